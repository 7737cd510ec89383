"""The true manipulator of n joints from a robot description: model error, joint friction, disturbance.

As for the paper's arm (manipulator.py, paper note 6), the true arm is the nominal one over
1 - model_error, here with the joint damping and Coulomb friction of the description added to the
true arm:
    M0/keep ddq + (C0 dq + G0)/keep = tau_c + tau_d - damping dq - friction sign(dq),  keep = 1 - model_error
    <=>  M0 ddq = keep (tau_c + tau_d - damping dq - friction sign(dq)) - (C0 dq + G0)
solved for ddq by a Cholesky solve (robot_model.dynamics.forward_dynamics). tau_c is the torque
input, clamped to +-effort when limit_torque is set.

Stiff joint damping: the damping alone gives ddq = -keep M0^-1 D dq, whose fastest mode decays at
the largest eigenvalue lambda of keep M0^-1 D; explicit RK4 of step h is stable only for
h lambda < 2.785. A light link behind a damped joint (the xArm7's wrist: lambda ~ 1.5e4 1/s) breaks
that at 1 ms. stiff_substeps picks, at the start of each communication step, the RK4 sub-steps that
keep h lambda <= DAMPING_STEP_LIMIT, lambda bounded by trace(keep M0^-1 D) = keep sum_i D_i (M0^-1)_ii
(>= the largest eigenvalue, M0^-1 D being similar to a positive semi-definite matrix). The ODE and
its RK4 are unchanged; without damping the substeps parameter is used as given (the bits of an arm
without damping do not change). Coulomb friction sticks (stick_slip_friction: at most the friction
in magnitude, within that the force that brings the joint to rest at 1 / STICKING_TIME), which
replaces sign(dq) in the equation above; its sticking mode counts in the sub-steps. The lumped disturbance that the observer
estimates is d = ddq - M0^-1 (tau - C0 dq - G0) (eq. 7 with F_d = M0 d), tau being the torque input as
given, so a clamp counts as disturbance.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from collections.abc import Callable, Sequence
from functools import cached_property

from ..robot_model import dynamics as reference_dynamics
from ..robot_model.compiled_dynamics import CompiledDynamics, compiled_dynamics
from ..robot_model.description import RobotDescription
from ..robot_model.disturbance import ExternalDisturbance
from ..robot_model.dynamics import cholesky_factor, cholesky_substitute, inertia_matrix
from ..robot_model.straight_line import exact_key, straight_line
from .integrator import Derivative, rk4_step


#: The largest h lambda the plant lets RK4 take for the damping's stiffest mode: RK4 is stable up to
#: 2.785 on the negative real axis; 1 leaves a factor 2.8 for M0(q) changing during the step and keeps
#: the decay accurate (RK4's factor at h lambda = 1 is 0.375 against exp(-1) = 0.368).
DAMPING_STEP_LIMIT = 1.0
#: The time constant (s) at which a sticking joint's velocity is brought to rest by its Coulomb
#: friction (stick_slip_friction): its mode decays at 1 / STICKING_TIME, which the sub-steps count
#: as stiffness (at the default 1 ms step, one sub-step of h lambda = 1).
STICKING_TIME = 1e-3
#: The projected Gauss-Seidel sweeps of stick_slip_friction (a fixed count: the friction is the same
#: function of the state at every evaluation, in Python and C).
FRICTION_SWEEPS = 20
#: How many plants' written functions a process keeps (RobotPlant.written_rk4_step and
#: written_feedthrough, two per plant).
KEPT_STEPS = 16
_written_steps: dict[tuple, Callable[..., tuple[float, ...]]] = {}
#: The most sub-steps stiff_substeps chooses; damping stiffer than that needs a smaller communication
#: step or less damping (the divergence message says so).
MAX_STIFF_SUBSTEPS = 10000


def stick_slip_friction(limits: Sequence[float], velocity: Sequence[float], sliding: Sequence[float],
                        response: Sequence[Sequence[float] | None]) -> list[float]:
    """The Coulomb friction forces of the joints (N.m), |friction_i| <= limits[i] (0 where a joint has
    none): together they bring the sticking joints' velocities to rest at the rate 1 / STICKING_TIME
    (M0^-1 friction = -(velocity / STICKING_TIME + sliding) on them), each joint that this would push
    beyond its limit sliding at it. A box-constrained linear problem, solved by FRICTION_SWEEPS sweeps
    of projected Gauss-Seidel from zero (MuJoCo's PGS solver for its frictionloss constraints).
    sliding: the joints' acceleration without friction; response[j]: column j of M0^-1 (None where
    limits[j] = 0)."""
    joints = [j for j, limit in enumerate(limits) if limit != 0.0]
    force = [0.0] * len(limits)
    for _ in range(FRICTION_SWEEPS):
        for i in joints:
            residual = velocity[i] / STICKING_TIME + sliding[i]
            for j in joints:
                residual += response[j][i] * force[j]
            limit = limits[i]
            force[i] = min(max(force[i] - residual / response[i][i], -limit), limit)
    return force


def damping_stiffness(robot: RobotDescription, q: Sequence[float], keep: float, damping: Sequence[float],
                      compiled: CompiledDynamics | None = None, lower: Sequence[Sequence[float]] | None = None
                      ) -> float:
    """keep sum_i D_i (M0(q)^-1)_ii: an upper bound of the largest eigenvalue of keep M0^-1 D (1/s);
    0.0 without damping (M0 is not formed then). compiled: the robot's CompiledDynamics, lower: M0(q)'s
    Cholesky factor, if the caller has them (the same numbers)."""
    n = robot.n
    if not any(damping):
        return 0.0
    if compiled is None:
        substitute = cholesky_substitute
        lower = lower or cholesky_factor(inertia_matrix(robot, q))
    else:
        substitute = compiled.cholesky_substitute
        lower = lower or compiled.cholesky_factor(compiled.inertia_matrix(q))
    total = 0.0                                               # one factorisation for the n solves
    for i in range(n):
        if damping[i] != 0.0:
            total += damping[i] * substitute(lower, [1.0 if j == i else 0.0 for j in range(n)])[i]
    return keep * total


def stiff_substeps(stiffness: float, step: float, substeps: int) -> int:
    """The RK4 sub-steps for a communication step `step`: at least `substeps`, and enough that
    (step / sub-steps) stiffness <= DAMPING_STEP_LIMIT (at most MAX_STIFF_SUBSTEPS)."""
    needed = step * stiffness / DAMPING_STEP_LIMIT
    if not needed > substeps:
        return substeps
    return min(MAX_STIFF_SUBSTEPS, math.ceil(needed))


@dataclass(frozen=True)
class RobotPlant:
    """Nominal robot, relative model error, joint friction, torque limit and external disturbance."""

    robot: RobotDescription
    model_error: float
    disturbance: ExternalDisturbance
    damping: tuple[float, ...]
    friction: tuple[float, ...]
    effort: tuple[float, ...]
    limit_torque: bool = False

    @cached_property
    def dynamics(self) -> CompiledDynamics:
        """The nominal robot's dynamics, written out for its joints (the same numbers as dynamics.py's)."""
        return compiled_dynamics(self.robot)

    def stiffness(self, q: Sequence[float], lower: Sequence[Sequence[float]] | None = None) -> float:
        """damping_stiffness at q, plus 1 / STICKING_TIME with friction: the stiffest decay rate,
        bounded (1/s). lower: M0(q)'s Cholesky factor, if the caller has it (formed's)."""
        stiffness = damping_stiffness(self.robot, q, 1.0 - self.model_error, self.damping, self.dynamics, lower)
        return stiffness + 1.0 / STICKING_TIME if any(self.friction) else stiffness

    def applied_torque(self, tau: Sequence[float]) -> list[float]:
        """The torque that acts: tau, or with limit_torque tau clamped to [-effort, effort]."""
        if not self.limit_torque:
            return list(tau)
        return [min(max(t, -limit), limit) for t, limit in zip(tau, self.effort)]

    def held_torque_force(self, tau: Sequence[float]) -> Callable[[float, Sequence[float]], list[float]]:
        """force(t, dq): keep (tau_c + tau_d(t) - damping dq), the right-hand side of
        M0 ddq = force + friction - (C0 dq + G0) without the friction, for the torque input tau held."""
        torque, sin = self.applied_torque(tau), math.sin
        return lambda t, dq: self._joint_forces(torque, t, dq, sin)

    def _joint_forces(self, torque: Sequence[float], t: float, dq: Sequence[float], sin: Callable[[float], float]
                      ) -> list[float]:
        """keep (tau_c + tau_d(t) - damping dq) per joint for the applied torque `torque` (held_torque_force's)."""
        keep = 1.0 - self.model_error
        return [keep * ((torque[i] + (offset + amplitude * sin(omega * t))) - damping * dq[i])
                for i, (offset, amplitude, omega, damping) in enumerate(self._disturbance_joints)]

    @cached_property
    def _disturbance_joints(self) -> tuple[tuple[float, float, float, float], ...]:
        """Per joint (offset, amplitude, 2 pi frequency, damping): the force's constants."""
        return tuple(zip(self.disturbance.offset, self.disturbance.amplitude,
                         [2.0 * math.pi * f for f in self.disturbance.frequency], self.damping))

    def _frictionless_rk4_step(self, t: float, h: float, x: Sequence[float], lower: Sequence[Sequence[float]],
                               bias: Sequence[float], torque: Sequence[float], functions=math) -> tuple[float, ...]:
        """rk4_step of held_torque_derivative for the applied torque `torque` held (no friction), its
        first stage from formed(q, dq) at x = (q, dq), (lower, bias): the same operations, written so
        that straight_line can record them."""
        n, robot = self.robot.n, self.robot

        def derivative(time: float, state: Sequence[float]) -> tuple:
            dq = state[n:]
            force = self._joint_forces(torque, time, dq, functions.sin)
            return (*dq, *reference_dynamics.forward_dynamics(robot, state[:n], dq, force, functions))

        dq = x[n:]
        force = self._joint_forces(torque, t, dq, functions.sin)
        first = (*dq, *cholesky_substitute(lower, [force[i] - bias[i] for i in range(n)]))
        return rk4_step(derivative, t, tuple(x), h, first)

    def _frictionless_feedthrough(self, t: float, x: Sequence[float], torque: Sequence[float],
                                  tau: Sequence[float], functions=math) -> tuple[list[list[float]], list[float],
                                                                                 list[float], list[float]]:
        """(formed at x = (q, dq), then feedthrough's ddq and d) for the applied torque `torque` and the
        torque input tau, no friction: the same operations, written so that straight_line can record them."""
        n = self.robot.n
        q, dq = x[:n], x[n:]
        lower, bias = reference_dynamics.factored_inertia_and_bias(self.robot, q, dq, functions)
        force = self._joint_forces(torque, t, dq, functions.sin)
        ddq = cholesky_substitute(lower, [force[i] - bias[i] for i in range(n)])
        nominal = cholesky_substitute(lower, [tau[i] - bias[i] for i in range(n)])
        return lower, bias, ddq, [ddq[i] - nominal[i] for i in range(n)]

    @cached_property
    def written_rk4_step(self) -> Callable[..., tuple[float, ...]]:
        """step(t, h, x, lower, bias, torque): _frictionless_rk4_step written out as straight-line code
        (straight_line.py: the same bits), shared with the last plants of this process with the same
        constants."""
        n = self.robot.n
        return self._written("rk4_step", self._frictionless_rk4_step, (None, None, 2 * n, (n, n), n, n))

    @cached_property
    def written_feedthrough(self) -> Callable[..., tuple]:
        """feedthrough(t, x, torque, tau) -> (lower, bias, ddq, d): _frictionless_feedthrough written out
        as straight-line code (the same bits), shared as written_rk4_step."""
        n = self.robot.n
        return self._written("feedthrough", self._frictionless_feedthrough, (None, 2 * n, n, n))

    def _written(self, name: str, function: Callable[..., object], shapes: tuple) -> Callable[..., object]:
        robot = self.robot
        key = (name, exact_key((robot.joint_constants, robot.gravity, robot.armature, self.model_error,
                                self._disturbance_joints)))
        written = _written_steps.pop(key, None) or straight_line(function, shapes, name)
        _written_steps[key] = written                 # the most recent last
        while len(_written_steps) > KEPT_STEPS:
            del _written_steps[next(iter(_written_steps))]
        return written

    def applied_acceleration(self, inertia: Sequence[Sequence[float]], bias: Sequence[float],
                             free: Sequence[float], dq: Sequence[float]) -> list[float]:
        """ddq = M0^-1 (free + friction - bias): free the force without friction (held_torque_force),
        the friction force of each joint with friction[i] != 0 that of stick_slip_friction."""
        return self.factored_acceleration(self.dynamics.cholesky_factor(inertia), bias, free, dq)

    def factored_acceleration(self, lower: Sequence[Sequence[float]], bias: Sequence[float],
                              free: Sequence[float], dq: Sequence[float]) -> list[float]:
        """applied_acceleration from M0's Cholesky factor (every solve of one step shares it)."""
        n, substitute = len(bias), self.dynamics.cholesky_substitute
        if not any(self.friction):
            return substitute(lower, [free[i] - bias[i] for i in range(n)])
        sliding = substitute(lower, [free[i] - bias[i] for i in range(n)])
        keep = 1.0 - self.model_error
        limits = [keep * friction for friction in self.friction]
        response = [substitute(lower, [1.0 if j == i else 0.0 for j in range(n)]) if limits[i] != 0.0
                    else None for i in range(n)]
        friction = stick_slip_friction(limits, dq, sliding, response)
        return substitute(lower, [(free[i] + friction[i] if limits[i] != 0.0 else free[i]) - bias[i]
                                           for i in range(n)])

    def held_torque_derivative(self, tau: Sequence[float]) -> Derivative:
        """d/dt (q_1..q_n, dq_1..dq_n) at (t, x) for the torque input tau held (integrate_fixed_step's)."""
        n, force = self.robot.n, self.held_torque_force(tau)

        if not any(self.friction):
            forward_dynamics = self.dynamics.forward_dynamics

            def derivative(t: float, x: Sequence[float]) -> tuple[float, ...]:
                dq = x[n:]
                return (*dq, *forward_dynamics(x[:n], dq, force(t, dq)))
            return derivative

        inertia_and_bias = self.dynamics.inertia_and_bias

        def derivative_with_friction(t: float, x: Sequence[float]) -> tuple[float, ...]:
            dq = x[n:]
            inertia, bias = inertia_and_bias(x[:n], dq)
            return (*dq, *self.applied_acceleration(inertia, bias, force(t, dq), dq))

        return derivative_with_friction

    def acceleration(self, t: float, q: Sequence[float], dq: Sequence[float], tau: Sequence[float]) -> list[float]:
        """ddq at (t, q, dq) for the torque input tau."""
        return list(self.held_torque_derivative(tau)(t, (*q, *dq))[self.robot.n:])

    def feedthrough(self, t: float, q: Sequence[float], dq: Sequence[float], tau: Sequence[float],
                    force: Callable[[float, Sequence[float]], list[float]] | None = None,
                    formed: tuple[Sequence[Sequence[float]], Sequence[float]] | None = None
                    ) -> tuple[list[float], list[float]]:
        """(ddq, d) at (t, q, dq) for the torque input tau, with d = ddq - M0^-1 (tau - C0 dq - G0)
        (eq. 7): M0 and C0 dq + G0 formed and M0 factored once for both solves; ddq is
        forward_dynamics' to the bit (the same operations). force: held_torque_force(tau), formed:
        (M0's Cholesky factor, C0 dq + G0) at (q, dq), if the caller has them."""
        lower, bias = formed or self.formed(q, dq)
        ddq = self.factored_acceleration(lower, bias, (force or self.held_torque_force(tau))(t, dq), dq)
        nominal = self.dynamics.cholesky_substitute(lower, [tau[i] - bias[i] for i in range(len(bias))])
        return ddq, [a - b for a, b in zip(ddq, nominal)]

    def formed(self, q: Sequence[float], dq: Sequence[float]) -> tuple[list[list[float]], list[float]]:
        """(the Cholesky factor of M0(q), C0(q, dq) dq + G0(q)): what every acceleration at (q, dq) needs,
        whatever the torque."""
        return self.dynamics.factored_inertia_and_bias(q, dq)
