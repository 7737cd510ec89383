"""One Master per process whose FMUs stay loaded from one run to the next (a sweep worker, the API's
warm child process).

Loading a run's FMUs (reading the model descriptions, extracting, dlopen, instantiating: about a
third of a 5 s run on the Python FMUs) is paid once per process: the next run over the same FMU
files resets the instances (fmi2Reset) and sets its own parameters, which gives results
bit-identical to a fresh Master (tests/test_sweep.py). A failed run frees the instances, and the
next loads them. FMU files are the same when their paths, sizes and modification times are: an
FMU rebuilt in place is loaded again.
"""
from __future__ import annotations

from pathlib import Path

from armcosim.master.cosimulation import Master
from armcosim.master.scenario import Scenario

_KEPT: list[tuple[dict, Master]] = []      # [(the FMU files' signature, the Master)]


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
