"""A fixed-step FMI 2.0 co-simulation master on fmpy, for any co-simulation FMUs a scenario names.

Semantics (also in the README):
- Set-up: every FMU is extracted, instantiated with logging on, given its scenario parameters, and
  taken through setupExperiment, enterInitializationMode and exitInitializationMode.
- Initial exchange: all outputs are read. Gauss-Seidel: in the step order, each FMU gets its inputs
  from the latest outputs, then its outputs are read again (they may feed through). Jacobi: all
  inputs are set, then all outputs read. The outputs then form the row at t_0.
- Step k (t_k = t_0 + k h): Gauss-Seidel: in order, each FMU gets its inputs from the latest
  outputs, does doStep(t_k, h), and its outputs are read, so a later FMU sees an earlier one's
  outputs of t_k + h. Jacobi: every FMU gets inputs from the outputs of t_k, all step, all outputs
  are read. After the step, the outputs form the row at t_(k+1).
- Values move with one fmi2Set/fmi2Get call per FMU, direction and type per step, through
  value references resolved once and preallocated buffers.
- Every instance is terminated and freed at the end, also after an error; a failure raises
  CoSimulationError naming the FMU, the time and the cause, with the rows recorded so far. An FMU
  that logs an error during exitInitializationMode fails the run there, before any step.
"""
from __future__ import annotations

import ctypes
import logging
import math
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy import calloc, free
from fmpy.fmi1 import FMICallException

from armcosim.master.result import Result
from armcosim.master.scenario import Scenario, ScenarioError, split_reference

LOG = logging.getLogger("armcosim.fmu")
STATUS_LABELS = ("ok", "warning", "discard", "error", "fatal", "pending")
_PROBLEMS = ("discard", "error", "fatal")
_WARNING = 1                # fmi2Warning: a status above it fails the call, as in fmpy's wrappers
EXCHANGED_TYPES = {  # FMI type -> (ctypes value type, getter name, setter name)
    "Real": (ctypes.c_double, "fmi2GetReal", "fmi2SetReal"),
    "Integer": (ctypes.c_int, "fmi2GetInteger", "fmi2SetInteger"),
    "Boolean": (ctypes.c_int, "fmi2GetBoolean", "fmi2SetBoolean"),
}


class CoSimulationError(RuntimeError):
    """A run that failed: which FMU, when, why, and the result rows recorded until then."""

    def __init__(self, message: str, instance: str, time: float, result: Result, stage: str = "doStep") -> None:
        super().__init__(message)
        self.instance = instance
        self.time = time
        self.result = result
        self.stage = stage          # "set-up", "initialisation" (the FMU refused it), "initial exchange", "doStep"


class _RefusedInitialisation(RuntimeError):
    """exitInitializationMode returned OK but the FMU logged an error (pythonfmu cannot return one)."""


@dataclass
class _Channel:
    """One direction of one FMI type for one FMU: value references and a preallocated buffer."""

    vrs: ctypes.Array
    values: ctypes.Array
    view: np.ndarray          # numpy view on `values`
    positions: np.ndarray     # where the values live in the master's output vector
    call: Callable            # the FMU's raw fmi2Get.../fmi2Set... (see _raw_function)
    function: str             # its FMI name, for errors
    arguments: tuple          # (component, vrs, count, values) as ctypes objects, built once


@dataclass
class _Instance:
    name: str
    path: Path
    description: object
    unzip_dir: str | None = None
    fmu: FMU2Slave | None = None
    callbacks: object = None
    messages: list[tuple[str, str]] = field(default_factory=list)
    outputs: list[_Channel] = field(default_factory=list)
    inputs: list[_Channel] = field(default_factory=list)
    instantiated: bool = False
    do_step: Callable | None = None      # the FMU's raw fmi2DoStep (see _raw_function)
    component: ctypes.c_void_p | None = None
    parameter_values: dict[str, object] = field(default_factory=dict)   # read back after initialisation

    def variable(self, name: str, where: str):
        for variable in self.description.modelVariables:
            if variable.name == name:
                return variable
        raise ScenarioError(f"{where}: FMU {self.path.name} of instance {self.name!r} has no variable {name!r}")

    def errors(self) -> str:
        found = [text for status, text in self.messages if status in _PROBLEMS]
        return " | ".join(found[-3:]) if found else "no message from the FMU"

    def logged_error(self) -> bool:
        return any(status in ("error", "fatal") for status, _ in self.messages)

    def logged_problem(self) -> bool:
        return any(status in _PROBLEMS for status, _ in self.messages)


