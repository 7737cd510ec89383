"""The step loop of a run whose exchanged values are all floats of 64 bits, in C (step_loop.c beside this file).

The Python loop of Master._run costs about 6 us per step in ctypes calls and bytecode, where the
native FMUs' own work is under 1 us (docs/performance.md): a sweep of the native FMUs spends most of
its time there. This loop makes the same FMI calls in the same order with the same values and the
same time t_k = t_0 + k h, so its results are bit for bit those of the Python loop
(tests/test_c_step_loop.py). It takes FMI 2.0 FMUs (fmi2GetReal, fmi2SetReal, fmi2DoStep) and FMI 3.0
FMUs (fmi3GetFloat64, fmi3SetFloat64 of scalars and arrays, fmi3DoStep), native or Python (pythonfmu
and pythonfmu3 take the GIL in each call), alone or mixed in one plan; a plan with a value of
another type (an Int32, a Boolean, a String, a Float32) steps in Python. It returns to Python at any
status other than OK, at an fmi3DoStep that raised eventHandlingNeeded, terminateSimulation or
earlyReturn, at an FMU's logged error, and every `count` steps, for the master to handle statuses,
events, signals, sinks and progress as before. The library is compiled once per machine into the
per-user cache with the system's C
compiler, with the sha256 of the library in a file beside it (step_loop_<digest>.so.sha256): a
library whose bytes differ (truncated, replaced, a link) is compiled anew before it is loaded, never
loaded as it is (a truncated .so killed the process with SIGBUS). Without a compiler (or no writable
cache, or a library that does not load), or with ARMCOSIM_PYTHON_LOOP=1, the master keeps its Python
loop and says why (a warning, and the result's step_loop, which run.json records: "C" or
"Python (why)").
"""
from __future__ import annotations

import contextlib
import ctypes
import hashlib
import logging
import os
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .checked_cache import entry_lock, intact_bytes, store, was_there

SOURCE = Path(__file__).with_name("step_loop.c")
#: compiled into the same library: result.csv's rows in C (master.result.ResultWriter)
CSV_SOURCE = Path(__file__).with_name("csv_rows.c")
#: -ffp-contract=off: t_k = t_0 + k h must round twice, as in Python.
FLAGS = ("-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-ffp-contract=off", "-shared", "-fPIC")
GET, SET, STEP = 0, 1, 2
LOG = logging.getLogger("armcosim.master")


#: The get and set functions the C loop calls (each by its FMI version's signature).
TRANSFERS = frozenset(("fmi2GetReal", "fmi2SetReal", "fmi3GetFloat64", "fmi3SetFloat64"))


class _Operation(ctypes.Structure):
    _fields_ = [("kind", ctypes.c_int), ("fmi_version", ctypes.c_int), ("function", ctypes.c_void_p),
                ("component", ctypes.c_void_p), ("vrs", ctypes.c_void_p), ("vr_count", ctypes.c_size_t),
                ("count", ctypes.c_size_t), ("values", ctypes.c_void_p), ("positions", ctypes.c_void_p),
                ("flags", ctypes.c_void_p)]


class LoopEnd(ctypes.Structure):
    _fields_ = [("steps_done", ctypes.c_long), ("stopped", ctypes.c_int), ("operation", ctypes.c_int),
                ("status", ctypes.c_int)]


_LIBRARY: list = []          # [(the loaded library or None, why not)], once per process


def _library():
    """The step loop function of the library, loaded once per process (None: none here)."""
    library = _loaded()
    return None if library is None else library.armcosim_step_loop


def _loaded():
    if not _LIBRARY:
        try:
            _LIBRARY.append((_load(), None))
        except _NoLibrary as reason:
            LOG.warning("no C step loop (%s): the master steps in Python", reason)
            _LIBRARY.append((None, str(reason)))
    return _LIBRARY[0][0]


def csv_rows_function():
    """The library's armcosim_csv_rows (csv_rows.c: rows as "%.17g" writes them), or None without the
    library (the caller formats in Python; the warning says why once)."""
    library = _loaded()
    return None if library is None else library.armcosim_csv_rows


def python_loop_reason() -> str | None:
    """Why this process has no C step loop (None: it has one, or has not looked for it yet)."""
    return _LIBRARY[0][1] if _LIBRARY else None


class _NoLibrary(Exception):
    """The C step loop cannot be compiled or loaded here (the message says why)."""


def _compile(target: Path) -> None:
    """Compile step_loop.c and its row formatter into target, its checksum recorded beside it."""
    compiler = os.environ.get("CC", "cc")
    partial = target.with_name(f".{target.name}.{os.getpid()}.part")
    try:
        subprocess.run([compiler, *FLAGS, "-o", str(partial), str(SOURCE), str(CSV_SOURCE), "-lm"], check=True,
                       capture_output=True)
        store(target, partial.read_bytes())
    except FileNotFoundError:
        raise _NoLibrary(f"no C compiler {compiler!r} found") from None
    except subprocess.CalledProcessError as error:
        raise _NoLibrary(f"{compiler} failed to compile {SOURCE.name}: "
                         f"{error.stderr.decode(errors='replace').strip()[:300]}") from None
    except OSError as error:
        raise _NoLibrary(f"cannot write {target}: {error.strerror or error}") from None
    finally:
        partial.unlink(missing_ok=True)


