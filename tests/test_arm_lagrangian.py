"""M, C, G of the arm and the plant's equation of motion against a Lagrangian derivation (sympy).

The reference (tests/reference_math.py) derives the two-link arm from its kinetic and potential
energy, without armcosim's code; the modules must agree with it for arms built from physical links
(masses, lengths, inertias) at random states. Agreement is to rounding: both sides are a few dozen
floating-point operations on values of order 1-100, so 1e-12 relative (about 5e3 ulp) is ample and
any wrong term (a sign, a factor 2, cos for sin) is off by order 1.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from armcosim.robot_model.closed_form import (
    ArmParameters,
    bias_torque,
    coriolis_matrix,
    gravity_vector,
    inertia_matrix,
    kinetic_energy,
    potential_energy,
)
from armcosim.robot_model.disturbance import ExternalDisturbance
from armcosim.robot_model.closed_form_manipulator import Manipulator

import reference_math as ref

RNG = np.random.default_rng(17)          # fixed seed: the same arms and states in every run
RTOL, ATOL = 1e-12, 1e-12


def _random_arm() -> ref.PhysicalArm:
    m1, m2 = RNG.uniform(0.5, 5.0, 2)
    l1 = RNG.uniform(0.3, 1.5)
    return ref.PhysicalArm(m1=m1, lc1=RNG.uniform(0.1, 1.0) * l1, inertia1=RNG.uniform(0.01, 1.0), l1=l1, m2=m2,
                           lc2=RNG.uniform(0.1, 1.0), inertia2=RNG.uniform(0.01, 1.0), g=RNG.uniform(1.0, 20.0))


CASES = [(_random_arm(), RNG.uniform(-math.pi, math.pi, 2), RNG.uniform(-3.0, 3.0, 2)) for _ in range(20)]
CASES.append((ref.DEFAULT_ARM, np.array([0.4, -1.1]), np.array([1.3, -0.7])))


def test_default_arm_is_the_papers_textbook_arm():
    p = ref.DEFAULT_ARM.textbook_parameters()
    assert [p[n] for n in ("p1", "p2", "p3", "p4", "p5", "g")] == pytest.approx([2.9, 0.76, 0.87, 3.04, 0.87, 9.8],
                                                                                 rel=1e-14)


@pytest.mark.parametrize("arm, q, dq", CASES)
def test_inertia_coriolis_gravity_match_the_lagrangian(arm, q, dq):
    model = ArmParameters(**arm.textbook_parameters())
    m11, m12, m22 = inertia_matrix(model, q[1])
    np.testing.assert_allclose([[m11, m12], [m12, m22]], ref.inertia(arm, q), rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(np.reshape(coriolis_matrix(model, q[1], dq[0], dq[1]), (2, 2)),
                               ref.coriolis(arm, q, dq), rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(gravity_vector(model, q[0], q[1]), ref.gravity(arm, q), rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(bias_torque(model, tuple(q), tuple(dq)),
                               ref.coriolis(arm, q, dq) @ dq + ref.gravity(arm, q), rtol=RTOL, atol=ATOL)


@pytest.mark.parametrize("arm, q, dq", CASES[:5])
def test_energies_are_the_lagrangians(arm, q, dq):
    # T = 1/2 dq^T M dq from the derivation's M; V = g (m1 y_c1 + m2 y_c2) written out here.
    model = ArmParameters(**arm.textbook_parameters())
    assert kinetic_energy(model, tuple(q), tuple(dq)) == pytest.approx(0.5 * dq @ ref.inertia(arm, q) @ dq, rel=RTOL)
    heights = (arm.m1 * arm.lc1 * math.sin(q[0])
               + arm.m2 * (arm.l1 * math.sin(q[0]) + arm.lc2 * math.sin(q[0] + q[1])))
    assert potential_energy(model, tuple(q)) == pytest.approx(arm.g * heights, rel=RTOL, abs=ATOL)


@pytest.mark.parametrize("model_error", [0.0, 0.1, 0.3])
@pytest.mark.parametrize("arm, q, dq", CASES[:6])
def test_plant_acceleration_is_the_true_arm_of_paper_note_6(arm, q, dq, model_error):
    # M ddq + C dq + G = tau + tau_d with M = M0 / (1 - model_error) (likewise C, G): solved here
    # with numpy from the Lagrangian's M0, C0, G0. The torque is nonzero, so model_error matters.
    t, tau = 0.37, np.array([12.0, -3.0])
    disturbance = ExternalDisturbance(offset=(1.0, -0.5), amplitude=(0.5, 0.8), frequency=(1.0, 2.5))
    plant = Manipulator(arm=ArmParameters(**arm.textbook_parameters()), model_error=model_error,
                        disturbance=disturbance)
    tau_d = ref.section_v_disturbance(t, (1.0, -0.5), (0.5, 0.8), (1.0, 2.5))
    expected = ref.true_acceleration(arm, model_error, q, dq, tau, tau_d)
    np.testing.assert_allclose(plant.acceleration(t, tuple(q), tuple(dq), tuple(tau)), expected, rtol=1e-11,
                               atol=1e-11)     # a 2x2 solve of a matrix with condition ~10: 10x RTOL


@pytest.mark.parametrize("arm, q, dq", CASES[:6])
def test_lumped_disturbance_is_eq_7(arm, q, dq):
    # d = M0^-1 F_d, F_d = tau_d - dM ddq - dC dq - dG with dX = X - X0 = model_error X (paper note 6).
    # An asymmetric disturbance, so that the joints' tau_d cannot be swapped unseen.
    model_error, t, tau = 0.1, 0.8, np.array([5.0, 7.0])
    offset, amplitude, frequency = (1.0, -0.4), (0.5, 0.9), (1.0, 1.7)
    plant = Manipulator(arm=ArmParameters(**arm.textbook_parameters()), model_error=model_error,
                        disturbance=ExternalDisturbance(offset=offset, amplitude=amplitude, frequency=frequency))
    tau_d = ref.section_v_disturbance(t, offset, amplitude, frequency)
    ddq = ref.true_acceleration(arm, model_error, q, dq, tau, tau_d)
    share = model_error / (1.0 - model_error)            # dX = model_error * X0 / (1 - model_error)
    f_d = (tau_d - share * (ref.inertia(arm, q) @ ddq + ref.coriolis(arm, q, dq) @ dq
                                                   + ref.gravity(arm, q)))
    expected = np.linalg.solve(ref.inertia(arm, q), f_d)
    np.testing.assert_allclose(plant.lumped_disturbance(t, tuple(q), tuple(dq), tuple(ddq)), expected, rtol=1e-10,
                               atol=1e-10)      # ddq itself comes through a solve: 100x RTOL
