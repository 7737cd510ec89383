"""state()/restore(): JSON round trip continues bit-identically; malformed states raise ValueError."""
import json
import math
import re

import pytest

from armcosim.controller_fmu.fractional import (
    FullHistoryGrunwaldLetnikov,
    TruncatedGrunwaldLetnikov,
)


def feed(d, start, count):
    return [d.update((math.sin(0.01 * k), math.exp(-0.001 * k))) for k in range(start, start + count)]


@pytest.mark.parametrize("make", [lambda: FullHistoryGrunwaldLetnikov(0.7, 2, 1e-3),
                                  lambda: TruncatedGrunwaldLetnikov(0.7, 2, 1e-3, memory_length=50)])
def test_round_trip_bit_identical(make):
    a = make()
    feed(a, 0, 3000)
    saved = json.loads(json.dumps(a.state()))
    expected = feed(a, 3000, 2000)
    b = make()
    b.restore(saved)
    assert feed(b, 3000, 2000) == expected
    a.restore(saved)                      # restoring into a used instance rewinds it
    assert feed(a, 3000, 2000) == expected


def without(state, key):
    s = dict(state)
    del s[key]
    return s


def malformed(state):
    """(label, bad state, the exact message): each names the key, the value found and what it must be."""
    m, active = state["mode_count"], len(state["modes"][0])
    ok_rows = [[0.0] * 5, [0.0] * 5]
    yield "not a dict", [1, 2], "state must be a dict, got list"
    yield "missing kind", without(state, "kind"), "state['kind'] = None, expected 'gl-full-soe-v2'"
    yield "other kind", dict(state, kind="gl-truncated-v1"), \
        "state['kind'] = 'gl-truncated-v1', expected 'gl-full-soe-v2'"
    for key in ["order", "step", "direct_lags", "mode_count"]:
        yield f"missing {key}", without(state, key), f"state lacks {key!r}"
    yield "other order", dict(state, order=0.5), "state['order'] = 0.5 does not match this instance (0.7)"
    yield "other step", dict(state, step=2e-3), "state['step'] = 0.002 does not match this instance (0.001)"
    yield "other window", dict(state, direct_lags=9), "state['direct_lags'] = 9 does not match this instance (8)"
    yield "float mode count", dict(state, mode_count=float(m)), \
        f"state['mode_count'] = {float(m)!r} does not match this instance ({m})"
    count_rule = "must be an int in [0, 2**53)"
    for label, count in [("missing", None), ("float", 1000.0), ("bool", True), ("negative", -1), ("2**53", 2 ** 53)]:
        bad = without(state, "count") if count is None else dict(state, count=count)
        yield f"{label} count", bad, f"state['count'] = {count!r} {count_rule}"
    lumped = state["lumped"]
    for label, value in [("missing", None), ("one more", lumped + 1), ("one less", lumped - 1), ("float", float(lumped))]:
        bad = without(state, "lumped") if value is None else dict(state, lumped=value)
        yield f"{label} lumped", bad, f"state['lumped'] = {value!r} is inconsistent with count = 1000 (must be {lumped})"
    for key, rows, cols in [("history", 2, 8), ("modes", 2, active), ("moments", 2, 5)]:
        good_rows = state[key]
        yield f"missing {key}", without(state, key), f"state[{key!r}] must be a list of {rows} lists"
        yield f"string {key}", dict(state, **{key: "abc"}), f"state[{key!r}] must be a list of {rows} lists"
        yield f"tuple {key}", dict(state, **{key: tuple(good_rows)}), f"state[{key!r}] must be a list of {rows} lists"
        yield f"one channel of {key}", dict(state, **{key: good_rows[:1]}), f"state[{key!r}] must be a list of {rows} lists"
        yield f"short {key} row", dict(state, **{key: [good_rows[0], good_rows[1][:-1]]}), \
            f"state[{key!r}][1] must be a list of {cols} numbers"
        yield f"long {key} row", dict(state, **{key: [good_rows[0] + [0.0], good_rows[1]]}), \
            f"state[{key!r}][0] must be a list of {cols} numbers"
        yield f"tuple {key} row", dict(state, **{key: [tuple(good_rows[0]), good_rows[1]]}), \
            f"state[{key!r}][0] must be a list of {cols} numbers"
    for value in ["x", True, None, math.nan, math.inf, -math.inf]:
        bad_rows = [list(ok_rows[0]), [0.0, 0.0, 0.0, value, 0.0]]   # full length: the value itself is refused
        yield f"{value!r} in moments", dict(state, moments=bad_rows), \
            f"state['moments'][1] holds {value!r}, not a finite number"


