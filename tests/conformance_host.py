"""A host that makes any FMI call, in any order, with any arguments, and reports the status: one
interface over FMI 2.0 and FMI 3.0 co-simulation FMUs (tests/test_conformance.py).

The FMU is loaded through fmpy (FMU2Slave / FMU3Slave) and every call goes to the raw ctypes
function fmpy bound (`_functions`), so a status above warning comes back as a number instead of an
exception. Values are the FMU's Real (FMI 2.0) or Float64 (FMI 3.0) variables; an FMI 3.0 array is
one variable of `size` elements, an FMI 2.0 variable always has one. Every message the FMU logs is
kept in `messages` as (status, category, text).
"""
from __future__ import annotations

import ctypes
import math
import shutil
from dataclasses import dataclass
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import (FMU2Slave)
from fmpy.fmi3 import FMU3Slave

from helpers import recording_callbacks, use_fmpy_printer

OK, WARNING, DISCARD, ERROR, FATAL = range(5)
STATUS_NAMES = {OK: "ok", WARNING: "warning", DISCARD: "discard", ERROR: "error", FATAL: "fatal"}
NO_SUCH_VR = 99_999                 # a value reference no armcosim FMU has
_FMI2_TERMINATED = 3                 # fmi2StatusKind fmi2Terminated


@dataclass(frozen=True)
class Variable:
    name: str
    vr: int
    size: int                        # elements (FMI 3.0 arrays); 1 for a scalar
    causality: str
    start: tuple[float, ...]


