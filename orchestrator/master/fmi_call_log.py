"""The FMI call log of a run (`armcosim run --log-fmi FILE`): every FMI call with its arguments and status.

As FMPy's `fmiCallLogger`, one line per call, `[instance] fmi2DoStep(c=0x..., currentCommunicationPoint=0.0,
communicationStepSize=0.001, noSetFMUStatePriorToCurrentPoint=1) -> OK`, in the order the master
makes the calls, for every FMU whatever its implementation (pythonfmu or native C), FMI 2.0 or 3.0.
The calls that fmpy's wrappers make (instantiate, set-up, initialisation, parameters, terminate,
free) are logged by fmpy itself; the raw functions that the master's loop calls with prepared ctypes
arguments (master.adapter.raw_function: get, set, doStep) are wrapped here, for a logged run only,
and formatted by the same fmpy code. An unlogged run keeps the raw function pointers: no cost. The
C step loop calls the FMUs' functions itself, so a logged run steps in Python (run.json's step_loop:
"Python (FMI call log)"); the calls and values are the same, so are the results.

The file is one the output folder claimed (OutputFolder.claim: listed as the run's, never through a
link); it is opened without following a link at its own name.
"""
from __future__ import annotations

import ctypes
import os
from pathlib import Path, PurePosixPath
from typing import TextIO
from collections.abc import Callable

from armcosim.master.scenario import ScenarioError

#: ctypes scalars passed by value, logged as their value (fmpy's wrappers pass Python numbers there)
_SCALARS = (ctypes.c_double, ctypes.c_float, ctypes.c_int, ctypes.c_size_t, ctypes.c_bool, ctypes.c_uint)


def check_log_name(name: str, option: str = "--log-fmi", taken: tuple[str, ...] = ()) -> str:
    """`name` when it is a file name inside the output folder that the run writes nothing else to,
    else ScenarioError naming the option and the rule."""
    path = PurePosixPath(name)
    if not name or len(path.parts) != 1 or name != str(path) or "\\" in name or name.startswith("."):
        raise ScenarioError(f"{option} {name!r}: give a file name for the output folder (--out), such as "
                            "fmi-calls.log: no folder, not hidden")
    if name in taken:
        raise ScenarioError(f"{option} {name!r}: the run writes {name} itself; choose another name, such as "
                            "fmi-calls.log")
    return name


class FmiCallLog:
    """The call log file; `logger(instance)` gives the fmiCallLogger of one FMU instance."""

    def __init__(self, path: Path | str) -> None:
        self.path = Path(path)
        descriptor = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | os.O_NOFOLLOW | os.O_CLOEXEC, 0o644)
        # line-buffered: a call that crashes the process (a native FMU's segmentation fault) finds the
        # calls before it in the file
        self._file: TextIO = os.fdopen(descriptor, "w", encoding="utf-8", buffering=1)
        self.calls = 0

    def logger(self, instance: str) -> Callable[[str], None]:
        prefix = f"[{instance}] "
        write = self._file.write

        def log(message: str) -> None:
            self.calls += 1
            write(prefix + message + "\n")

        return log

    def close(self) -> None:
        self._file.close()

    def __enter__(self) -> FmiCallLog:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def logged_function(fmu, name: str, function: Callable) -> Callable:
    """`function`, the raw C function `name` of fmpy's FMU object `fmu`, calling fmu.fmiCallLogger
    after each call with the arguments and the status, formatted as fmpy formats its own calls."""
    loaded = fmu._functions[name]            # fmpy's ctypes function: argnames, argtypes, restype
    argnames, argtypes, restype = loaded.argnames, loaded.argtypes, loaded.restype
    describe = fmu._log_fmi_args

    def call(*arguments):
        status = function(*arguments)
        describe(name, argnames, argtypes,
                 [argument.value if isinstance(argument, _SCALARS) else argument for argument in arguments],
                 restype, status)
        return status

    return call
