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

import dataclasses
import pickle
import struct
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
    """loaded_master of the scenario pickled in `pickled`, checked by whoever pickled it; the kept
    Master as it stands when it was last set for these very bytes by this function (and has run
    nothing else since: its scenario is the same object), and set by the new values alone
    (Master.reuse_for with `changed`) when the scenario differs from its last one in parameter
    values only; its FMU files unchanged either way."""
    if _PICKLED and _KEPT and _KEPT[0][1].scenario is _PICKLED[0][1] and _files_unchanged():
        master = _KEPT[0][1]
        if _PICKLED[0][0] == pickled:
            return master
        scenario = pickle.loads(pickled)
        changed = _changed_parameters(master.scenario, scenario)
        if changed is not None:
            master.reuse_for(scenario, changed)
            _PICKLED[:] = [(pickled, master.scenario)]
            return master
    else:
        scenario = pickle.loads(pickled)
    _PICKLED.clear()
    master = loaded_master(scenario)
    _PICKLED.append((pickled, master.scenario))
    return master


def _files_unchanged() -> bool:
    """Whether the kept Master's FMU files are still there as it loaded them."""
    try:
        return _signature(_KEPT[0][1].scenario) == _KEPT[0][0]
    except OSError:
        return False


def _changed_parameters(old: Scenario, new: Scenario) -> dict[str, list[str]] | None:
    """Per instance the parameters whose values `new` sets otherwise than (or besides) `old`, when
    that is all that differs (the same instances in the same order, FMU files and steps, every other
    field the same to the bit); else None."""
    if [field.name for field in dataclasses.fields(old) if field.name != "instances" and
            not _same(getattr(old, field.name), getattr(new, field.name))] or list(old.instances) != list(new.instances):
        return None
    changed = {}
    for name, spec in new.instances.items():
        before = old.instances[name]
        if spec.fmu != before.fmu or not _same(spec.step, before.step) or not set(before.parameters) <= set(spec.parameters):
            return None
        names = [key for key, value in spec.parameters.items()
                 if key not in before.parameters or not _same(value, before.parameters[key])]
        if names:
            changed[name] = names
    return changed


def _same(a: object, b: object) -> bool:
    """a equals b as the FMUs would be given it: of the same type, floats to the bit (0.0 is not -0.0)."""
    if type(a) is not type(b):
        return False
    if isinstance(a, float):
        return struct.pack("<d", a) == struct.pack("<d", b)
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(map(_same, a, b))
    if isinstance(a, dict):
        return list(a) == list(b) and all(_same(a[key], b[key]) for key in a)
    return a == b
