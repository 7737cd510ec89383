"""A joint reference carried as a table: per joint and segment the coefficients of a quintic in the
time since the segment's start, evaluated by Horner's rule.

The table is computed when the FMU is built (armcosim.tasks) and evaluated here and in the C twin
(native/models/table_trajectory/table.c) with the same operations in the same order, so both give
the same bits. The quintic of a segment [t_k, t_(k+1)] with s = t - t_k is

    q(s)   = c0 + s (c1 + s (c2 + s (c3 + s (c4 + s c5))))
    dq(s)  = c1 + s (2 c2 + s (3 c3 + s (4 c4 + s 5 c5)))
    ddq(s) = 2 c2 + s (6 c3 + s (12 c4 + s 20 c5))

dq and ddq are the exact derivatives of q. Before the first knot and from the last knot on, the
reference holds the motion's first and last position at rest (dq = ddq = 0).
"""
from __future__ import annotations

import json
import math
from bisect import bisect_right
from dataclasses import dataclass
from collections.abc import Sequence

Vector = tuple[float, ...]
#: c0..c5 of one segment of one joint.
Coefficients = tuple[float, float, float, float, float, float]


def hermite_quintic(p0: float, v0: float, a0: float, p1: float, v1: float, a1: float, h: float) -> Coefficients:
    """The quintic on [0, h] with position, velocity and acceleration p0, v0, a0 at 0 and p1, v1, a1 at h."""
    h2, h3 = h * h, h * h * h
    c3 = (20.0 * (p1 - p0) - (8.0 * v1 + 12.0 * v0) * h - (3.0 * a0 - a1) * h2) / (2.0 * h3)
    c4 = (30.0 * (p0 - p1) + (14.0 * v1 + 16.0 * v0) * h + (3.0 * a0 - 2.0 * a1) * h2) / (2.0 * h3 * h)
    c5 = (12.0 * (p1 - p0) - 6.0 * (v1 + v0) * h - (a0 - a1) * h2) / (2.0 * h3 * h2)
    return (p0, v0, 0.5 * a0, c3, c4, c5)


@dataclass(frozen=True)
class TableReference:
    """knots t_0 < ... < t_K (s); coefficients[j][k]: joint j's quintic on [t_k, t_(k+1)]; the
    first and last positions, held outside the knots."""

    knots: Vector
    coefficients: tuple[tuple[Coefficients, ...], ...]
    first: Vector
    last: Vector

    @property
    def n(self) -> int:
        return len(self.coefficients)

    @property
    def start_time(self) -> float:
        return self.knots[0]

    @property
    def end_time(self) -> float:
        return self.knots[-1]

    def evaluate(self, t: float) -> tuple[Vector, Vector, Vector]:
        """(q_d, dq_d, ddq_d) at time t."""
        knots, n = self.knots, self.n
        if not knots[0] <= t < knots[-1]:          # also a NaN time: held, never extrapolated
            held = self.first if t < knots[0] else self.last
            return held, (0.0,) * n, (0.0,) * n
        k = bisect_right(knots, t) - 1             # knots[k] <= t < knots[k + 1]
        s = t - knots[k]
        position, velocity, acceleration = [], [], []
        for joint in self.coefficients:
            c0, c1, c2, c3, c4, c5 = joint[k]
            position.append(c0 + s * (c1 + s * (c2 + s * (c3 + s * (c4 + s * c5)))))
            velocity.append(c1 + s * (2.0 * c2 + s * (3.0 * c3 + s * (4.0 * c4 + s * (5.0 * c5)))))
            acceleration.append(2.0 * c2 + s * (6.0 * c3 + s * (12.0 * c4 + s * (20.0 * c5))))
        return tuple(position), tuple(velocity), tuple(acceleration)

    def to_json(self) -> str:
        """The table as JSON (floats written with repr: read back to the same doubles)."""
        return json.dumps({"knots": self.knots, "coefficients": self.coefficients, "first": self.first,
                           "last": self.last})

    @classmethod
    def from_json(cls, text: str) -> TableReference:
        data = json.loads(text)
        return cls(knots=tuple(map(float, data["knots"])),
                   coefficients=tuple(tuple(tuple(map(float, c)) for c in joint) for joint in data["coefficients"]),
                   first=tuple(map(float, data["first"])), last=tuple(map(float, data["last"])))

    @classmethod
    def from_samples(cls, times: Sequence[float], position: Sequence[Sequence[float]],
                     velocity: Sequence[Sequence[float]], acceleration: Sequence[Sequence[float]]) -> TableReference:
        """The C2 table through samples: position[k][j], velocity, acceleration of joint j at times[k],
        one quintic per interval matching all three at both ends."""
        if len(times) < 2 or any(not b > a for a, b in zip(times, times[1:])):
            raise ValueError("a table needs two or more increasing times")
        if not all(math.isfinite(x) for row in (times, *position, *velocity, *acceleration) for x in row):
            raise ValueError("a table needs finite samples")
        n = len(position[0])
        coefficients = tuple(tuple(hermite_quintic(position[k][j], velocity[k][j], acceleration[k][j],
                                                   position[k + 1][j], velocity[k + 1][j], acceleration[k + 1][j],
                                                   times[k + 1] - times[k]) for k in range(len(times) - 1))
                             for j in range(n))
        return cls(knots=tuple(map(float, times)), coefficients=coefficients,
                   first=tuple(float(x) for x in position[0]), last=tuple(float(x) for x in position[-1]))
