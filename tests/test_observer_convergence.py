"""The AFSMDO (eq. 16-19) converging on known disturbances, in a closed loop written in the test.

The loop is the nominal arm of tests/reference_math.py (Lagrangian M0, C0, G0) with a known
lumped disturbance d(t) added in acceleration units, as eq. 7 defines it:
    dq_k+1 = dq_k + h (M0^-1 (tau_k - C0 dq_k - G0) + d(t_k)),   q_k+1 = q_k + h dq_k+1,
driven by the controller (the plain-Python law, and the controller FMU through FMI) tracking
Section V's reference with Section V's gains. Then the observer's sliding variable over each
interval is exactly d - d_hat (eq. 20), whatever torque the law chose, so these tests check the
observer and the torque it is told about, not the surface or D^a.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from armcosim.robot_model.closed_form import ArmParameters
from armcosim.controller_fmu.gains import JointGains

import reference_math as ref
from helpers import SingleFmu, paper_law

H = 1e-3
ARM = ref.DEFAULT_ARM
#: Section V's observer gains (written here, not read from the code).
B1, B2, H1, H2 = 80.0, 80.0, 1.2, 0.8
#: Fixed-time bound of the continuous observer: for de/dt = -b1 sig^h1(e) - b2 sig^h2(e),
#: T <= 1/(b1 (h1 - 1)) + 1/(b2 (1 - h2)) from any initial error (Polyakov 2012, Lemma 1): 0.125 s.
FIXED_TIME = 1.0 / (B1 * (H1 - 1.0)) + 1.0 / (B2 * (1.0 - H2))


def _reference(t: float):
    """Section V's q_d1 = sin 3t, q_d2 = cos 3t and their derivatives, written out."""
    return ((math.sin(3 * t), math.cos(3 * t)), (3 * math.cos(3 * t), -3 * math.sin(3 * t)),
            (-9 * math.sin(3 * t), -9 * math.cos(3 * t)))


def _law_controller():
    law = paper_law(ArmParameters())

    def step(k, q, dq, q_ref, dq_ref, ddq_ref):
        o = law.step(H, q, dq, q_ref, dq_ref, ddq_ref)
        return np.array(o.torque), np.array(o.disturbance_estimate)
    return step, lambda: None


def _fmu_controller(path):
    fmu = SingleFmu(path)

    def step(k, q, dq, q_ref, dq_ref, ddq_ref):
        fmu.set_values({f"{n}[{i}]": v[i - 1] for n, v in (("q", q), ("dq", dq), ("q_ref", q_ref),
                                                            ("dq_ref", dq_ref), ("ddq_ref", ddq_ref)) for i in (1, 2)})
        fmu.step(k * H, H)
        values = fmu.get("tau[1]", "tau[2]", "d_hat[1]", "d_hat[2]")
        return np.array(values[:2]), np.array(values[2:])
    return step, fmu.close


def observer_errors(controller, disturbance, steps: int) -> np.ndarray:
    """d(t_k) - d_hat_k for k = 0 .. steps-1 in the loop of the module docstring."""
    step, close = controller
    q, dq, errors = np.zeros(2), np.zeros(2), []
    try:
        for k in range(steps):
            t = k * H
            tau, d_hat = step(k, tuple(map(float, q)), tuple(map(float, dq)), *_reference(t))
            d = disturbance(t)
            errors.append(d - d_hat)
            a_nominal = np.linalg.solve(ref.inertia(ARM, q), tau - ref.coriolis(ARM, q, dq) @ dq - ref.gravity(ARM, q))
            dq = dq + H * (a_nominal + d)
            q = q + H * dq
    finally:
        close()
    return np.array(errors)


def constant(t: float) -> np.ndarray:
    return np.array([3.0, -2.0])


AMPLITUDE, FREQUENCY = np.array([2.0, 1.5]), 1.0


def sinusoid(t: float) -> np.ndarray:
    return AMPLITUDE * np.sin(2 * math.pi * FREQUENCY * t + np.array([0.0, 0.3]))


def _check_constant(errors: np.ndarray) -> None:
    # From any initial error the continuous observer is exact by FIXED_TIME; the sampled one then
    # chatters in a band set by the sign and h2 terms: measured 2.05e-6 / 1.49e-6 rad/s2 (the
    # fixed point of x = h b2 x^h2 alone is (h b2)^(1/(1-h2)) = 3.3e-6). 1.5x the measured band.
    # Using the previous sample's torque in eq. 17 leaves 0.24 / 0.03 here.
    settled = errors[int(math.ceil(FIXED_TIME / H)):]
    assert np.all(np.abs(settled) <= np.array([3.1e-6, 2.3e-6])), np.abs(settled).max(axis=0)
    assert np.all(np.abs(errors[0]) == [3.0, 2.0])        # d_hat(0) = 0: the start is the whole disturbance


def _sinusoid_bound() -> np.ndarray:
    # Theory: once settled, e = d - d_hat obeys de/dt = d' - (b1 sig^h1(e) + b2 sig^h2(e) + b3 sign(e)),
    # so at a maximum of |e| (de/dt = 0) b1 |e|^h1 + b2 |e|^h2 <= |d'|max (b3 >= 0 only helps), and the
    # sampled estimate lags d by one sample (s_a is d of the previous interval): + h |d'|max.
    rate = AMPLITUDE * 2 * math.pi * FREQUENCY
    peak = np.array([brentq(lambda x, r=r: B1 * x ** H1 + B2 * x ** H2 - r, 0.0, 10.0) for r in rate])
    return peak + H * rate


