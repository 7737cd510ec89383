"""A robot description as the controller's nominal model (NominalModel of nominal.py), n joints.

Beside M0, C0, G0 the model may carry the joints' viscous damping D0 and Coulomb friction F0 (the
description's `<dynamics damping friction>` by default), added to the bias the law compensates:
    h0 = C0 dq + G0 + D0 dq + F0 tanh(dq / friction_smoothing)
so that eq. 29 gives tau = M0 (...) + h0 and the observer models M0^-1 (tau - h0) (eq. 17). The
friction is smoothed: sign(dq) of a measured velocity would switch the torque by 2 F0 at every
sign change of the noise-free but sampled dq; tanh reaches 0.76 F0 at dq = friction_smoothing.
A joint whose nominal_damping[i] and nominal_friction[i] are 0 is the paper's formulation (its
bias is C0 dq + G0 to the bit: the terms are not added).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

from ..robot_model.description import RobotDescription
from ..robot_model.dynamics import cholesky_solve, inertia_and_bias

#: The default friction_smoothing eps of tanh(dq / eps) (rad/s, m/s for a prismatic joint).
FRICTION_SMOOTHING = 0.01


@dataclass(frozen=True)
class RobotNominal:
    """M0 by the CRBA, h0 = C0 dq + G0 (+ D0 dq + F0 tanh(dq / eps)) by the RNEA, M0^-1 b by a Cholesky solve.

    damping, friction: per joint (empty: none); friction_smoothing: eps > 0."""

    robot: RobotDescription
    damping: tuple[float, ...] = ()
    friction: tuple[float, ...] = ()
    friction_smoothing: float = FRICTION_SMOOTHING

    @property
    def n(self) -> int:
        return self.robot.n

    def inertia_and_bias(self, q: Sequence[float], dq: Sequence[float]) -> tuple[object, Sequence[float]]:
        inertia, bias = inertia_and_bias(self.robot, q, dq)
        for i, damping in enumerate(self.damping):
            if damping != 0.0:
                bias[i] = bias[i] + damping * dq[i]
        for i, friction in enumerate(self.friction):
            if friction != 0.0:
                bias[i] = bias[i] + friction * math.tanh(dq[i] / self.friction_smoothing)
        return inertia, bias

    def multiply(self, inertia: object, x: Sequence[float]) -> Sequence[float]:
        """M0 x, each row summed left to right from its first product (as multiply_symmetric does)."""
        product = []
        for row in inertia:
            total = row[0] * x[0]
            for j in range(1, len(x)):
                total += row[j] * x[j]
            product.append(total)
        return product

    def solve(self, inertia: object, b: Sequence[float]) -> Sequence[float]:
        return cholesky_solve(inertia, b)
