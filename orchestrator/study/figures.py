"""Figures of a manipulator run (PNG, and PDF on request): tracking, |e|, torque, disturbance estimate.

Drawn with matplotlib's object API on the Agg canvas (no pyplot: no global figure registry to
import or clean up). Importing matplotlib and drawing take longer than the paper scenario's
co-simulation, so `armcosim run` draws its figures in a separate process that it starts before the
run (armcosim.study.figure_process): the import happens beside the co-simulation, and the drawing
beside writing result.csv. A run's figures are laid out at fixed margins, with plain tick labels on
their log axes: constrained layout's measuring pass and mathtext's parser cost more than the drawing
itself (docs/performance.md). The paper's figures (study.paper_figures), drawn once per reproduce
with longer legends, keep matplotlib's constrained layout.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import LogFormatter

from armcosim.master.result import Result
from armcosim.study.metrics import JOINTS, PAPER_JOINTS, TrackedJoint, controller_samples
from armcosim.study.plot_sample import FIGURE_NAMES

#: Size of the two-joint figures (inches) and, at fixed margins, the room around their axes; a figure
#: of more joints grows by JOINT_HEIGHT inches per joint beyond two, so each joint keeps its axis legible.
FIGURE_SIZE = (8.0, 6.0)
JOINT_HEIGHT = 1.9
#: Inches left of the axes (y tick labels and label), above them (the title), between them.
LEFT_MARGIN, TOP_MARGIN, AXES_GAP = 0.85, 0.5, 0.35
#: Inches below the axes for the time axis' labels, and per row of the legend under them.
TIME_AXIS_MARGIN, LEGEND_ROW = 0.55, 0.22
#: Legend entries per row.
LEGEND_COLUMNS = 3


def joint_figure(title: str, ylabel: str, fixed_margins: bool = False, joints: int = 2):
    """A titled figure with one axis per joint above each other, shared time axis in seconds.

    fixed_margins: axes at the margins above (legend_below sets the bottom one) instead of
    matplotlib's constrained layout, which measures every label first."""
    width, height = FIGURE_SIZE[0], FIGURE_SIZE[1] + JOINT_HEIGHT * max(0, joints - 2)
    figure = Figure(figsize=(width, height), layout=None if fixed_margins else "constrained")
    FigureCanvasAgg(figure)
    axes = figure.subplots(joints, 1, sharex=True, squeeze=False)[:, 0]
    if fixed_margins:
        figure.subplots_adjust(left=LEFT_MARGIN / width, right=1 - 0.25 / width, top=1 - TOP_MARGIN / height,
                               hspace=AXES_GAP / ((height - TOP_MARGIN - TIME_AXIS_MARGIN) / joints))
    figure.suptitle(title)
    for joint, axis in enumerate(axes, start=1):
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


def plain_log_axis(axis) -> None:
    """A log y axis labelled 1e-05, 0.001, ... without mathtext (whose parser costs more than drawing
    a figure): the decades, and the ticks between them when the axis spans too few decades for those."""
    axis.set_yscale("log")
    axis.yaxis.set_major_formatter(LogFormatter(labelOnlyBase=True))
    axis.yaxis.set_minor_formatter(LogFormatter(labelOnlyBase=False, minor_thresholds=(2, 0.4)))


def save_figure(figure, path: Path, kinds: tuple[str, ...]) -> list[Path]:
    """Write a figure as each of `kinds` (png, pdf) beside `path` (its suffix replaced); return the paths.

    The PNG at zlib level 1: a fifth less drawing time than the default 6, files 10% larger."""
    written = []
    for kind in kinds:
        target = Path(path).with_suffix(f".{kind}")
        if kind == "png":
            figure.savefig(target, dpi=120, pil_kwargs={"compress_level": 1})
        else:
            figure.savefig(target)
        written.append(target)
    return written


#: The four figures of a run, by name (study.plot_sample.FIGURE_NAMES): the title and y label of their axes.
RUN_FIGURES = dict(zip(FIGURE_NAMES, (
    ("Trajectory tracking", "angle (rad)"),
    ("Tracking error |e| = |q_d - q|", "|e| (rad)"),
    ("Control torque", "torque tau (N.m)"),
    ("Lumped disturbance d = M0^-1 F_d and observer estimate", "d (rad/s^2)"),
), strict=True))
#: The y labels of a prismatic joint's axes: it moves in m under a force in N.
PRISMATIC_LABELS = {"tracking": "position (m)", "tracking_error": "|e| (m)", "control_torque": "force tau (N)",
                    "disturbance_estimate": "d (m/s^2)"}


