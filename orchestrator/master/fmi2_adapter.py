"""The master's FMI 2.0 co-simulation adapter: fmpy's FMU2Slave and the raw fmi2 functions.

- Set-up: instantiated with logging on through one process-wide logger (FmiLogRouter), parameters
  set, then setupExperiment, enterInitializationMode and exitInitializationMode.
- Values: Real, Integer, Boolean, Enumeration and String, one fmi2Get/fmi2Set call per channel.
- doStep (FMI 2.0 section 4.2.2): fmi2Warning is logged; fmi2Pending (an asynchronous FMU) is
  waited for through fmi2GetStatus(fmi2DoStepStatus); fmi2Discard with
  fmi2GetBooleanStatus(fmi2Terminated) true is a terminate request, its end time
  fmi2GetRealStatus(fmi2LastSuccessfulTime); any other discard, an error or a fatal status fails.
"""
from __future__ import annotations

import ctypes
import time as clock

from fmpy import calloc, free
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)

from armcosim.master import adapter as shared
from armcosim.master.adapter import DISCARD, Port, TerminationRequest

_PENDING = 5                                                         # fmi2Pending
_DO_STEP_STATUS, _LAST_SUCCESSFUL_TIME, _TERMINATED = 0, 2, 3        # fmi2StatusKind values
PENDING_TIMEOUT = 3600.0    # s an asynchronous doStep may stay pending before the run fails
_TRUE = ctypes.c_int(1)
TYPES = {  # FMI type -> (ctypes value type, getter name, setter name)
    "Real": (ctypes.c_double, "fmi2GetReal", "fmi2SetReal"),
    "Integer": (ctypes.c_int, "fmi2GetInteger", "fmi2SetInteger"),
    "Boolean": (ctypes.c_int, "fmi2GetBoolean", "fmi2SetBoolean"),
    "Enumeration": (ctypes.c_int, "fmi2GetInteger", "fmi2SetInteger"),   # the item's value
    "String": (ctypes.c_char_p, "fmi2GetString", "fmi2SetString"),        # held as codes (master.strings)
}


class FmiLogRouter:
    """One FMI 2.0 logger for the whole process, handing each message to the instance the FMU names.

    fmpy's logger proxy (which formats the printf-style message) keeps the Python logger in one C
    static that every instantiate overwrites, so per-instance loggers would all receive every FMU's
    messages through the last one registered. This router lives as long as the process, so the C
    static never points at a freed callback, and it files messages by instance name.
    """

    def __init__(self) -> None:
        self.instances: dict[str, object] = {}
        self.callback = fmi2CallbackLoggerTYPE(self._log)

    def _log(self, environment, instance_name, status, category, message) -> None:
        name = instance_name.decode("utf-8", "replace") if instance_name else "?"
        owner = self.instances.get(name)
        shared.deliver_message(owner, name, status, message.decode("utf-8", "replace") if message else "",
                               category.decode("utf-8", "replace") if category else "")


_LOG_ROUTER = FmiLogRouter()


