"""What a joint's encoder measures, as plain math (no FMI): the C twin native/models/joint_sensor/
sensor.c repeats every operation in the same order and gives the same bits.

At each sample (a communication step of length h), per joint in order:

    z       = a standard normal number from the seeded generator (below), drawn even when noise = 0
    q_m     = r floor((q + noise z) / r + 1/2),   r = 2 pi / counts    (counts = 0: q + noise z)
    v_raw   = (q_m - q_m,previous) / h                                 (0 at the first sample)
    dq_m    = v_raw                                      when velocity_filter T = 0
            = dq_m,previous + h / (T + h) (v_raw - dq_m,previous)   else (first-order low-pass)

and the sensor's outputs are (q_m, dq_m) of `delay` samples before (of the first sample while
there are fewer). The generator is splitmix64 (Steele, Lea, Flood 2014) from the 64-bit seed; a
normal number takes two of its outputs, u = (x >> 11) 2^-53 in [0, 1), by Box-Muller:
z = sqrt(-2 ln(1 - u1)) cos(2 pi u2).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..parameter_table.parameter_spec import ParameterSpec

MASK64 = (1 << 64) - 1
TWO_PI = 6.283185307179586           # 2 pi as a double (math.pi * 2.0), the C twin's literal
#: The longest delay, in samples (the C twin's buffer is fixed: no allocation per step).
MAX_DELAY = 1000

SENSOR_PARAMETERS = (
    ParameterSpec("counts", 0, "Encoder counts per revolution; 0: the angle is not quantised", minimum=0,
                  maximum=2 ** 31 - 1, integer=True),
    ParameterSpec("noise", 0.0, "Standard deviation of the angle noise before quantisation", unit="rad",
                  minimum=0.0),
    ParameterSpec("delay", 0, "Samples (communication steps) between a measurement and its output",
                  minimum=0, maximum=MAX_DELAY, integer=True),
    ParameterSpec("seed", 0, "Seed of the noise generator (splitmix64)", minimum=-2 ** 31, maximum=2 ** 31 - 1,
                  integer=True),
    ParameterSpec("velocity_filter", 0.0, "Time constant of the first-order low-pass on the velocity "
                  "difference of the quantised angle; 0: the plain difference", unit="s", minimum=0.0),
)


def splitmix64(state: int) -> tuple[int, int]:
    """(the next state, the next 64-bit output) of splitmix64."""
    state = (state + 0x9E3779B97F4A7C15) & MASK64
    z = state
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK64
    return state, z ^ (z >> 31)


def standard_normal(state: int) -> tuple[int, float]:
    """(the next state, a standard normal number) by Box-Muller from two splitmix64 outputs."""
    state, first = splitmix64(state)
    state, second = splitmix64(state)
    u1 = 1.0 - (first >> 11) * 2.0 ** -53          # (0, 1]: the logarithm stays finite
    u2 = (second >> 11) * 2.0 ** -53
    return state, math.sqrt(-2.0 * math.log(u1)) * math.cos(TWO_PI * u2)


def quantised(angle: float, counts: int) -> float:
    """The angle rounded to the nearest encoder count (half counts up); counts = 0: unchanged."""
    if counts == 0:
        return angle
    resolution = TWO_PI / counts
    return resolution * math.floor(angle / resolution + 0.5)


@dataclass
class SensorSettings:
    counts: int = 0
    noise: float = 0.0
    delay: int = 0
    seed: int = 0
    velocity_filter: float = 0.0


@dataclass
class EncoderBank:
    """The sensors of n joints: the generator's state, the last measurement and the delay line."""

    n: int
    settings: SensorSettings
    state: int = 0
    started: bool = False
    previous: list[float] = field(default_factory=list)     # q_m of the last sample
    velocity: list[float] = field(default_factory=list)     # dq_m of the last sample
    line: list[list[float]] = field(default_factory=list)   # delay + 1 samples (q_m..., dq_m...), oldest first

    def __post_init__(self) -> None:
        self.state = self.settings.seed % (1 << 64)         # two's complement of a negative seed
        self.previous, self.velocity = [0.0] * self.n, [0.0] * self.n

    def sample(self, angle: list[float], h: float) -> None:
        """Measure the joints' angles at a sample; h: the time since the last sample (s)."""
        s = self.settings
        measured, velocity = [], []
        for i in range(self.n):
            self.state, z = standard_normal(self.state)
            q = quantised(angle[i] + s.noise * z, s.counts)
            raw = (q - self.previous[i]) / h if self.started else 0.0
            v = raw if s.velocity_filter == 0.0 or not self.started else \
                self.velocity[i] + h / (s.velocity_filter + h) * (raw - self.velocity[i])
            measured.append(q)
            velocity.append(v)
        self.previous, self.velocity = measured, velocity
        entry = measured + velocity
        if not self.started:
            self.line = [list(entry) for _ in range(s.delay + 1)]
            self.started = True
        else:
            self.line = self.line[1:] + [entry]

    def outputs(self) -> list[float]:
        """(q_m[1..n], dq_m[1..n]) of `delay` samples before; zeros before the first sample."""
        return list(self.line[0]) if self.started else [0.0] * (2 * self.n)