class RunFigures:
    """The four figures of a run, laid out before there is anything to draw: the figure process
    builds them while the co-simulation runs, so that draw() only adds the curves and saves
    (laid out again there for a run of other than `joints` joints). Drawn once."""

    def __init__(self, joints: int = 2) -> None:
        self._figures = self._layout(joints)

    @staticmethod
    def _layout(joints: int) -> dict:
        figures = {name: joint_figure(title, ylabel, fixed_margins=True, joints=joints)
                   for name, (title, ylabel) in RUN_FIGURES.items()}
        for axis in figures["tracking_error"][1]:
            plain_log_axis(axis)
        return figures

    def draw(self, result: Result, out_dir: Path | str, label: str = "controller",
             joints: tuple[TrackedJoint, ...] = PAPER_JOINTS, kinds: tuple[str, ...] = ("png",),
             names: list[tuple[str, str]] | None = None) -> list[Path]:
        """Draw the tracked joints of `result`, write each figure into out_dir as each of `kinds`
        (png, pdf) and return the paths. KeyError, before any file is written, when a signal they draw
        (reference, measured, torque, estimate, disturbance) was not named or not recorded. names: per
        joint (its URDF name, its position's unit), a robot's (study.joint_limits.tracked_names): each
        axis names the joint, in m and N for a prismatic one."""
        if not self._figures:
            raise RuntimeError("these figures were drawn already: make a new RunFigures")
        t = result.times

        def column(name: str | None):
            if name is None:
                raise KeyError("a figure needs a signal the [tracking] section does not name")
            return result.column(name)

        def signals(tracked: TrackedJoint) -> tuple:
            column(tracked.estimate)                   # KeyError if not named or not recorded
            return (column(tracked.reference), column(tracked.measured), column(tracked.torque),
                    column(tracked.disturbance), controller_samples(result, tracked.estimate, tracked))

        curves = [signals(tracked) for tracked in joints]
        figures, self._figures = self._figures, {}
        if len(figures["tracking"][1]) != len(joints):
            figures = self._layout(len(joints))
        for number, (name, unit) in enumerate(names or (), start=1):
            for figure_name, (_, axes) in figures.items():
                ylabel = PRISMATIC_LABELS[figure_name] if unit == "m" else RUN_FIGURES[figure_name][1]
                axes[number - 1].set_ylabel(f"joint {number} {name}: {ylabel}".replace(" :", ":"))
        for (reference, measured, _, _, _), axis in zip(curves, figures["tracking"][1]):
            axis.plot(t, reference, "k--", lw=1.2, label="desired q_d")
            axis.plot(t, measured, lw=1.0, label=f"actual q ({label})")
        for (reference, measured, _, _, _), axis in zip(curves, figures["tracking_error"][1]):
            axis.plot(t, np.abs(reference - measured), lw=1.0, label=label)
        for (_, _, torque, _, _), axis in zip(curves, figures["control_torque"][1]):
            axis.plot(t, torque, lw=0.6, label=label)
        for (_, _, _, disturbance, estimate), axis in zip(curves, figures["disturbance_estimate"][1]):
            axis.plot(t, disturbance, "k", lw=1.2, label="true d (plant)")
            axis.plot(*estimate, lw=0.8, label="estimate d_hat (AFSMDO), at the instant it estimates")
        out_dir = Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        written = []
        for name, (figure, axes) in figures.items():
            legend_below(figure, axes[0])
            written.extend(save_figure(figure, out_dir / name, kinds))
        return written


def write_figures(result: Result, out_dir: Path | str, label: str = "controller",
                  joints: tuple[TrackedJoint, ...] = PAPER_JOINTS, kinds: tuple[str, ...] = ("png",),
                  names: list[tuple[str, str]] | None = None) -> list[Path]:
    """Write the four standard figures of the tracked joints into out_dir, as each of `kinds` (png,
    pdf), and return their paths (RunFigures, laid out and drawn at once)."""
    return RunFigures().draw(result, out_dir, label, joints, kinds, names)


def legend_below(figure, axis) -> None:
    """One legend for the whole figure, below the axes, so that it hides no curve; reference curves first.

    Under constrained layout it takes its room outside the axes; at fixed margins the axes' bottom
    margin grows by a row of legend per LEGEND_COLUMNS entries."""
    handles, labels = axis.get_legend_handles_labels()
    order = sorted(range(len(labels)), key=lambda i: (not labels[i].startswith(("desired", "true")), labels[i]))
    columns = min(len(labels), LEGEND_COLUMNS)
    entries = dict(ncol=columns, fontsize="small", frameon=False)
    ordered = ([handles[i] for i in order], [labels[i] for i in order])
    if figure.get_layout_engine() is not None:
        figure.legend(*ordered, loc="outside lower center", **entries)
        return
    rows = math.ceil(len(labels) / columns) if labels else 0
    figure.subplots_adjust(bottom=(TIME_AXIS_MARGIN + rows * LEGEND_ROW + 0.1) / figure.get_figheight())
    figure.legend(*ordered, loc="lower center", bbox_to_anchor=(0.5, 0.12 / figure.get_figheight()), **entries)
