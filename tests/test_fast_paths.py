"""The hot paths written out for speed (issue 5) compute exactly what the readable definitions do.

Bit-identity, not a tolerance: the fast paths keep every floating-point operation and its order, so
any difference means a changed formula. A closed loop with sign() switching can amplify a 1-ulp
change far beyond 1e-12 (PAPER-NOTES), so "close" would not protect the end-to-end results.
"""
from __future__ import annotations

import random

from plant_fmu.arm_dynamics import ArmParameters, bias_torque, inertia_matrix, solve_symmetric
from plant_fmu.disturbance import ExternalDisturbance
from plant_fmu.integrator import integrate_fixed_step, integrate_two_joints
from plant_fmu.manipulator import Manipulator

# A non-default arm and disturbance, so that no parameter can be silently ignored.
PLANT = Manipulator(arm=ArmParameters(p1=3.1, p2=0.7, p3=0.9, p4=2.8, p5=0.95, g=9.81), model_error=0.17,
                    disturbance=ExternalDisturbance(offset=(0.8, -1.2), amplitude=(0.4, 0.9), frequency=(1.3, 0.6)))


def _composed_derivative(t, x, tau):
    """d/dt (q, dq) from the arm_dynamics definitions of eq. 6, as the plant computed it before."""
    q, dq = x[:2], x[2:]
    keep = 1.0 - PLANT.model_error
    tau_d = PLANT.disturbance.torque(t)
    bias = bias_torque(PLANT.arm, q, dq)
    ddq = solve_symmetric(inertia_matrix(PLANT.arm, q[1]),
                          (keep * (tau[0] + tau_d[0]) - bias[0], keep * (tau[1] + tau_d[1]) - bias[1]))
    return (dq[0], dq[1], ddq[0], ddq[1])


def _random_cases(count):
    generator = random.Random(20240605)
    for _ in range(count):
        state = tuple(generator.uniform(-3.0, 3.0) for _ in range(4))
        if generator.random() < 0.2:                      # a joint at rest: the zero terms of C dq
            state = (state[0], state[1], 0.0, state[3])
        yield (generator.uniform(0.0, 100.0), state, (generator.uniform(-250, 250), generator.uniform(-90, 90)),
               generator.choice((1, 2, 4, 7)))


def test_plant_acceleration_is_bit_identical_to_eq_6_composed():
    for t, state, tau, _ in _random_cases(2000):
        assert PLANT.acceleration(t, state[:2], state[2:], tau) == _composed_derivative(t, state, tau)[2:]


def test_two_joint_rk4_is_bit_identical_to_the_generic_rk4():
    for t, state, tau, substeps in _random_cases(500):
        generic = integrate_fixed_step(lambda tt, x: _composed_derivative(tt, x, tau), t, state, 1e-3, substeps)
        assert integrate_two_joints(PLANT.held_torque_acceleration(tau), t, state, 1e-3, substeps) == generic
