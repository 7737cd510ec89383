"""The tune's trials on Dask: optuna asks for gains, each trial's K runs go to one worker as one task
(one master, FMUs loaded once: tuning.evaluation), and the value is told back as it finishes. As many
trials run at once as the cluster has workers (the sweep runner's cluster: sweeps.runner.dask_client).

Only this process talks to the storage: the study is asked and told in memory and written through
(tuning.stored_study) once a round's trials are submitted. The finished trials are taken as they
finish (sweeps.completions, as a sweep's batches), without a waiting coroutine per poll. A trial
whose value is NaN (a draw failed or diverged) is told as failed with the reason and the tune goes
on. A stop signal (or KeyboardInterrupt) cancels the trials running: they are told as failed,
marked interrupted, and queued again (optuna's enqueue), so
that a rerun on the same storage evaluates them first; every finished trial is kept.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass

from armcosim.sweeps.runner import FmuFiles, SweepInterrupted
from armcosim.tuning.evaluation import Evaluation, evaluate
from armcosim.tuning.problem import TuneProblem
from armcosim.tuning.stored_study import StoredStudy
from armcosim.sweeps.worker_loss import SharedInputs

POLL_SECONDS = 0.25
INTERRUPTED = "interrupted"          # user attribute of a trial cut short by a stop signal


@dataclass
class TrialsDone:
    finished: int                    # trials complete or failed in the study (interrupted ones left out)
    added: int                       # of which this call ran


def counted(study) -> int:
    """Trials that count towards --trials: complete, or failed other than by an interruption."""
    from optuna.trial import TrialState

    return sum(1 for t in study.get_trials(deepcopy=False)
               if t.state == TrialState.COMPLETE or (t.state == TrialState.FAIL and not t.user_attrs.get(INTERRUPTED)))


def run_trials(client, problem: TuneProblem, stored: StoredStudy, trials: int,
               show_progress: bool | None = None, inputs: SharedInputs | None = None) -> TrialsDone:
    """Run trials until the study has `trials` counted ones; each round's asks and tells go into the
    storage once the round's trials are submitted (tuning.stored_study). Raises SweepInterrupted on
    a stop signal, with every trial written. inputs: the problem's shared_inputs (made here if None)."""
    from optuna.trial import TrialState

    from armcosim.master.interrupt import requested
    from armcosim.sweeps.completions import Completions
    from armcosim.tuning.study import distributions
    from tqdm import tqdm

    study = stored.study
    inputs = inputs or shared_inputs(client, problem)
    space = distributions(problem)
    draws = problem.draws.search(problem.samples)
    objective = problem.space.objective
    workers = max(1, len(client.scheduler_info().get("workers", {})))
    already = counted(study)
    if already == 0 and not study.get_trials(deepcopy=False, states=(TrialState.WAITING,)):
        defaults = {name: value for name, value in problem.defaults.items()
                    if space[name].low <= value <= space[name].high}
        if len(defaults) == len(space):          # the scenario's own gains first: the tune starts from them
            stored.enqueue(defaults, {"defaults": True})
    completions = Completions()              # the trials as they finish (sweeps.completions)
    pending: dict = {}
    added, changed = 0, True
    bar = tqdm(total=trials, initial=min(already, trials), unit="trial", disable=not (
        sys.stderr.isatty() if show_progress is None else show_progress), file=sys.stderr)
    try:
        while already + added + len(pending) < trials or pending:
            stop = requested()
            if stop is not None:
                raise SweepInterrupted(stop)
            while len(pending) < workers and already + added + len(pending) < trials:
                trial = study.ask(space)
                shared_base, shared_fmus = inputs.current()
                future = client.submit(evaluate, shared_base, shared_fmus, problem.overrides(trial.params), draws,
                                       problem.joints, problem.efforts, objective, pure=False)
                pending[completions.watch(future)] = trial
                changed = True
            if changed:                  # the trials just asked, and those told before, while the workers run
                stored.write()
                changed = False
            for future in completions.take(POLL_SECONDS):      # in the order they finished
                if future not in pending:
                    continue
                if future.status not in ("finished", "error", "cancelled"):   # "lost": Dask computes it again
                    completions.watch(future)
                    continue
                changed = True
                trial = pending.pop(future)
                evaluation = _evaluation(future)
                _tell(study, trial, evaluation, objective)
                added += 1
                bar.update(1)
                best = _best(study)
                bar.set_postfix_str(f"best {best:.4g}" if best is not None else "no trial succeeded yet")
    except (SweepInterrupted, KeyboardInterrupt) as stop:
        for future, trial in pending.items():
            future.cancel()
            trial.set_user_attr(INTERRUPTED, True)
            study.tell(trial, state=TrialState.FAIL)
            stored.enqueue(trial.params, {"resumed": trial.number})
        stored.write()
        bar.close()
        if isinstance(stop, KeyboardInterrupt):
            import signal

            raise SweepInterrupted(signal.SIGINT) from None
        raise
    stored.write()
    bar.close()
    return TrialsDone(already + added, added)


