"""One set of gains on a list of draws, run in one process (a Dask worker): one master, its FMUs loaded
once and reset between the draws (application.kept_master), so that a trial's K runs cost K runs and not K
loads. Never raises: a failed draw is recorded with its message and ends the evaluation (a trial's value
is NaN then anyway), or with keep_going the next draw runs (the held-out comparison counts it)."""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field

from armcosim.master.scenario import Scenario, ScenarioError
from armcosim.tuning.objective import DrawScore, draw_score, quantile
from armcosim.tuning.space import Objective


@dataclass
class Evaluation:
    scores: list[DrawScore] = field(default_factory=list)     # the draws that ran, in order
    failures: list[str] = field(default_factory=list)         # each failed draw's message

    @property
    def error(self) -> str:
        """The first failed draw's message; empty: every draw ran."""
        return self.failures[0] if self.failures else ""

    def value(self, objective: Objective) -> float:
        """The trial's value: the objective's quantile of the draws' costs (NaN after a failure)."""
        return quantile([score.cost for score in self.scores], objective.quantile) if not self.error else float("nan")


def evaluate(base: Scenario, fmus, overrides: dict[str, float], draws: list[dict[str, float]], joints, efforts,
             objective: Objective, first_sample: int = 0, keep_going: bool = False) -> Evaluation:
    """Run `base` with the gains' values on each draw; the score of each (fmus: sweeps.runner.FmuFiles)."""
    from armcosim.application.checked_run import PreparedRun
    from armcosim.master.cosimulation import CoSimulationError

    logging.getLogger("armcosim.fmu").disabled = True      # the FMU's message is recorded in the evaluation
    evaluation = Evaluation()
    prepared = PreparedRun(base, fmus.localise if fmus is not None else None)
    for index, draw in enumerate(draws):
        where = f"draw {first_sample + index}"
        try:
            result = prepared.run({**overrides, **draw})
            times = result.times
            errors = [result.column(j.reference) - result.column(j.measured) for j in joints]
            torques = [result.column(j.torque) for j in joints]
            score = draw_score(times, errors, torques, list(efforts), objective)
        except (ScenarioError, CoSimulationError) as error:
            failure = f"{where}: {error}"
        except Exception as error:  # noqa: BLE001 - a failed trial is recorded and the tune goes on
            failure = f"{where}: {type(error).__name__}: {error}"
        else:
            if math.isfinite(score.cost):
                evaluation.scores.append(score)
                continue
            failure = f"{where}: the cost is {score.cost!r} (a diverged run)"
        evaluation.failures.append(failure)
        if not keep_going:
            break
    return evaluation