class RawHost:
    """One instance of one FMU; `fmi3` says which standard the FMU implements."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self.description = read_model_description(str(path))
        self.fmi3 = self.description.fmiVersion.startswith("3")
        self.unzip_dir = extract(str(path))
        kind = FMU3Slave if self.fmi3 else FMU2Slave
        self.fmu = kind(guid=self.description.guid, unzipDirectory=self.unzip_dir,
                        modelIdentifier=self.description.coSimulation.modelIdentifier, instanceName="conformance")
        self.raw = self.fmu._functions
        self.messages: list[tuple[int, str, str]] = []
        self.variables = self._real_variables()
        self._callbacks = None

    # ----- the FMU's variables ------------------------------------------------------------------
    def _real_variables(self) -> dict[str, Variable]:
        found = {}
        for v in self.description.modelVariables:
            if v.type not in ("Real", "Float64"):
                continue
            size = 1
            if self.fmi3 and v.dimensions:
                size = 1
                for dimension in v.dimensions:
                    size *= int(dimension.start) if dimension.start is not None else int(
                        next(x for x in self.description.modelVariables
                             if x.valueReference == dimension.valueReference).start)
            start = tuple(float(x) for x in str(v.start).split()) if v.start is not None else ()
            found[v.name] = Variable(v.name, v.valueReference, size, v.causality, start)
        return found

    def of_causality(self, causality: str) -> list[Variable]:
        return [v for v in self.variables.values() if v.causality == causality]

    # ----- lifecycle ---------------------------------------------------------------------------
    def instantiate(self, token: str | None = None, null_name: bool = False) -> bool:
        """True when the FMU gave an instance; token: the GUID / instantiation token to pass;
        null_name: pass NULL as the instance name."""
        if token is not None:
            self.fmu.guid = token
        function = "fmi3InstantiateCoSimulation" if self.fmi3 else "fmi2Instantiate"
        if null_name:                            # fmpy's instantiate passes its name first
            raw = self.raw[function]
            setattr(self.fmu, function, lambda name, *rest: raw(None, *rest))
        try:
            if self.fmi3:
                self.fmu.instantiate(loggingOn=True, logMessage=self._log3)
            else:
                callbacks = self._callbacks = recording_callbacks(
                    lambda status, category, text: self.messages.append((status, category, text)))
                self.fmu.instantiate(callbacks=callbacks, loggingOn=True)
        except Exception:  # noqa: BLE001 - fmpy raises when fmiInstantiate returned NULL
            self.fmu.component = None
        finally:
            self.fmu.guid = self.description.guid
            if null_name:
                delattr(self.fmu, function)
        return bool(self.fmu.component)

    def _log3(self, environment, status, category, message) -> None:
        self.messages.append((status, category.decode("utf-8", "replace"), message.decode("utf-8", "replace")))

    def enter_initialization(self, start: float = 0.0) -> int:
        """FMI 2.0: fmi2SetupExperiment then fmi2EnterInitializationMode (the worse status);
        FMI 3.0: fmi3EnterInitializationMode."""
        c = self.fmu.component
        if self.fmi3:
            return self.raw["fmi3EnterInitializationMode"](c, False, 0.0, start, False, 0.0)
        setup = self.raw["fmi2SetupExperiment"](c, False, 0.0, start, False, 0.0)
        return max(setup, self.raw["fmi2EnterInitializationMode"](c))

    def exit_initialization(self) -> int:
        return self.raw["fmi3ExitInitializationMode" if self.fmi3 else "fmi2ExitInitializationMode"](self.fmu.component)

    def initialize(self, start: float = 0.0) -> None:
        assert self.instantiate(), f"{self.path.name} gave no instance"
        assert self.enter_initialization(start) == OK and self.exit_initialization() == OK, self.messages

    def step(self, t: float, h: float, instance=...) -> tuple[int, bool]:
        """doStep's status and whether the FMU asks to end the simulation (FMI 3.0 terminateSimulation;
        FMI 2.0: fmi2GetBooleanStatus(fmi2Terminated) after a discard)."""
        c = self.fmu.component if instance is ... else instance
        if self.fmi3:
            event, terminate, early, last = ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool(), ctypes.c_double()
            status = self.raw["fmi3DoStep"](c, t, h, True, ctypes.byref(event), ctypes.byref(terminate),
                                            ctypes.byref(early), ctypes.byref(last))
            return status, terminate.value
        status = self.raw["fmi2DoStep"](c, t, h, True)
        terminated = ctypes.c_int(0)
        if status == DISCARD:
            self.raw["fmi2GetBooleanStatus"](c, _FMI2_TERMINATED, ctypes.byref(terminated))
        return status, bool(terminated.value)

    def terminate(self) -> int:
        return self.raw["fmi3Terminate" if self.fmi3 else "fmi2Terminate"](self.fmu.component)

    def free(self) -> None:
        if self.fmu.component:
            self.raw["fmi3FreeInstance" if self.fmi3 else "fmi2FreeInstance"](self.fmu.component)
            self.fmu.component = None

    def close(self) -> None:
        self.free()
        if self._callbacks is not None:
            use_fmpy_printer()          # or a later FMU on fmpy's defaults would log through a freed function
            self._callbacks = None
        shutil.rmtree(self.unzip_dir, ignore_errors=True)

    # ----- values ------------------------------------------------------------------------------
    def get(self, vrs: list[int], n_values: int, instance=..., vr_array=...) -> tuple[int, list[float]]:
        """fmi2GetReal (n_values = len(vrs)) or fmi3GetFloat64 with this nValues: the status and the
        n_values doubles of the buffer (NaN where nothing was written). The buffer has one double
        more, which no FMU may write."""
        c = self.fmu.component if instance is ... else instance
        buffer = (ctypes.c_double * (n_values + 1))(*([float("nan")] * (n_values + 1)))
        references = (ctypes.c_uint32 * len(vrs))(*vrs) if vr_array is ... else vr_array
        if self.fmi3:
            status = self.raw["fmi3GetFloat64"](c, references, len(vrs), buffer, n_values)
        else:
            assert n_values == len(vrs), "FMI 2.0 has no nValues"
            status = self.raw["fmi2GetReal"](c, references, len(vrs), buffer)
        assert math.isnan(buffer[n_values]), f"{self.path.name} wrote past nValues = {n_values}"
        return status, list(buffer)[:n_values]

    def set(self, vrs: list[int], values: list[float], instance=..., vr_array=...) -> int:
        """fmi2SetReal or fmi3SetFloat64 (nValues = len(values))."""
        c = self.fmu.component if instance is ... else instance
        references = (ctypes.c_uint32 * len(vrs))(*vrs) if vr_array is ... else vr_array
        buffer = (ctypes.c_double * len(values))(*values)
        if self.fmi3:
            return self.raw["fmi3SetFloat64"](c, references, len(vrs), buffer, len(values))
        assert len(values) == len(vrs), "FMI 2.0 has no nValues"
        return self.raw["fmi2SetReal"](c, references, len(vrs), buffer)

    def logged(self, status: int) -> list[str]:
        return [text for logged, _, text in self.messages if logged == status]
