"""Tracking metrics of a manipulator run, computed from recorded FMU outputs.

Names follow the paper scenario's instances: plant.q[i], trajectory.q_ref[i], controller.tau[i],
controller.d_hat[i], plant.d[i]. The tracking error is taken from the plant and trajectory columns,
which belong to the same communication point (the controller's e[i] is its sample of the previous
point, see the README's stepping semantics).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from armcosim.master.result import Result

JOINTS = (1, 2)


@dataclass(frozen=True)
class TrackedJoint:
    """The recorded signals of one tracked joint; the optional ones may be None (reported as nan)."""

    reference: str
    measured: str
    torque: str | None = None
    estimate: str | None = None          # the observer's disturbance estimate
    disturbance: str | None = None       # the true disturbance it estimates


#: The paper scenario's signals (scenarios/paper.toml names the same in its [tracking] section).
PAPER_JOINTS = tuple(TrackedJoint(f"trajectory.q_ref[{j}]", f"plant.q[{j}]", f"controller.tau[{j}]",
                                  f"controller.d_hat[{j}]", f"plant.d[{j}]") for j in JOINTS)


@dataclass(frozen=True)
class JointMetrics:
    joint: int
    rmse: float                  # position error RMSE over the whole run (rad)
    rmse_after_transient: float  # position error RMSE for t > transient (rad)
    settling_time: float         # first time after which |e| stays in the band (s); inf if never
    peak_torque: float           # max |tau| (N.m)
    observer_error_rms: float    # RMS of d_hat - d for t > observer_transient (rad/s2)


def tracking_error(result: Result, joint: int) -> np.ndarray:
    """e = q_ref - q at every recorded communication point (eq. 8)."""
    return result.column(f"trajectory.q_ref[{joint}]") - result.column(f"plant.q[{joint}]")


def rms(values: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(values)))) if len(values) else math.nan


def settling_time(time: np.ndarray, error: np.ndarray, band: float) -> float:
    """First time after which |error| stays within band until the end; inf if it ends outside."""
    outside = np.flatnonzero(np.abs(error) > band)
    if len(outside) == 0:
        return float(time[0])
    last = outside[-1]
    return math.inf if last == len(time) - 1 else float(time[last + 1])


def joint_metrics(result: Result, band: float = 0.02, transient: float = 2.0,
                  observer_transient: float = 1.0, joints: tuple[TrackedJoint, ...] = PAPER_JOINTS) -> list[JointMetrics]:
    """One row per tracked joint, from the signals `joints` names (KeyError if one was not recorded)."""
    time = result.times
    metrics = []
    for number, tracked in enumerate(joints, start=1):
        error = result.column(tracked.reference) - result.column(tracked.measured)          # eq. 8
        observer = (result.column(tracked.estimate) - result.column(tracked.disturbance)
                    if tracked.estimate and tracked.disturbance else None)
        metrics.append(JointMetrics(
            joint=number,
            rmse=rms(error),
            rmse_after_transient=rms(error[time > transient]),
            settling_time=settling_time(time, error, band),
            peak_torque=float(np.max(np.abs(result.column(tracked.torque)))) if tracked.torque else math.nan,
            observer_error_rms=rms(observer[time > observer_transient]) if observer is not None else math.nan,
        ))
    return metrics


def format_settling(value: float, stop_time: float) -> str:
    return f">{stop_time:g}" if math.isinf(value) else f"{value:.3f}"


def metrics_table(metrics: list[JointMetrics], stop_time: float, band: float, transient: float = 2.0,
                  observer_transient: float = 1.0) -> str:
    """A plain-text table, one row per joint."""
    header = (f"{'joint':>5}  {'RMSE (rad)':>10}  {f'RMSE t>{transient:g}s':>12}  "
              f"{f'settling ({band:g} rad)':>19}  {'peak |tau| (N.m)':>16}  {f'd_hat-d RMS t>{observer_transient:g}s':>18}")
    lines = [header, "-" * len(header)]
    for m in metrics:
        lines.append(f"{m.joint:>5}  {m.rmse:>10.4f}  {m.rmse_after_transient:>12.2e}  "
                     f"{format_settling(m.settling_time, stop_time) + ' s':>19}  {m.peak_torque:>16.2f}  "
                     f"{m.observer_error_rms:>18.4f}")
    return "\n".join(lines)


def torque_chattering(time: np.ndarray, torque: np.ndarray, after: float = 2.0) -> float:
    """RMS of the torque's step-to-step change tau_(k+1) - tau_k over the steps that end after `after` (N.m).

    A sampled torque that follows the motion smoothly changes by about |dtau/dt| h per step; switching
    on sign(s) adds jumps of the switching gain's size at every flip, so the measure grows with the
    amplitude and the frequency of chattering. It is taken after the transient so that the large
    torques of the first instants (the peak at t = 0) do not mask the steady-state behaviour. It
    depends on the step h: compare runs of the same step only.
    """
    changes = np.diff(torque)[time[1:] > after]
    return rms(changes)
