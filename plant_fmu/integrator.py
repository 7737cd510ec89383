"""Fixed-step classical Runge-Kutta (RK4) for a state held as a tuple of floats."""
from __future__ import annotations

from typing import Callable, Sequence

State = tuple[float, ...]
Derivative = Callable[[float, State], State]


def rk4_step(derivative: Derivative, t: float, x: State, h: float) -> State:
    """One RK4 step of dx/dt = derivative(t, x) from t to t + h."""
    k1 = derivative(t, x)
    k2 = derivative(t + 0.5 * h, tuple(xi + 0.5 * h * ki for xi, ki in zip(x, k1)))
    k3 = derivative(t + 0.5 * h, tuple(xi + 0.5 * h * ki for xi, ki in zip(x, k2)))
    k4 = derivative(t + h, tuple(xi + h * ki for xi, ki in zip(x, k3)))
    sixth = h / 6.0
    return tuple(
        xi + sixth * (a + 2.0 * b + 2.0 * c + d) for xi, a, b, c, d in zip(x, k1, k2, k3, k4)
    )


def integrate_fixed_step(
    derivative: Derivative, t: float, x: Sequence[float], duration: float, substeps: int
) -> State:
    """Advance x over [t, t + duration] with `substeps` equal RK4 steps.

    Sub-step times are computed as t + i h (not by accumulation) so that results do not depend on
    rounding drift.
    """
    h = duration / substeps
    state = tuple(x)
    for i in range(substeps):
        state = rk4_step(derivative, t + i * h, state, h)
    return state