class Fmi2Adapter(shared.Adapter):
    """One FMI 2.0 co-simulation FMU of the master."""

    version = "2.0"
    types = TYPES

    @staticmethod
    def arguments(component, vrs, values, count: int, codec) -> tuple:
        return (component, vrs, ctypes.c_size_t(count), values)

    def output_dependencies(self) -> dict[str, list[str] | None]:
        """Output name -> the inputs it depends on directly (ModelStructure/Outputs), None when undeclared."""
        found: dict[str, list[str] | None] = {}
        for unknown in self.description.outputs:
            dependencies = unknown.dependencies
            found[unknown.variable.name] = None if dependencies is None else [
                variable.name for variable in dependencies if variable.causality == "input"]
        return found

    def load(self, unzip_dir: str) -> None:
        self.fmu = self._new_fmu(FMU2Slave, unzip_dir)
        _LOG_ROUTER.instances[self.owner.name] = self.owner
        callbacks = fmi2CallbackFunctions()
        callbacks.logger = _LOG_ROUTER.callback
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        from fmpy.logging import addLoggerProxy
        addLoggerProxy(ctypes.byref(callbacks))
        self.callbacks = callbacks         # kept alive as long as the instance
        self.fmu.instantiate(callbacks=callbacks, loggingOn=True)
        self.component = ctypes.c_void_p(self.fmu.component)
        self._do_step = shared.raw_function(self.fmu, "fmi2DoStep")

    def reset(self) -> None:
        _LOG_ROUTER.instances[self.owner.name] = self.owner
        self.fmu.reset()

    def set_start_values(self, values: list[tuple[Port, object]]) -> None:
        fmu = self.fmu
        setters = {"Real": fmu.setReal, "Integer": fmu.setInteger, "Boolean": fmu.setBoolean,
                   "String": fmu.setString, "Enumeration": fmu.setInteger}
        by_type: dict[str, tuple[list[int], list]] = {}
        for port, value in values:
            vrs, chosen = by_type.setdefault(port.type, ([], []))
            vrs.append(port.valueReference)
            chosen.append(value)
        for type_name, (vrs, chosen) in by_type.items():
            setters[type_name](vrs, chosen)

    def initialise(self, start: float, stop: float) -> None:
        self.fmu.setupExperiment(startTime=start, stopTime=stop)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def parameter_values(self) -> dict[str, object]:
        """Every parameter's value as the initialised FMU reports it (the values the run uses)."""
        fmu = self.fmu
        getters = {"Real": fmu.getReal, "Integer": fmu.getInteger, "Boolean": fmu.getBoolean,
                   "Enumeration": fmu.getInteger,
                   "String": lambda vrs: [value.decode("utf-8", "replace") for value in fmu.getString(vrs)]}
        parameters = [v for v in self.description.modelVariables
                      if v.causality == "parameter" and v.type in getters]
        values = {}
        for type_name, getter in getters.items():
            chosen = [v for v in parameters if v.type == type_name]
            if chosen:
                values.update(zip((v.name for v in chosen), getter([v.valueReference for v in chosen])))
        return {v.name: values[v.name] for v in parameters}

    def do_step(self, t: float, h: ctypes.c_double) -> None:
        status = self._do_step(self.component, ctypes.c_double(t), h, _TRUE)
        if status:
            self.step_status(status, t, h.value)

    @property
    def raw_step(self):
        """The raw fmi2DoStep (raw_function), which the C step loop (master.c_step_loop) calls itself."""
        return self._do_step

    def step_status(self, status: int, t: float, h: float) -> None:
        """doStep(t, h) returned `status` (not OK), here or in the C step loop. A discard with
        fmi2Terminated is a request to end the simulation; a discard without it is a step this
        fixed-step master cannot redo with another size, so the run fails. (h: the FMI 3.0 adapter's
        step_status needs it for an event's time; the same call serves both.)"""
        if status == _PENDING:
            status = self._wait_for_step(t)
        if status == DISCARD:
            # A refused step says fmi2Terminated true too, so that any host ends the run there: a discard
            # that came with a logged error, or with a message in a category the scenario names for
            # refused steps (armcosim's FMUs log them so), is taken as the failure the FMU says it is,
            # not as a request to end.
            if self._asks_to_terminate() and not self.owner.failed_step():
                raise TerminationRequest()
            raise FMICallException(function="fmi2DoStep", status=status)
        shared.call_status(self.owner, "fmi2DoStep", status)

    def _wait_for_step(self, t: float) -> int:
        """Poll fmi2GetStatus(fmi2DoStepStatus) until the asynchronous step is no longer pending."""
        fmu = self.fmu
        status = ctypes.c_int(_PENDING)
        deadline = clock.monotonic() + PENDING_TIMEOUT
        while status.value == _PENDING:
            if clock.monotonic() > deadline:
                fmu.cancelStep()
                raise RuntimeError(f"doStep(t = {t:.9g} s) still pending after {PENDING_TIMEOUT:g} s; step cancelled")
            clock.sleep(0.0005)
            fmu.fmi2GetStatus(fmu.component, _DO_STEP_STATUS, ctypes.byref(status))
        return status.value

    def _asks_to_terminate(self) -> bool:
        try:
            return bool(self.fmu.getBooleanStatus(_TERMINATED))
        except FMICallException:       # an FMU that cannot tell does not ask to terminate
            return False

    def last_successful_time(self) -> float | None:
        """After a terminate request: fmi2LastSuccessfulTime, None when the FMU cannot tell."""
        try:
            return self.fmu.getRealStatus(_LAST_SUCCESSFUL_TIME)
        except FMICallException:
            return None
