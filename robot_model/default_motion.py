"""The default scenario's reference and disturbance of any arm, fitted to the motion they go with.

The default reference is q_ref = offset + scale A sin(w t) (offset the start pose, A the amplitudes
of parameters.reference_amplitudes, w = ANGULAR_FREQUENCY), the default disturbance a constant
torque vector tau_d = T (DISTURBANCE_OFFSET + DISTURBANCE_AMPLITUDE sin(2 pi t)). Both come from the
same sampled motion (MOTION_SAMPLES phases of one period of the reference):

- T is the constant torque whose lumped acceleration M0(q)^-1 T comes closest, in least squares over
  the motion's poses, to 1 rad/s2 on every joint: the paper's disturbance read as an acceleration
  wherever the arm is, not only at the start pose. M0(q0) 1, exact at the start pose alone, is
  ill-conditioned where two joint axes nearly line up (the xArm7's joints 1, 3 and 5 with joint 2
  upright): a few tenths of a radian away M0(q)^-1 M0(q0) 1 reached 64 rad/s2 on its joint 3.
- scale is 1 unless the torque the motion needs, inverse dynamics along it with the joint's damping
  and friction plus the disturbance's peak, exceeds EFFORT_SHARE of an effort limit somewhere on
  it; then the largest SCALE_STEP^k (k = 1 .. MAX_SCALE_STEPS) for which it fits (the fit redone for
  each scale), or the smallest tried, marked as not fitting.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from collections.abc import Sequence

from .description import RobotDescription
from .dynamics import cholesky_solve, inertia_matrix, inverse_dynamics
from .joint_labels import joint_unit
from .parameters import (ANGULAR_FREQUENCY, DISTURBANCE_AMPLITUDE, DISTURBANCE_OFFSET, EFFORT_SHARE,
                         reference_amplitudes, start_pose)

#: Poses per period of the reference at which the disturbance is fitted and the torque checked: a
#: multiple of 4, so that the peaks of sin and cos (the reference's extremes and its top speed) are among them.
MOTION_SAMPLES = 32
#: The factor the default amplitude shrinks by per step while the motion asks too much torque.
SCALE_STEP = 0.9
#: The most steps: 0.9^22 = 0.098, a tenth of the amplitude, below which the motion hardly moves the arm.
MAX_SCALE_STEPS = 22


@dataclass(frozen=True)
class DefaultMotion:
    """The default reference (offset, amplitude = scale times the unscaled amplitude) and disturbance
    (offset, amplitude: N.m or N) of an arm, the peak torque the motion needs per joint (N.m or N) and
    that as a share of the joint's effort limit (0 without a limit); fits: every share within EFFORT_SHARE."""

    offset: tuple[float, ...]
    amplitude: tuple[float, ...]
    scale: float
    disturbance_offset: tuple[float, ...]
    disturbance_amplitude: tuple[float, ...]
    peak_torque: tuple[float, ...]
    peak_share: tuple[float, ...]
    fits: bool

    def report(self, robot: RobotDescription) -> dict:
        """What run.json says of the default motion: the scale, the margin and the worst joint."""
        worst = max(range(robot.n), key=lambda i: self.peak_share[i])
        return {"amplitude_scale": self.scale, "effort_share_allowed": EFFORT_SHARE, "fits": self.fits,
                "worst_joint": worst + 1, "worst_joint_name": robot.joint_names[worst],
                "worst_share": self.peak_share[worst],
                "peak_torque": list(self.peak_torque)}

    def sentence(self, robot: RobotDescription) -> str:
        """One line for the run's output when the amplitude was scaled (empty when it was not)."""
        if self.scale == 1.0:
            return ""
        worst = max(range(robot.n), key=lambda i: self.peak_share[i])
        unit, effort = joint_unit(robot, worst, "N.m"), robot.effort[worst]
        said = (f"the default reference's amplitude is scaled by {self.scale:.3g} so that the torque it needs "
                f"(inverse dynamics with damping and friction, plus the default disturbance's peak) stays within "
                f"{EFFORT_SHARE:g} of every effort limit: joint {worst + 1} ({robot.joint_names[worst]}) needs "
                f"{self.peak_torque[worst]:.3g} {unit} of its {effort:g} {unit}")
        return said if self.fits else said + "; it does not fit even so, at the smallest scale tried"


