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
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from armcosim.sweeps.columns import RunColumns
from armcosim.sweeps.outcome import RunOutcome
from armcosim.sweeps.spec import SweepSpec
from armcosim.sweeps.statistics import (SobolDesign, clopper_pearson_upper, ranks, spearman_of_ranks, spearman_rho,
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


class SweepStatistics:
    """A finished sweep's statistics over its columns (sweeps.columns), each taken once: the groups,
    the ranks of every input and metric over the runs they are taken on, Spearman's rho of each pair
    (shared by percentiles.csv, sensitivity.csv, the summary and the figures) and the most
    influential input of each metric."""

    def __init__(self, spec: SweepSpec, columns: RunColumns) -> None:
        self.spec = spec
        self.columns = columns
        self.groups = columns.groups(GROUP_KEY if GROUP_KEY in spec.varied_keys else None, "all")
        self._ranks: dict[tuple[str, bytes], np.ndarray | None] = {}
        self._rho: dict[tuple[str, str, bytes], float] = {}
        self._influence: dict[str, tuple[str | None, float]] = {}

    @classmethod
    def of(cls, spec: SweepSpec, outcomes: list[RunOutcome] | SweepStatistics) -> SweepStatistics:
        """The statistics of these outcomes (given statistics as they are)."""
        if isinstance(outcomes, SweepStatistics):
            return outcomes
        return cls(spec, RunColumns.of(outcomes, label_keys=(GROUP_KEY,)))

    def finished(self, positions: np.ndarray, metric: str) -> np.ndarray:
        """The metric of the runs at `positions` that finished, in run order (NaN: not taken)."""
        return self.columns.metrics[metric][positions[self.columns.ok[positions]]]

    def taken(self, positions: np.ndarray, metric: str, finite: bool) -> np.ndarray:
        """The positions among these whose run finished with the metric taken (finite: and finite)."""
        values = self.columns.metrics[metric][positions]
        return positions[np.isfinite(values) if finite else ~np.isnan(values)]

    def rho(self, key: str, metric: str, positions: np.ndarray) -> float:
        """spearman_rho of the input and the metric over the runs at `positions`."""
        runs = positions.tobytes()
        if (key, metric, runs) not in self._rho:
            self._rho[key, metric, runs] = spearman_of_ranks(self._ranked(key, positions, runs, self.columns.values),
                                                             self._ranked(metric, positions, runs, self.columns.metrics))
        return self._rho[key, metric, runs]

    def _ranked(self, name: str, positions: np.ndarray, runs: bytes, table: dict) -> np.ndarray | None:
        if (name, runs) not in self._ranks:
            self._ranks[name, runs] = ranks(table[name][positions])
        return self._ranks[name, runs]

    def most_influential(self, metric: str) -> tuple[str | None, float]:
        """The [random] parameter whose Spearman rho with the metric, within each controller, is largest
        in magnitude on average over the controllers (the controllers' own differences do not count),
        and that mean |rho|; (None, NaN) without [random] keys or finished runs."""
        if metric not in self._influence:
            best: tuple[str | None, float] = (None, math.nan)
            members = [self.taken(positions, metric, finite=False) for positions in self.groups.values()]
            for key in self.spec.random:
                correlations = [abs(self.rho(key, metric, runs)) for runs in members if len(runs) > 2]
                correlations = [c for c in correlations if not math.isnan(c)]
                if correlations and not (np.mean(correlations) <= best[1]):
                    best = (key, float(np.mean(correlations)))
            self._influence[metric] = best
        return self._influence[metric]

    def sensitivity_rows(self, metrics: list[str]) -> list[list]:
        """Per controller, metric and [random] input: the finished runs with the metric finite, Spearman's
        rho and the first-order Sobol index S1 with its 95 % half-width (NaN where they cannot be taken)."""
        keys = list(self.spec.random)
        taken = []                                # (group, metric, its runs, the draws' bytes)
        designs: dict[bytes, dict[str, np.ndarray]] = {}
        for group, positions in self.groups.items():
            for metric in metrics:
                done = self.taken(positions, metric, finite=True)
                draws = {key: self.columns.values[key][done] for key in keys}
                drawn = b"".join(values.tobytes() for values in draws.values())
                designs.setdefault(drawn, draws)
                taken.append((group, metric, done, drawn))
        # RBD-FAST's orderings of the same draws, shared by the metrics taken on the same runs and by the
        # controllers (which run on the same draws: common random numbers); they and each metric's
        # periodograms are numpy's and pocketfft's work on large arrays, done without Python's lock, so
        # they are taken in threads on the cores the runs have left (the same numbers in any thread).
        with ThreadPoolExecutor(_cores(), thread_name_prefix="armcosim-sobol") as pool:
            made = dict(zip(designs, pool.map(SobolDesign, designs.values())))
            sobols = pool.map(lambda item: made[item[3]].indices(self.columns.metrics[item[1]][item[2]]), taken)
            rows = []
            for (group, metric, done, _), sobol in zip(taken, sobols):
                for key in keys:
                    rows.append([group, metric, key, len(done), self.rho(key, metric, done), *sobol[key]])
        return rows

    def exceedance(self, positions: np.ndarray, bound: float, joints: tuple[int, ...] = JOINTS) -> Exceedance:
        """exceedance of the runs at `positions`."""
        return _exceedance(self.columns, positions, bound, joints)


def _cores() -> int:
    """The cores this process may run on."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def exceedance(outcomes: list[RunOutcome], bound: float, joints: tuple[int, ...] = JOINTS) -> Exceedance:
    """Runs whose RMSE after the transient exceeds `bound` on any joint, i.e. whose largest joint RMSE
    does (failed runs count too)."""
    columns = RunColumns.of(outcomes, [f"{METRIC}[{joint}]" for joint in joints])
    return _exceedance(columns, np.arange(len(columns)), bound, joints)


def _exceedance(columns: RunColumns, positions: np.ndarray, bound: float, joints: tuple[int, ...]) -> Exceedance:
    exceeding = ~columns.ok[positions]                  # a failed run's metrics are NaN: it exceeds
    for joint in joints:
        exceeding |= ~(columns.metrics[f"{METRIC}[{joint}]"][positions] <= bound)     # NaN exceeds
    count, runs = int(exceeding.sum()), len(positions)
    return Exceedance(runs, count, *wilson_interval(count, runs), clopper_pearson_upper(count, runs))


def percentiles(values: np.ndarray) -> list[float]:
    """PERCENTILES of the finished runs' values (NaN: none), on the empirical distribution."""
    return _percentiles(values, PERCENTILES)


def most_influential(spec: SweepSpec, outcomes: list[RunOutcome] | SweepStatistics, metric: str) -> tuple[str | None, float]:
    """SweepStatistics.most_influential of these outcomes."""
    return SweepStatistics.of(spec, outcomes).most_influential(metric)


def sensitivity_rows(spec: SweepSpec, outcomes: list[RunOutcome] | SweepStatistics, metrics: list[str]) -> list[list]:
    """SweepStatistics.sensitivity_rows of these outcomes."""
    return SweepStatistics.of(spec, outcomes).sensitivity_rows(metrics)


def write_sensitivity_csv(path: Path, statistics: SweepStatistics, metrics: list[str]) -> Path:
    """sensitivity.csv: controller, metric, input, runs, spearman_rho (monotone dependence, -1..1),
    first_order_sobol (the share of the metric's variance the input explains alone, 0..1) and
    first_order_sobol_conf95 (its bootstrap 95 % half-width); empty where it cannot be taken."""
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["controller", "metric", "input", "runs", "spearman_rho", "first_order_sobol",
                         "first_order_sobol_conf95"])
        for row in statistics.sensitivity_rows(metrics):
            writer.writerow([*row[:4], *("" if math.isnan(v) else f"{v:.4f}" for v in row[4:])])
    return path


