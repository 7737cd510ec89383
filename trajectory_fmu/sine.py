"""Sinusoidal joint references q_d = offset + A sin(w t + phase) and their two derivatives."""
from __future__ import annotations

import math
from dataclasses import dataclass

Vector = tuple[float, ...]


@dataclass(frozen=True)
class SineReference:
    """Per-joint amplitude (rad), angular frequency (rad/s), phase (rad) and offset (rad), any number of joints."""

    amplitude: Vector
    angular_frequency: Vector
    phase: Vector
    offset: Vector

    def evaluate(self, t: float) -> tuple[Vector, Vector, Vector]:
        """(q_d, dq_d, ddq_d) at time t."""
        sin, cos = math.sin, math.cos
        position, velocity, acceleration = [], [], []
        for a, w, phase, offset in zip(self.amplitude, self.angular_frequency, self.phase, self.offset):
            angle = w * t + phase
            s, c = sin(angle), cos(angle)
            position.append(offset + a * s)
            velocity.append(a * w * c)
            acceleration.append(-a * w * w * s)
        return tuple(position), tuple(velocity), tuple(acceleration)


#: Section V's reference of the paper's two joints: q_d1 = sin(3t), q_d2 = cos(3t) = sin(3t + pi/2).
SECTION_V_REFERENCE = SineReference(amplitude=(1.0, 1.0), angular_frequency=(3.0, 3.0), phase=(0.0, math.pi / 2.0),
                                    offset=(0.0, 0.0))
