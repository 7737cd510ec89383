"""The control law's torque for known inputs, worked term by term from the paper (eq. 10-14, 16-19,
29, 36, 37 with paper notes 1-5), on the plain-Python law and on the controller FMU through FMI.

The reference below is written from the equations, not from controller_fmu: M0, C0 and G0 come
from the Lagrangian derivation of tests/reference_math.py (the paper's arm as physical links).

Only the first two samples are used, so that the test does not depend on how D^a is computed over
a long history: every Grunwald-Letnikov variant whose samples before t = 0 are zero gives
    D^a e_0 = h^-a e_0,   D^a e_1 = h^-a (e_1 + w_1 e_0) with w_1 = -a.

Tolerance: the reference adds the same terms in another order, so it differs from the module by a
few ulp of the largest term (torques of order 100 N.m -> ~1e-13); 1e-12 relative with 1e-10 N.m
absolute leaves a margin, while every term checked contributes at least 1e-4 N.m
(`_assert_each_term_matters`), a million times the tolerance.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from armcosim.robot_model.closed_form import ArmParameters
from armcosim.controller_fmu.gains import JointGains

import reference_math as ref
from helpers import SingleFmu, paper_law, settings_and_gains

H = 1e-3
#: Gains all different from one another and from Section V's, so that swapping two (m1 and m2,
#: eta1 and eta2, b1 and b2, ...) or reading a default changes the torque. a = 0.3 makes D^a e
#: differ clearly from e (at the paper's a = 0.001 it is 0.993 e).
GAINS = dict(m1=0.7, m2=0.4, a=0.3, l1=2.2, l2=1.4, k1_hat0=6.0, k2=0.3, k3_hat0=9.0, k4=0.2, eta1=40.0,
             eta2=65.0, b1=70.0, b2=95.0, v=0.2, h1=1.3, h2=0.7, b3_hat0=0.05, de_floor=1e-3)
#: Sample 0 and sample 1: (q, dq, q_ref, dq_ref, ddq_ref). dq at sample 1 is set by the test.
SAMPLE0 = ((0.1, -0.2), (0.3, 0.5), (0.4, 0.3), (1.1, -0.6), (-2.0, 1.5))
SAMPLE1_Q, SAMPLE1_REF = (0.1003, -0.1995), ((0.43, 0.32), (1.0, -0.7), (-2.2, 1.4))
#: The disturbance the observer sees on the first interval, in rad/s2 per joint (s_a of eq. 16).
OBSERVED = np.array([2.0, -1.5])
ARM = ref.DEFAULT_ARM
P = ARM.textbook_parameters()
TERMS = ("feedforward", "k1", "integral", "k3", "k4", "equivalent", "compensation")


def sign(x):
    return np.sign(np.asarray(x, dtype=float))


def torque_by_terms(variant: int, form: int, e, de, fractional, fractional_rate, k1, k3, integral, d_hat,
                    q, dq, ddq_ref) -> dict[str, np.ndarray]:
    """Each term of tau = M0 (ddq_d + R + E - d_hat) + C0 dq + G0, as a torque (N.m)."""
    g = GAINS
    m1, m2, l1, l2 = g["m1"], g["m2"], g["l1"], g["l2"]
    e, de = np.asarray(e, float), np.asarray(de, float)
    if variant == 3:
        s = de + m1 * ref.sig(e, l1)                                                  # NTSM, paper note 4
        equivalent = m1 * l1 * de * np.abs(e) ** (l1 - 1.0)                           # eq. 37
    else:
        s = fractional + m1 * ref.sig(e, l1) + m2 * ref.sig(de, l2)                   # eq. 10, paper note 1
        if form == 1:                                                                 # eq. 29 as printed
            equivalent = ref.sig(de, 2.0 - l2) * (fractional + m1 * l1 * np.abs(e) ** (l1 - 1.0)) / (l2 * m2)
        else:     # derived from eq. 11, paper note 3: (1/(l2 m2)) |de|^(1-l2) (D^(a+1) e + m1 l1 |e|^(l1-1) de)
            floored = np.maximum(np.abs(de), g["de_floor"])
            equivalent = floored ** (1.0 - l2) * (fractional_rate + m1 * l1 * np.abs(e) ** (l1 - 1.0) * de) / (l2 * m2)
    m0 = ref.inertia(ARM, q)
    accelerations = {
        "feedforward": np.asarray(ddq_ref, float),
        "k1": np.asarray(k1) * ref.sig(s, 0.5),                                       # eq. 12
        "integral": np.asarray(integral, float),
        "k3": np.asarray(k3) * s,
        "k4": g["k4"] * sign(s),
        "equivalent": equivalent,
        "compensation": -np.asarray(d_hat, float) if variant != 4 else np.zeros(2),   # controller 4: no d_hat
    }
    terms = {name: m0 @ value for name, value in accelerations.items()}
    terms["bias"] = ref.coriolis(ARM, q, dq) @ np.asarray(dq) + ref.gravity(ARM, q)
    terms["s"] = s
    return terms


def _total(terms) -> np.ndarray:
    return sum(value for name, value in terms.items() if name != "s")


def _assert_each_term_matters(terms, names) -> None:
    for name in names:
        assert np.max(np.abs(terms[name])) > 1e-4, name      # else the test could not see that term wrong


def expected_two_samples(variant: int, form: int, dq1) -> list[dict]:
    """The reference's torque and diagnostics at samples 0 and 1."""
    g, a = GAINS, GAINS["a"]
    q0, dq0, qr0, dqr0, ddqr0 = (np.array(x) for x in SAMPLE0)
    e0, de0 = qr0 - q0, dqr0 - dq0                                                    # eq. 8, paper note 2
    fractional0 = H ** -a * e0
    k1, k3 = np.full(2, g["k1_hat0"]), np.full(2, g["k3_hat0"])
    # Sample 0: no integral yet, no estimate yet (the observer starts on the measured velocity),
    # and the derived form's D^(a+1) e is zero (there is no earlier D^a e to difference).
    terms0 = torque_by_terms(variant, form, e0, de0, fractional0, np.zeros(2), k1, k3, np.zeros(2), np.zeros(2),
                             q0, dq0, ddqr0)
    tau0, s0 = _total(terms0), terms0["s"]
    # The torque tau0 acts until sample 1; the observer's model of that interval (eq. 17).
    a_nominal0 = np.linalg.solve(ref.inertia(ARM, q0), tau0 - ref.coriolis(ARM, q0, dq0) @ dq0 - ref.gravity(ARM, q0))
    # Explicit Euler over [t0, t1] of eq. 12's integral and of eq. 13-14 (controller 2: fixed gains, eq. 36).
    integral1 = H * g["k2"] * sign(s0)
    if variant != 2:
        common = g["m2"] * g["l2"] * np.abs(de0) ** (g["l2"] - 1.0)
        k1 = k1 + H * g["eta1"] * common * np.abs(s0) ** 1.5                          # eq. 13
        k3 = k3 + H * g["eta2"] * common * np.abs(s0) ** 2                            # eq. 14
    # Sample 1. Observer (eq. 16-19 sampled, paper note 7): m_hat1 = dq0 + h (d_hat0 + a_nominal0),
    # z = dq - m_hat, s_a = (z1 - z0) / h with z0 = 0, then d_hat and b3_hat by Euler.
    q1, (qr1, dqr1, ddqr1) = np.array(SAMPLE1_Q), (np.array(x) for x in SAMPLE1_REF)
    m_hat1 = dq0 + H * a_nominal0
    s_a = (dq1 - m_hat1) / H
    d_hat1 = H * (g["b1"] * ref.sig(s_a, g["h1"]) + g["b2"] * ref.sig(s_a, g["h2"]) + g["b3_hat0"] * sign(s_a))
    e1, de1 = qr1 - q1, dqr1 - dq1
    fractional1 = H ** -a * (e1 - a * e0)
    terms1 = torque_by_terms(variant, form, e1, de1, fractional1, (fractional1 - fractional0) / H, k1, k3, integral1,
                             d_hat1, q1, dq1, ddqr1)
    return [dict(terms=terms0, tau=tau0, s=s0, e=e0, d_hat=np.zeros(2), k1=np.full(2, g["k1_hat0"]),
                 k3=np.full(2, g["k3_hat0"])),
            dict(terms=terms1, tau=_total(terms1), s=terms1["s"], e=e1, d_hat=d_hat1, k1=k1, k3=k3, s_a=s_a)]


