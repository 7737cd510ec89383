"""Sinusoidal joint references q_d = offset + A sin(w t + phase) and their two derivatives."""
from __future__ import annotations

import math
from dataclasses import dataclass

Vector2 = tuple[float, float]


@dataclass(frozen=True)
class SineReference:
    """Per-joint amplitude (rad), angular frequency (rad/s), phase (rad) and offset (rad).

    The defaults are Section V's q_d1 = sin(3t), q_d2 = cos(3t) = sin(3t + pi/2).
    """

    amplitude: Vector2 = (1.0, 1.0)
    angular_frequency: Vector2 = (3.0, 3.0)
    phase: Vector2 = (0.0, math.pi / 2.0)
    offset: Vector2 = (0.0, 0.0)

    def evaluate(self, t: float) -> tuple[Vector2, Vector2, Vector2]:
        """(q_d, dq_d, ddq_d) at time t."""
        (a1, a2), (w1, w2) = self.amplitude, self.angular_frequency
        angle1, angle2 = w1 * t + self.phase[0], w2 * t + self.phase[1]
        s1, c1, s2, c2 = math.sin(angle1), math.cos(angle1), math.sin(angle2), math.cos(angle2)
        return ((self.offset[0] + a1 * s1, self.offset[1] + a2 * s2),
                (a1 * w1 * c1, a2 * w2 * c2),
                (-a1 * w1 * w1 * s1, -a2 * w2 * w2 * s2))
