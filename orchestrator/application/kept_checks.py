"""The Python API's checks of a call, kept for the next call with the same arguments while the files
they were made of stay as they were.

armcosim.run checks every call in the caller's process before it runs: RunOptions.check() (the
scenario file and its bases read, the overrides set, the FMUs built if stale, their archives
checked) and a Master of the checked scenario (every name, type and range against the model
descriptions): 5 to 15 ms for the paper, most of what a native 10 s run itself takes. A loop of calls
with the same arguments makes the same checked scenario every time, so it is kept, keyed by the
arguments (the options, each value with its type and exact bits; the working directory; the
environment variables that choose the default FMU folder), for as long as what it was made of is
unchanged: the scenario as given (a name of a shipped scenario stays one only while no file of that
name appears), the scenario file and its bases and their folders (where a new file could take a
base's name), and the FMU files, each the same inode, size, modification and change time. A check
during which one of them changed (one changed less than STILL_NS before it started: a file system's
clock ticks coarsely) is not kept. armcosim's own sources, whose digests tell build=True whether an
FMU is stale, are taken as those of the running process: restart it after editing armcosim itself.

What is kept is the checked run and its scenario pickled once: the warm child takes those bytes as
they are (application.child_run), and each RunResult unpickles a scenario of its own only when it
is asked for one, so that no caller can change the kept one.
"""
from __future__ import annotations

import dataclasses
import os
import pickle
import struct
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from armcosim.application.checked_run import CheckedRun
from armcosim.application.run_options import RunOptions
from armcosim.locations import DEFAULT_SCENARIO
from armcosim.master.scenario import Override, Scenario, ScenarioError

if TYPE_CHECKING:
    from armcosim.master.cosimulation import Master

#: A file changed this recently before a check began may have changed during it unseen (coarse clocks).
STILL_NS = 1_000_000_000
#: The most checked calls kept (the least recently used goes first).
KEPT_CALLS = 16
_ENVIRONMENT = ("XDG_CACHE_HOME", "HOME", "LOCALAPPDATA")   # locations.user_fmu_cache
_OPTIONS = tuple(field.name for field in dataclasses.fields(RunOptions) if field.name != "overrides")

Signature = tuple[tuple[int, int, int, int, int] | None, ...]


@dataclass(frozen=True)
class KeptCheck:
    checked: CheckedRun                 # its scenario is the kept one: hand out `pickled` instead
    pickled: bytes                      # checked.scenario, pickled (b"" for a base, never handed out)
    watched: tuple[Path, ...] = ()
    signature: Signature = ()
    master: Master | None = None        # a base's: its checks against the FMUs, made once


_KEPT: dict[tuple, KeptCheck] = {}
_BASES: dict[tuple, KeptCheck] = {}      # the same, of the options without their values (see checked_call)
_LOCK = threading.Lock()


def checked_call(options: RunOptions) -> KeptCheck:
    """The options checked (RunOptions.check, then a Master of the scenario: ScenarioError as they
    raise it), from the kept check of the same arguments when its files are unchanged.

    A call that differs from a kept one only in its values (set=, stop, step, algorithm, record,
    output_interval) takes the kept check of its scenario without them (a scenario file's: not
    --native's) and sets and checks its values over it, as RunOptions.check() does after it has read
    the files: the same copy with the values set and Scenario.check(); against the FMUs, the base's
    Master checks the values set on instances (_check_against_fmus); the build check and the
    archives' are the base's (values name no FMU file)."""
    from armcosim.master.cosimulation import Master

    key = _key(options)
    kept = _unchanged(_KEPT, key)
    if kept is not None:
        return kept
    bare = dataclasses.replace(options, overrides=(), stop=None, step=None, algorithm=None, record=None,
                               output_interval=None)
    bare_key = _key(bare) if bare != options and not options.native else None
    base = _unchanged(_BASES, bare_key) if bare_key is not None else None
    if base is not None:
        overrides = options.all_overrides()
        scenario = base.checked.scenario.with_values(overrides)      # a copy: the base stays as it is
        scenario.check()
        checked = CheckedRun(scenario, base.checked.folder_name, overrides, base.checked.inputs)
        _check_against_fmus(scenario, overrides, base.master)
        kept = KeptCheck(checked, pickle.dumps(scenario, protocol=pickle.HIGHEST_PROTOCOL), base.watched,
                         base.signature)
        _keep(_KEPT, key, kept)
        return kept
    started = time.time_ns()
    checked = options.check()
    Master(checked.scenario)                # every check against the FMUs
    kept = KeptCheck(checked, pickle.dumps(checked.scenario, protocol=pickle.HIGHEST_PROTOCOL))
    if checked.inputs is None:
        return kept
    fmus = {spec.fmu for spec in checked.scenario.instances.values()}
    scenario_files = [path for path in checked.inputs if path not in fmus]
    watched = tuple(dict.fromkeys([Path(options.scenario or DEFAULT_SCENARIO), *checked.inputs,
                                   *(path.parent for path in scenario_files)]))
    signature = _signature(watched)
    if any(stat is not None and max(stat[3], stat[4]) >= started - STILL_NS for stat in signature):
        return kept                         # changed while it was checked, or too recently to tell
    kept = dataclasses.replace(kept, watched=watched, signature=signature)
    _keep(_KEPT, key, kept)
    if bare_key is not None:                # the base of the next call with other values
        try:
            bare_checked = bare.check()
        except ScenarioError:               # a file's own value that these options' values replace
            return kept
        try:
            master = Master(bare_checked.scenario)
        except ScenarioError:               # the same: each call's Master is then made whole
            master = None
        if bare_checked.inputs == checked.inputs and _signature(watched) == signature:
            _keep(_BASES, bare_key, KeptCheck(bare_checked, b"", watched, signature, master))
    return kept