def second_velocity() -> np.ndarray:
    """dq at sample 1 such that the observer sees OBSERVED on the first interval: dq1 = m_hat1 + h OBSERVED."""
    q0, dq0 = (np.array(x) for x in SAMPLE0[:2])
    tau0 = _total(expected_two_samples(1, 1, np.zeros(2))[0]["terms"])      # sample 0 is the same for dq1 = 0
    a_nominal0 = np.linalg.solve(ref.inertia(ARM, q0), tau0 - ref.coriolis(ARM, q0, dq0) @ dq0 - ref.gravity(ARM, q0))
    return dq0 + H * (a_nominal0 + OBSERVED)


def _run_law(variant: int, form: int, samples) -> list[dict]:
    law = paper_law(ArmParameters(**P), variant=variant, equivalent_form=form, **GAINS)
    outputs = []
    for q, dq, q_ref, dq_ref, ddq_ref in samples:
        o = law.step(H, q, dq, q_ref, dq_ref, ddq_ref)
        outputs.append(dict(tau=o.torque, s=o.sliding_variable, e=o.tracking_error, d_hat=o.disturbance_estimate,
                            k1=o.k1_hat, k3=o.k3_hat))
    return outputs


def _run_fmu(path, variant: int, form: int, samples) -> list[dict]:
    names = [f"{n}[{i}]" for n in ("tau", "s", "e", "d_hat", "k1_hat", "k3_hat") for i in (1, 2)]
    outputs = []
    with SingleFmu(path, {"variant": variant, "equivalent_form": form, **GAINS, **P}) as fmu:
        for k, sample in enumerate(samples):
            fmu.set_values({f"{n}[{i}]": sample[j][i - 1] for j, n in enumerate(("q", "dq", "q_ref", "dq_ref",
                                                                                   "ddq_ref")) for i in (1, 2)})
            fmu.step(k * H, H)
            v = fmu.get(*names)
            outputs.append(dict(tau=v[0:2], s=v[2:4], e=v[4:6], d_hat=v[6:8], k1=v[8:10], k3=v[10:12]))
    return outputs


