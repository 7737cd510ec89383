"""The master's FMI 3.0 co-simulation adapter: fmpy's FMU3Slave and the raw fmi3 functions.

- Set-up: fmi3InstantiateCoSimulation with logging on, early return not allowed, and event mode
  used when the FMU declares hasEventMode; parameters set (an array whole: its start values with
  the scenario's elements over them), then enterInitializationMode(start, stop) and
  exitInitializationMode; in event mode, fmi3UpdateDiscreteStates until no update is needed, then
  fmi3EnterStepMode.
- Values: Float32, Float64, Int8 to UInt64, Boolean, String, Binary and Enumeration, scalars and
  arrays (an array is read and set whole), one fmi3Get/fmi3Set call per channel.
- doStep (FMI 3.0 section 4.3): a warning is logged; terminateSimulation is a terminate request
  ending at lastSuccessfulTime; eventHandlingNeeded (event mode) is answered at t + h by event mode,
  fmi3UpdateDiscreteStates until done, and step mode again, before the master reads the outputs;
  a discard without terminateSimulation, an early return, an error or a fatal status fails.
Clocks (and so scheduled execution) are not supported: a Clock variable cannot be exchanged.
"""
from __future__ import annotations

import ctypes

from fmpy.fmi3 import FMU3Slave

from armcosim.master import adapter as shared
from armcosim.master.adapter import DISCARD, Port, TerminationRequest

_INTEGERS = ("Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64")
TYPES = {  # FMI type -> (ctypes value type, getter name, setter name)
    "Float64": (ctypes.c_double, "fmi3GetFloat64", "fmi3SetFloat64"),
    "Float32": (ctypes.c_float, "fmi3GetFloat32", "fmi3SetFloat32"),
    **{name: (getattr(ctypes, f"c_{name.lower()}"), f"fmi3Get{name}", f"fmi3Set{name}") for name in _INTEGERS},
    "Boolean": (ctypes.c_bool, "fmi3GetBoolean", "fmi3SetBoolean"),
    "Enumeration": (ctypes.c_int64, "fmi3GetInt64", "fmi3SetInt64"),   # the item's value
    "String": (ctypes.c_char_p, "fmi3GetString", "fmi3SetString"),      # held as codes (master.strings)
    "Binary": (ctypes.POINTER(ctypes.c_uint8), "fmi3GetBinary", "fmi3SetBinary"),   # codes of the hex text
}
_TRUE = ctypes.c_bool(True)


class StepFlags(ctypes.Structure):
    """fmi3DoStep's output arguments, in one structure that the C step loop (master.c_step_loop) writes too."""

    _fields_ = [("event_handling_needed", ctypes.c_bool), ("terminate_simulation", ctypes.c_bool),
                ("early_return", ctypes.c_bool), ("last_successful_time", ctypes.c_double)]


def _value(type_name: str, text: str):
    """A start value of the model description as the setter takes it."""
    if type_name in ("Float32", "Float64"):
        return float(text)
    if type_name == "Boolean":
        return text in ("true", "1")
    if type_name == "Binary":
        return bytes.fromhex(text)
    if type_name == "String":
        return text
    return int(text)


