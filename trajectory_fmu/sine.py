"""Sinusoidal joint references q_d = offset + A sin(w t + phase) and their two derivatives."""
from __future__ import annotations

import math
from dataclasses import dataclass

from plant_fmu.arm_dynamics import Vector2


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
        q, dq, ddq = [], [], []
        for i in range(2):
            a, w = self.amplitude[i], self.angular_frequency[i]
            angle = w * t + self.phase[i]
            s, c = math.sin(angle), math.cos(angle)
            q.append(self.offset[i] + a * s)
            dq.append(a * w * c)
            ddq.append(-a * w * w * s)
        return (q[0], q[1]), (dq[0], dq[1]), (ddq[0], ddq[1])
