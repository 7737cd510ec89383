"""The Monte Carlo summary of a sweep: per controller, percentiles of every metric of runs.csv and the
probability that the tracking error after the transient exceeds the sweep's error_bound, with a
95 % Wilson score interval; and, per metric, the [random] parameter that moves it most.

Percentiles are those of the empirical distribution (numpy's "inverted_cdf": the smallest value
with at least p % of the runs at or below it), so an infinite settling time (never settled) is a
value like any other and no percentile is an average of two runs. A failed run (diverged, refused)
has no metrics: it counts as an exceedance, since its error was not kept within the bound.

The Wilson score interval (Wilson 1927) is used rather than the normal approximation p +- z sqrt(p(1-p)/n),
which collapses to a zero-width interval when no run (or every run) exceeds the bound; Wilson's
stays inside [0, 1] and gives, for 0 of n, an upper limit of about z^2 / n.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from armcosim.sweeps.outcome import RunOutcome
from armcosim.sweeps.spec import SweepSpec
from armcosim.sweeps.summary import GROUP_KEY, METRIC, TRANSIENT

PERCENTILES = (5, 25, 50, 75, 95, 99)
PERCENTILES_FILE = "percentiles.csv"
FIGURE_FILES = ("montecarlo_distributions.png", "montecarlo_sensitivity.png")     # sweeps.montecarlo_figures
FILES = (PERCENTILES_FILE, *FIGURE_FILES)
Z_95 = 1.959963984540054                 # the standard normal's 97.5 % quantile: a two-sided 95 % interval
JOINTS = (1, 2)


def wilson_interval(exceeding: int, runs: int, z: float = Z_95) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion exceeding / runs (both ends in [0, 1])."""
    if runs < 1 or not 0 <= exceeding <= runs:
        raise ValueError(f"wilson_interval({exceeding}, {runs}): needs 0 <= exceeding <= runs and runs >= 1")
    p = exceeding / runs
    denominator = 1 + z * z / runs
    centre = (p + z * z / (2 * runs)) / denominator
    half = z / denominator * math.sqrt(p * (1 - p) / runs + z * z / (4 * runs * runs))
    return max(0.0, centre - half), min(1.0, centre + half)


@dataclass(frozen=True)
class Exceedance:
    runs: int
    exceeding: int                      # runs with the error above the bound on a joint, or failed
    low: float
    high: float

    @property
    def probability(self) -> float:
        return self.exceeding / self.runs


def exceedance(outcomes: list[RunOutcome], bound: float, joints: tuple[int, ...] = JOINTS) -> Exceedance:
    """Runs whose RMSE after the transient exceeds `bound` on any joint, i.e. whose largest joint RMSE
    does (failed runs count too)."""
    exceeding = sum(1 for outcome in outcomes if not outcome.ok or any(
        not outcome.metrics[f"{METRIC}[{joint}]"] <= bound for joint in joints))       # NaN counts as exceeding
    return Exceedance(len(outcomes), exceeding, *wilson_interval(exceeding, len(outcomes)))


def percentiles(values: np.ndarray) -> list[float]:
    """PERCENTILES of the finished runs' values (NaN: none), on the empirical distribution."""
    finite_or_inf = values[~np.isnan(values)]
    if not len(finite_or_inf):
        return [math.nan] * len(PERCENTILES)
    return [float(v) for v in np.percentile(finite_or_inf, PERCENTILES, method="inverted_cdf")]


def groups(spec: SweepSpec, outcomes: list[RunOutcome]) -> dict[object, list[RunOutcome]]:
    """The outcomes per controller (per value of controller.variant; one group "all" if not varied)."""
    found: dict[object, list[RunOutcome]] = {}
    for outcome in outcomes:
        found.setdefault(outcome.run.values[GROUP_KEY] if GROUP_KEY in spec.varied_keys else "all", []).append(outcome)
    return found


def metric_values(outcomes: list[RunOutcome], metric: str) -> np.ndarray:
    """One metric of the finished runs, in run order."""
    return np.array([outcome.metrics[metric] for outcome in outcomes if outcome.ok], dtype=float)


def _ranks(values: np.ndarray) -> np.ndarray:
    """Ranks 0..n-1 with ties given their mean rank (infinite values are ranked as the largest)."""
    order = np.argsort(values, kind="stable")
    ranks = np.empty(len(values))
    ranks[order] = np.arange(len(values))
    _, inverse, counts = np.unique(values, return_inverse=True, return_counts=True)
    sums = np.bincount(inverse, weights=ranks)
    return sums[inverse] / counts[inverse]


