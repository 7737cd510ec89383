"""The tune's study in memory, written through to its optuna storage (armcosim.tuning.stored_study).

No FMUs: the objective is a function of the gains. What is checked is what the tune relies on: the
sampler asks the same gains as on the storage itself (CMA-ES across a generation, TPE), the storage
holds every trial as the memory does after each write (a running trial as running, as a tune killed
outright leaves it), a queued trial taken by the tune is running there with its gains, a reopened
storage resumes the same study, and a storage that another process adds trials to is refused.
"""
from __future__ import annotations

import math

import optuna
import pytest

from armcosim.tuning.stored_study import StorageDiverged, StoredStudy

SPACE = {f"gain{i}": optuna.distributions.FloatDistribution(0.1, 10.0, log=True) for i in range(3)}


def _objective(params: dict[str, float]) -> float:
    return sum((math.log(value) - 0.3 * i) ** 2 for i, value in enumerate(params.values()))


def _storage(tmp_path, name: str):
    return optuna.storages.RDBStorage(f"sqlite:///{tmp_path / name}")


def _sampler(kind: str):
    if kind == "cmaes":
        return optuna.samplers.CmaEsSampler(seed=3, warn_independent_sampling=False)
    return optuna.samplers.TPESampler(seed=3, multivariate=True, n_startup_trials=5)


def _stored(storage, kind: str) -> StoredStudy:
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(study_name="s", storage=storage, sampler=_sampler(kind), load_if_exists=True)
    return StoredStudy(study, storage, storage.get_study_id_from_name("s"))


def _same(a, b) -> bool:
    return ((a.number, a.state, a.values, a.params, a.distributions, a.user_attrs, a.system_attrs)
            == (b.number, b.state, b.values, b.params, b.distributions, b.user_attrs, b.system_attrs))


@pytest.mark.parametrize("kind", ["cmaes", "tpe"])
def test_the_sampler_asks_the_same_gains_as_on_the_storage_itself(tmp_path, kind):
    # 10 trials: after the queued one, CMA-ES's first generation for 3 gains is 7 trials, so the last
    # two are asked from an optimizer told the first generation; TPE leaves its random start after 5
    plain = optuna.create_study(study_name="s", storage=_storage(tmp_path, "plain.db"), sampler=_sampler(kind))
    storage = _storage(tmp_path, "stored.db")
    stored = _stored(storage, kind)
    plain.enqueue_trial({name: 1.0 for name in SPACE})
    stored.enqueue({name: 1.0 for name in SPACE}, {"defaults": True})
    for _ in range(10):
        a, b = plain.ask(SPACE), stored.study.ask(SPACE)
        stored.write()
        assert a.params == b.params                        # the same floats, to the bit
        plain.tell(a, _objective(a.params))
        b.set_user_attr("draws_run", 2)
        stored.study.tell(b, _objective(b.params))
    stored.write()
    written = optuna.load_study(study_name="s", storage=f"sqlite:///{tmp_path / 'stored.db'}").trials
    assert len(written) == 10 and all(_same(a, b) for a, b in zip(written, stored.study.trials))
    assert [t.params for t in written] == [t.params for t in plain.trials]
    assert [t.values for t in written] == [t.values for t in plain.trials]
    assert written[0].user_attrs == {"defaults": True, "draws_run": 2}
    if kind == "cmaes":                          # the second generation was asked: the optimizer was told
        assert written[-1].system_attrs["cma:generation"] == 1


def test_the_storage_holds_a_running_trial_and_a_taken_queued_one_and_resumes(tmp_path):
    storage = _storage(tmp_path, "tune.db")
    stored = _stored(storage, "cmaes")
    first = stored.study.ask(SPACE)
    stored.write()
    seen = optuna.load_study(study_name="s", storage=f"sqlite:///{tmp_path / 'tune.db'}").trials
    # a tune killed now leaves the trial running in the storage, with its gains
    assert [t.state for t in seen] == [optuna.trial.TrialState.RUNNING] and seen[0].params == first.params
    first.set_user_attr("interrupted", True)
    stored.study.tell(first, state=optuna.trial.TrialState.FAIL)
    stored.enqueue(first.params, {"resumed": first.number})         # as a stop signal leaves it
    stored.write()
    again = _stored(storage, "cmaes")                                # the rerun on the same storage
    assert all(_same(a, b) for a, b in zip(again.study.trials, stored.study.trials))
    assert again.study.trials[1].state == optuna.trial.TrialState.WAITING
    taken = again.study.ask(SPACE)                                   # the queued gains first
    again.write()
    assert taken.number == 1 and taken.params == first.params
    row = optuna.load_study(study_name="s", storage=f"sqlite:///{tmp_path / 'tune.db'}").trials[1]
    assert row.state == optuna.trial.TrialState.RUNNING and row.params == first.params
    again.study.tell(taken, 0.5)
    again.write()
    row = optuna.load_study(study_name="s", storage=f"sqlite:///{tmp_path / 'tune.db'}").trials[1]
    assert row.state == optuna.trial.TrialState.COMPLETE and row.value == 0.5 and row.user_attrs == {"resumed": 0}


def test_a_storage_another_process_adds_trials_to_is_refused(tmp_path):
    storage = _storage(tmp_path, "tune.db")
    stored = _stored(storage, "tpe")
    stored.study.ask(SPACE)
    other = optuna.load_study(study_name="s", storage=f"sqlite:///{tmp_path / 'tune.db'}")
    other.ask(SPACE)                             # trial 0 of the storage is now the other process's
    with pytest.raises(StorageDiverged, match="another process adds trials to this study"):
        stored.write()
