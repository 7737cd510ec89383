"""The external disturbance torque tau_d of Section V: offset + amplitude sin(2 pi f t) per joint."""
from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class ExternalDisturbance:
    """tau_d,i(t) = offset_i + amplitude_i sin(2 pi frequency_i t), in N.m, for as many joints as the
    tuples have entries."""

    offset: tuple[float, ...]
    amplitude: tuple[float, ...]
    frequency: tuple[float, ...]

    def torque(self, t: float) -> tuple[float, ...]:
        sin, two_pi = math.sin, 2.0 * math.pi
        return tuple([offset + amplitude * sin(two_pi * frequency * t)
                      for offset, amplitude, frequency in zip(self.offset, self.amplitude, self.frequency)])


#: Section V's disturbance of the paper's two joints: 1 + 0.5 sin(2 pi t) N.m on each.
SECTION_V_DISTURBANCE = ExternalDisturbance(offset=(1.0, 1.0), amplitude=(0.5, 0.5), frequency=(1.0, 1.0))