def write_percentiles_csv(path: Path, statistics: SweepStatistics, metrics: list[str]) -> Path:
    """controller, metric, finished runs, the PERCENTILES, the [random] input that moves it most and its
    mean |Spearman rho| within the controllers."""
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["controller", "metric", "runs", *(f"p{p}" for p in PERCENTILES),
                         "most_influential", "mean_abs_spearman_rho"])
        influence = {metric: statistics.most_influential(metric) for metric in metrics}
        for group, positions in statistics.groups.items():
            for metric in metrics:
                values = statistics.finished(positions, metric)
                key, rho = influence[metric]
                writer.writerow([group, metric, len(values), *(repr(v) for v in percentiles(values)),
                                 key or "", "" if math.isnan(rho) else f"{rho:.3f}"])
    return path


def montecarlo_table(spec: SweepSpec, outcomes: list[RunOutcome] | SweepStatistics,
                     joints: tuple[int, ...] = JOINTS) -> str:
    """The printed summary: per controller, the RMSE after the transient's percentiles per joint and
    the exceedance probability of spec.error_bound with its Wilson interval and Clopper-Pearson
    upper bound; below, what was random and what the probability means."""
    bound = spec.error_bound
    header = ["controller" if GROUP_KEY in spec.varied_keys else "runs of", "runs"]
    for joint in joints:
        header += [f"e{joint} p50", f"e{joint} p95", f"e{joint} p99"]
    header += [f"P(e > {bound:g})", "95% Wilson", "95% upper"]
    rows = [header]
    statistics = SweepStatistics.of(spec, outcomes)
    for group, positions in statistics.groups.items():
        row = [str(group), str(len(positions))]
        for joint in joints:
            values = percentiles(statistics.finished(positions, f"{METRIC}[{joint}]"))
            row += [_shown(values[PERCENTILES.index(p)]) for p in (50, 95, 99)]
        found = statistics.exceedance(positions, bound, joints)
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


def write_tables(statistics: SweepStatistics, folder, metrics: list[str]) -> list[Path]:
    """percentiles.csv and sensitivity.csv of `metrics`, claimed in the sweep's OutputFolder (its
    figures: sweeps.montecarlo_figures)."""
    return [write_percentiles_csv(folder.claim(PERCENTILES_FILE), statistics, metrics),
            write_sensitivity_csv(folder.claim(SENSITIVITY_FILE), statistics, metrics)]