def _check_sinusoid(errors: np.ndarray) -> None:
    # Measured 0.068 / 0.050 rad/s2 against the bound's 0.081 / 0.059 (1.2x on both); the
    # previous sample's torque in eq. 17 gives 0.135 / 0.112.
    settled = errors[int(math.ceil(FIXED_TIME / H)):]
    assert np.all(np.abs(settled).max(axis=0) <= _sinusoid_bound()), (np.abs(settled).max(axis=0), _sinusoid_bound())


def test_sinusoid_bound_is_the_theory():
    np.testing.assert_allclose(_sinusoid_bound(), [0.0810, 0.0591], atol=5e-4)
    assert FIXED_TIME == pytest.approx(0.125, rel=1e-12)


def test_law_observer_converges_on_a_constant_disturbance():
    _check_constant(observer_errors(_law_controller(), constant, 400))


def test_law_observer_tracks_a_sinusoidal_disturbance():
    _check_sinusoid(observer_errors(_law_controller(), sinusoid, 1200))


def test_controller_fmu_observer_converges_on_a_constant_disturbance(controller_fmu):
    _check_constant(observer_errors(_fmu_controller(controller_fmu), constant, 400))


def test_controller_fmu_observer_tracks_a_sinusoidal_disturbance(controller_fmu):
    _check_sinusoid(observer_errors(_fmu_controller(controller_fmu), sinusoid, 1200))


def test_three_samples_of_the_observer_by_hand():
    # Eq. 16-19 sampled (paper note 7), worked out sample by sample with b3_hat(0) large enough that
    # eq. 19's accumulation shows at the third sample:
    #   m_hat_k = m_hat_k-1 + h (d_hat_k-1 + a_k-1), z_k = dq_k - m_hat_k, s_k = (z_k - z_k-1) / h,
    #   d_hat_k = d_hat_k-1 + h (b1 sig^h1(s_k) + b2 sig^h2(s_k) + b3_k-1 sign(s_k)), b3_k = b3_k-1 + h v |s_k|,
    # starting from m_hat_0 = dq_0, z_0 = 0, d_hat_0 = 0.
    from armcosim.controller_fmu.observer import DisturbanceObserver

    b1, b2, h1, h2, v, b3 = 70.0, 95.0, 1.3, 0.7, 0.2, 0.5
    observer = DisturbanceObserver((JointGains(b1=b1, b2=b2, h1=h1, h2=h2, v=v, b3_hat0=b3),) * 2)
    velocities = [np.array([0.3, -0.2]), np.array([0.305, -0.21]), np.array([0.3093, -0.2188]),
                  np.array([0.3152, -0.2301])]
    nominal = [np.array([2.0, -3.0]), np.array([1.5, -2.5]), np.array([1.0, -1.0]), np.array([0.0, 0.0])]
    m_hat, z, d_hat, b3_hat = velocities[0].copy(), np.zeros(2), np.zeros(2), np.full(2, b3)
    for k, (dq, a) in enumerate(zip(velocities, nominal)):
        got = observer.update(tuple(map(float, dq)), H)
        if k > 0:
            m_hat = m_hat + H * (d_hat + nominal[k - 1])
            s = (dq - m_hat - z) / H
            z = dq - m_hat
            d_hat = d_hat + H * (b1 * ref.sig(s, h1) + b2 * ref.sig(s, h2) + b3_hat * np.sign(s))
            b3_hat = b3_hat + H * v * np.abs(s)
        np.testing.assert_allclose(got, d_hat, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(observer.state.switching_gain, b3_hat, rtol=1e-13)
        # what the controller outputs as b3_hat[1..2] and s_a[1..2]: each joint its own
        np.testing.assert_allclose(observer.switching_gain(), b3_hat, rtol=1e-13)
        np.testing.assert_allclose(observer.sliding_variable(), s if k > 0 else np.zeros(2), rtol=1e-9)   # h^-1 amplifies rounding
        observer.hold_torque(tuple(map(float, a)))
    assert np.min(np.abs(d_hat)) > 0.01 and np.min(b3_hat - b3) > 1e-6        # every term moved


@pytest.mark.parametrize("h1, step, expected", [
    (1.2, 1e-3, (2 / (1e-3 * 80 * 1.2)) ** 5),        # about 3.9e6 rad/s2
    (1.2, 1e-2, (2 / (1e-2 * 80 * 1.2)) ** 5),        # 39.25
    (1.2, 1.5e-2, (2 / (1.5e-2 * 80 * 1.2)) ** 5),    # 5.17
    (1.5, 1e-3, (2 / (1e-3 * 80 * 1.5)) ** 2),
    (1.001, 1e-3, math.inf),                          # (25)^1000 overflows a double: no bound
    (1.0000001, 2 / (1.5 * 80 * 1.0000001), math.inf),   # ratio 1.5 ^ 1e7
    (1.2, 0.1, (2 / (0.1 * 80 * 1.2)) ** 5),          # ratio < 1: a bound below 1 rad/s2
])
def test_stable_error_bound_of_the_sampled_eq_18(h1, step, expected):
    # The error e = d - d_hat moves per sample by -h b1 sig^h1(e) - ...; the b1 term's slope
    # h b1 h1 |e|^(h1-1) exceeds 2 (the map overshoots without bound) for |e| above
    # (2 / (h b1 h1))^(1/(h1-1)) (paper note 7). Values written out here, not from the code.
    from armcosim.controller_fmu.observer import stable_error_bound

    assert stable_error_bound(JointGains(h1=h1), step) == pytest.approx(expected, rel=1e-12)
