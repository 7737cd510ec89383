"""The tune's files: tuned.toml (the scenario with the best gains), trials.csv, the figures, and report.md
with the default and the tuned gains compared on held-out draws.

The comparison gives, for each set of gains on the same K' held-out draws, percentiles of the draws'
cost and of the largest joint's RMSE after the transient, and the probability that that RMSE exceeds
the objective's error_bound (a failed draw counts as exceeding) with its 95 % Clopper-Pearson
interval (scipy.stats.binomtest, "exact"): an interval that never has less than 95 % coverage, and
whose upper end for 0 of n is 1 - 0.025^(1/n), the interval to quote for a small K'.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from armcosim.builder.fmu_folders import NATIVE_FOLDER
from armcosim.builder.generated_text import toml_value
from armcosim.tuning.evaluation import Evaluation
from armcosim.tuning.objective import NO_LIMIT
from armcosim.tuning.problem import TuneProblem
from armcosim.tuning.space import CONTROLLER

PERCENTILES = (50, 90, 95, 100)
CONFIDENCE = 0.95
FIGURES = ("objective_per_trial.png", "gains_vs_objective.png")
FILES = ("tuned.toml", "trials.csv", *FIGURES, "report.md", "index.html")


@dataclass(frozen=True)
class HeldOut:
    """One set of gains on the held-out draws."""

    draws: int
    costs: tuple[float, ...]                  # the draws that ran
    worst_rmse: tuple[float, ...]
    peak_share: tuple[float, ...]             # per draw: the largest peak |tau| / effort over the joints
    exceeding: int                            # draws with the largest RMSE > error_bound, or failed
    low: float
    high: float
    failed: int

    @property
    def probability(self) -> float:
        return self.exceeding / self.draws

    def percentiles(self, values: tuple[float, ...]) -> list[float]:
        if not values:
            return [math.nan] * len(PERCENTILES)
        return [float(v) for v in np.percentile(np.array(values), PERCENTILES, method="inverted_cdf")]


def clopper_pearson(exceeding: int, draws: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """The exact (Clopper-Pearson) interval of a binomial proportion."""
    from scipy.stats import binomtest

    interval = binomtest(exceeding, draws).proportion_ci(confidence_level=confidence, method="exact")
    return float(interval.low), float(interval.high)


def held_out(evaluation: Evaluation, draws: int, problem: TuneProblem) -> HeldOut:
    bound = problem.space.objective.error_bound
    scores = evaluation.scores
    failed = draws - len(scores)
    exceeding = failed + sum(1 for score in scores if not score.worst_rmse <= bound)
    limited = [(i, effort) for i, effort in enumerate(problem.efforts) if effort < NO_LIMIT]
    shares = tuple(max(score.peak_torque[i] / effort for i, effort in limited) for score in scores) if limited else ()
    return HeldOut(draws, tuple(s.cost for s in scores), tuple(s.worst_rmse for s in scores), shares, exceeding,
                   *clopper_pearson(exceeding, draws), failed)


def tuned_scenario_text(problem: TuneProblem, params: dict[str, float], value: float, native: bool) -> str:
    """tuned.toml: the tuned scenario's base with the best gains (every text through toml_value)."""
    lines = ["# Gains found by armcosim tune (docs/tuning.md): the best trial's, objective "
             f"{value!r} over its {problem.samples} draws."]
    if native:
        lines.append("# Tuned on the native FMUs (the same numbers as the pythonfmu ones): it runs them too.")
    lines.append(f"base = {toml_value(base_reference(problem))}")
    robot = robot_table(problem)
    if robot:
        lines += ["", "[robot]"] + [f"{key} = {toml_value(value)}" for key, value in robot.items()]
    if native:                         # the twins, found in the FMU directory's native/ folder as the base's FMUs
        for instance, spec in problem.scenario.instances.items():
            if spec.fmu.parent.name == NATIVE_FOLDER:
                lines += ["", f"[instances.{instance}]", f"fmu = {toml_value(f'{NATIVE_FOLDER}/{spec.fmu.name}')}"]
    lines += ["", f"[instances.{CONTROLLER}.parameters]"]
    for name, targets in problem.targets.items():
        for target in targets:
            lines.append(f"{toml_value(target)} = {float(params[name])!r}")
    overrides = problem.simulation_overrides
    if overrides:
        lines += ["", "[simulation]"] + [f"{key} = {toml_value(value)}" for key, value in overrides.items()]
    return "\n".join(lines) + "\n"