def _load():
    source = SOURCE.read_bytes() + CSV_SOURCE.read_bytes()
    digest = hashlib.sha256(source + " ".join(FLAGS).encode()).hexdigest()[:16]
    target = _cache_folder() / f"step_loop_{digest}.so"
    with contextlib.ExitStack() as held:  # a sweep's workers start together: one checking while another moved
        try:                              # the library in would see a checksum not yet its own
            target.parent.mkdir(parents=True, exist_ok=True)
            held.enter_context(entry_lock(target))
        except OSError as error:
            raise _NoLibrary(f"cannot write {target}: {error.strerror or error}") from None
        if intact_bytes(target) is None:  # missing, truncated, replaced: compiled anew, never loaded as it is
            if was_there(target):
                LOG.warning("the cached C step loop %s is damaged (its checksum differs): compiling it anew",
                            target)
            _compile(target)
    try:
        library = ctypes.CDLL(str(target))
        function, rows = library.armcosim_step_loop, library.armcosim_csv_rows
    except (OSError, AttributeError) as error:
        raise _NoLibrary(f"{target} does not load: {error}") from None
    function.restype = None
    function.argtypes = [ctypes.POINTER(_Operation), ctypes.c_int, ctypes.c_double, ctypes.c_double, ctypes.c_long,
                         ctypes.c_long, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_long, ctypes.c_void_p,
                         ctypes.POINTER(ctypes.c_int), ctypes.POINTER(LoopEnd)]
    rows.restype = ctypes.c_size_t
    rows.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_long, ctypes.c_long, ctypes.c_void_p, ctypes.c_size_t]
    return library


def _cache_folder() -> Path:
    """The per-user cache, $XDG_CACHE_HOME/armcosim/step-loop (~/.cache/...): kept across runs, and
    never left in the temp directory that a run's extracted FMUs are removed from."""
    cache = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(cache) / "armcosim" / "step-loop"


@dataclass
class FlatOperation:
    """One FMI call of the plan: kind, the instance, and its channel (None for a step)."""

    kind: int
    instance: object
    channel: object


class CStepLoop:
    """The plan's calls as a C array; run() steps `count` steps from step k into rows of `block`."""

    def __init__(self, function, flat: list[FlatOperation], current: np.ndarray, block: np.ndarray,
                 recorded: np.ndarray, error_flag: ctypes.c_int) -> None:
        self.function, self.flat = function, flat
        self.current, self.block = current, block
        self.recorded = np.ascontiguousarray(recorded, dtype=np.int64)
        self.error_flag = error_flag
        self.end = LoopEnd()
        self._kept = []                    # the position arrays the C array points to
        self.operations = (_Operation * len(flat))()
        for slot, operation in zip(self.operations, flat):
            slot.kind = operation.kind
            adapter = operation.instance.adapter
            slot.fmi_version = 3 if adapter.version == "3.0" else 2
            if operation.kind == STEP:
                slot.function = ctypes.cast(adapter.raw_step, ctypes.c_void_p).value
                slot.component = adapter.component.value
                if slot.fmi_version == 3:       # fmi3DoStep writes its output arguments there
                    slot.flags = ctypes.addressof(adapter.step_flags)
                continue
            channel = operation.channel
            slot.function = ctypes.cast(channel.call, ctypes.c_void_p).value
            slot.component = channel.arguments[0].value
            slot.vrs = ctypes.addressof(channel.vrs)
            slot.vr_count = len(channel.vrs)
            slot.count = len(channel.positions)
            slot.values = ctypes.addressof(channel.values)
            if not channel.in_place:
                positions = np.ascontiguousarray(channel.positions, dtype=np.int64)
                self._kept.append(positions)
                slot.positions = positions.ctypes.data

    def run(self, start: float, h: float, k: int, count: int, row: int) -> LoopEnd:
        """Steps k .. k + count - 1, their rows into block[row:]; the LoopEnd says where it stopped."""
        self.function(self.operations, len(self.operations), start, h, k, count, self.current.ctypes.data,
                      self.block[row:].ctypes.data, self.block.shape[1], self.recorded.ctypes.data,
                      self.error_flag, ctypes.byref(self.end))
        return self.end


def loop_name() -> str:
    """Which loop the last step_loop call of this process left the run to: "C", "Python" (a plan
    the C loop does not take), or "Python (why there is no C loop here)"."""
    return _VERDICT[0]


_VERDICT = ["Python"]


def step_loop(plan: list[tuple], current: np.ndarray, block: np.ndarray, recorded: np.ndarray,
              error_flag: ctypes.c_int, kinds: tuple) -> CStepLoop | None:
    """The C loop of a plan of (kind, instance, channels) whose channels are all FMI 2.0 Real or FMI 3.0
    Float64 (kinds: the master's get, set and step markers), or None: a channel of another type, a
    call wrapped in Python, or no C compiler here."""
    _VERDICT[0] = "Python"
    if os.environ.get("ARMCOSIM_PYTHON_LOOP") == "1":
        _VERDICT[0] = "Python (ARMCOSIM_PYTHON_LOOP=1)"
        return None
    if current.dtype != np.float64 or not block.flags.c_contiguous:
        return None
    get, set_, step = kinds
    flat = []
    for kind, instance, channels in plan:
        if kind is step:           # the FMU's raw fmi2DoStep or fmi3DoStep
            if not isinstance(getattr(instance.adapter, "raw_step", None), ctypes._CFuncPtr):
                return None
            flat.append(FlatOperation(STEP, instance, None))
            continue
        for channel in channels:
            if channel.function not in TRANSFERS or not isinstance(channel.call, ctypes._CFuncPtr):
                return None                # another type, or a call wrapped in Python (a logged run, tests)
            flat.append(FlatOperation(GET if kind is get else SET, instance, channel))
    function = _library()
    _VERDICT[0] = "C" if function is not None else f"Python ({python_loop_reason()})"
    return CStepLoop(function, flat, current, block, recorded, error_flag) if function is not None else None
