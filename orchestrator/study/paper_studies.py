"""The runs of a reproduction beyond one per controller, and what is measured from them.

- Numerical noise: every controller again with 4 times the plant's RK4 substeps. A metric's noise is
  its change under that refinement; a settling, reaching or convergence time is also only resolved
  to one sample h. A difference between two controllers inside the sum of their noises is a tie.
- What the paper leaves open (paper notes 8 and 10): Table 1's cells for controllers 1-3 with
  k1_hat(0) = k3_hat(0) in {5, 8} and the arm starting at rest at q = 0 or on the reference
  (q(0) = q_d(0), dq(0) = dq_d(0), read from the trajectory FMU's outputs at t_0).
- The observer's initial error: controller 1 with the observer's initial estimate d_hat0 in
  OBSERVER_INITIAL_ESTIMATES, so its convergence is measured over a range of initial errors.

A run whose parameters are already those of a controller's main run is not run again.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass, fields
from pathlib import Path

from armcosim.application.overrides import override
from armcosim.master.scenario import Override
from armcosim.master.result import Result
from armcosim.study.metrics import (
    JOINTS,
    JointMetrics,
    format_settling,
    joint_metrics,
    observer_error,
    significant,
    torque_chattering,
)

REFINEMENT = 4                                  # plant substeps multiplied by this for the noise runs
GAIN_STARTS = (5.0, 8.0)                        # k1_hat(0) = k3_hat(0), paper note 8
STARTS = ("rest", "reference")                  # q(0) = dq(0) = 0, or on q_d(0), dq_d(0) (paper note 10)
OBSERVER_INITIAL_ESTIMATES = (-20.0, 0.0, 20.0)  # d_hat0 (rad/s2); d(0) is of order 1 in the paper scenario
TABLE1_CONTROLLERS = (1, 2, 3)


@dataclass(frozen=True)
class StudyRun:
    """One extra co-simulation: which controller, and the values it sets over the scenario."""

    study: str                 # "noise", "open" or "observer"
    controller: int
    overrides: tuple[Override, ...]
    label: str

    @property
    def name(self) -> str:
        return f"{self.study} controller {self.controller}: {self.label}"


def main_controller(runs: dict[int, object]) -> int:
    """The controller whose run the report and figures show in detail: 1 (the paper's) when it ran, else
    the lowest (runs: anything keyed by controller variant)."""
    return 1 if 1 in runs else min(runs)


def reference_start(result: Result) -> dict[str, float]:
    """Plant q0, dq0 on the reference at t_0, from the trajectory FMU's outputs of a run."""
    return {f"{state}0[{joint}]": float(result.column(f"trajectory.{reference}[{joint}]")[0])
            for state, reference in (("q", "q_ref"), ("dq", "dq_ref")) for joint in JOINTS}


def _start_values(start: str, on_reference: dict[str, float]) -> dict[str, float]:
    return on_reference if start == "reference" else {name: 0.0 for name in on_reference}


def open_key(gain: float, start: str) -> str:
    return f"k_hat(0) = {gain:g}, {'on the reference' if start == 'reference' else 'at rest at q = 0'}"


def study_runs(substeps: int, on_reference: dict[str, float], controllers: tuple[int, ...] = (1, 2, 3, 4)
               ) -> list[StudyRun]:
    """Every extra run for the controllers of a reproduction, before deduplication against the main runs:
    the noise runs of each, the open runs of those in Table 1, the observer runs if controller 1 is one."""
    runs = [StudyRun("noise", c, (override("plant.substeps", REFINEMENT * substeps),), f"{REFINEMENT * substeps} substeps")
            for c in controllers]
    for controller in (c for c in TABLE1_CONTROLLERS if c in controllers):
        for gain in GAIN_STARTS:
            for start in STARTS:
                values = {"controller.k1_hat0": gain, "controller.k3_hat0": gain,
                          **{f"plant.{name}": value for name, value in _start_values(start, on_reference).items()}}
                runs.append(StudyRun("open", controller, tuple(override(k, v) for k, v in values.items()),
                                     open_key(gain, start)))
    runs += [StudyRun("observer", 1, (override("controller.d_hat0", estimate),), f"d_hat(0) = {estimate:g}")
             for estimate in OBSERVER_INITIAL_ESTIMATES if 1 in controllers]
    return runs


def already_run(run: StudyRun, reported: dict[str, dict[str, object]]) -> bool:
    """True when the main run of run.controller used every value this run sets (reported by the FMUs)."""
    for value in run.overrides:
        instance, name = value.key.split(".", 1)
        if float(reported[instance][name]) != float(value.value):
            return False
    return True


@dataclass(frozen=True)
class Studies:
    """The measured results of the extra runs (results by StudyRun; main runs where they were reused)."""

    results: dict[StudyRun, Result]
    step_size: float
    stop_time: float
    band: float
    transient: float
    observer_transient: float

    def metrics(self, run: StudyRun) -> dict[int, JointMetrics]:
        found = joint_metrics(self.results[run], band=self.band, transient=self.transient,
                              observer_transient=self.observer_transient)
        return {m.joint: m for m in found}

    def write_csv(self, path: Path) -> Path:
        """One row per run and joint: the study, the controller, the overrides and every JointMetrics field."""
        names = [f.name for f in fields(JointMetrics)]
        with Path(path).open("w", newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow(["study", "controller", "overrides", *names])
            for run in self.results:
                for metrics in self.metrics(run).values():
                    writer.writerow([run.study, run.controller, " ".join(value.text for value in run.overrides),
                                     *(repr(getattr(metrics, name)) for name in names)])
        return Path(path)

    def runs(self, study: str) -> list[StudyRun]:
        return [run for run in self.results if run.study == study]

    def noise(self, main: dict[int, Result]) -> dict[tuple[int, int], dict[str, float]]:
        """(controller, joint) -> measure -> its numerical noise: |change with REFINEMENT x substeps|, plus
        one sample h for times (they are resolved to one sample). Measures: the JointMetrics fields and
        "chattering"."""
        noise = {}
        for run in self.runs("noise"):
            measured = [self._measures(main[run.controller]), self._measures(self.results[run])]
            for joint in JOINTS:
                changes = {}
                for name, a in measured[0][joint].items():
                    b = measured[1][joint][name]
                    change = 0.0 if a == b else abs(a - b)         # inf == inf: no change
                    changes[name] = change + (self.step_size if name.endswith("_time") else 0.0)
                noise[(run.controller, joint)] = changes
        return noise

    def _measures(self, result: Result) -> dict[int, dict[str, float]]:
        found = {}
        for m in joint_metrics(result, band=self.band, transient=self.transient,
                               observer_transient=self.observer_transient):
            values = {f.name: getattr(m, f.name) for f in fields(JointMetrics) if f.name != "joint"}
            values["chattering"] = torque_chattering(result.times, result.column(f"controller.tau[{m.joint}]"),
                                                     after=self.transient)
            found[m.joint] = values
        return found

    def open_table(self, paper: dict[int, dict[int, tuple[str, str]]]) -> list[str]:
        """Markdown: Table 1's settling time and RMSE for each unknown the paper leaves open."""
        runs = self.runs("open")
        keys = list(dict.fromkeys(run.label for run in runs))
        lines = ["| controller | joint | paper | " + " | ".join(keys) + " |",
                 "| --- | --- | ---: |" + " ---: |" * len(keys)]
        for controller in sorted({run.controller for run in runs}):
            by_key = {run.label: self.metrics(run) for run in runs if run.controller == controller}
            for joint in JOINTS:
                settling, rmse = paper[controller].get(joint, ("-", "-"))       # Table 1 has joints 1 and 2
                cells = [f"{format_settling(by_key[key][joint].settling_time, self.stop_time)} s / "
                         f"{significant(by_key[key][joint].rmse)}" for key in keys]
                lines.append(f"| {controller} | {joint} | {settling} s / {rmse} | " + " | ".join(cells) + " |")
        return lines

    def observer_rows(self) -> list[tuple[float, int, float, float, float]]:
        """(d_hat0, joint, initial error d_hat0 - d(t_0), error RMS after the transient, time it stays in the band)."""
        rows = []
        for run in self.runs("observer"):
            result, metrics = self.results[run], self.metrics(run)
            estimate = float(run.overrides[0].value)
            for joint in JOINTS:
                initial = estimate - float(result.column(f"plant.d[{joint}]")[0])
                rows.append((estimate, joint, initial, metrics[joint].observer_error_rms,
                             metrics[joint].observer_settling_time))
        return rows

    def observer_errors(self) -> dict[float, dict[int, tuple]]:
        """d_hat0 -> joint -> (t_k, d_hat - d) for the observer figure."""
        return {float(run.overrides[0].value): {joint: observer_error(self.results[run], joint)
                                                           for joint in JOINTS}
                for run in self.runs("observer")}


def compare(smaller: float, larger: float, noise: float) -> str:
    """'holds' if smaller < larger by more than noise, 'tie' if within it, else 'does not hold'."""
    if math.isinf(smaller) and math.isinf(larger):
        return "tie"
    if abs(larger - smaller) <= noise * (1.0 + 1e-9):      # 1e-9: times that are n samples apart exactly
        return "tie"
    return "holds" if smaller < larger else "does not hold"


@dataclass(frozen=True)
class TieRule:
    """The one rule by which the report compares two measured numbers: a difference within the sum of
    the two controllers' numerical noise on that measure and joint (Studies.noise: the change under
    REFINEMENT x the plant's substeps, plus one sample h for times) is a tie. A number of another run of
    the same controller and joint (the study runs) is judged with that controller's noise."""

    noise: dict[tuple[int, int], dict[str, float]]

    def margins(self, measure: str, joint: int, controllers: tuple[int, ...]) -> str:
        """The noise that decides each step of controllers[0] < controllers[1] < ... (the sum of the pair's
        noises), as text: '1.2e-12 rad' for one step, '1.2e-12, 3.4e-09' for more."""
        return ", ".join(f"{self.noise[(a, joint)][measure] + self.noise[(b, joint)][measure]:.2g}"
                         for a, b in zip(controllers, controllers[1:]))

    def ordered(self, measure: str, joint: int, values: dict[int, float]) -> str:
        """Verdict on values[c1] < values[c2] < ... (controllers in the order given): 'holds' when every
        step holds, 'tie' when one is a tie and none fails, else 'does not hold'."""
        controllers = tuple(values)
        verdicts = [compare(values[a], values[b], self.noise[(a, joint)][measure] + self.noise[(b, joint)][measure])
                    for a, b in zip(controllers, controllers[1:])]
        return "does not hold" if "does not hold" in verdicts else "tie" if "tie" in verdicts else "holds"