#: The simulation keys that change nothing a Master checks against the FMUs (Scenario.check checks them).
_TIMES = ("start_time", "stop_time", "step_size", "algorithm", "output_interval")


def _check_against_fmus(scenario: Scenario, overrides: tuple[Override, ...], base: Master | None) -> None:
    """What Master(scenario) checks, ScenarioError as it raises it: with the base's Master (the same
    scenario but for these values), the values set on instances alone, in the order the whole check
    meets them; a Master of its own when the values reach anything else it checks (record, order)."""
    from armcosim.master.cosimulation import Master

    heads = [override.key.split(".", 1) for override in overrides]
    if base is None or any(head == "simulation" and name not in _TIMES for head, name in heads):
        Master(scenario)
        return
    named: dict[str, set[str]] = {}
    for head, name in heads:
        if head != "simulation":
            named.setdefault(head, set()).add(name)
    changed = {instance: [name for name in scenario.instances[instance].parameters if name in names]
               for instance, names in named.items()}
    with _LOCK:                             # the base's Master takes each call's scenario in turn
        base.reuse_for(scenario, changed)


def _unchanged(kept_calls: dict[tuple, KeptCheck], key: tuple) -> KeptCheck | None:
    with _LOCK:
        kept = kept_calls.pop(key, None)
    if kept is None or _signature(kept.watched) != kept.signature:
        return None
    _keep(kept_calls, key, kept)            # the most recently used last
    return kept


def _keep(kept_calls: dict[tuple, KeptCheck], key: tuple, kept: KeptCheck) -> None:
    with _LOCK:
        kept_calls[key] = kept
        while len(kept_calls) > KEPT_CALLS:
            del kept_calls[next(iter(kept_calls))]


def forget() -> None:
    """Drop every kept check (the next call of any arguments checks again)."""
    with _LOCK:
        _KEPT.clear()
        _BASES.clear()


def _key(options: RunOptions) -> tuple:
    typed = tuple((override.key, _exact(override.value), override.text) for override in options.overrides)
    return (tuple(getattr(options, name) for name in _OPTIONS), typed, os.getcwd(),
            tuple(os.environ.get(name) for name in _ENVIRONMENT))


def _exact(value: object) -> object:
    """A value as a key that tells apart what == does not: 1, 1.0 and True; 0.0 and -0.0; NaNs by their bits."""
    if isinstance(value, float):
        return float, struct.pack("<d", value)
    if isinstance(value, list):
        return list, tuple(_exact(item) for item in value)
    return type(value), value


def _signature(paths: tuple[Path, ...]) -> Signature:
    """Per path (inode, device, size, modification and change time in ns), None where there is none."""
    signature = []
    for path in paths:
        try:
            stat = os.stat(path)
        except (OSError, ValueError):
            signature.append(None)
            continue
        signature.append((stat.st_ino, stat.st_dev, stat.st_size, stat.st_mtime_ns, stat.st_ctime_ns))
    return tuple(signature)