def motion_samples(robot: RobotDescription, offset: Sequence[float], amplitude: Sequence[float]
                   ) -> list[tuple[list[float], list[float], list[float]]]:
    """(q, dq, ddq) of offset + amplitude sin(w t) at MOTION_SAMPLES phases evenly over one period."""
    w = ANGULAR_FREQUENCY
    samples = []
    for k in range(MOTION_SAMPLES):
        phase = 2.0 * math.pi * k / MOTION_SAMPLES
        s, c = math.sin(phase), math.cos(phase)
        samples.append(([o + a * s for o, a in zip(offset, amplitude)], [a * w * c for a in amplitude],
                        [-a * w * w * s for a in amplitude]))
    return samples


def fitted_disturbance_torque(robot: RobotDescription, poses: Sequence[Sequence[float]]) -> tuple[float, ...]:
    """The torque T minimising sum over the poses of |M0(q)^-1 T - (1, ..., 1)|^2 (rad/s2): the normal
    equations (sum X^2) T = sum X 1 with X = M0(q)^-1 (symmetric), solved by Cholesky: plain sums in
    a fixed order, no LAPACK, so the same description gives the same bits run after run."""
    n = robot.n
    normal = [[0.0] * n for _ in range(n)]
    right = [0.0] * n
    for q in poses:
        inertia = inertia_matrix(robot, list(q))
        columns = [cholesky_solve(inertia, [1.0 if r == c else 0.0 for r in range(n)]) for c in range(n)]
        inverse = [[columns[c][r] for c in range(n)] for r in range(n)]      # X[r][c]
        for r in range(n):
            right[r] += sum(inverse[r])
            for c in range(n):
                normal[r][c] += sum(inverse[r][k] * inverse[k][c] for k in range(n))
    return tuple(cholesky_solve(normal, right))


def needed_torque(robot: RobotDescription, samples, disturbance_peak: Sequence[float]) -> tuple[float, ...]:
    """Per joint max over the samples of |tau_ID + D dq| + F + |disturbance peak|: what the arm must
    give to follow the motion against the disturbance (N.m or N)."""
    peak = [0.0] * robot.n
    for q, dq, ddq in samples:
        tau = inverse_dynamics(robot, q, dq, ddq)
        for i in range(robot.n):
            peak[i] = max(peak[i], abs(tau[i] + robot.damping[i] * dq[i]))
    return tuple(peak[i] + robot.friction[i] + abs(disturbance_peak[i]) for i in range(robot.n))


@functools.lru_cache(maxsize=16)          # the plant, its disturbance and the trajectory all ask
def default_motion(robot: RobotDescription) -> DefaultMotion:
    """The arm's default reference and disturbance (the module's rule). Deterministic."""
    offset, unscaled = start_pose(robot), reference_amplitudes(robot)
    motion = None
    for step in range(MAX_SCALE_STEPS + 1):
        scale = SCALE_STEP ** step
        amplitude = tuple(scale * a for a in unscaled)
        samples = motion_samples(robot, offset, amplitude)
        torque = fitted_disturbance_torque(robot, [q for q, _, _ in samples])
        needed = needed_torque(robot, samples, [abs(t) * (DISTURBANCE_OFFSET + DISTURBANCE_AMPLITUDE) for t in torque])
        shares = tuple(need / effort if math.isfinite(effort) else 0.0 for need, effort in zip(needed, robot.effort))
        motion = DefaultMotion(offset=offset, amplitude=amplitude, scale=scale,
                               disturbance_offset=tuple(DISTURBANCE_OFFSET * t for t in torque),
                               disturbance_amplitude=tuple(DISTURBANCE_AMPLITUDE * t for t in torque),
                               peak_torque=needed, peak_share=shares, fits=max(shares) <= EFFORT_SHARE)
        if motion.fits:
            break
    return motion
