"""The Monte Carlo figures: the empirical distribution of every metric per controller
(montecarlo_distributions.png), and every metric against the [random] parameter that moves it most
(montecarlo_sensitivity.png). Drawn as the sweep's other figures (sweeps.figures): object API, Agg,
fixed margins; at most four short tick labels per axis (14 panels side by side leave each about
3 inches), so that no two labels overlap.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import (FuncFormatter, LogLocator, MaxNLocator, NullFormatter, NullLocator,
                               ScalarFormatter)

from armcosim.sweeps.columns import RunColumns
from armcosim.sweeps.figures import columns_of, prepared
from armcosim.sweeps.montecarlo import FIGURE_FILES, JOINTS
from armcosim.sweeps.outcome import RunOutcome
from armcosim.sweeps.spec import SweepSpec
from armcosim.sweeps.summary import GROUP_KEY, METRIC

#: JointMetrics field -> (unit, log axis)
METRICS = {"rmse": ("rad", True), "rmse_after_transient": ("rad", True), "settling_time": ("s", False),
           "peak_torque": ("N.m", False), "observer_error_rms": ("rad/s^2", True),
           "reaching_time": ("s", False), "observer_settling_time": ("s", False)}
DPI = 90


def _short(value: float, _position=None) -> str:
    """A tick label of at most 5 characters or so: 0.25, 250, 1e-05, 2e-03."""
    if value == 0 or 1e-2 <= abs(value) < 1e4:
        return f"{value:.4g}"
    return f"{value:.0e}".replace("e-0", "e-").replace("e+0", "e")


def _few_ticks(axis, which: str, log: bool) -> None:
    """At most 4 major ticks with short labels, no minor labels: a log axis at decades (1, 2, 5 within
    them for data spanning one or two, round numbers for less), a linear one at round numbers with
    as many digits as their spacing needs (1.3995, never 1.4 twice)."""
    scale = axis.xaxis if which == "x" else axis.yaxis
    if log:
        (axis.set_xscale if which == "x" else axis.set_yscale)("log")
        low, high = (axis.get_xlim() if which == "x" else axis.get_ylim())
        decades = math.log10(high / low) if low > 0 and high > low else 0.0
        if decades < 1:
            scale.set_major_locator(MaxNLocator(nbins=3, min_n_ticks=2))
            scale.set_major_formatter(ScalarFormatter(useOffset=False))
        else:
            scale.set_major_locator(LogLocator(base=10, subs=(1.0,) if decades >= 2 else (1.0, 2.0, 5.0),
                                               numticks=4))
            scale.set_major_formatter(FuncFormatter(_short))
        scale.set_minor_locator(LogLocator(base=10, subs="auto", numticks=10))
        scale.set_minor_formatter(NullFormatter())
    else:
        scale.set_major_locator(MaxNLocator(nbins=3, min_n_ticks=2))
        scale.set_major_formatter(ScalarFormatter(useOffset=False))
        scale.set_minor_locator(NullLocator())
    axis.tick_params(axis=which, labelsize=7)


def _panels(joints: tuple[int, ...]):
    figure = Figure(figsize=(3.0 * len(METRICS), 3.2 * len(joints)))
    FigureCanvasAgg(figure)
    axes = figure.subplots(len(joints), len(METRICS), squeeze=False)
    figure.subplots_adjust(left=0.04, right=0.99, top=0.86, bottom=0.1, hspace=0.45, wspace=0.28)
    for row, joint in enumerate(joints):
        for column, name in enumerate(METRICS):
            axes[row][column].set_title(f"{name}[{joint}] ({METRICS[name][0]})", fontsize=9)
            axes[row][column].grid(True, alpha=0.3)
    return figure, axes


def layout_montecarlo_figures(joints: tuple[int, ...] = JOINTS) -> dict[str, tuple]:
    """Both figures as (figure, axes) without their data and titles, to be drawn into by
    write_montecarlo_figures: the panels, their titles and labels and ticks made, each figure drawn
    once empty (sweeps.figures.prepared)."""
    layouts = {name: _panels(joints) for name in FIGURE_FILES}
    figure, axes = layouts[FIGURE_FILES[0]]
    for row in axes:
        row[0].set_ylabel("share of runs <= x")
    for (figure, axes), which in zip(layouts.values(), ("xaxis", "yaxis")):   # the metric's axis
        prepared(figure, DPI, [getattr(axis, which) for row in axes
                               for axis, (_, log) in zip(row, METRICS.values()) if log])
    return layouts


def _legend(axis, **options) -> None:
    """A legend where the panel drew something (a metric no run has, e.g. NaN for short runs, draws nothing)."""
    if axis.get_legend_handles_labels()[0]:
        axis.legend(fontsize=7, **options)


def _label(group: object) -> str:
    return f"controller {group}" if group != "all" else "all runs"


def _positive(values: np.ndarray) -> np.ndarray:
    """Values a log axis can show (a metric of exactly 0 or infinite is left out of the curve)."""
    return values[np.isfinite(values) & (values > 0)]


def write_montecarlo_figures(spec: SweepSpec, runs: RunColumns | list[RunOutcome], out_dir: Path,
                             joints: tuple[int, ...] = JOINTS,
                             influence: dict[str, tuple[str | None, float]] | None = None,
                             layouts: dict[str, tuple] | None = None) -> list[Path]:
    """Write both figures into out_dir; nothing when no run finished. influence: each metric's most
    influential input and its mean |rho| (sweeps.montecarlo.SweepStatistics.most_influential), taken
    here when not given. layouts: layout_montecarlo_figures(joints), each drawn into once."""
    columns = columns_of(runs)
    if not columns.finished:
        return []
    if influence is None:
        from armcosim.sweeps.montecarlo import SweepStatistics

        statistics = SweepStatistics(spec, columns)
        influence = {f"{name}[{joint}]": statistics.most_influential(f"{name}[{joint}]")
                     for joint in joints for name in METRICS}
    layouts = layouts or layout_montecarlo_figures(joints)
    by_group = columns.groups(GROUP_KEY if GROUP_KEY in spec.varied_keys else None, "all")
    finished = columns.finished
    note = f"{finished} runs" + (f", {len(columns) - finished} failed runs left out" if finished < len(columns) else "")
    written = []

    figure, axes = layouts.pop(FIGURE_FILES[0])
    figure.suptitle(f"Empirical distribution of each metric per controller ({note}); a curve below 1 at "
                    "the right: the rest never settled (inf)")
    for row, joint in enumerate(joints):
        for column, (name, (_, log)) in enumerate(METRICS.items()):
            axis = axes[row][column]
            metric = f"{name}[{joint}]"
            for group, positions in by_group.items():
                values = columns.metrics[metric][positions[columns.ok[positions]]]
                shown = np.sort(_positive(values) if log else values[np.isfinite(values)])
                if len(values):
                    axis.step(shown, np.arange(1, len(shown) + 1) / len(values), where="post", label=_label(group))
            _few_ticks(axis, "x", log)
            if name == METRIC and spec.error_bound is not None:
                axis.axvline(spec.error_bound, color="k", linestyle="--", linewidth=0.8, label="error_bound")
            axis.set_ylim(0, 1.02)
    _legend(axes[0][0])
    written.append(out_dir / FIGURE_FILES[0])
    figure.savefig(written[-1], dpi=DPI)

    figure, axes = layouts.pop(FIGURE_FILES[1])
    figure.suptitle(f"Each metric against the uncertainty that moves it most (largest |Spearman rank "
                    f"correlation| within the controllers; {note})")
    for row, joint in enumerate(joints):
        for column, (name, (_, log)) in enumerate(METRICS.items()):
            axis = axes[row][column]
            metric = f"{name}[{joint}]"
            key, rho = influence[metric]
            if key is None:
                continue
            for group, positions in by_group.items():
                done = positions[columns.ok[positions]]
                x, y = columns.values[key][done], columns.metrics[metric][done]
                keep = np.isfinite(y) & ((y > 0) if log else True)
                axis.scatter(x[keep], y[keep], s=3, alpha=0.4, linewidths=0, rasterized=True, label=_label(group))
            _few_ticks(axis, "y", log)
            _few_ticks(axis, "x", False)
            axis.set_xlabel(f"{key} (|rho| {rho:.2f})" if not math.isnan(rho) else key, fontsize=8)
    _legend(axes[0][0], markerscale=4)
    written.append(out_dir / FIGURE_FILES[1])
    figure.savefig(written[-1], dpi=DPI)
    return written
