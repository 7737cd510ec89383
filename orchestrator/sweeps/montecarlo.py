"""The Monte Carlo summary of a sweep: per controller, percentiles of every metric of runs.csv and the
probability that the tracking error after the transient exceeds the sweep's error_bound, with its
95 % Wilson interval and one-sided 95 % Clopper-Pearson upper bound; per metric and input, Spearman's
rho and the first-order Sobol index (sensitivity.csv); and, per metric, the [random] input that
moves it most. Every statistic is defined once, in armcosim.sweeps.statistics.

What is random: the [random] inputs, each drawn from the distribution the sweep file states (with
its seed); the controllers and the [grid] values are not. So a probability here is one under those
distributions (probabilistic robustness), not a worst case over the inputs' ranges. A failed run
(diverged, refused) has no metrics: it counts as an exceedance, since its error was not kept within
the bound.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from armcosim.sweeps.outcome import RunOutcome
from armcosim.sweeps.spec import SweepSpec
from armcosim.sweeps.statistics import (clopper_pearson_upper, first_order_sobol, spearman_rho,
                                        wilson_interval)
from armcosim.sweeps.statistics import percentiles as _percentiles
from armcosim.sweeps.summary import GROUP_KEY, METRIC, TRANSIENT

PERCENTILES = (5, 25, 50, 75, 95, 99)
PERCENTILES_FILE = "percentiles.csv"
SENSITIVITY_FILE = "sensitivity.csv"
FIGURE_FILES = ("montecarlo_distributions.png", "montecarlo_sensitivity.png")     # sweeps.montecarlo_figures
FILES = (PERCENTILES_FILE, SENSITIVITY_FILE, *FIGURE_FILES)
JOINTS = (1, 2)
__all__ = ["wilson_interval", "clopper_pearson_upper", "spearman_rho"]     # the statistics, for the tests and API


@dataclass(frozen=True)
class Exceedance:
    runs: int
    exceeding: int                      # runs with the error above the bound on a joint, or failed
    low: float                          # the two-sided 95 % Wilson score interval
    high: float
    upper: float                        # the one-sided 95 % Clopper-Pearson upper bound

    @property
    def probability(self) -> float:
        return self.exceeding / self.runs


def exceedance(outcomes: list[RunOutcome], bound: float, joints: tuple[int, ...] = JOINTS) -> Exceedance:
    """Runs whose RMSE after the transient exceeds `bound` on any joint, i.e. whose largest joint RMSE
    does (failed runs count too)."""
    exceeding = sum(1 for outcome in outcomes if not outcome.ok or any(
        not outcome.metrics[f"{METRIC}[{joint}]"] <= bound for joint in joints))       # NaN counts as exceeding
    return Exceedance(len(outcomes), exceeding, *wilson_interval(exceeding, len(outcomes)),
                      clopper_pearson_upper(exceeding, len(outcomes)))


def percentiles(values: np.ndarray) -> list[float]:
    """PERCENTILES of the finished runs' values (NaN: none), on the empirical distribution."""
    return _percentiles(values, PERCENTILES)


def groups(spec: SweepSpec, outcomes: list[RunOutcome]) -> dict[object, list[RunOutcome]]:
    """The outcomes per controller (per value of controller.variant; one group "all" if not varied)."""
    found: dict[object, list[RunOutcome]] = {}
    for outcome in outcomes:
        found.setdefault(outcome.run.values[GROUP_KEY] if GROUP_KEY in spec.varied_keys else "all", []).append(outcome)
    return found


def metric_values(outcomes: list[RunOutcome], metric: str) -> np.ndarray:
    """One metric of the finished runs, in run order."""
    return np.array([outcome.metrics[metric] for outcome in outcomes if outcome.ok], dtype=float)


def most_influential(spec: SweepSpec, outcomes: list[RunOutcome], metric: str) -> tuple[str | None, float]:
    """The [random] parameter whose Spearman rho with the metric, within each controller, is largest
    in magnitude on average over the controllers (the controllers' own differences do not count),
    and that mean |rho|; (None, NaN) without [random] keys or finished runs."""
    best: tuple[str | None, float] = (None, math.nan)
    members = [[o for o in group if o.ok and not math.isnan(o.metrics[metric])]
               for group in groups(spec, outcomes).values()]
    for key in spec.random:
        correlations = [abs(spearman_rho(np.array([o.run.values[key] for o in group]),
                                         np.array([o.metrics[metric] for o in group])))
                        for group in members if len(group) > 2]
        correlations = [c for c in correlations if not math.isnan(c)]
        if correlations and not (np.mean(correlations) <= best[1]):
            best = (key, float(np.mean(correlations)))
    return best


