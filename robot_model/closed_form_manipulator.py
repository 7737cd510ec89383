"""The true manipulator: nominal arm plus the paper's model error, driven by torque and tau_d.

Section V sets Delta M = 0.1 M, Delta C = 0.1 C, Delta G = 0.1 G with M = M0 + Delta M, so the true
model is the nominal one divided by (1 - model_error) (paper note 6). The lumped disturbance
that the observer estimates is d = M0^-1 F_d with F_d = tau_d - Delta M ddq - Delta C dq - Delta G
(eq. 7 and Assumption 1).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from collections.abc import Callable
from typing import NamedTuple

from .closed_form import (
    ArmParameters,
    Vector2,
    bias_torque,
    inertia_matrix,
    multiply_symmetric,
    solve_symmetric,
)
from .disturbance import SECTION_V_DISTURBANCE, ExternalDisturbance

#: (ddq1, ddq2) = acceleration(t, q1, q2, dq1, dq2) of the two-joint arm for a torque held.
Acceleration = Callable[[float, float, float, float, float], tuple[float, float]]


class AccelerationConstants(NamedTuple):
    """The parameter products held_torque_acceleration reads, formed once per model."""

    keep: float                 # 1 - model_error
    p2: float
    p3: float
    p1_p2: float                # p1 + p2
    twice_p3: float             # 2 p3
    p4_g: float                 # p4 g
    p5_g: float                 # p5 g
    offset1: float              # the external disturbance's offset, amplitude, angular frequency per joint
    offset2: float
    amplitude1: float
    amplitude2: float
    omega1: float
    omega2: float


@dataclass(frozen=True)
class Manipulator:
    """Nominal arm, relative model error and external disturbance of the simulated robot."""

    arm: ArmParameters = field(default_factory=ArmParameters)
    model_error: float = 0.1
    disturbance: ExternalDisturbance = SECTION_V_DISTURBANCE

    def acceleration(self, t: float, q: Vector2, dq: Vector2, tau: Vector2) -> Vector2:
        """ddq of eq. 6 with the true model M = M0 / (1 - model_error) (likewise C and G).

        M ddq + C dq + G = tau + tau_d  <=>  M0 ddq = (1 - model_error)(tau + tau_d) - C0 dq - G0.
        """
        return self.held_torque_acceleration(tau)(t, q[0], q[1], dq[0], dq[1])

    def held_torque_acceleration(self, tau: Vector2) -> Acceleration:
        """acceleration(t, q1, q2, dq1, dq2) for the torque tau held: the integrator's inner loop.

        M0 ddq = (1 - model_error)(tau + tau_d(t)) - C0(q, dq) dq - G0(q), with M0, C0, G0 written
        out from arm_dynamics (inertia_matrix, coriolis_matrix, gravity_vector), tau_d from
        ExternalDisturbance.torque and the 2x2 solve of solve_symmetric: the same floating-point
        operations in the same order, so the result is bit-identical to composing those functions
        (tests/test_fast_paths.py checks it), with the parameter products formed once and no tuples
        or calls but the trigonometry. RK4 evaluates it 4 times per sub-step.
        """
        (keep, p2, p3, p1_p2, twice_p3, p4_g, p5_g, offset1, offset2, amplitude1, amplitude2,
         omega1, omega2) = self._acceleration_constants
        tau1, tau2 = tau
        cos, sin = math.cos, math.sin

        def acceleration(t: float, q1: float, q2: float, dq1: float, dq2: float) -> Vector2:
            rhs1 = keep * (tau1 + (offset1 + amplitude1 * sin(omega1 * t)))        # (1 - e)(tau + tau_d)
            rhs2 = keep * (tau2 + (offset2 + amplitude2 * sin(omega2 * t)))
            c2, h = cos(q2), p3 * sin(q2)
            gravity2 = p5_g * cos(q1 + q2)
            rhs1 -= -h * dq2 * dq1 + -h * (dq1 + dq2) * dq2 + (p4_g * cos(q1) + gravity2)  # C0 dq + G0
            rhs2 -= h * dq1 * dq1 + gravity2
            m11, m12 = p1_p2 + twice_p3 * c2, p2 + p3 * c2                               # M0 (m22 = p2)
            det = m11 * p2 - m12 * m12
            return ((p2 * rhs1 - m12 * rhs2) / det, (m11 * rhs2 - m12 * rhs1) / det)

        return acceleration

    @cached_property
    def _acceleration_constants(self) -> AccelerationConstants:
        """The parameter products of held_torque_acceleration, formed once per model (it is built every step)."""
        arm, (offset1, offset2), (amplitude1, amplitude2) = self.arm, self.disturbance.offset, self.disturbance.amplitude
        frequency = self.disturbance.frequency
        return AccelerationConstants(
            keep=1.0 - self.model_error, p2=arm.p2, p3=arm.p3, p1_p2=arm.p1 + arm.p2, twice_p3=2.0 * arm.p3,
            p4_g=arm.p4 * arm.g, p5_g=arm.p5 * arm.g, offset1=offset1, offset2=offset2, amplitude1=amplitude1,
            amplitude2=amplitude2, omega1=2.0 * math.pi * frequency[0], omega2=2.0 * math.pi * frequency[1])

    def state_derivative(self, t: float, state: tuple[float, ...], tau: Vector2) -> tuple[float, ...]:
        """d/dt (q1, q2, dq1, dq2) for the torque tau held constant."""
        q1, q2, dq1, dq2 = state
        ddq1, ddq2 = self.held_torque_acceleration(tau)(t, q1, q2, dq1, dq2)
        return (dq1, dq2, ddq1, ddq2)

    def lumped_disturbance(self, t: float, q: Vector2, dq: Vector2, ddq: Vector2) -> Vector2:
        """d = M0^-1 F_d, F_d = tau_d - Delta M ddq - Delta C dq - Delta G (eq. 7).

        Delta X = model_error X = model_error / (1 - model_error) X0 for X in M, C, G.
        """
        uncertain_share = self.model_error / (1.0 - self.model_error)
        m0 = inertia_matrix(self.arm, q[1])
        m0_ddq = multiply_symmetric(m0, ddq)
        bias = bias_torque(self.arm, q, dq)
        tau_d = self.disturbance.torque(t)
        lumped = (
            tau_d[0] - uncertain_share * (m0_ddq[0] + bias[0]),
            tau_d[1] - uncertain_share * (m0_ddq[1] + bias[1]),
        )
        return solve_symmetric(m0, lumped)
