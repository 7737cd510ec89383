"""A robot description as the controller's nominal model (NominalModel of nominal.py), n joints.

Beside M0, C0, G0 the model may carry the joints' viscous damping D0 and Coulomb friction F0 (the
description's `<dynamics damping friction>` by default), added to the bias the law compensates:
    h0 = C0 dq + G0 + D0 w + F0 tanh(w / friction_smoothing)
with w the reference velocity dq_ref (feedforward_velocity = 1, the default) or the measured dq (0).
So eq. 29 gives tau = M0 (...) + h0 and the observer models M0^-1 (tau - h0) (eq. 17). Feedforward at
dq_ref is the usual choice for friction (a joint at rest with dq = 0 gets no breakaway torque from
F0 tanh(dq / eps) and sticks at every reversal); it also lets the arm's own damping pull dq towards
dq_ref instead of being cancelled (measured on the xArm7 and the Unitree Z1: docs/robots.md). The
friction is smoothed: sign() would switch the torque by 2 F0 in one sample; tanh reaches 0.76 F0 at
|w| = friction_smoothing.
A joint whose nominal_damping[i] and nominal_friction[i] are 0 is the paper's formulation (its
bias is C0 dq + G0 to the bit: the terms are not added).

The torque is held over the sample period h, and a damped joint does not keep the acceleration
the held torque gives it: under M ddq = u - D (dq - dq_k) its velocity moves by (1 - e^(-lambda h)) / lambda
per unit of M^-1 u over the interval, not by h, lambda being the joint's decay rate. On a light
damped link (the xArm7's wrist: lambda h ~ 20 at 1 ms) the law would get 1/20 of the acceleration it
asks for. So each damped joint's commanded acceleration is scaled by the held-torque gain
    phi_i = lambda_i h / (1 - e^(-lambda_i h)),   lambda_i = D0_i (M0^-1)_ii
(1 as lambda h -> 0, lambda h for a stiff joint): tau = M0 (phi * x) + h0 in eq. 29, and the observer's
model M0^-1 (tau - h0) / phi (eq. 17) is the acceleration that torque gives over the interval. The
diagonal lambda_i leaves out the coupling of the joints' damping through M0^-1, which the observer
takes as disturbance. held_torque_gain = 0 leaves phi out (M0 and M0^-1 as they are).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from collections.abc import Callable, Sequence
from functools import cached_property

from ..robot_model.compiled_dynamics import CompiledDynamics, compiled_dynamics
from ..robot_model.description import RobotDescription
from ..robot_model.dynamics import cholesky_solve

#: The default friction_smoothing eps of tanh(dq / eps) (rad/s, m/s for a prismatic joint).
FRICTION_SMOOTHING = 0.001


@dataclass(frozen=True)
class HeldInertia:
    """M0 with each joint's held-torque gain phi (1.0 for a joint without damping)."""

    matrix: list[list[float]]
    hold: list[float]


def held_torque_gains(inertia: Sequence[Sequence[float]], damping: Sequence[float], step: float,
                      solve: Callable[[Sequence[Sequence[float]], Sequence[float]], list[float]] = cholesky_solve
                      ) -> list[float]:
    """phi_i = x / (1 - e^-x), x = D0_i (M0^-1)_ii h, per joint; 1.0 where D0_i = 0. solve: M0^-1 b
    (dynamics.cholesky_solve, or the robot's compiled one: the same numbers)."""
    n = len(inertia)
    hold = [1.0] * n
    for i in range(n):
        if damping[i] != 0.0:
            x = damping[i] * solve(inertia, [1.0 if j == i else 0.0 for j in range(n)])[i] * step
            hold[i] = x / -math.expm1(-x)
    return hold


@dataclass(frozen=True)
class RobotNominal:
    """M0 by the CRBA, h0 = C0 dq + G0 (+ D0 dq + F0 tanh(dq / eps)) by the RNEA, M0^-1 b by a Cholesky solve.

    damping, friction: per joint (empty: none); friction_smoothing: eps > 0."""

    robot: RobotDescription
    damping: tuple[float, ...] = ()
    friction: tuple[float, ...] = ()
    friction_smoothing: float = FRICTION_SMOOTHING
    feedforward_velocity: int = 1
    held_torque_gain: int = 1

    @property
    def n(self) -> int:
        return self.robot.n

    @cached_property
    def dynamics(self) -> CompiledDynamics:
        """The nominal robot's dynamics, written out for its joints (the same numbers as dynamics.py's)."""
        return compiled_dynamics(self.robot)

    def inertia_and_bias(self, q: Sequence[float], dq: Sequence[float], dq_ref: Sequence[float],
                         step: float) -> tuple[object, Sequence[float]]:
        """(M0, or HeldInertia with a nominal damping; h0) at (q, dq) for a torque held over step."""
        velocity = dq_ref if self.feedforward_velocity else dq
        inertia, bias = self.dynamics.inertia_and_bias(q, dq)
        for i, damping in enumerate(self.damping):
            if damping != 0.0:
                bias[i] = bias[i] + damping * velocity[i]
        for i, friction in enumerate(self.friction):
            if friction != 0.0:
                bias[i] = bias[i] + friction * math.tanh(velocity[i] / self.friction_smoothing)
        if self.held_torque_gain and any(self.damping):
            return HeldInertia(inertia, held_torque_gains(inertia, self.damping, step, self.dynamics.cholesky_solve)), bias
        return inertia, bias

    def multiply(self, inertia: object, x: Sequence[float]) -> Sequence[float]:
        """M0 x (M0 (phi x) for a HeldInertia), each row summed left to right from its first product."""
        if isinstance(inertia, HeldInertia):
            hold = inertia.hold
            x = [hold[i] * x[i] for i in range(len(x))]
            inertia = inertia.matrix
        return self.dynamics.matrix_product(inertia, x)

    def solve(self, inertia: object, b: Sequence[float]) -> Sequence[float]:
        """M0^-1 b (M0^-1 b / phi for a HeldInertia)."""
        if isinstance(inertia, HeldInertia):
            solved = self.dynamics.cholesky_solve(inertia.matrix, b)
            return [solved[i] / inertia.hold[i] for i in range(len(solved))]
        return self.dynamics.cholesky_solve(inertia, b)