def sensitivity_rows(spec: SweepSpec, outcomes: list[RunOutcome], metrics: list[str]) -> list[list]:
    """Per controller, metric and [random] input: the finished runs with the metric finite, Spearman's
    rho and the first-order Sobol index S1 with its 95 % half-width (NaN where they cannot be taken)."""
    rows = []
    for group, members in groups(spec, outcomes).items():
        for metric in metrics:
            done = [o for o in members if o.ok and math.isfinite(o.metrics[metric])]
            output = np.array([o.metrics[metric] for o in done], dtype=float)
            draws = {key: np.array([o.run.values[key] for o in done], dtype=float) for key in spec.random}
            sobol = first_order_sobol(draws, output)
            for key in spec.random:
                rows.append([group, metric, key, len(done), spearman_rho(draws[key], output), *sobol[key]])
    return rows


def write_sensitivity_csv(path: Path, spec: SweepSpec, outcomes: list[RunOutcome], metrics: list[str]) -> Path:
    """sensitivity.csv: controller, metric, input, runs, spearman_rho (monotone dependence, -1..1),
    first_order_sobol (the share of the metric's variance the input explains alone, 0..1) and
    first_order_sobol_conf95 (its bootstrap 95 % half-width); empty where it cannot be taken."""
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["controller", "metric", "input", "runs", "spearman_rho", "first_order_sobol",
                         "first_order_sobol_conf95"])
        for row in sensitivity_rows(spec, outcomes, metrics):
            writer.writerow([*row[:4], *("" if math.isnan(v) else f"{v:.4f}" for v in row[4:])])
    return path


def write_percentiles_csv(path: Path, spec: SweepSpec, outcomes: list[RunOutcome], metrics: list[str]) -> Path:
    """controller, metric, finished runs, the PERCENTILES, the [random] input that moves it most and its
    mean |Spearman rho| within the controllers."""
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["controller", "metric", "runs", *(f"p{p}" for p in PERCENTILES),
                         "most_influential", "mean_abs_spearman_rho"])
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
    the exceedance probability of spec.error_bound with its Wilson interval and Clopper-Pearson
    upper bound; below, what was random and what the probability means."""
    bound = spec.error_bound
    header = ["controller" if GROUP_KEY in spec.varied_keys else "runs of", "runs"]
    for joint in joints:
        header += [f"e{joint} p50", f"e{joint} p95", f"e{joint} p99"]
    header += [f"P(e > {bound:g})", "95% Wilson", "95% upper"]
    rows = [header]
    for group, members in groups(spec, outcomes).items():
        row = [str(group), str(len(members))]
        for joint in joints:
            values = percentiles(metric_values(members, f"{METRIC}[{joint}]"))
            row += [_shown(values[PERCENTILES.index(p)]) for p in (50, 95, 99)]
        found = exceedance(members, bound, joints)
        row += [f"{found.probability:.4f}", f"[{found.low:.4f}, {found.high:.4f}]", f"{found.upper:.4f}"]
        rows.append(row)
    widths = [max(len(row[i]) for row in rows) for i in range(len(header))]
    lines = ["  ".join(cell.rjust(width) for cell, width in zip(row, widths)) for row in rows]
    lines.insert(1, "-" * len(lines[0]))
    names = [f"e{joint}" for joint in joints]
    either = " or ".join(names) if len(names) <= 2 else f"any of {names[0]} ... {names[-1]}"
    lines.append(f"{', '.join(names) if len(names) <= 2 else f'{names[0]} ... {names[-1]}'}: RMSE of the joint's "
                 f"tracking error for t > {TRANSIENT:g} s (rad), percentiles of the "
                 f"runs that finished; P: share of runs with {either} > {bound:g} rad (failed runs count), "
                 "with its two-sided 95 % Wilson score interval and one-sided 95 % Clopper-Pearson upper bound")
    random = ", ".join(f"{key} ~ {law}" for key, law in spec.random.items()) or "nothing"
    lines.append(f"random: {random} (seed {spec.seed}); P is the probability under these distributions "
                 "(probabilistic robustness), not a worst case over their ranges; every metric's percentiles "
                 "in percentiles.csv, its Spearman rho and first-order Sobol index per input in sensitivity.csv")
    return "\n".join(lines)


def _shown(value: float) -> str:
    """A percentile as the summary prints it: n/a where no finished run has the metric (NaN)."""
    return "n/a" if math.isnan(value) else f"{value:.3g}"


def write_tables(spec: SweepSpec, outcomes: list[RunOutcome], folder, metrics: list[str]) -> list[Path]:
    """percentiles.csv and sensitivity.csv of `metrics`, claimed in the sweep's OutputFolder (its
    figures: sweeps.montecarlo_figures)."""
    return [write_percentiles_csv(folder.claim(PERCENTILES_FILE), spec, outcomes, metrics),
            write_sensitivity_csv(folder.claim(SENSITIVITY_FILE), spec, outcomes, metrics)]
