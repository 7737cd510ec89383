"""Figures of a manipulator run (PNG, with a PDF beside each): tracking, |e|, torque, disturbance estimate.

Drawn with matplotlib's object API on the Agg canvas (no pyplot: no global figure registry to
import or clean up). Importing matplotlib and drawing take longer than the paper scenario's
co-simulation, so `armcosim run` draws its figures in a separate process that it starts before the
run (armcosim.study.figure_process): the import happens beside the co-simulation, and the drawing
beside writing result.csv.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from armcosim.study.metrics import JOINTS, PAPER_JOINTS, TrackedJoint, controller_samples
from armcosim.master.result import Result

#: The files write_figures writes (each PNG with a PDF beside it).
FIGURE_FILES = tuple(f"{name}.{kind}" for name in ("tracking", "tracking_error", "control_torque",
                                                   "disturbance_estimate") for kind in ("png", "pdf"))
#: Rows a figure draws at most; a longer run is drawn from every k-th row (PlotSample).
PLOT_ROWS = 20_000


def two_joint_figure(title: str, ylabel: str):
    """A titled figure with one axis per joint above each other, shared time axis in seconds."""
    figure = Figure(figsize=(8, 6), layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.subplots(2, 1, sharex=True)
    figure.suptitle(title)
    for joint, axis in zip(JOINTS, axes):
        axis.set_ylabel(f"joint {joint}: {ylabel}")
        axis.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time (s)")
    return figure, axes


def two_joint_panels(title: str, ylabels: tuple[str, ...], widths: tuple[float, ...] | None = None):
    """A titled figure with one column of panels per ylabel, one row per joint: axes[row][column], time in s."""
    columns = len(ylabels)
    figure = Figure(figsize=(5.5 * columns, 6), layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.subplots(2, columns, gridspec_kw={"width_ratios": widths or (1.0,) * columns})
    figure.suptitle(title)
    for joint, row in zip(JOINTS, axes):
        for axis, ylabel in zip(row, ylabels):
            axis.set_ylabel(f"joint {joint}: {ylabel}")
            axis.grid(True, alpha=0.3)
    for axis in axes[-1]:
        axis.set_xlabel("time (s)")
    return figure, axes


def save_figure(figure, path: Path) -> Path:
    """Write a figure as PNG, and as PDF beside it (vector, for print); return the PNG path.

    The PNG at zlib level 1: a fifth less drawing time than the default 6, files 10% larger."""
    figure.savefig(path, dpi=120, pil_kwargs={"compress_level": 1})
    figure.savefig(Path(path).with_suffix(".pdf"))
    return path


def write_figures(result: Result, out_dir: Path | str, label: str = "controller",
                  joints: tuple[TrackedJoint, ...] = PAPER_JOINTS) -> list[Path]:
    """Write the four standard figures of the tracked joints into out_dir and return their paths.

    KeyError when a signal they draw (reference, measured, torque, estimate, disturbance) was not named
    or not recorded."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    t = result.times
    written = []

    def save(figure, name: str) -> None:
        written.append(save_figure(figure, out_dir / name))

    def column(name: str | None):
        if name is None:
            raise KeyError("a figure needs a signal the [tracking] section does not name")
        return result.column(name)

    figure, axes = two_joint_figure("Trajectory tracking", "angle (rad)")
    for tracked, axis in zip(joints, axes):
        axis.plot(t, column(tracked.reference), "k--", lw=1.2, label="desired q_d")
        axis.plot(t, column(tracked.measured), lw=1.0, label=f"actual q ({label})")
    legend_below(figure, axes[0])
    save(figure, "tracking.png")

    figure, axes = two_joint_figure("Tracking error |e| = |q_d - q|", "|e| (rad)")
    for tracked, axis in zip(joints, axes):
        axis.semilogy(t, np.abs(column(tracked.reference) - column(tracked.measured)), lw=1.0, label=label)
    legend_below(figure, axes[0])
    save(figure, "tracking_error.png")

    figure, axes = two_joint_figure("Control torque", "torque tau (N.m)")
    for tracked, axis in zip(joints, axes):
        axis.plot(t, column(tracked.torque), lw=0.6, label=label)
    legend_below(figure, axes[0])
    save(figure, "control_torque.png")

    figure, axes = two_joint_figure("Lumped disturbance d = M0^-1 F_d and observer estimate", "d (rad/s^2)")
    for tracked, axis in zip(joints, axes):
        axis.plot(t, column(tracked.disturbance), "k", lw=1.2, label="true d (plant)")
        column(tracked.estimate)                                   # KeyError if not named or not recorded
        axis.plot(*controller_samples(result, tracked.estimate, tracked), lw=0.8,
                  label="estimate d_hat (AFSMDO), at the instant it estimates")
    legend_below(figure, axes[0])
    save(figure, "disturbance_estimate.png")
    return written


def legend_below(figure, axis) -> None:
    """One legend for the whole figure, below the axes, so that it hides no curve; reference curves first."""
    handles, labels = axis.get_legend_handles_labels()
    order = sorted(range(len(labels)), key=lambda i: (not labels[i].startswith(("desired", "true")), labels[i]))
    figure.legend([handles[i] for i in order], [labels[i] for i in order], loc="outside lower center",
                  ncol=min(len(labels), 3), fontsize="small", frameon=False)


class PlotSample:
    """A sink of the master keeping the rows the figures of a run of `total_rows` rows draw, in bounded
    memory: every row up to PLOT_ROWS, beyond that every k-th row (k the smallest that keeps at most
    PLOT_ROWS), the first one included. Rows are kept whole, so quantities derived from several
    columns (the tracking error) stay exact at the rows drawn. `result` is the sample as a Result;
    `joints(joints)` the tracked joints to draw it with: when rows are skipped a controller's outputs
    can no longer be paired with the row before (controller_sample_lag), so each is drawn at the row
    that records it, one step (at most 1/20000 of the run) from its instant."""

    def __init__(self, names: list[str], total_rows: int, max_rows: int = PLOT_ROWS) -> None:
        self.every = max(1, -(-total_rows // max_rows))
        self.result = Result.empty(names, -(-total_rows // self.every))
        self._seen = 0                      # rows received so far

    def write(self, time: np.ndarray, values: np.ndarray) -> None:
        first = -self._seen % self.every    # index in this block of the next row to keep
        self.result.write(time[first::self.every], values[first::self.every])
        self._seen += len(time)

    def joints(self, joints: tuple[TrackedJoint, ...]) -> tuple[TrackedJoint, ...]:
        if self.every == 1:
            return joints
        return tuple(dataclasses.replace(joint, sampled_error=None) for joint in joints)
