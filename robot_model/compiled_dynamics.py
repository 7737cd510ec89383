"""dynamics.py's per-step functions for one robot description, each written out as straight-line code.

The plant's RK4 stages and the controller's samples call the same few functions of dynamics.py for
the same description thousands of times. CompiledDynamics records each once for the description
(straight_line.py) and keeps the compiled result: the same arguments and results as dynamics.py's
function of the same name without the robot, the same bits (every operation of dynamics.py performed
in its order on the same operands, so the C twin is still matched bit for bit), at about two thirds of
the cost. Each is written the first time it is called, and `compiled_dynamics(robot)` keeps the
last KEPT descriptions' of a process, so an FMU instantiated again (a reset, a run after a run)
does not write them again.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from functools import cached_property

from . import dynamics
from .description import RobotDescription
from .straight_line import exact_key, straight_line

#: How many descriptions' written dynamics a process keeps (compiled_dynamics).
KEPT = 8
_kept: dict[tuple, CompiledDynamics] = {}


def compiled_dynamics(robot: RobotDescription) -> CompiledDynamics:
    """The CompiledDynamics of robot, shared with every description of the same dynamics constants,
    bit for bit (joint constants, gravity, rotor inertia), that this process wrote last."""
    key = exact_key((robot.joint_constants, robot.gravity, robot.armature))
    kept = _kept.pop(key, None) or CompiledDynamics(robot)
    _kept[key] = kept                                 # the most recent last
    while len(_kept) > KEPT:
        del _kept[next(iter(_kept))]
    return kept


class CompiledDynamics:
    """forward_dynamics, inertia_and_bias, factored_inertia_and_bias, inertia_matrix, cholesky_factor,
    cholesky_substitute, cholesky_solve and matrix_product of dynamics.py for `robot`, written out for
    its n joints."""

    def __init__(self, robot: RobotDescription) -> None:
        self.robot = robot
        self.n = robot.n

    @cached_property
    def forward_dynamics(self) -> Callable[[Sequence[float], Sequence[float], Sequence[float]], list[float]]:
        """ddq = M(q)^-1 (tau - C(q, dq) dq - G(q)) (dynamics.forward_dynamics)."""
        robot, n = self.robot, self.n
        return straight_line(lambda q, dq, tau, functions=math: dynamics.forward_dynamics(robot, q, dq, tau, functions),
                             (n, n, n), "forward_dynamics")

    @cached_property
    def inertia_and_bias(self) -> Callable[[Sequence[float], Sequence[float]], tuple[list[list[float]], list[float]]]:
        """(M(q), C(q, dq) dq + G(q)) (dynamics.inertia_and_bias)."""
        robot, n = self.robot, self.n
        return straight_line(lambda q, dq, functions=math: dynamics.inertia_and_bias(robot, q, dq, functions),
                             (n, n), "inertia_and_bias")

    @cached_property
    def factored_inertia_and_bias(self) -> Callable[[Sequence[float], Sequence[float]],
                                                    tuple[list[list[float]], list[float]]]:
        """(the Cholesky factor of M(q), C(q, dq) dq + G(q)): cholesky_factor of inertia_and_bias's M in
        one function (NotPositiveDefinite as there)."""
        robot, n = self.robot, self.n
        return straight_line(lambda q, dq, functions=math: dynamics.factored_inertia_and_bias(robot, q, dq, functions),
                             (n, n), "factored_inertia_and_bias")

    @cached_property
    def inertia_matrix(self) -> Callable[[Sequence[float]], list[list[float]]]:
        """M(q) (dynamics.inertia_matrix)."""
        robot = self.robot
        return straight_line(lambda q, functions=math: dynamics.inertia_matrix(robot, q, functions), (self.n,),
                             "inertia_matrix")

    @cached_property
    def cholesky_factor(self) -> Callable[[Sequence[Sequence[float]]], list[list[float]]]:
        """L with L L^T = M for an n x n M (dynamics.cholesky_factor; NotPositiveDefinite as there)."""
        return straight_line(dynamics.cholesky_factor, ((self.n, self.n),), "cholesky_factor")

    @cached_property
    def cholesky_substitute(self) -> Callable[[Sequence[Sequence[float]], Sequence[float]], list[float]]:
        """x with L L^T x = rhs (dynamics.cholesky_substitute)."""
        return straight_line(lambda lower, rhs, functions=math: dynamics.cholesky_substitute(lower, rhs),
                             ((self.n, self.n), self.n), "cholesky_substitute")

    @cached_property
    def cholesky_solve(self) -> Callable[[Sequence[Sequence[float]], Sequence[float]], list[float]]:
        """x with M x = rhs (dynamics.cholesky_solve)."""
        return straight_line(dynamics.cholesky_solve, ((self.n, self.n), self.n), "cholesky_solve")

    @cached_property
    def matrix_product(self) -> Callable[[Sequence[Sequence[float]], Sequence[float]], list[float]]:
        """M x for an n x n M (dynamics.matrix_product)."""
        return straight_line(lambda matrix, x, functions=math: dynamics.matrix_product(matrix, x),
                             ((self.n, self.n), self.n), "matrix_product")