CASES = [(1, 1), (1, 2), (2, 1), (3, 1), (4, 1), (4, 2)]


def _check(outputs, variant: int, form: int, dq1) -> None:
    expected = expected_two_samples(variant, form, dq1)
    for k, (got, want) in enumerate(zip(outputs, expected)):
        for key in ("e", "s", "d_hat", "k1", "k3", "tau"):
            np.testing.assert_allclose(got[key], want[key], rtol=1e-12, atol=1e-10, err_msg=f"sample {k}: {key}")


def _samples(dq1) -> list:
    return [SAMPLE0, (SAMPLE1_Q, tuple(float(v) for v in dq1), *SAMPLE1_REF)]


@pytest.mark.parametrize("variant, form", CASES)
def test_two_samples_of_the_law_match_the_paper_term_by_term(variant, form):
    dq1 = second_velocity()
    expected = expected_two_samples(variant, form, dq1)
    # Every term of the law is large enough at one of the two samples for a wrong one to show.
    _assert_each_term_matters(expected[0]["terms"], ("feedforward", "k1", "k3", "k4", "equivalent", "bias"))
    _assert_each_term_matters(expected[1]["terms"], ("integral",) + (("compensation",) if variant != 4 else ()))
    if variant != 2:      # the adaptation of eq. 13-14 moves the gains measurably within one sample
        assert np.min(expected[1]["k1"] - GAINS["k1_hat0"]) > 1e-4 and np.min(expected[1]["k3"] - GAINS["k3_hat0"]) > 1e-4
    _check(_run_law(variant, form, _samples(dq1)), variant, form, dq1)


@pytest.mark.parametrize("variant, form", CASES)
def test_two_samples_of_the_controller_fmu_match_the_paper(controller_fmu, variant, form):
    dq1 = second_velocity()
    _check(_run_fmu(controller_fmu, variant, form, _samples(dq1)), variant, form, dq1)