def base_reference(problem: TuneProblem) -> str:
    """The base of tuned.toml: the scenario file (absolute), or "robot" for a robot description."""
    from armcosim.locations import shipped_scenarios

    if problem.robot_options is not None:
        return "robot"
    source = Path(problem.scenario.source).resolve()
    shipped = shipped_scenarios().get(source.stem)
    return source.stem if shipped is not None and Path(shipped).resolve() == source else str(source)


def robot_table(problem: TuneProblem) -> dict:
    """tuned.toml's [robot] table: the one `armcosim run --robot ...` makes of the same options (the
    description and the motion as absolute paths, the plant)."""
    from armcosim.robot_scenario import robot_run_data

    options = problem.robot_options
    if options is None:
        return {}
    return robot_run_data(options.robot, options.joints, options.robot_name, options.reference_table(),
                          options.plant, dict(options.xacro_args), dict(options.packages))["robot"]


def write_trials_csv(path: Path, study, problem: TuneProblem) -> Path:
    """One row per finished trial: number, state, value, the gains, the largest RMSE's quantile, error."""
    from optuna.trial import TrialState

    names = problem.space.trial_names(len(problem.joints))
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["trial", "state", "objective", *names, "worst_rmse_quantile", "draws_run", "error"])
        for trial in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE, TrialState.FAIL)):
            attrs = trial.user_attrs
            writer.writerow([trial.number, trial.state.name.lower() + (" (interrupted)" if attrs.get("interrupted") else ""),
                             "" if trial.value is None else repr(trial.value),
                             *(repr(trial.params[n]) if n in trial.params else "" for n in names),
                             repr(attrs["worst_rmse_p90"]) if "worst_rmse_p90" in attrs else "",
                             attrs.get("draws_run", ""), attrs.get("error", "")])
    return path