class Master:
    """Prepare with the scenario (all checks happen here), then run() once."""

    def __init__(self, scenario: Scenario) -> None:
        scenario.check()
        self.scenario = scenario
        self.instances: dict[str, _Instance] = {}
        for name, spec in scenario.instances.items():
            if not spec.fmu.is_file():
                raise ScenarioError(f"instance {name!r}: FMU file {str(spec.fmu)!r} not found")
            try:
                description = read_model_description(str(spec.fmu))
            except Exception as error:  # noqa: BLE001 - any unreadable FMU is a scenario problem
                raise ScenarioError(f"instance {name!r}: {spec.fmu} is not a readable FMU: {error}") from None
            if description.fmiVersion != "2.0" or description.coSimulation is None:
                raise ScenarioError(f"instance {name!r}: {spec.fmu.name} is not an FMI 2.0 co-simulation FMU")
            self.instances[name] = _Instance(name, spec.fmu, description)
        self._check_parameters()
        self.record_names = self._record_names()
        self._check_connections()

    # ----- checks before anything runs -------------------------------------------------------
    def _check_parameters(self) -> None:
        for name, spec in self.scenario.instances.items():
            instance = self.instances[name]
            for parameter, value in spec.parameters.items():
                where = f"instance {name!r}, parameter {parameter!r}"
                variable = instance.variable(parameter, where)
                if variable.causality not in ("parameter", "input") or variable.variability == "constant":
                    raise ScenarioError(f"{where}: {parameter} is a {variable.variability} {variable.causality}, "
                                        "not a parameter that can be set")
                _check_value(variable, value, f"{where} of {instance.path.name}")

    def _record_names(self) -> list[str]:
        if self.scenario.record is None:
            return [f"{name}.{v.name}" for name, instance in self.instances.items()
                    for v in instance.description.modelVariables
                    if v.causality == "output" and v.type in EXCHANGED_TYPES]
        for ref in self.scenario.record:
            instance, variable = split_reference(ref)
            found = self.instances[instance].variable(variable, f"record entry {ref!r}")
            if found.type not in EXCHANGED_TYPES:
                raise ScenarioError(f"record entry {ref!r}: {found.type} variables cannot be recorded")
        return list(self.scenario.record)

    def _check_connections(self) -> None:
        for target, source in self.scenario.connections.items():
            where = f"connection {target!r} = {source!r}"
            t_instance, t_name = split_reference(target)
            s_instance, s_name = split_reference(source)
            t_var = self.instances[t_instance].variable(t_name, where)
            s_var = self.instances[s_instance].variable(s_name, where)
            if t_var.causality != "input":
                raise ScenarioError(f"{where}: {target} is a {t_var.causality}, not an input")
            if s_var.causality != "output":
                raise ScenarioError(f"{where}: {source} is a {s_var.causality}, not an output")
            if t_var.type != s_var.type or t_var.type not in EXCHANGED_TYPES:
                raise ScenarioError(f"{where}: cannot connect a {s_var.type} output to a {t_var.type} input")

    def parameters_used(self) -> dict[str, dict[str, object]]:
        """Per instance initialised in the last run, every parameter value the FMU reported."""
        return {name: dict(instance.parameter_values) for name, instance in self.instances.items()
                if instance.parameter_values}

    # ----- running --------------------------------------------------------------------------
    def run(self, progress: Callable[[int], None] | None = None) -> Result:
        """Run the scenario; progress(steps_done_since_last_call) is called about 100 times."""
        scenario = self.scenario
        steps = scenario.step_count
        time = scenario.start_time + np.arange(steps + 1) * scenario.step_size
        result = Result.preallocate(self.record_names, time)
        exchanged = self._exchanged_names()
        current = np.zeros(len(exchanged))
        record_positions = np.array([exchanged.index(name) for name in self.record_names], dtype=int)
        order = [self.instances[name] for name in scenario.order]
        gauss_seidel = scenario.algorithm == "gauss-seidel"
        # What failed is told by `what`, `instance` and `t` as they stand when an exception leaves
        # the try block: the loops below keep them current without any bookkeeping per step.
        what, instance, t = "set-up", order[0], scenario.start_time
        try:
            for instance in order:
                self._instantiate(instance, exchanged)
            what = "initial exchange"
            for instance in order:
                _get(instance, current)
            for instance in order:
                _set(instance, current)
                if gauss_seidel:
                    _get(instance, current)
            if not gauss_seidel:
                for instance in order:
                    _get(instance, current)
            result.values[0] = current[record_positions]
            result.rows = 1
            start, h = scenario.start_time, scenario.step_size
            step_size = ctypes.c_double(h)
            chunk = max(1, steps // 100)
            rows = result.values
            what = "doStep"
            # Every output recorded, in the exchange order (the default): a row is a plain copy.
            recorded = slice(None) if np.array_equal(record_positions, np.arange(len(exchanged))) else record_positions
            for k in range(steps):
                t = start + k * h
                if gauss_seidel:
                    for instance in order:
                        _set(instance, current)
                        _do_step(instance, t, step_size)
                        _get(instance, current)
                else:
                    for instance in order:
                        _set(instance, current)
                    for instance in order:
                        _do_step(instance, t, step_size)
                    for instance in order:
                        _get(instance, current)
                rows[k + 1] = current[recorded]
                result.rows = k + 2
                if progress is not None and (k + 1) % chunk == 0:
                    progress(chunk)
        except Exception as error:  # noqa: BLE001 - every failure is reported with its context
            if isinstance(error, _RefusedInitialisation):
                what = "initialisation"
            cause = instance.errors() if instance.logged_problem() else str(error)
            raise CoSimulationError(
                f"FMU {instance.name!r} ({instance.path.name}) failed in {what} at t = {t:.9g} s: {cause}",
                instance.name, t, result, what) from error
        finally:
            self._release()
        return result

    def _exchanged_names(self) -> list[str]:
        names = list(dict.fromkeys(self.record_names + list(self.scenario.connections.values())))
        return names

    def _instantiate(self, instance: _Instance, exchanged: list[str]) -> None:
        description = instance.description
        instance.unzip_dir = extract(str(instance.path), unzipdir=tempfile.mkdtemp(prefix="armcosim_"))
        instance.fmu = FMU2Slave(guid=description.guid, unzipDirectory=instance.unzip_dir,
                                 modelIdentifier=description.coSimulation.modelIdentifier,
                                 instanceName=instance.name)
        instance.callbacks = self._callbacks(instance)
        instance.fmu.instantiate(callbacks=instance.callbacks, loggingOn=True)
        instance.instantiated = True
        parameters = self.scenario.instances[instance.name].parameters
        by_type: dict[str, tuple[list[int], list]] = {}
        for name, value in parameters.items():
            variable = instance.variable(name, "parameter")
            vrs, values = by_type.setdefault(variable.type, ([], []))
            vrs.append(variable.valueReference)
            values.append(value)
        fmu = instance.fmu
        setters = {"Real": fmu.setReal, "Integer": fmu.setInteger, "Boolean": fmu.setBoolean,
                   "String": fmu.setString}
        for kind, (vrs, values) in by_type.items():
            setters[kind](vrs, values)
        fmu.setupExperiment(startTime=self.scenario.start_time, stopTime=self.scenario.stop_time)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        # pythonfmu 0.7.0 ignores what exit_initialization_mode returns and turns an exception into
        # fmi2Fatal with a double free (docs/fmi-notes.md), so an armcosim FMU refuses its parameters by
        # logging an error and returning OK. Any FMU that logged an error here is taken at its word.
        if instance.logged_error():
            raise _RefusedInitialisation(instance.errors())
        instance.parameter_values = _parameter_values(instance)
        instance.outputs = self._channels(instance, [n for n in exchanged if n.startswith(instance.name + ".")],
                                          exchanged, getter=True)
        targets = [t for t in self.scenario.connections if split_reference(t)[0] == instance.name]
        instance.inputs = self._channels(instance, targets, exchanged, getter=False)
        instance.do_step = _raw_function(instance.fmu, "fmi2DoStep")

    def _channels(self, instance: _Instance, refs: list[str], exchanged: list[str], getter: bool) -> list[_Channel]:
        grouped: dict[str, list[tuple[int, int]]] = {}
        for ref in refs:
            variable = instance.variable(split_reference(ref)[1], ref)
            source = ref if getter else self.scenario.connections[ref]
            grouped.setdefault(variable.type, []).append((variable.valueReference, exchanged.index(source)))
        channels = []
        instance.component = ctypes.c_void_p(instance.fmu.component)
        for kind, pairs in grouped.items():
            value_type, get_name, set_name = EXCHANGED_TYPES[kind]
            values = (value_type * len(pairs))()
            vrs = (ctypes.c_uint * len(pairs))(*[vr for vr, _ in pairs])
            channels.append(_Channel(
                vrs=vrs,
                values=values,
                view=np.ctypeslib.as_array(values),
                positions=np.array([position for _, position in pairs], dtype=int),
                call=_raw_function(instance.fmu, get_name if getter else set_name),
                function=get_name if getter else set_name,
                arguments=(instance.component, vrs, ctypes.c_size_t(len(pairs)), values),
            ))
        return channels

    def _callbacks(self, instance: _Instance):
        _LOG_ROUTER.instances[instance.name] = instance
        callbacks = fmi2CallbackFunctions()
        callbacks.logger = _LOG_ROUTER.callback
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        from fmpy.logging import addLoggerProxy
        addLoggerProxy(ctypes.byref(callbacks))
        return callbacks

    def _release(self) -> None:
        for instance in self.instances.values():
            if instance.instantiated:
                try:
                    instance.fmu.terminate()
                except Exception:  # noqa: BLE001 - free every instance even if one cannot terminate
                    pass
                try:
                    instance.fmu.freeInstance()
                except Exception:  # noqa: BLE001
                    pass
                instance.instantiated = False
            if instance.unzip_dir:
                shutil.rmtree(instance.unzip_dir, ignore_errors=True)
                instance.unzip_dir = None


class _LogRouter:
    """One FMI logger for the whole process, handing each message to the instance the FMU names.

    fmpy's logger proxy (which formats the printf-style message) keeps the Python logger in one C
    static that every instantiate overwrites, so per-instance loggers would all receive every FMU's
    messages through the last one registered. This router lives as long as the process, so the C
    static never points at a freed callback, and it files messages by instance name.
    """

    def __init__(self) -> None:
        self.instances: dict[str, _Instance] = {}
        self.callback = fmi2CallbackLoggerTYPE(self._log)

    def _log(self, environment, instance_name, status, category, message) -> None:
        label = STATUS_LABELS[status] if 0 <= status < len(STATUS_LABELS) else str(status)
        name = instance_name.decode("utf-8", "replace") if instance_name else "?"
        text = message.decode("utf-8", "replace") if message else ""
        instance = self.instances.get(name)
        if instance is not None:
            instance.messages.append((label, text))
            del instance.messages[:-200]           # keep the latest messages only
        if status >= 1:
            LOG.warning("[%s] %s: %s", name, label, text)


_LOG_ROUTER = _LogRouter()


def _parameter_values(instance: _Instance) -> dict[str, object]:
    """Every parameter's value as the initialised FMU reports it (the values the run uses)."""
    fmu = instance.fmu
    getters = {"Real": fmu.getReal, "Integer": fmu.getInteger, "Boolean": fmu.getBoolean, "String": fmu.getString}
    parameters = [v for v in instance.description.modelVariables
                  if v.causality == "parameter" and v.type in getters]
    values = {}
    for kind, getter in getters.items():
        chosen = [v for v in parameters if v.type == kind]
        if chosen:
            values.update(zip((v.name for v in chosen), getter([v.valueReference for v in chosen])))
    return {v.name: values[v.name] for v in parameters}


# The step loop calls the FMU's C functions directly: fmpy's wrappers add a Python call and a
# status check per call, and ctypes' conversion of each argument through argtypes costs more than
# the call itself (measured: 2.4 us against 0.6 us for a 4-argument call). So the loop uses its own
# function pointers without argtypes and passes only ctypes objects built once (component, value
# references, count, buffer; doStep's times as c_double), and checks the status itself, raising
# fmpy's own FMICallException as its wrappers do.
_TRUE = ctypes.c_int(1)


def _raw_function(fmu: FMU2Slave, name: str) -> Callable:
    """A function pointer to `name` of the FMU's library taking ctypes objects only, returning the status."""
    function = fmu.dll._FuncPtr(ctypes.cast(getattr(fmu.dll, name), ctypes.c_void_p).value)
    function.restype = ctypes.c_int            # fmi2Status; argtypes stay None: callers pass ctypes objects
    return function


def _get(instance: _Instance, current: np.ndarray) -> None:
    for channel in instance.outputs:
        status = channel.call(*channel.arguments)
        if status > _WARNING:
            raise FMICallException(function=channel.function, status=status)
        current[channel.positions] = channel.view


def _set(instance: _Instance, current: np.ndarray) -> None:
    for channel in instance.inputs:
        channel.view[:] = current[channel.positions]
        status = channel.call(*channel.arguments)
        if status > _WARNING:
            raise FMICallException(function=channel.function, status=status)


def _do_step(instance: _Instance, t: float, h: ctypes.c_double) -> None:
    status = instance.do_step(instance.component, ctypes.c_double(t), h, _TRUE)
    if status > _WARNING:
        raise FMICallException(function="fmi2DoStep", status=status)


def _check_value(variable, value, where: str) -> None:
    """Type and declared-range check of one start value against the model description."""
    kind = variable.type
    allowed = f"allowed range {_declared_range(variable)}" if kind in ("Real", "Integer") else ""
    if kind == "Real":
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ScenarioError(f"{where}: {value!r} is not a number; {allowed}")
        if not math.isfinite(value):
            raise ScenarioError(f"{where}: {value!r} is not finite; {allowed}")
    elif kind == "Integer":
        if isinstance(value, bool) or not isinstance(value, int):
            raise ScenarioError(f"{where}: {value!r} is not an integer; {allowed}")
    elif kind == "Boolean":
        if not isinstance(value, bool):
            raise ScenarioError(f"{where}: {value!r} is not true or false")
        return
    elif kind == "String":
        if not isinstance(value, str):
            raise ScenarioError(f"{where}: {value!r} is not a string")
        return
    else:
        raise ScenarioError(f"{where}: {kind} parameters are not supported")
    low = float(variable.min) if variable.min is not None else -math.inf
    high = float(variable.max) if variable.max is not None else math.inf
    if not low <= value <= high:
        raise ScenarioError(f"{where}: {value!r} is outside the {allowed} that the FMU declares")


def _declared_range(variable) -> str:
    """The declared [min, max] as interval text; a bound declared as the double next to a short
    number is shown as that number, open: [1.0000000000000002, 2] is the same set of doubles as
    (1, 2] (armcosim FMUs declare open bounds so, fmu_support/slave_base.py)."""
    integer = variable.type == "Integer"
    low = float(variable.min) if variable.min is not None else -math.inf
    high = float(variable.max) if variable.max is not None else math.inf
    low_text, low_open = _bound_text(low, -math.inf, integer)
    high_text, high_open = _bound_text(high, math.inf, integer)
    return f"{'(' if low_open else '['}{low_text}, {high_text}{')' if high_open else ']'}"


def _bound_text(bound: float, outward: float, integer: bool) -> tuple[str, bool]:
    if math.isinf(bound):
        return ("inf" if bound > 0 else "-inf"), True
    if integer:
        return str(int(bound)), False
    neighbour = math.nextafter(bound, outward)
    if len(_short(neighbour)) < len(_short(bound)):
        return _short(neighbour), True
    return _short(bound), False


def _short(x: float) -> str:
    text = repr(x)
    return text[:-2] if text.endswith(".0") else text