def test_observer_sees_the_disturbance_of_the_first_interval():
    # By construction of dq1 the observer's sliding variable at sample 1 is OBSERVED: it uses the
    # torque of sample 0 (the one that acted over the interval), not an earlier one.
    dq1 = second_velocity()
    np.testing.assert_allclose(expected_two_samples(1, 1, dq1)[1]["s_a"], OBSERVED, rtol=1e-9)
    law = paper_law(ArmParameters(**P), **GAINS)
    for sample in _samples(dq1):
        law.step(H, *sample)
    np.testing.assert_allclose(law.observer.state.sliding_variable, OBSERVED, rtol=1e-9)  # h^-1 amplifies rounding


def test_a_restored_law_continues_exactly_as_the_original():
    # FMU state save and restore carry the law's whole state: a fresh law given the saved state
    # produces the same outputs, bit for bit, as the one that kept going.
    values = dict(GAINS, variant=1, equivalent_form=2, fo_memory_length=7, a=0.4)
    original = paper_law(ArmParameters(**P), **values)

    def sample(k):
        t = k * H
        return ((0.2 * math.sin(t), -0.1 + t), (0.2 * math.cos(t), 1.0), (math.sin(3 * t), math.cos(3 * t)),
                (3 * math.cos(3 * t), -3 * math.sin(3 * t)), (-9 * math.sin(3 * t), -9 * math.cos(3 * t)))

    for k in range(12):
        original.step(H, *sample(k))
    restored = paper_law(ArmParameters(**P), **values)
    restored.restore(original.state())
    for k in range(12, 24):
        assert restored.step(H, *sample(k)) == original.step(H, *sample(k))
    # The saved state is a snapshot: restoring it into a second law after the first has run on
    # from it gives the same outputs again (no list of the state is shared with a running law).
    saved = original.state()
    first, second = paper_law(ArmParameters(**P), **values), paper_law(ArmParameters(**P), **values)
    first.restore(saved)
    outputs = [first.step(H, *sample(k)) for k in range(24, 30)]
    second.restore(saved)
    assert [second.step(H, *sample(k)) for k in range(24, 30)] == outputs


@pytest.mark.parametrize("variant", [1, 2, 3, 4])
def test_an_arm_at_rest_on_its_reference_gets_the_gravity_torque_only(variant):
    # e = de = 0 and ddq_d = 0: s = 0 and D^a e = 0, so every switching term is sign(0) = 0, the
    # equivalent term is 0 and, as dq stays 0, the observer sees no disturbance: tau = G0(q).
    q = (0.4, -0.9)
    law = paper_law(ArmParameters(**P), variant=variant, **GAINS)
    for _ in range(4):
        o = law.step(H, q, (0.0, 0.0), q, (0.0, 0.0), (0.0, 0.0))
        np.testing.assert_allclose(o.torque, ref.gravity(ARM, q), rtol=1e-13)
        assert o.sliding_variable == (0.0, 0.0) and o.disturbance_estimate == (0.0, 0.0)
        assert o.k1_hat == (GAINS["k1_hat0"],) * 2 and o.k3_hat == (GAINS["k3_hat0"],) * 2


@pytest.mark.parametrize("variant", [1, 2])
def test_integral_and_adaptive_gains_accumulate_sample_after_sample(variant):
    # Explicit Euler of eq. 12's integral and eq. 13-14 over many samples, from the law's own s
    # (its value is checked against the paper above): int_k = h k2 sum sign(s_j),
    # k1_k = k1_0 + h eta1 m2 l2 sum |de_j|^(l2-1) |s_j|^1.5, k3 likewise with eta2 and s_j^2.
    g = GAINS
    law = paper_law(ArmParameters(**P), variant=variant, **g)
    integral, k1, k3 = np.zeros(2), np.full(2, g["k1_hat0"]), np.full(2, g["k3_hat0"])
    for k in range(8):
        q, dq = (0.1 + 0.01 * k, -0.2), (0.3 - 0.1 * k, 0.5 + 0.2 * k)
        q_ref, dq_ref = (0.4, 0.3 - 0.05 * k), (1.1, -0.6 + 0.1 * k * k)
        o = law.step(H, q, dq, q_ref, dq_ref, (0.0, 0.0))
        np.testing.assert_allclose(o.k1_hat, k1, rtol=1e-13)
        np.testing.assert_allclose(o.k3_hat, k3, rtol=1e-13)
        s, de = np.array(o.sliding_variable), np.array(dq_ref) - np.array(dq)
        integral = integral + H * g["k2"] * np.sign(s)
        if variant != 2:
            common = g["m2"] * g["l2"] * np.abs(de) ** (g["l2"] - 1.0)
            k1, k3 = k1 + H * g["eta1"] * common * np.abs(s) ** 1.5, k3 + H * g["eta2"] * common * s ** 2
    np.testing.assert_allclose(law.state()["switching_integral"], integral, rtol=1e-13)
    assert abs(integral[1]) > 2 * H * g["k2"]          # the sum really accumulated over samples