def write_figures(out_dir: Path, study, problem: TuneProblem) -> list[Path]:
    """The objective per trial with the best so far, and each gain against the objective (the best trial starred)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullFormatter
    from optuna.trial import TrialState

    complete = [t for t in study.get_trials(deepcopy=False) if t.state == TrialState.COMPLETE]
    numbers = [t.number for t in complete]
    values = [t.value for t in complete]
    figure, axis = plt.subplots(figsize=(7, 4))
    axis.plot(numbers, values, "o", markersize=3, label="trial")
    axis.step(numbers, np.minimum.accumulate(values) if values else [], where="post", label="best so far")
    axis.set_xlabel("trial")
    axis.set_ylabel("objective")
    if _spans_decades(values):
        axis.set_yscale("log")
        axis.yaxis.set_minor_formatter(NullFormatter())
    axis.legend()
    figure.tight_layout()
    paths = [out_dir / FIGURES[0]]
    figure.savefig(paths[0], dpi=110)
    plt.close(figure)
    names = problem.space.trial_names(len(problem.joints))
    ranges = problem.space.ranges(len(problem.joints))
    columns = min(4, len(names))
    rows = -(-len(names) // columns)
    figure, axes = plt.subplots(rows, columns, figsize=(3 * columns, 2.6 * rows), squeeze=False)
    best = min(complete, key=lambda t: t.value) if complete else None
    for axis, name in zip(axes.flat, names):
        axis.plot([t.params[name] for t in complete], values, "o", markersize=3)
        if best is not None:
            axis.plot([best.params[name]], [best.value], "*", color="tab:red", markersize=10, label="best")
        if ranges[name].log:
            axis.set_xscale("log")
            axis.xaxis.set_minor_formatter(NullFormatter())   # the decades' labels only: minor ones collide
        axis.set_xlim(ranges[name].low, ranges[name].high)   # the whole searched range
        if _spans_decades(values):
            axis.set_yscale("log")
            axis.yaxis.set_minor_formatter(NullFormatter())
        axis.set_xlabel(name)
        axis.set_ylabel("objective")
    for axis in list(axes.flat)[len(names):]:
        axis.set_visible(False)
    figure.tight_layout()
    paths.append(out_dir / FIGURES[1])
    figure.savefig(paths[1], dpi=110)
    plt.close(figure)
    return paths


def _spans_decades(values: list[float]) -> bool:
    """Whether positive values span more than a factor 10 (a log axis then has labelled decades)."""
    return bool(values) and min(values) > 0 and max(values) > 10 * min(values)


def _cells(values: list[float]) -> list[str]:
    return ["n/a" if math.isnan(v) else f"{v:.3g}" for v in values]


def summary_facts(problem: TuneProblem, study, seconds: float, native: bool) -> list[tuple[str, str]]:
    """(name, value) of the tune: the scenario, the trials, the objective, the best value (report.md's
    list and index.html's facts)."""
    from optuna.trial import TrialState

    objective = problem.space.objective
    trials = study.get_trials(deepcopy=False)
    complete = sum(1 for t in trials if t.state == TrialState.COMPLETE)
    failed = sum(1 for t in trials if t.state == TrialState.FAIL)
    q = f"p{objective.quantile * 100:g}"
    return [("scenario", f"{problem.scenario.name}, {problem.scenario.stop_time - problem.scenario.start_time:g} s at "
                         f"{problem.scenario.step_size:g} s, {len(problem.joints)} joints{', native FMUs' if native else ''}"),
            ("trials", f"{len(trials)} ({complete} complete, {failed} failed), each on the same {problem.samples} "
                       f"draws (seed {problem.draws.seed}); this session {seconds:.0f} s"),
            ("objective", f"{q} over the draws of the cost = largest joint's RMSE for t > {objective.transient:g} s "
                          f"+ {objective.chattering_weight:g} x chattering (total variation of tau per s per effort limit) "
                          f"+ {objective.torque_weight:g} x peak |tau| beyond the effort limit (share)"),
            ("best value", f"{study.best_value!r} (trial {study.best_trial.number})")]


def gains_table(problem: TuneProblem, best: dict[str, float]) -> tuple[list[str], list[list[str]]]:
    """Headers and rows: each tuned gain's range, default and tuned value."""
    ranges = problem.space.ranges(len(problem.joints))
    rows = [[name, f"[{ranges[name].low:g}, {ranges[name].high:g}]{' log' if ranges[name].log else ''}",
             f"{problem.defaults[name]:.6g}", f"{value:.6g}"] for name, value in best.items()]
    return ["gain", "range", "default", "tuned"], rows


def held_out_table(problem: TuneProblem, default: HeldOut, tuned: HeldOut) -> tuple[list[str], list[list[str]]]:
    """Headers and rows: the default and the tuned gains on the held-out draws."""
    headers = (["gains"] + [f"cost p{p}" for p in PERCENTILES] + [f"RMSE p{p}" for p in PERCENTILES]
               + [f"P(RMSE > {problem.space.objective.error_bound:g})", f"{CONFIDENCE:.0%} Clopper-Pearson", "failed"])
    rows = [[label, *_cells(held.percentiles(held.costs)), *_cells(held.percentiles(held.worst_rmse)),
             f"{held.probability:.3f}", f"[{held.low:.3f}, {held.high:.3f}]", str(held.failed)]
            for label, held in (("default", default), ("tuned", tuned))]
    return headers, rows


HELD_OUT_NOTE = ("RMSE: the largest joint's RMSE for t > transient (rad); p100 is the largest draw. A failed draw "
                 "counts as exceeding the bound.")


def limits_lines(problem: TuneProblem, default: HeldOut, tuned: HeldOut) -> tuple[list[tuple[int, float]], list[str]]:
    """The effort limits ((joint, N.m)) and a line per set of gains on its largest peak |tau| share."""
    limited = [(i + 1, e) for i, e in enumerate(problem.efforts) if e < NO_LIMIT]
    lines = []
    for label, held in (("default", default), ("tuned", tuned)):
        if limited and held.peak_share:
            shares = held.percentiles(held.peak_share)
            lines.append(f"{label}: largest peak |tau| / limit over the joints, p50 {shares[0]:.3g}, "
                         f"p90 {shares[1]:.3g}, max {shares[-1]:.3g}")
    return limited, lines


def _markdown(headers: list[str], rows: list[list[str]], left: int = 1) -> list[str]:
    """A markdown table, its first `left` columns left-aligned and the others right."""
    return (["| " + " | ".join(headers) + " |", "|" + " --- |" * left + " ---: |" * (len(headers) - left)]
            + ["| " + " | ".join(row) + " |" for row in rows])


def report_text(problem: TuneProblem, study, default: HeldOut, tuned: HeldOut, best: dict[str, float],
                seconds: float, native: bool) -> str:
    """report.md: the problem, the best gains against the defaults, the held-out comparison, the torque limits."""
    lines = [f"# Tune of {problem.source}", "",
             *(f"- {name}: {value}" for name, value in summary_facts(problem, study, seconds, native)), "",
             "## Gains", "", *_markdown(*gains_table(problem, best), left=2),
             "", f"## Held-out draws ({tuned.draws} plants the search never saw)", "",
             *_markdown(*held_out_table(problem, default, tuned)), "", HELD_OUT_NOTE, "", "## Torque limits", ""]
    limited, shares = limits_lines(problem, default, tuned)
    if not limited:
        lines.append("The plant declares no effort limits: no torque penalty applies.")
    else:
        lines += _markdown(["joint", "effort limit (N.m)"], [[str(i), f"{e:g}"] for i, e in limited], left=0)
        lines += [f"\n{line}" for line in shares]
    return "\n".join(lines) + "\n"


FIGURE_CAPTIONS = {"objective_per_trial.png": "the objective of each trial and the best so far",
                   "gains_vs_objective.png": "each gain against the objective, the best trial starred"}


def write_page(folder, problem: TuneProblem, study, default: HeldOut, tuned: HeldOut, best: dict[str, float],
               seconds: float, native: bool, command: str) -> Path:
    """index.html of the tune folder: report.md's facts and tables, the figures, the command."""
    from armcosim.pages.tune_page import write_tune_page

    limited, shares = limits_lines(problem, default, tuned)
    gains, held = gains_table(problem, best), held_out_table(problem, default, tuned)
    tables = [{"title": "Gains", "headers": gains[0], "rows": gains[1]},
              {"title": f"Held-out draws ({tuned.draws} plants the search never saw)", "headers": held[0],
               "rows": held[1]}]
    if limited:
        tables.append({"title": "Torque limits", "headers": ["joint", "effort limit (N.m)"],
                       "rows": [[str(i), f"{e:g}"] for i, e in limited]})
    notes = [HELD_OUT_NOTE, *(shares if limited else ["The plant declares no effort limits: no torque penalty applies."])]
    facts = [*summary_facts(problem, study, seconds, native), ("tuned scenario", "tuned.toml (armcosim run it)")]
    figures = [(Path(folder.path) / name, caption) for name, caption in FIGURE_CAPTIONS.items()]
    return write_tune_page(folder, f"armcosim tune: {problem.source}", facts, tables, notes, figures, command)
