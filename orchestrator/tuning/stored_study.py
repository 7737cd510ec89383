"""The tune's study asked and told in memory, each trial written through to its storage.

optuna's RDB storage commits each parameter of an asked trial on its own and reads the study's
trials back at every ask: on SQLite (a commit is an fsync) about 110 ms of CPU and 0.4 s of wall
time per trial in the submitting process, during which the worker whose trial ended waits for its
next one. So the sampler asks and is told on an in-memory copy of the study (optuna's
InMemoryStorage holding the stored trials in their order: the sampler sees the same trials, and
CMA-ES and TPE draw the same gains, bit for bit), and `write()` brings the storage up to it: a new
trial in one write (running, with its gains and the sampler's state), a told one's outcome and
attributes, once the next trial is on its way to the worker. The storage holds what it held before:
a trial is there, running, while it runs (a tune killed outright leaves it so), and told as soon as
the next one is asked; optuna-dashboard shows it live.

The storage's trial numbers are the memory's: a trial is written where the memory numbered it, and
a storage that numbers it otherwise (another process adding trials to the same study) stops the tune
(StorageDiverged) rather than recording trials under the wrong numbers.
"""
from __future__ import annotations

import copy


class StorageDiverged(RuntimeError):
    """The storage's study gained trials this tune did not write (another process writes it)."""


class StoredStudy:
    """`study`: the in-memory optuna Study to ask, tell and read; write() puts what changed into the
    storage's study (an optuna RDBStorage and its study id)."""

    def __init__(self, stored, storage, study_id: int) -> None:
        import optuna

        self.storage, self.study_id = storage, study_id
        memory = optuna.storages.InMemoryStorage()
        memory_id = memory.create_new_study(stored.directions, stored.study_name)
        for key, value in stored.user_attrs.items():
            memory.set_study_user_attr(memory_id, key, value)
        trials = stored.get_trials(deepcopy=False)
        for trial in trials:
            memory.create_new_trial(memory_id, template_trial=trial)
        self._count = len(trials)                 # trials in the storage
        # trial number -> the storage's copy, of the trials not finished there (a finished one never changes)
        self._open = {trial.number: copy.deepcopy(trial) for trial in trials if not trial.state.is_finished()}
        self._ids: dict[int, int] = {}            # trial number -> the storage's trial id
        self.study = optuna.load_study(study_name=stored.study_name, storage=memory, sampler=stored.sampler)

    def enqueue(self, params: dict[str, float], user_attrs: dict) -> None:
        """A trial of these gains first in line (optuna's enqueue_trial), in the storage at the next write()."""
        self.study.enqueue_trial(params, user_attrs=user_attrs)

    def write(self) -> None:
        """What changed in memory since the last write, into the storage: the trials it holds unfinished
        brought up to date, then the new ones in number order."""
        trials = self.study.get_trials(deepcopy=False)
        for number in sorted(self._open):
            if _differs(self._open[number], trials[number]):
                self._update(self._open[number], trials[number])
        for trial in trials[self._count:]:
            self._create(trial)

    def _create(self, trial) -> None:
        trial_id = self.storage.create_new_trial(self.study_id, template_trial=trial)
        number = self.storage.get_trial_number_from_id(trial_id)
        if number != trial.number:
            raise StorageDiverged(f"the storage numbered trial {trial.number} as {number}: another process adds "
                                  "trials to this study; give each tune its own --storage")
        self._ids[trial.number] = trial_id
        self._count += 1
        self._written(trial)

    def _update(self, written, trial) -> None:
        from optuna.trial import TrialState

        trial_id = self._ids.get(trial.number)
        if trial_id is None:
            trial_id = self._ids[trial.number] = self.storage.get_trial_id_from_study_id_trial_number(
                self.study_id, trial.number)
        if written.state == TrialState.WAITING and trial.state != TrialState.WAITING:
            # a queued trial this tune took: running (refused when another process took it first)
            if not self.storage.set_trial_state_values(trial_id, TrialState.RUNNING):
                raise StorageDiverged(f"trial {trial.number}, queued in the storage, was taken by another process; "
                                      "give each tune its own --storage")
        for name, value in trial.params.items():
            if name not in written.params:
                distribution = trial.distributions[name]
                self.storage.set_trial_param(trial_id, name, distribution.to_internal_repr(value), distribution)
        for key, value in trial.system_attrs.items():
            if key not in written.system_attrs or written.system_attrs[key] != value:
                self.storage.set_trial_system_attr(trial_id, key, value)
        for key, value in trial.user_attrs.items():
            if key not in written.user_attrs or written.user_attrs[key] != value:
                self.storage.set_trial_user_attr(trial_id, key, value)
        if trial.state.is_finished():
            self.storage.set_trial_state_values(trial_id, trial.state, trial.values)
        self._written(trial)

    def _written(self, trial) -> None:
        if trial.state.is_finished():
            self._open.pop(trial.number, None)
        else:
            self._open[trial.number] = copy.deepcopy(trial)


def _differs(written, trial) -> bool:
    return (written.state != trial.state or written.values != trial.values or written.params != trial.params
            or written.user_attrs != trial.user_attrs or written.system_attrs != trial.system_attrs)
