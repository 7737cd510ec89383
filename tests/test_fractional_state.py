"""state()/restore(): JSON round trip continues bit-identically; malformed states raise ValueError."""
import json
import math

import pytest

from armcosim.controller_fmu.fractional import (
    FullHistoryGrunwaldLetnikov,
    GrunwaldLetnikovDerivative,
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


def test_alias():
    assert GrunwaldLetnikovDerivative is FullHistoryGrunwaldLetnikov


def malformed(state):
    yield "not a dict", [1, 2]
    for key in ["kind", "order", "history", "modes", "moments", "mode_count", "count", "lumped"]:
        s = dict(state); del s[key]; yield f"missing {key}", s
    s = dict(state, order=0.5); yield "other order", s
    s = dict(state, step=2e-3); yield "other step", s
    s = dict(state, mode_count=float(state["mode_count"])); yield "float count", s
    s = dict(state, history=state["history"][:1]); yield "one channel", s
    s = dict(state, modes=[m[:-1] for m in state["modes"]]); yield "short modes", s
    s = dict(state, moments=[[0.0, 0.0, "x"], [0.0, 0.0, 0.0]]); yield "string", s
    s = dict(state, moments=[[0.0, 0.0, True], [0.0, 0.0, 0.0]]); yield "bool", s
    s = dict(state, moments=[[0.0, 0.0, math.nan], [0.0, 0.0, 0.0]]); yield "nan", s
    s = dict(state, history="abc"); yield "string history", s
    s = dict(state, count=float(state["count"])); yield "float count", s
    s = dict(state, count=-1); yield "negative count", s
    s = dict(state, count=state["count"] * 1000); yield "count inconsistent with lumped", s
    s = dict(state, lumped=state["lumped"] + 1); yield "lumped inconsistent", s


def test_malformed_states_raise_value_error():
    d = FullHistoryGrunwaldLetnikov(0.7, 2, 1e-3)
    feed(d, 0, 1000)
    good = d.state()
    before = json.dumps(good)
    for label, bad in malformed(good):
        with pytest.raises(ValueError):
            d.restore(bad)
    assert json.dumps(d.state()) == before     # failed restores leave the state unchanged


def test_bad_construction():
    for args in [(0.0, 2, 1e-3), (1.0, 2, 1e-3), (0.5, 0, 1e-3), (0.5, 2, 0.0), (0.5, 2, math.inf)]:
        with pytest.raises(ValueError):
            FullHistoryGrunwaldLetnikov(*args)
