"""One Master per process whose FMUs stay loaded from one run to the next (a sweep worker, the API's
warm child process).

Loading a run's FMUs (reading the model descriptions, extracting, dlopen, instantiating: about a
third of a 5 s run on the Python FMUs) is paid once per process: the next run over the same FMU
files resets the instances (fmi2Reset) and sets its own parameters, which gives results
bit-identical to a fresh Master (tests/test_sweep.py). A failed run frees the instances, and the
next loads them. FMU files are the same when their paths, sizes and modification times are: an
FMU rebuilt in place is loaded again.

master_for_pickled() takes a scenario as the bytes of its pickle (the API's warm child): the same
bytes as the kept Master's last scenario need neither unpickling nor its checks again.
"""
from __future__ import annotations

import pickle
from pathlib import Path

from armcosim.master.cosimulation import Master
from armcosim.master.scenario import Scenario

_KEPT: list[tuple[dict, Master]] = []      # [(the FMU files' signature, the Master)]
_PICKLED: list[tuple[bytes, Scenario]] = []  # [(a pickle, its scenario)] last set into the kept Master that way


def _signature(scenario: Scenario) -> dict[str, tuple[Path, int, int]]:
    signature = {}
    for name, spec in scenario.instances.items():
        stat = spec.fmu.stat()
        signature[name] = (spec.fmu, stat.st_size, stat.st_mtime_ns)
    return signature


def loaded_master(scenario: Scenario) -> Master:
    """A Master for `scenario`, the process's kept one when its FMU files are the same (ScenarioError
    for a scenario the FMUs refuse, as the constructor raises it)."""
    signature = _signature(scenario)
    if _KEPT:
        kept_signature, master = _KEPT[0]
        if kept_signature == signature:
            master.reuse_for(scenario)
            return master
        master.close()
        _KEPT.clear()
    master = Master(scenario, keep_loaded=True)
    _KEPT.append((signature, master))
    return master


def kept(master: Master) -> bool:
    """Whether `master` is the process's kept one (loaded_master has not replaced it since)."""
    return bool(_KEPT) and _KEPT[0][1] is master


def master_for_pickled(pickled: bytes) -> Master:
    """loaded_master of the scenario pickled in `pickled`; the kept Master as it stands when it was last
    set for these very bytes by this function (and has run nothing else since: its scenario is the
    same object) and its FMU files are unchanged."""
    if _PICKLED and _KEPT and _PICKLED[0][0] == pickled:
        signature, master = _KEPT[0]
        if master.scenario is _PICKLED[0][1] and _signature(master.scenario) == signature:
            return master
    _PICKLED.clear()
    master = loaded_master(pickle.loads(pickled))
    _PICKLED.append((pickled, master.scenario))
    return master
