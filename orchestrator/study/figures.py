"""PNG figures of a manipulator run: tracking, tracking error, control torque, disturbance estimate."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402 - the backend must be chosen first

from armcosim.study.metrics import JOINTS, tracking_error  # noqa: E402
from armcosim.master.result import Result  # noqa: E402


def two_joint_figure(title: str, ylabel: str):
    """A titled figure with one axis per joint above each other, shared time axis in seconds."""
    figure, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True, constrained_layout=True)
    figure.suptitle(title)
    for joint, axis in zip(JOINTS, axes):
        axis.set_ylabel(f"joint {joint}: {ylabel}")
        axis.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time (s)")
    return figure, axes


def save_figure(figure, path: Path) -> Path:
    """Write a figure as PNG and release it."""
    figure.savefig(path, dpi=120)
    plt.close(figure)
    return path


def write_figures(result: Result, out_dir: Path | str, label: str = "controller") -> list[Path]:
    """Write the four standard figures into out_dir and return their paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    t = result.times
    written = []

    def save(figure, name: str) -> None:
        written.append(save_figure(figure, out_dir / name))

    figure, axes = two_joint_figure("Trajectory tracking", "angle (rad)")
    for joint, axis in zip(JOINTS, axes):
        axis.plot(t, result.column(f"trajectory.q_ref[{joint}]"), "k--", lw=1.2, label="desired q_ref")
        axis.plot(t, result.column(f"plant.q[{joint}]"), lw=1.0, label=f"actual q ({label})")
        axis.legend(loc="upper right")
    save(figure, "tracking.png")

    figure, axes = two_joint_figure("Tracking error e = q_ref - q", "error (rad)")
    for joint, axis in zip(JOINTS, axes):
        axis.plot(t, tracking_error(result, joint), lw=1.0, label=label)
        axis.legend(loc="upper right")
    save(figure, "tracking_error.png")

    figure, axes = two_joint_figure("Control torque", "torque (N.m)")
    for joint, axis in zip(JOINTS, axes):
        axis.plot(t, result.column(f"controller.tau[{joint}]"), lw=0.6, label=label)
        axis.legend(loc="upper right")
    save(figure, "control_torque.png")

    figure, axes = two_joint_figure("Lumped disturbance d = M0^-1 F_d and observer estimate", "d (rad/s^2)")
    for joint, axis in zip(JOINTS, axes):
        axis.plot(t, result.column(f"plant.d[{joint}]"), "k", lw=1.2, label="true d (plant)")
        axis.plot(t, result.column(f"controller.d_hat[{joint}]"), lw=0.8, label="estimate d_hat (AFSMDO)")
        axis.legend(loc="upper right")
    save(figure, "disturbance_estimate.png")
    return written
