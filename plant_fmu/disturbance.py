"""The external disturbance torque tau_d of Section V: offset + amplitude sin(2 pi f t) per joint."""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..arm_model.dynamics import Vector2


@dataclass(frozen=True)
class ExternalDisturbance:
    """tau_d,i(t) = offset_i + amplitude_i sin(2 pi frequency_i t), in N.m (Section V: 1 + 0.5 sin(2 pi t))."""

    offset: Vector2 = (1.0, 1.0)
    amplitude: Vector2 = (0.5, 0.5)
    frequency: Vector2 = (1.0, 1.0)

    def torque(self, t: float) -> Vector2:
        return (
            self.offset[0] + self.amplitude[0] * math.sin(2.0 * math.pi * self.frequency[0] * t),
            self.offset[1] + self.amplitude[1] * math.sin(2.0 * math.pi * self.frequency[1] * t),
        )
