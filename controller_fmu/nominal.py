"""The controller's nominal model M0, C0, G0 behind one small interface, for the law of any n joints.

FoNftsmLaw needs, at each sample, M0(q) and h0 = C0(q, dq) dq + G0(q), the product M0 x (eq. 29) and
the solve M0^-1 b (the observer's model, eq. 17); `step`, the sample period, lets a model whose
torque acts differently over a held interval (RobotNominal's joint damping) say so, and dq_ref, the
reference velocity, lets a friction model take the direction of the motion asked for. The paper's two-link arm gives them in closed form
(robot_model.closed_form, the 2x2 products and Cramer's rule: the paper FMU's operations, unchanged); a
robot description gives them by the CRBA, the RNEA and a Cholesky solve (RobotNominal in
nominal_robot.py).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol
from collections.abc import Sequence

from ..robot_model.closed_form import ArmParameters, bias_torque, inertia_matrix, multiply_symmetric, solve_symmetric


class NominalModel(Protocol):
    """What the control law asks of its nominal model; `inertia` is whatever multiply/solve take."""

    @property
    def n(self) -> int: ...

    def inertia_and_bias(self, q: Sequence[float], dq: Sequence[float], dq_ref: Sequence[float],
                         step: float) -> tuple[object, Sequence[float]]: ...

    def multiply(self, inertia: object, x: Sequence[float]) -> Sequence[float]: ...

    def solve(self, inertia: object, b: Sequence[float]) -> Sequence[float]: ...


@dataclass(frozen=True)
class ClosedFormArm:
    """The paper's textbook arm (paper note 9) as a NominalModel of two joints."""

    arm: ArmParameters

    @property
    def n(self) -> int:
        return 2

    def inertia_and_bias(self, q: Sequence[float], dq: Sequence[float], dq_ref: Sequence[float],
                         step: float) -> tuple[object, Sequence[float]]:
        return inertia_matrix(self.arm, q[1]), bias_torque(self.arm, q, dq)

    def multiply(self, inertia: object, x: Sequence[float]) -> Sequence[float]:
        return multiply_symmetric(inertia, (x[0], x[1]))

    def solve(self, inertia: object, b: Sequence[float]) -> Sequence[float]:
        return solve_symmetric(inertia, (b[0], b[1]))
