"""Physics of the arm model: inertia, Christoffel structure, energy, model error, lumped disturbance."""
import math

import numpy as np
import pytest

from armcosim.robot_model.closed_form import (
    ArmParameters,
    coriolis_matrix,
    inertia_matrix,
    kinetic_energy,
    multiply_symmetric,
    potential_energy,
    solve_symmetric,
)
from armcosim.robot_model.disturbance import ExternalDisturbance
from armcosim.plant_fmu.integrator import integrate_fixed_step
from armcosim.robot_model.closed_form_manipulator import Manipulator

ARM = ArmParameters()
ANGLES = np.linspace(-math.pi, math.pi, 25)


def test_inertia_is_symmetric_positive_definite():
    for q2 in ANGLES:
        m11, m12, m22 = inertia_matrix(ARM, q2)
        eigenvalues = np.linalg.eigvalsh([[m11, m12], [m12, m22]])
        assert eigenvalues.min() > 0.0


def test_dm_dt_minus_two_c_is_skew_symmetric():
    h = 1e-6
    for q2 in ANGLES:
        for dq1, dq2 in ((0.7, -1.3), (2.0, 0.5), (-0.4, 0.0)):
            # dM/dt = dM/dq2 * dq2, by a central difference (error O(h^2) ~ 1e-12).
            plus, minus = inertia_matrix(ARM, q2 + h), inertia_matrix(ARM, q2 - h)
            dm = np.array([[plus[0] - minus[0], plus[1] - minus[1]],
                           [plus[1] - minus[1], plus[2] - minus[2]]]) / (2 * h) * dq2
            c = np.array(coriolis_matrix(ARM, q2, dq1, dq2)).reshape(2, 2)
            n = dm - 2 * c
            np.testing.assert_allclose(n + n.T, 0.0, atol=1e-8)


def test_solve_inverts_multiply():
    m = inertia_matrix(ARM, 0.4)
    x = solve_symmetric(m, (1.5, -0.25))
    np.testing.assert_allclose(multiply_symmetric(m, x), (1.5, -0.25), rtol=1e-14)


def test_energy_is_conserved_without_torque_gravity_and_disturbance():
    # With tau = 0, g = 0, tau_d = 0 the arm is conservative: T = 1/2 dq^T M dq is constant.
    # (The model error is left at its default: with no torque and no disturbance it only scales M,
    # C and G together and cannot change the motion; test_energy_balance_with_a_held_torque sees it.)
    # RK4 at 1 ms over 5 s drifts by O(h^4) per unit time: relative drift < 1e-9 is ample.
    no_gravity = ArmParameters(g=0.0)
    plant = Manipulator(arm=no_gravity, disturbance=ExternalDisturbance((0.0, 0.0), (0.0, 0.0), (1.0, 1.0)))
    state = (0.3, -0.8, 1.5, -2.0)
    energy0 = kinetic_energy(no_gravity, state[:2], state[2:])
    for k in range(5000):
        state = integrate_fixed_step(lambda t, x: plant.state_derivative(t, x, (0.0, 0.0)), k * 1e-3, state,
                                     1e-3, 1)
    assert kinetic_energy(no_gravity, state[:2], state[2:]) == pytest.approx(energy0, rel=1e-9)


@pytest.mark.parametrize("model_error", [-0.5, 0.0, 0.1, 0.3])
def test_energy_balance_with_a_held_torque(model_error):
    # The true arm M = M0 / (1 - model_error) (likewise C, G) has energy E = (T0 + V0) / (1 - model_error),
    # and a torque held constant does the work tau . (q(T) - q(0)) on it: E(T) - E(0) = W exactly for the
    # continuous model. Measured RK4 error over 1 s at 1 ms: 8.7e-12, 5.2e-12, 1.4e-12 relative; 1e-10
    # is above that by about 10x because it is at the level of rounding (a reordered sum moves it),
    # while a plant that ignored the model error misses by 10 % and 30 % (1e9 times the bound).
    tau = (6.0, -2.5)
    plant = Manipulator(model_error=model_error,
                        disturbance=ExternalDisturbance((0.0, 0.0), (0.0, 0.0), (1.0, 1.0)))

    def energy(x):
        return (kinetic_energy(ARM, x[:2], x[2:]) + potential_energy(ARM, x[:2])) / (1.0 - model_error)

    state = start = (0.3, -0.8, 0.4, 0.0)
    for k in range(1000):
        state = integrate_fixed_step(lambda t, x: plant.state_derivative(t, x, tau), k * 1e-3, state, 1e-3, 1)
    work = tau[0] * (state[0] - start[0]) + tau[1] * (state[1] - start[1])
    scale = max(abs(energy(start)), abs(energy(state)), abs(work))
    assert abs(energy(state) - energy(start) - work) <= 1e-10 * scale


def test_energy_with_gravity_is_conserved_too():
    # Gravity is conservative: T + V is constant (V has gradient G) for the nominal model.
    plant = Manipulator(model_error=0.0, disturbance=ExternalDisturbance((0.0, 0.0), (0.0, 0.0), (1.0, 1.0)))
    state = (0.3, -0.8, 0.0, 0.0)

    def energy(x):
        return kinetic_energy(ARM, x[:2], x[2:]) + potential_energy(ARM, x[:2])

    e0 = energy(state)
    for k in range(3000):
        state = integrate_fixed_step(lambda t, x: plant.state_derivative(t, x, (0.0, 0.0)), k * 1e-3, state,
                                     1e-3, 1)
    assert energy(state) == pytest.approx(e0, rel=1e-8)


@pytest.mark.parametrize("model_error", [-0.6, 0.1])
def test_lumped_disturbance_closed_form(model_error):
    # From eq. 6-7 with M = M0/(1-eps): F_d = (1-eps) tau_d - eps tau, so d = M0^-1 F_d; the same
    # algebra holds for eps < 0 (an arm lighter than its nominal model, Delta M = eps M negative).
    plant = Manipulator(model_error=model_error)
    t, q, dq, tau = 0.37, (0.2, -1.1), (0.5, 1.4), (12.0, -3.0)
    ddq = plant.acceleration(t, q, dq, tau)
    tau_d = plant.disturbance.torque(t)
    eps = plant.model_error
    expected = solve_symmetric(inertia_matrix(ARM, q[1]),
                               ((1 - eps) * tau_d[0] - eps * tau[0], (1 - eps) * tau_d[1] - eps * tau[1]))
    np.testing.assert_allclose(plant.lumped_disturbance(t, q, dq, ddq), expected, rtol=1e-12)


def test_problems_of_a_non_physical_arm():
    assert ArmParameters().problems() == []
    assert any("positive definite" in p for p in ArmParameters(p1=0.1, p2=0.1, p3=1.0).problems())
