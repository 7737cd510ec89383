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
from armcosim.sweeps.statistics import median

if TYPE_CHECKING:
    from armcosim.sweeps.outcome import RunOutcome

GROUP_KEY = "controller.variant"     # one box / one curve per value of this key
X_KEY = "plant.model_error"          # the abscissa of the second plot
METRICS = (("rmse", "RMSE over the run"), ("rmse_after_transient", "RMSE for t > 2 s"))


def _groups(outcomes: list[RunOutcome]) -> dict[object, list[RunOutcome]]:
    groups: dict[object, list] = {}
    for outcome in outcomes:
        if outcome.ok:
            groups.setdefault(outcome.run.values.get(GROUP_KEY, "base"), []).append(outcome)
    return dict(sorted(groups.items(), key=lambda item: str(item[0])))


def _figure(title: str, xlabel: str, joints: tuple[int, ...]):
    figure = Figure(figsize=(5 * len(joints), 7))
    FigureCanvasAgg(figure)
    axes = figure.subplots(len(METRICS), len(joints), sharex=True, squeeze=False)
    figure.subplots_adjust(left=0.08, right=0.98, top=0.9, bottom=0.09, hspace=0.25, wspace=0.2)
    figure.suptitle(title)
    for row, (_, label) in enumerate(METRICS):
        for column, joint in enumerate(joints):
            axis = axes[row][column]
            plain_log_axis(axis)
            axis.grid(True, alpha=0.3)
            axis.set_title(f"joint {joint}: {label}", fontsize=10)
            axis.set_ylabel("rad")
    for axis in axes[-1]:
        axis.set_xlabel(xlabel)
    return figure, axes


def _label(group: object) -> str:
    return f"controller {group}" if group != "base" else "base scenario"


def write_sweep_figures(outcomes: list[RunOutcome], out_dir: Path | str,
                        joints: tuple[int, ...] = JOINTS) -> list[Path]:
    """Write rmse_distribution.png and, if the model error varies, rmse_vs_model_error.png."""
    out_dir = Path(out_dir)
    groups = _groups(outcomes)
    if not groups:
        return []
    failed = sum(not outcome.ok for outcome in outcomes)
    note = f"{len(outcomes) - failed} runs" + (f", {failed} failed runs left out" if failed else "")
    written = []

    figure, axes = _figure(f"Tracking RMSE per controller ({note})", "", joints)
    for row, (metric, _) in enumerate(METRICS):
        for column, joint in enumerate(joints):
            data = [[o.metrics[f"{metric}[{joint}]"] for o in runs] for runs in groups.values()]
            axes[row][column].boxplot(data, whis=(0, 100))
            axes[row][column].set_xticks(range(1, len(groups) + 1), [_label(g) for g in groups])
    written.append(out_dir / "rmse_distribution.png")
    figure.savefig(written[-1], dpi=110)

    if not any(X_KEY in outcome.run.values for outcome in outcomes):
        return written
    # A model error drawn at random (Monte Carlo) gives nearly every run an x of its own: a median and a
    # band of one run each say nothing more than the run, so the runs are drawn as points.
    drawn = all(len({o.run.values.get(X_KEY) for o in runs}) > len(runs) // 2 for runs in groups.values())
    how = "each run a point" if drawn else "median, band = min to max"
    figure, axes = _figure(f"Tracking RMSE against model error: {how} ({note})", "model error (Delta M / M)", joints)
    for row, (metric, _) in enumerate(METRICS):
        for column, joint in enumerate(joints):
            axis = axes[row][column]
            for group, runs in groups.items():
                xs, middle, low, high = _band(runs, f"{metric}[{joint}]")
                if drawn:
                    axis.scatter(xs, middle, s=3, alpha=0.4, linewidths=0, rasterized=True, label=_label(group))
                    continue
                line, = axis.plot(xs, middle, "o-", label=_label(group))
                axis.fill_between(xs, low, high, color=line.get_color(), alpha=0.15)
    axes[0][0].legend(fontsize=8, **({"markerscale": 4} if drawn else {}))
    written.append(out_dir / "rmse_vs_model_error.png")
    figure.savefig(written[-1], dpi=110)
    return written


def _band(runs: list[RunOutcome], metric: str) -> tuple[list[float], list[float], list[float], list[float]]:
    """(each model error in order, the median, least and largest `metric` of the runs at it). A Monte
    Carlo sweep draws the model error, so nearly every run has an x of its own: a lone value is its
    own median and band, taken as it is (10,000 medians of one value took seconds)."""
    by_x: dict[float, list[float]] = {}
    for o in runs:
        by_x.setdefault(o.run.values[X_KEY], []).append(o.metrics[metric])
    xs = sorted(by_x)
    middle, low, high = [], [], []
    for x in xs:
        values = by_x[x]
        if len(values) == 1:
            middle.append(values[0])
            low.append(values[0])
            high.append(values[0])
            continue
        values = np.array(values)
        middle.append(median(values))
        low.append(values.min())
        high.append(values.max())
    return xs, middle, low, high