def test_malformed_states_are_refused_naming_key_value_and_rule():
    d = FullHistoryGrunwaldLetnikov(0.7, 2, 1e-3)
    feed(d, 0, 1000)
    good = d.state()
    before = json.dumps(good)
    for label, bad, message in malformed(good):
        with pytest.raises(ValueError) as refused:
            d.restore(bad)
        assert str(refused.value) == message, label
    assert json.dumps(d.state()) == before     # failed restores leave the state unchanged
    fresh = FullHistoryGrunwaldLetnikov(0.7, 2, 1e-3)
    fresh.restore(good)
    assert feed(d, 1000, 10) == feed(fresh, 1000, 10)


def test_bad_construction_names_the_parameter_and_its_range():
    cases = [((0.0, 2, 1e-3), {}, "order = 0.0 must be in (0, 1)"),
             ((1.0, 2, 1e-3), {}, "order = 1.0 must be in (0, 1)"),
             ((math.nan, 2, 1e-3), {}, "order = nan must be in (0, 1)"),
             ((0.5, 2, 0.0), {}, "step = 0.0 must be a positive finite number"),
             ((0.5, 2, -1e-3), {}, "step = -0.001 must be a positive finite number"),
             ((0.5, 2, math.inf), {}, "step = inf must be a positive finite number"),
             ((0.5, 0, 1e-3), {}, "channels = 0 and direct_lags = 8 must be >= 1"),
             ((0.5, 2, 1e-3), {"direct_lags": 0}, "channels = 2 and direct_lags = 0 must be >= 1")]
    limits = "spacing, tolerance and lump must be > 0 and max_lag >= 1"
    cases += [((0.5, 2, 1e-3), {key: value}, limits) for key, value in
              [("spacing", 0.0), ("tolerance", 0.0), ("lump", 0.0), ("max_lag", 0.5)]]
    for args, options, message in cases:
        with pytest.raises(ValueError) as refused:
            FullHistoryGrunwaldLetnikov(*args, **options)
        assert str(refused.value) == message
    for options in ({"direct_lags": 1}, {"max_lag": 1.0}):      # the edges of the ranges are allowed
        assert FullHistoryGrunwaldLetnikov(0.5, 1, 1e-3, **options).update((1.0,)) == [1e-3 ** -0.5]   # w_0 h^-a
    with pytest.raises(ValueError) as refused:
        TruncatedGrunwaldLetnikov(0.5, 0, 1e-3)
    assert str(refused.value) == "channels = 0 and memory_length = 1000 must be >= 1"


def test_truncated_state_is_checked_as_the_full_one():
    d = TruncatedGrunwaldLetnikov(0.7, 2, 1e-3, memory_length=50)
    feed(d, 0, 100)
    good = d.state()
    for bad, message in [(dict(good, kind="gl-full-soe-v2"), "state['kind'] = 'gl-full-soe-v2', expected 'gl-truncated-v1'"),
                         (dict(good, memory_length=60), "state['memory_length'] = 60 does not match this instance (50)"),
                         (without(good, "memory_length"), "state lacks 'memory_length'"),
                         (dict(good, history=[good["history"][0], good["history"][1][:49]]),
                          "state['history'][1] must be a list of 50 numbers")]:
        with pytest.raises(ValueError) as refused:
            d.restore(bad)
        assert str(refused.value) == message
    assert d.state() == good


def lumped_by_rule(nodes, count):
    """Mode i is lumped while x_i * (oldest lag) <= delta = 0.01; after `count` samples left the
    direct window the oldest lag is count - 1 (fractional.py, "Method")."""
    return sum(1 for x in nodes if x * (count - 1) <= 0.01)


@pytest.mark.parametrize("count", [0, 1, 2, 10, 1000, 123_456, 10 ** 9, 10 ** 14, 10 ** 15, 2 ** 53 - 1])
def test_restore_takes_the_lumped_count_of_the_rule_and_no_other(count):
    d = FullHistoryGrunwaldLetnikov(0.7, 2, 1e-3)
    m = d.mode_count
    lumped = lumped_by_rule(d._nodes, count)
    assert (lumped == m) == (count <= 1) and (lumped == 0) == (count >= 10 ** 15)   # x_0 = 2.8e-17: 0.01 / x_0 = 3.5e14

    def state(lumped):
        return {"kind": "gl-full-soe-v2", "order": 0.7, "step": 1e-3, "direct_lags": 8, "mode_count": m,
                "count": count, "lumped": lumped, "history": [[0.0] * 8] * 2,
                "modes": [[0.0] * (m - lumped)] * 2, "moments": [[0.0] * 5] * 2}
    d.restore(state(lumped))
    assert d.state()["count"] == count and d.active_mode_count == m - lumped
    for other in (lumped - 1, lumped + 1):
        if 0 <= other <= m:
            with pytest.raises(ValueError, match=re.escape(f"(must be {lumped})")):
                d.restore(state(other))


