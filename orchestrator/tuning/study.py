"""The tune's optuna study: its storage (any optuna storage URL; sqlite:///DIR/tune.db by default), the
check that a storage being resumed was made for the same problem, and the samplers.

A study remembers, as user attributes, the fingerprint of its problem (problem.TuneProblem.fingerprint:
the robot and scenario, the space, the objective, the draws); a storage holding a study of that name
made for another problem is refused, naming what differs, and is left as it is.
"""
from __future__ import annotations

import logging
from pathlib import Path
from typing import TYPE_CHECKING

from armcosim.tuning.space import TuneError

if TYPE_CHECKING:       # annotations only: `armcosim run` builds the tune parser (SAMPLERS) without the problem's imports
    from armcosim.tuning.problem import TuneProblem
    from armcosim.tuning.stored_study import StoredStudy

STUDY_NAME = "armcosim-tune"
STORAGE_FILE = "tune.db"
SAMPLERS = ("cmaes", "tpe")
#: How long a SQLite storage waits for another process's lock before it is refused (s).
SQLITE_TIMEOUT = 5


def default_storage(out_dir: Path) -> str:
    return f"sqlite:///{(Path(out_dir) / STORAGE_FILE).resolve()}"


def distributions(problem: TuneProblem) -> dict:
    """trial name -> optuna FloatDistribution of its range."""
    import optuna

    ranges = problem.space.ranges(len(problem.joints))
    return {name: optuna.distributions.FloatDistribution(gain.low, gain.high, log=gain.log)
            for name, gain in ranges.items()}


def make_sampler(name: str, seed: int):
    import optuna

    if name == "cmaes":
        # restart_strategy none, the default; independent sampling (random) for the first trial only
        return optuna.samplers.CmaEsSampler(seed=seed, warn_independent_sampling=False)
    if name == "tpe":
        return optuna.samplers.TPESampler(seed=seed, multivariate=True)
    raise TuneError(f"--sampler {name!r}: choose one of {', '.join(SAMPLERS)}")


def open_study(problem: TuneProblem, storage: str, sampler: str, seed: int) -> StoredStudy:
    """The study in `storage`, created or resumed (TuneError for a storage that cannot be opened, is
    locked, or holds the study of another problem), asked and told in memory and written through to
    the storage (tuning.stored_study)."""
    from armcosim.tuning.stored_study import StoredStudy

    import optuna
    from sqlalchemy.exc import OperationalError, ArgumentError

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    logging.getLogger("optuna").setLevel(logging.WARNING)
    try:
        engine = {"connect_args": {"timeout": SQLITE_TIMEOUT}} if storage.startswith("sqlite") else {}
        rdb = optuna.storages.RDBStorage(storage, engine_kwargs=engine)
        study = optuna.create_study(study_name=STUDY_NAME, storage=rdb, sampler=make_sampler(sampler, seed),
                                    direction="minimize", load_if_exists=True)
        fingerprint = problem.fingerprint()
        found = study.user_attrs
        if "fingerprint" not in found:
            if study.trials:
                raise TuneError(f"--storage {storage}: its study {STUDY_NAME!r} was not made by armcosim tune; "
                                "choose another storage")
            study.set_user_attr("fingerprint", fingerprint)
            study.set_user_attr("source", problem.source)
            study.set_user_attr("sampler", sampler)
        else:
            differing = [part for part in fingerprint if found["fingerprint"].get(part) != fingerprint[part]]
            if differing:
                raise TuneError(f"--storage {storage}: its study was made for another tune ({found.get('source')!r}; "
                                f"differs in: {', '.join(differing)}); resume it with the same robot, space, "
                                "--samples and objective, or choose a new --storage or --out")
    except OperationalError as error:
        reason = str(error.orig) if getattr(error, "orig", None) is not None else str(error)
        hint = " (another tune is using it)" if "locked" in reason else ""
        raise TuneError(f"--storage {storage}: cannot be used: {reason}{hint}") from None
    except (ArgumentError, ValueError, ImportError) as error:
        if isinstance(error, TuneError):
            raise
        raise TuneError(f"--storage {storage}: not a storage optuna can open ({error})") from None
    return StoredStudy(study, rdb, rdb.get_study_id_from_name(STUDY_NAME))
