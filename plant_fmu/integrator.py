"""Fixed-step classical Runge-Kutta (RK4): for any state held as a tuple of floats, and for the
two-joint mechanical state (q1, q2, dq1, dq2) the plant integrates."""
from __future__ import annotations

from collections.abc import Callable, Sequence

from ..robot_model.closed_form_manipulator import Acceleration

State = tuple[float, ...]
Derivative = Callable[[float, State], State]


def rk4_step(derivative: Derivative, t: float, x: State, h: float, k1: State | None = None) -> State:
    """One RK4 step of dx/dt = derivative(t, x) from t to t + h (k1: derivative(t, x), if known already)."""
    if k1 is None:
        k1 = derivative(t, x)
    k2 = derivative(t + 0.5 * h, tuple(xi + 0.5 * h * ki for xi, ki in zip(x, k1)))
    k3 = derivative(t + 0.5 * h, tuple(xi + 0.5 * h * ki for xi, ki in zip(x, k2)))
    k4 = derivative(t + h, tuple(xi + h * ki for xi, ki in zip(x, k3)))
    sixth = h / 6.0
    return tuple(
        xi + sixth * (a + 2.0 * b + 2.0 * c + d) for xi, a, b, c, d in zip(x, k1, k2, k3, k4)
    )


def integrate_fixed_step(
    derivative: Derivative, t: float, x: Sequence[float], duration: float, substeps: int,
    first: State | None = None,
) -> State:
    """Advance x over [t, t + duration] with `substeps` equal RK4 steps.

    Sub-step times are computed as t + i h (not by accumulation) so that results do not depend on
    rounding drift. first: derivative(t, x) when the caller has it already (a plant whose
    feedthrough was read at t), which the first stage then takes instead of evaluating it again.
    """
    h = duration / substeps
    state = tuple(x)
    for i in range(substeps):
        state = rk4_step(derivative, t + i * h, state, h, first if i == 0 else None)
    return state


def integrate_two_joints(
    acceleration: Acceleration, t: float, x: Sequence[float], duration: float, substeps: int
) -> State:
    """integrate_fixed_step for x = (q1, q2, dq1, dq2) and dx/dt = (dq1, dq2, acceleration(t, q, dq)).

    The same RK4 stages, operations and sub-step times as integrate_fixed_step (so the result is
    bit-identical), written out for the four state components: the velocity part of each stage is
    the previous stage's velocity, and no tuple is built between stages.
    """
    h = duration / substeps
    half, sixth = 0.5 * h, h / 6.0
    q1, q2, v1, v2 = x
    for i in range(substeps):
        start = t + i * h
        middle = start + 0.5 * h
        a1, b1 = acceleration(start, q1, q2, v1, v2)                                    # k1
        q1_2, q2_2, v1_2, v2_2 = q1 + half * v1, q2 + half * v2, v1 + half * a1, v2 + half * b1
        a2, b2 = acceleration(middle, q1_2, q2_2, v1_2, v2_2)                           # k2
        q1_3, q2_3, v1_3, v2_3 = q1 + half * v1_2, q2 + half * v2_2, v1 + half * a2, v2 + half * b2
        a3, b3 = acceleration(middle, q1_3, q2_3, v1_3, v2_3)                           # k3
        q1_4, q2_4, v1_4, v2_4 = q1 + h * v1_3, q2 + h * v2_3, v1 + h * a3, v2 + h * b3
        a4, b4 = acceleration(start + h, q1_4, q2_4, v1_4, v2_4)                        # k4
        q1, q2, v1, v2 = (q1 + sixth * (v1 + 2.0 * v1_2 + 2.0 * v1_3 + v1_4),
                          q2 + sixth * (v2 + 2.0 * v2_2 + 2.0 * v2_3 + v2_4),
                          v1 + sixth * (a1 + 2.0 * a2 + 2.0 * a3 + a4),
                          v2 + sixth * (b1 + 2.0 * b2 + 2.0 * b3 + b4))
    return (q1, q2, v1, v2)