def test_state_holds_the_samples_and_their_moments():
    """After n samples: count = n, the last N0 samples newest first, and per channel the moments
    T_p = sum_m m^p v_(n-1-m) of the samples v that left the window (v_i = x_(i-N0), zero before),
    summed here directly. Integer samples keep every sum exact in doubles (T_4 < 3 * 1000^5 / 5)."""
    n, n0 = 1000, 8
    samples = [((k * 7) % 5 - 2, (k * 3) % 7 - 3) for k in range(n)]
    d = FullHistoryGrunwaldLetnikov(0.7, 2, 1e-3)
    for x in samples:
        d.update(x)
    state = d.state()
    assert state["count"] == n
    lumped = lumped_by_rule(d._nodes, n)
    assert state["lumped"] == lumped and d.active_mode_count == d.mode_count - lumped
    flat = d.flat_state()
    assert flat[:2] == [float(n), float(lumped)]
    width = n0 + d.mode_count + 5            # C layout per channel: history, z (lumped slots zero), moments
    assert len(flat) == 2 + 2 * width
    for channel in range(2):
        history = [float(samples[n - 1 - j][channel]) for j in range(n0)]
        left = [0.0] * n0 + [float(x[channel]) for x in samples[: n - n0]]    # v_i, i = 0 .. n-1
        moments = [float(sum(m ** p * left[n - 1 - m] for m in range(n))) for p in range(5)]
        assert state["history"][channel] == history
        assert state["moments"][channel] == moments
        block = flat[2 + channel * width: 2 + (channel + 1) * width]
        assert block[:n0] == history
        assert block[n0: n0 + lumped] == [0.0] * lumped
        assert block[n0 + lumped: n0 + d.mode_count] == state["modes"][channel]
        assert block[-5:] == moments


def test_a_state_updated_at_an_activation_boundary_is_restorable():
    # Mode i is activated by the update at which (samples already out of the window) > threshold_i
    # (fractional.py: "lumped while count - 1 <= this"); restore() must apply the same strict rule.
    # The rule matters where a threshold 0.01 / x_i is an integer a count can equal: for a = 0.5 the
    # slowest modes' thresholds (3.9e15, 1.6e15, 6.4e14) are integers in doubles.
    d = FullHistoryGrunwaldLetnikov(0.5, 1, 1e-3)
    boundaries = [int(t) for t in d._thresholds if t.is_integer() and t < 2 ** 53 - 2]
    assert len(boundaries) == 3
    for count in boundaries:
        lumped = sum(1 for t in d._thresholds if count - 1 <= t)
        d.restore({"kind": "gl-full-soe-v2", "order": 0.5, "step": 1e-3, "direct_lags": 8,
                   "mode_count": d.mode_count, "count": count, "lumped": lumped, "history": [[0.0] * 8],
                   "modes": [[0.0] * (d.mode_count - lumped)], "moments": [[0.0] * 5]})
        d.update((1.0,))                       # count -> count + 1: the mode at `count` stays lumped
        after = d.state()
        assert after["lumped"] == sum(1 for t in d._thresholds if count <= t) == lumped
        FullHistoryGrunwaldLetnikov(0.5, 1, 1e-3).restore(after)


def test_the_slowest_mode_is_activated_last_and_then_every_mode_is_explicit():
    # a = 0.7: the slowest mode (x_0 = 2.8e-17) leaves its Taylor regime after 0.01 / x_0 = 3.5e14
    # samples. From a state with only it lumped, the next update activates it, from its moments
    # z_0 = C_0 (T0 - x_0 T1 + ...): with the moments all zero here z_0 = 0, and the output of a unit
    # sample is w_0 h^-a. Then no mode is lumped and the state has every z_i.
    d = FullHistoryGrunwaldLetnikov(0.7, 1, 1e-3)
    m = d.mode_count
    count = int(0.01 / d._nodes[0]) + 2
    assert sum(1 for x in d._nodes if x * (count - 1) <= 0.01) == 0 and \
        sum(1 for x in d._nodes if x * (count - 2) <= 0.01) == 1
    d.restore({"kind": "gl-full-soe-v2", "order": 0.7, "step": 1e-3, "direct_lags": 8, "mode_count": m,
               "count": count - 1, "lumped": 1, "history": [[0.0] * 8], "modes": [[0.0] * (m - 1)],
               "moments": [[0.0] * 5]})
    assert d.update((1.0,)) == [1e-3 ** -0.7]
    state = d.state()
    assert (state["count"], state["lumped"], len(state["modes"][0])) == (count, 0, m)
    assert d.active_mode_count == m and len(d.flat_state()) == 2 + 8 + m + 5
    # From then on the explicit modes alone carry the sample: lag j gives h^-a w_j (w_j written out
    # by the recurrence here; within the SOE's 3e-12 of test_fractional.py).
    w = [1.0]
    for j in range(1, 21):
        w.append(w[-1] * (1.0 - 1.7 / j))
        out = d.update((0.0,))[0]
        assert abs(out - 1e-3 ** -0.7 * w[j]) <= 3e-12 * 1e-3 ** -0.7 * abs(w[j]), j