def rank_correlation(x: np.ndarray, y: np.ndarray) -> float:
    """Spearman's rank correlation of x and y (NaN where either has no spread)."""
    rx, ry = _ranks(x) - (len(x) - 1) / 2, _ranks(y) - (len(y) - 1) / 2
    norm = math.sqrt(float(rx @ rx) * float(ry @ ry))
    return float(rx @ ry) / norm if norm > 0 else math.nan


def most_influential(spec: SweepSpec, outcomes: list[RunOutcome], metric: str) -> tuple[str | None, float]:
    """The [random] parameter whose rank correlation with the metric, within each controller, is
    largest in magnitude on average over the controllers (the controllers' own differences do not
    count), and that mean |correlation|; (None, NaN) without [random] keys or finished runs."""
    best: tuple[str | None, float] = (None, math.nan)
    members = [[o for o in group if o.ok and not math.isnan(o.metrics[metric])]
               for group in groups(spec, outcomes).values()]
    for key in spec.random:
        correlations = [abs(rank_correlation(np.array([o.run.values[key] for o in group]),
                                             np.array([o.metrics[metric] for o in group])))
                        for group in members if len(group) > 2]
        correlations = [c for c in correlations if not math.isnan(c)]
        if correlations and not (np.mean(correlations) <= best[1]):
            best = (key, float(np.mean(correlations)))
    return best


def write_percentiles_csv(path: Path, spec: SweepSpec, outcomes: list[RunOutcome], metrics: list[str]) -> Path:
    """controller, metric, finished runs, the PERCENTILES, the parameter that moves it most, |rho|."""
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["controller", "metric", "runs", *(f"p{p}" for p in PERCENTILES),
                         "most_influential", "rank_correlation"])
        influence = {metric: most_influential(spec, outcomes, metric) for metric in metrics}
        for group, members in groups(spec, outcomes).items():
            for metric in metrics:
                values = metric_values(members, metric)
                key, rho = influence[metric]
                writer.writerow([group, metric, len(values), *(repr(v) for v in percentiles(values)),
                                 key or "", "" if math.isnan(rho) else f"{rho:.3f}"])
    return path


def montecarlo_table(spec: SweepSpec, outcomes: list[RunOutcome], joints: tuple[int, ...] = JOINTS) -> str:
    """The printed summary: per controller, the RMSE after the transient's percentiles per joint and
    the exceedance probability of spec.error_bound with its Wilson interval."""
    bound = spec.error_bound
    header = ["controller" if GROUP_KEY in spec.varied_keys else "runs of", "runs"]
    for joint in joints:
        header += [f"e{joint} p50", f"e{joint} p95", f"e{joint} p99"]
    header += [f"P(e > {bound:g})", "95% interval"]
    rows = [header]
    for group, members in groups(spec, outcomes).items():
        row = [str(group), str(len(members))]
        for joint in joints:
            values = percentiles(metric_values(members, f"{METRIC}[{joint}]"))
            row += [_shown(values[PERCENTILES.index(p)]) for p in (50, 95, 99)]
        found = exceedance(members, bound, joints)
        row += [f"{found.probability:.4f}", f"[{found.low:.4f}, {found.high:.4f}]"]
        rows.append(row)
    widths = [max(len(row[i]) for row in rows) for i in range(len(header))]
    lines = ["  ".join(cell.rjust(width) for cell, width in zip(row, widths)) for row in rows]
    lines.insert(1, "-" * len(lines[0]))
    names = [f"e{joint}" for joint in joints]
    either = " or ".join(names) if len(names) <= 2 else f"any of {names[0]} ... {names[-1]}"
    lines.append(f"{', '.join(names) if len(names) <= 2 else f'{names[0]} ... {names[-1]}'}: RMSE of the joint's "
                 f"tracking error for t > {TRANSIENT:g} s (rad), percentiles of the "
                 f"runs that finished; P: share of runs with {either} > {bound:g} rad (failed runs count), "
                 "Wilson score interval; every metric's percentiles in percentiles.csv")
    return "\n".join(lines)


def _shown(value: float) -> str:
    """A percentile as the summary prints it: n/a where no finished run has the metric (NaN)."""
    return "n/a" if math.isnan(value) else f"{value:.3g}"