def _evaluation(future) -> Evaluation:
    try:
        return future.result()
    except Exception as error:  # noqa: BLE001 - a worker lost or failed: the trial fails, the tune goes on
        return Evaluation(failures=[f"the worker running it failed: {type(error).__name__}: {error}"])


def _tell(study, trial, evaluation: Evaluation, objective) -> None:
    import math

    from optuna.trial import TrialState

    value = evaluation.value(objective)
    trial.set_user_attr("draws_run", len(evaluation.scores))
    if evaluation.scores:
        costs = [score.cost for score in evaluation.scores]
        trial.set_user_attr("worst_rmse_p90", _p(evaluation, objective))
        trial.set_user_attr("cost_max", max(costs))
    if math.isnan(value):
        trial.set_user_attr("error", evaluation.error or "the objective is NaN")
        study.tell(trial, state=TrialState.FAIL)
    else:
        study.tell(trial, value)


def _p(evaluation: Evaluation, objective) -> float:
    from armcosim.tuning.objective import quantile

    return quantile([score.worst_rmse for score in evaluation.scores], objective.quantile)


def _best(study) -> float | None:
    try:
        return study.best_value
    except ValueError:               # no complete trial yet
        return None


def shared_inputs(client, problem: TuneProblem) -> SharedInputs:
    """The scenario the trials run and its FMU files (read and hashed here, once), scattered to the
    workers once for the whole tune: the trials and the held-out comparison (each worker prepares the
    scenario once: application.prepared_base)."""
    base = problem.run_scenario
    return SharedInputs(client, base, FmuFiles.of(base))


def evaluate_on(client, problem: TuneProblem, params: dict[str, float], draws: list[dict[str, float]],
                first_sample: int, inputs: SharedInputs | None = None) -> Evaluation:
    """Gains on a list of draws, split over the workers (in order); the draws' scores in draw order.
    inputs: the problem's shared_inputs (made here if None). Raises SweepInterrupted on a stop signal."""
    shared_base, fmus = (inputs or shared_inputs(client, problem)).current()
    workers = max(1, len(client.scheduler_info().get("workers", {})))
    size = max(1, -(-len(draws) // workers))
    futures = [client.submit(evaluate, shared_base, fmus, problem.overrides(params), draws[i:i + size],
                             problem.joints, problem.efforts, problem.space.objective, first_sample + i, True,
                             pure=False)
               for i in range(0, len(draws), size)]
    from distributed import wait

    from armcosim.master.interrupt import requested

    while True:                                   # a stop signal is looked at while the draws run
        if requested() is not None:
            for future in futures:
                future.cancel()
            raise SweepInterrupted(requested())
        try:
            wait(futures, timeout=POLL_SECONDS)
            break
        except TimeoutError:
            continue
    joined = Evaluation()
    for future in futures:
        part = _evaluation(future)
        joined.scores += part.scores
        joined.failures += part.failures
    return joined