def test_initial_outputs_and_refused_gains():
    from armcosim.controller_fmu.control_law import initial_output

    o = initial_output((JointGains(k1_hat0=6.5, k3_hat0=2.5, b3_hat0=0.125, d_hat0=0.75),) * 2)
    assert (o.torque, o.tracking_error, o.sliding_variable, o.observer_sliding_variable) == ((0.0, 0.0),) * 4
    assert (o.k1_hat, o.k3_hat, o.b3_hat, o.disturbance_estimate) == ((6.5, 6.5), (2.5, 2.5), (0.125, 0.125),
                                                                      (0.75, 0.75))
    with pytest.raises(ValueError, match=r"^joint 1: m1 = -1.0 .*; joint 1: l2 = 2.5 .*; joint 2: m1 = -1.0 "):
        paper_law(ArmParameters(**P), m1=-1.0, l2=2.5)


def test_sig_and_sign_at_the_points_that_matter():
    from armcosim.controller_fmu.gains import sig, sign as module_sign

    assert [module_sign(x) for x in (-2.0, -0.0, 0.0, 1e-300, 3.0)] == [-1, 0, 0, 1, 1]
    assert [sig(x, 0.5) for x in (-4.0, -1.0, 0.0, 1.0, 4.0)] == [-2.0, -1.0, 0.0, 1.0, 2.0]
    assert sig(0.0, 1.5) == 0.0 and sig(-8.0, 1.0 / 3.0) == pytest.approx(-2.0, rel=1e-15)


@pytest.mark.parametrize("memory", [0, 3])
def test_the_law_takes_the_d_a_its_memory_length_asks_for(memory):
    # fo_memory_length = 0: D^a from t = 0; N > 0: the GL sum over the last N samples only. Five
    # samples of e (two joints) against the sums written out here with w_0 = 1, w_1 = -a,
    # w_2 = a (a - 1) / 2, w_3 = w_2 (1 - (a + 1) / 3), w_4 = w_3 (1 - (a + 1) / 4).
    from armcosim.controller_fmu.control_law import fractional_derivative

    a, h = GAINS["a"], H
    derivative = fractional_derivative(settings_and_gains(fo_memory_length=memory, **GAINS)[0], h, 2)
    w = [1.0, -a, a * (a - 1) / 2]
    w += [w[2] * (1 - (a + 1) / 3)]
    w += [w[3] * (1 - (a + 1) / 4)]
    errors = [(0.3, -0.1), (0.25, 0.05), (-0.4, 0.2), (0.1, 0.7), (0.6, -0.3)]
    for k, e in enumerate(errors):
        got = derivative.update(e)
        lags = range(min(k + 1, memory or k + 1))
        for joint in range(2):
            expected = h ** -a * sum(w[j] * errors[k - j][joint] for j in lags)
            assert got[joint] == pytest.approx(expected, rel=1e-13, abs=1e-12), (k, joint)   # a few ulp of h^-a |e|


def test_a_state_saved_before_the_first_sample_restores_a_fresh_law():
    # Before its first sample the law has no D^a yet (the step fixes it): a state saved then, restored
    # into a law that has run, must give what a fresh law gives (the two-sample reference of this
    # module is the check of what that is; here only the equality with a fresh law).
    arm = ArmParameters(**P)
    fresh, used = paper_law(arm, **GAINS), paper_law(arm, **GAINS)
    for sample in _samples((0.2, -0.1)):
        used.step(H, *sample)
    used.restore(paper_law(arm, **GAINS).state())
    for sample in _samples((0.2, -0.1)):
        assert used.step(H, *sample) == fresh.step(H, *sample)