class Fmi3Adapter(shared.Adapter):
    """One FMI 3.0 co-simulation FMU of the master."""

    version = "3.0"
    types = TYPES

    def __init__(self, owner, description) -> None:
        super().__init__(owner, description)
        self.event_mode = bool(description.coSimulation.hasEventMode)
        self.step_flags = flags = StepFlags()
        self._flags = tuple(ctypes.byref(flags, getattr(StepFlags, name).offset) for name, _ in StepFlags._fields_)
        self._ended_at: float | None = None

    @staticmethod
    def arguments(component, vrs, values, count: int, codec) -> tuple:
        if isinstance(codec, shared.BinaryCodec):
            return (component, vrs, ctypes.c_size_t(len(vrs)), codec.sizes, values, ctypes.c_size_t(count))
        return (component, vrs, ctypes.c_size_t(len(vrs)), values, ctypes.c_size_t(count))

    def output_dependencies(self) -> dict[str, list[str] | None]:
        """Output port -> the input ports it depends on directly (ModelStructure/Output), None when undeclared;
        an array element depends on every element of the inputs its variable depends on."""
        found: dict[str, list[str] | None] = {}
        for unknown in self.description.outputs:
            dependencies = unknown.dependencies
            inputs = None if dependencies is None else [
                element.name for variable in dependencies if variable.causality == "input"
                for element in self._elements[id(variable)]]
            for element in self._elements[id(unknown.variable)]:
                found[element.name] = inputs
        return found

    def load(self, unzip_dir: str) -> None:
        self.fmu = self._new_fmu(FMU3Slave, unzip_dir)
        self.fmu.instantiate(loggingOn=True, eventModeUsed=self.event_mode, earlyReturnAllowed=False,
                             logMessage=self._log)
        self.component = ctypes.c_void_p(self.fmu.component)
        self._do_step = shared.raw_function(self.fmu, "fmi3DoStep")

    def _log(self, environment, status, category, message) -> None:
        shared.deliver_message(self.owner, self.owner.name, status,
                               message.decode("utf-8", "replace") if message else "",
                               category.decode("utf-8", "replace") if category else "")

    def reset(self) -> None:
        self.fmu.reset()

    def set_start_values(self, values: list[tuple[Port, object]]) -> None:
        """Scalars as given; an array whole, the elements not given at their start values."""
        chosen: dict[int, list] = {}
        for port, value in values:
            elements = self.element_ports(port)
            if id(port.variable) not in chosen:
                chosen[id(port.variable)] = [_value(port.type, element.start_value) if element.start_value is not None
                                             else None for element in elements]
            chosen[id(port.variable)][port.index] = bytes.fromhex(value) if port.type == "Binary" else value
        for key, array in chosen.items():
            variable = self._elements[key][0].variable
            getattr(self.fmu, f"set{'Int64' if variable.type == 'Enumeration' else variable.type}")(
                [variable.valueReference], array)

    def initialise(self, start: float, stop: float) -> None:
        self.fmu.enterInitializationMode(startTime=start, stopTime=stop)
        self.fmu.exitInitializationMode()
        if self.event_mode:
            if self._update_discrete_states():
                raise RuntimeError("the FMU asked to terminate the simulation during initialisation")
            self.fmu.enterStepMode()

    def _update_discrete_states(self) -> bool:
        """fmi3UpdateDiscreteStates until no further update is needed; True if the FMU asks to terminate."""
        while True:
            needs_update, terminate, *_ = self.fmu.updateDiscreteStates()
            if terminate:
                return True
            if not needs_update:
                return False

    def parameter_values(self) -> dict[str, object]:
        """Every parameter's value (array elements by port name) as the initialised FMU reports it."""
        values: dict[str, object] = {}
        for variable in self.description.modelVariables:
            if variable.causality not in ("parameter", "structuralParameter") or variable.type not in TYPES:
                continue
            elements = self._elements[id(variable)]
            getter = getattr(self.fmu, f"get{'Int64' if variable.type == 'Enumeration' else variable.type}")
            read = getter([variable.valueReference], len(elements))
            for element, value in zip(elements, read):
                values[element.name] = value.hex() if isinstance(value, bytes) else value
        return values

    def do_step(self, t: float, h: ctypes.c_double) -> None:
        status = self._do_step(self.component, ctypes.c_double(t), h, _TRUE, *self._flags)
        flags = self.step_flags
        if status or flags.terminate_simulation or flags.event_handling_needed or flags.early_return:
            self.step_status(status, t, h.value)

    @property
    def raw_step(self):
        """The raw fmi3DoStep (raw_function), which the C step loop (master.c_step_loop) calls itself,
        its output arguments into step_flags."""
        return self._do_step

    def step_status(self, status: int, t: float, h: float) -> None:
        """doStep(t, h) returned `status` or raised a flag (step_flags), here or in the C step loop."""
        flags = self.step_flags
        if flags.terminate_simulation and status <= DISCARD and not self.owner.failed_step():
            self._ended_at = flags.last_successful_time
            raise TerminationRequest()
        if status:
            shared.call_status(self.owner, "fmi3DoStep", status)
        if flags.early_return:
            raise RuntimeError(f"fmi3DoStep returned early at t = {flags.last_successful_time:.9g} s although "
                               "early return was not allowed")
        if flags.event_handling_needed and self.event_mode:
            self.fmu.enterEventMode()
            if self._update_discrete_states():
                self._ended_at = t + h
                raise TerminationRequest()
            self.fmu.enterStepMode()

    def last_successful_time(self) -> float | None:
        """After a terminate request: the time the FMU got to (doStep's lastSuccessfulTime, or the
        event's time when it asked in event mode)."""
        return self._ended_at

    def release(self) -> None:
        super().release()
        self._ended_at = None
