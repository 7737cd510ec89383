"""The true manipulator: nominal arm plus the paper's model error, driven by torque and tau_d.

Section V sets Delta M = 0.1 M, Delta C = 0.1 C, Delta G = 0.1 G with M = M0 + Delta M, so the true
model is the nominal one divided by (1 - model_error) (PAPER-NOTES point 6). The lumped disturbance
that the observer estimates is d = M0^-1 F_d with F_d = tau_d - Delta M ddq - Delta C dq - Delta G
(eq. 7 and Assumption 1).
"""
from __future__ import annotations

from dataclasses import dataclass, field

from plant_fmu.arm_dynamics import (
    ArmParameters,
    Vector2,
    bias_torque,
    inertia_matrix,
    multiply_symmetric,
    solve_symmetric,
)
from plant_fmu.disturbance import ExternalDisturbance


@dataclass(frozen=True)
class Manipulator:
    """Nominal arm, relative model error and external disturbance of the simulated robot."""

    arm: ArmParameters = field(default_factory=ArmParameters)
    model_error: float = 0.1
    disturbance: ExternalDisturbance = field(default_factory=ExternalDisturbance)

    def acceleration(self, t: float, q: Vector2, dq: Vector2, tau: Vector2) -> Vector2:
        """ddq of eq. 6 with the true model M = M0 / (1 - model_error) (likewise C and G).

        M ddq + C dq + G = tau + tau_d  <=>  M0 ddq = (1 - model_error)(tau + tau_d) - C0 dq - G0.
        """
        keep = 1.0 - self.model_error
        tau_d = self.disturbance.torque(t)
        bias = bias_torque(self.arm, q, dq)
        rhs = (keep * (tau[0] + tau_d[0]) - bias[0], keep * (tau[1] + tau_d[1]) - bias[1])
        return solve_symmetric(inertia_matrix(self.arm, q[1]), rhs)

    def state_derivative(self, t: float, state: tuple[float, ...], tau: Vector2) -> tuple[float, ...]:
        """d/dt (q1, q2, dq1, dq2) for the torque tau held constant."""
        q = (state[0], state[1])
        dq = (state[2], state[3])
        ddq = self.acceleration(t, q, dq, tau)
        return (dq[0], dq[1], ddq[0], ddq[1])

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
