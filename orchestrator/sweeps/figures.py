"""PNG plots of a sweep: RMSE distribution per controller, RMSE against model error per controller.

Drawn as the run's figures are (study.figures): matplotlib's object API on the Agg canvas, no
pyplot, fixed margins and plain tick labels on the log axes, which cost less than the drawing
they would otherwise add to every sweep (docs/performance.md).
"""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from armcosim.study.figures import plain_log_axis
from armcosim.study.metrics import JOINTS
from armcosim.sweeps.columns import RunColumns
from armcosim.sweeps.statistics import median

if TYPE_CHECKING:
    from armcosim.sweeps.outcome import RunOutcome

GROUP_KEY = "controller.variant"     # one box / one curve per value of this key
X_KEY = "plant.model_error"          # the abscissa of the second plot
METRICS = (("rmse", "RMSE over the run"), ("rmse_after_transient", "RMSE for t > 2 s"))


def columns_of(runs: RunColumns | list[RunOutcome]) -> RunColumns:
    """The runs as columns grouped by GROUP_KEY (sweeps.columns), made from outcomes if need be."""
    return runs if isinstance(runs, RunColumns) else RunColumns.of(runs, label_keys=(GROUP_KEY,))


def _groups(columns: RunColumns) -> dict[object, np.ndarray]:
    """The finished runs' positions per controller, in the order of the controllers' names."""
    groups = columns.groups(GROUP_KEY, "base", finished_only=True)
    return dict(sorted(groups.items(), key=lambda item: str(item[0])))


#: The two figures' files, and the resolution they are saved at.
DISTRIBUTION_FILE, VERSUS_FILE = "rmse_distribution.png", "rmse_vs_model_error.png"
DPI = 110
#: Ticks made per axis as the figures are laid out (sweeps.tail_figures: while the runs go): as many as
#: the drawing of 10,000 runs needed (each tick is a dozen matplotlib objects, made otherwise as the
#: figure is saved); minor ones on the log axes only. A figure that needs more makes them as it draws.
MAJOR_TICKS, MINOR_TICKS = 10, 56


def layout_sweep_figures(joints: tuple[int, ...] = JOINTS) -> dict[str, tuple]:
    """Both figures as (figure, axes) without their data and titles, to be drawn into by
    write_sweep_figures: axes, panel titles, labels and ticks made, each figure drawn once empty
    (prepared)."""
    return {DISTRIBUTION_FILE: _figure("", joints), VERSUS_FILE: _figure("model error (Delta M / M)", joints)}


def prepared(figure: Figure, dpi: float, log_scales=()) -> None:
    """`figure` drawn once (nothing saved) at the resolution it is saved at, after making MAJOR_TICKS
    on each of its axes and MINOR_TICKS on each of `log_scales` (matplotlib Axis objects): its text
    laid out and fonts loaded, its ticks there to be reused when it is drawn with its data."""
    for axes in figure.axes:
        axes.xaxis.get_major_ticks(MAJOR_TICKS)
        axes.yaxis.get_major_ticks(MAJOR_TICKS)
    for scale in log_scales:
        scale.get_minor_ticks(MINOR_TICKS)
    figure.set_dpi(dpi)
    figure.canvas.draw()


def _figure(xlabel: str, joints: tuple[int, ...]):
    figure = Figure(figsize=(5 * len(joints), 7))
    FigureCanvasAgg(figure)
    axes = figure.subplots(len(METRICS), len(joints), sharex=True, squeeze=False)
    figure.subplots_adjust(left=0.08, right=0.98, top=0.9, bottom=0.09, hspace=0.25, wspace=0.2)
    for row, (_, label) in enumerate(METRICS):
        for column, joint in enumerate(joints):
            axis = axes[row][column]
            plain_log_axis(axis)
            axis.grid(True, alpha=0.3)
            axis.set_title(f"joint {joint}: {label}", fontsize=10)
            axis.set_ylabel("rad")
    for axis in axes[-1]:
        axis.set_xlabel(xlabel)
    prepared(figure, DPI, [axis.yaxis for axis in figure.axes])
    return figure, axes


def _label(group: object) -> str:
    return f"controller {group}" if group != "base" else "base scenario"


def write_sweep_figures(runs: RunColumns | list[RunOutcome], out_dir: Path | str,
                        joints: tuple[int, ...] = JOINTS, layouts: dict[str, tuple] | None = None) -> list[Path]:
    """Write rmse_distribution.png and, if the model error varies, rmse_vs_model_error.png; into
    `layouts` (layout_sweep_figures(joints), each drawn into once) when given."""
    out_dir = Path(out_dir)
    columns = columns_of(runs)
    groups = _groups(columns)
    if not groups:
        return []
    layouts = layouts or layout_sweep_figures(joints)
    failed = len(columns) - columns.finished
    note = f"{columns.finished} runs" + (f", {failed} failed runs left out" if failed else "")
    written = []

    figure, axes = layouts.pop(DISTRIBUTION_FILE)
    figure.suptitle(f"Tracking RMSE per controller ({note})")
    for row, (metric, _) in enumerate(METRICS):
        for column, joint in enumerate(joints):
            data = [columns.metrics[f"{metric}[{joint}]"][positions] for positions in groups.values()]
            axes[row][column].boxplot(data, whis=(0, 100))
            axes[row][column].set_xticks(range(1, len(groups) + 1), [_label(g) for g in groups])
    written.append(out_dir / DISTRIBUTION_FILE)
    figure.savefig(written[-1], dpi=DPI)

    if X_KEY not in columns.values:
        return written
    # A model error drawn at random (Monte Carlo) gives nearly every run an x of its own: a median and a
    # band of one run each say nothing more than the run, so the runs are drawn as points.
    model_error = columns.values[X_KEY]
    drawn = all(len(np.unique(model_error[positions])) > len(positions) // 2 for positions in groups.values())
    how = "each run a point" if drawn else "median, band = min to max"
    figure, axes = layouts.pop(VERSUS_FILE)
    figure.suptitle(f"Tracking RMSE against model error: {how} ({note})")
    for row, (metric, _) in enumerate(METRICS):
        for column, joint in enumerate(joints):
            axis = axes[row][column]
            for group, positions in groups.items():
                xs, middle, low, high = _band(model_error[positions], columns.metrics[f"{metric}[{joint}]"][positions])
                if drawn:
                    axis.scatter(xs, middle, s=3, alpha=0.4, linewidths=0, rasterized=True, label=_label(group))
                    continue
                line, = axis.plot(xs, middle, "o-", label=_label(group))
                axis.fill_between(xs, low, high, color=line.get_color(), alpha=0.15)
    axes[0][0].legend(fontsize=8, **({"markerscale": 4} if drawn else {}))
    written.append(out_dir / VERSUS_FILE)
    figure.savefig(written[-1], dpi=DPI)
    return written


def _band(xs: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(each model error in order, the median, least and largest of the values of the runs at it). A
    Monte Carlo sweep draws the model error, so nearly every run has an x of its own: a lone value is
    its own median and band, taken as it is (10,000 medians of one value took seconds)."""
    order = np.argsort(xs, kind="stable")              # each x's runs in run order
    xs, values = xs[order], values[order]
    starts = np.flatnonzero(np.r_[True, xs[1:] != xs[:-1]])
    ends = np.r_[starts[1:], len(xs)]
    middle, low, high = values[starts].copy(), values[starts].copy(), values[starts].copy()
    for at in np.flatnonzero(ends - starts > 1):
        shared = values[starts[at]:ends[at]]
        middle[at], low[at], high[at] = median(shared), shared.min(), shared.max()
    return xs[starts], middle, low, high
