"""What the master's loop needs of one FMU, whatever its FMI version: ports, channels, statuses.

The loop (master.cosimulation) knows no FMI version. It asks an adapter (master.fmi2_adapter,
master.fmi3_adapter) to load, initialise, step, reset and free an FMU, and moves values through
channels that the adapter builds once: a channel is one raw C function of the FMU (fmi2GetReal,
fmi3SetFloat64, ...) with its ctypes arguments prepared, and the positions of its values in the
master's exchange vector. This module holds what both versions share:

- Port: one scalar value of an FMU, by the name the scenario uses. An FMI 2.0 variable is one port;
  an FMI 3.0 array variable `q` of shape (2,) is the ports `q[1]` and `q[2]` (row-major, 1-based,
  `m[1,2]` for more dimensions), so an FMI 3.0 array connects to the scalar elements of an FMI 2.0
  FMU and result columns keep their names whatever the version.
- Channel building: one channel per FMI type; an array is read and written whole, so elements that
  the scenario does not exchange get positions of their own (`padding`) in the exchange vector.
- Codecs for String and Binary values, held as codes in the exchange vector (master.strings).
- The status rules: a warning is logged and counted, anything worse fails the call.
"""
from __future__ import annotations

import ctypes
import logging
import math
from dataclasses import dataclass
from typing import Any, Protocol
from collections.abc import Callable

import numpy as np
from fmpy.fmi1 import FMICallException

from armcosim.master.strings import StringTable

LOG = logging.getLogger("armcosim.fmu")
STATUS_LABELS = ("ok", "warning", "discard", "error", "fatal", "pending")
PROBLEMS = ("discard", "error", "fatal")
WARNING = 1                 # fmi2Warning = fmi3Warning: a status above it fails the call, as in fmpy's wrappers
ERROR = 3                   # fmi2Error = fmi3Error: a message logged with it (or fatal) fails the run
DISCARD = 2                 # fmi2Discard = fmi3Discard
WARNINGS_SHOWN = 5          # warning statuses logged per instance; the rest are counted
SAME_KIND = {"Real": "Float64", "Integer": "Int32"}   # FMI 2.0 type -> the FMI 3.0 type of the same values
INTEGER_RANGES = {"Int8": (-2**7, 2**7 - 1), "UInt8": (0, 2**8 - 1), "Int16": (-2**15, 2**15 - 1),
                  "UInt16": (0, 2**16 - 1), "Int32": (-2**31, 2**31 - 1), "UInt32": (0, 2**32 - 1),
                  "Int64": (-2**63, 2**63 - 1), "UInt64": (0, 2**64 - 1)}
FLOAT_TYPES = ("Real", "Float32", "Float64")


def kind(type_name: str) -> str:
    """The type of a variable's values across versions: an FMI 2.0 Real connects to an FMI 3.0 Float64."""
    return SAME_KIND.get(type_name, type_name)


def connectable(source: str, target: str) -> bool:
    """Whether an output of type `source` may feed an input of type `target`: the same kind, any two
    float types (Float64 to Float32 rounds to the nearest Float32), or integer types whose target
    range holds every value of the source's (UInt16 to Int32, not Int32 to Int8)."""
    source, target = kind(source), kind(target)
    if source == target or (source in FLOAT_TYPES and target in FLOAT_TYPES):
        return True
    if source in INTEGER_RANGES and target in INTEGER_RANGES:
        (low, high), (target_low, target_high) = INTEGER_RANGES[source], INTEGER_RANGES[target]
        return target_low <= low and high <= target_high
    return False


class TerminationRequest(Exception):
    """doStep said the FMU asks to end the simulation (FMI 2.0: fmi2Discard and fmi2Terminated;
    FMI 3.0: terminateSimulation): the run ends here, cleanly."""


class RefusedInitialisation(RuntimeError):
    """The FMU logged an error in exitInitializationMode: returning OK (pythonfmu cannot return an
    error) or an error status (the native FMUs, as the standard asks)."""


@dataclass(frozen=True)
class Port:
    """One scalar value of an FMU: a scalar variable, or element `index` (row-major) of an array.
    Every attribute of the variable (type, causality, valueReference, min, max, ...) reads through."""

    name: str
    variable: Any               # fmpy's ModelVariable
    index: int = 0
    size: int = 1               # the variable's element count

    def __getattr__(self, attribute: str):
        if attribute.startswith("__") or attribute == "variable":   # copy and pickle probe before __init__
            raise AttributeError(attribute)
        return getattr(self.variable, attribute)

    @property
    def start_value(self) -> str | None:
        """This element's start value as the model description writes it (None: no start)."""
        start = self.variable.start
        if start is None or self.size == 1:
            return start
        values = start.split()
        return values[self.index] if len(values) == self.size else values[0]


def ports_of(description) -> dict[str, Port]:
    """Every variable of a model description as ports, in declaration order."""
    ports: dict[str, Port] = {}
    for variable in description.modelVariables:
        shape = tuple(getattr(variable, "shape", None) or ())
        if not shape:
            ports[variable.name] = Port(variable.name, variable)
            continue
        size = math.prod(shape)
        for index, element in enumerate(np.ndindex(*shape)):
            label = ",".join(str(i + 1) for i in element)
            ports[f"{variable.name}[{label}]"] = Port(f"{variable.name}[{label}]", variable, index, size)
    return ports


def raw_function(fmu, name: str) -> Callable:
    """A function pointer to `name` of the FMU's library taking ctypes objects only, returning the status.

    The step loop calls the FMU's C functions directly: fmpy's wrappers add a Python call and a
    status check per call, and ctypes' conversion of each argument through argtypes costs more than
    the call itself (measured: 2.4 us against 0.6 us for a 4-argument call). So the loop uses its own
    function pointers without argtypes and passes only ctypes objects built once (component, value
    references, counts, buffer), and checks the status itself, raising fmpy's own FMICallException
    as its wrappers do."""
    function = fmu.dll._FuncPtr(ctypes.cast(getattr(fmu.dll, name), ctypes.c_void_p).value)
    function.restype = ctypes.c_int            # the status; argtypes stay None: callers pass ctypes objects
    if fmu.fmiCallLogger is not None:          # a logged run (master.fmi_call_log): each call written down
        from armcosim.master.fmi_call_log import logged_function
        return logged_function(fmu, name, function)
    return function


class InstanceReport(Protocol):
    """What an adapter tells the master of its instance, and asks of it: the adapters' only way into
    the master's record of an instance (master.cosimulation keeps it)."""

    name: str

    def logged(self, label: str, text: str, category: str) -> None:
        """The FMU logged `text` with status `label` in the log category `category` ("" for none)."""

    def warned(self) -> int:
        """A call returned a warning status: the count of them so far."""

    def failed_step(self) -> bool:
        """The FMU logged an error or a refused step since it was instantiated."""


def call_status(owner: InstanceReport, function: str, status: int) -> None:
    """A call returned something else than OK: log a warning, raise for anything worse.
    `owner`: what the master hears of the instance (InstanceReport)."""
    if status > WARNING:
        raise FMICallException(function=function, status=status)
    warnings = owner.warned()
    if warnings <= WARNINGS_SHOWN:
        label = function[:4] + "Warning"                 # fmi2Warning, fmi3Warning
        LOG.warning("[%s] %s returned %s%s", owner.name, function, label,
                    " (further warnings are counted, not shown)" if warnings == WARNINGS_SHOWN else "")


class ErrorFlag:
    """Set when any FMU logs an error or fatal message; the master clears and reads it (and the C
    step loop, master.c_step_loop, reads `flag` itself)."""

    def __init__(self) -> None:
        self.flag = ctypes.c_int(0)

    @property
    def raised(self) -> bool:
        return bool(self.flag.value)

    @raised.setter
    def raised(self, value: bool) -> None:
        self.flag.value = int(value)


ERROR_LOGGED = ErrorFlag()


def terminate_and_free(fmu) -> None:
    """fmiXTerminate and fmiXFreeInstance through fmpy, the second also when the first fails."""
    try:
        fmu.terminate()
    except Exception:  # noqa: BLE001 - free every instance even if one cannot terminate
        pass
    try:
        fmu.freeInstance()
    except Exception:  # noqa: BLE001
        pass


def deliver_message(owner: InstanceReport | None, name: str, status: int, text: str, category: str = "") -> None:
    """An FMU's log message: told to its instance `owner` (InstanceReport; None: an instance not
    known) and logged under the instance name when not OK: a
    warning as a warning; a discard or an error of a known instance only as a debug line (shown
    with --verbose), since the error the run then raises carries it already."""
    if status >= ERROR:
        ERROR_LOGGED.raised = True
    label = STATUS_LABELS[status] if 0 <= status < len(STATUS_LABELS) else str(status)
    if owner is not None:
        owner.logged(label, text, category)
    if status >= 1:
        (LOG.debug if owner is not None and status >= DISCARD else LOG.warning)("[%s] %s: %s", name, label, text)


@dataclass
class Channel:
    """One direction of one FMI type for one FMU: value references and a preallocated buffer."""

    vrs: ctypes.Array         # the value references (the C step loop passes them itself)
    values: ctypes.Array
    view: np.ndarray | None   # numpy view on `values` (None when a codec converts them)
    positions: np.ndarray     # where the values live in the master's exchange vector
    call: Callable            # the FMU's raw get or set function (raw_function)
    function: str             # its FMI name, for errors
    arguments: tuple          # the call's ctypes arguments, built once
    codec: StringCodec | BinaryCodec | None = None    # String and Binary values: codes in the exchange vector
    in_place: bool = False    # `values` is the stretch of the exchange vector at `positions`: no copy


class StringCodec:
    """String values as codes of a run's StringTable."""

    def __init__(self, strings: StringTable) -> None:
        self.strings = strings

    def read(self, channel: Channel) -> list[int]:
        return [self.strings.code(value) for value in channel.values]

    def write(self, channel: Channel, codes: np.ndarray) -> None:
        raw = self.strings.raw
        for index, code in enumerate(codes):
            channel.values[index] = raw[int(code)]


class BinaryCodec:
    """FMI 3.0 Binary values as codes of their hexadecimal text (the text result files show)."""

    def __init__(self, strings: StringTable, count: int) -> None:
        self.strings = strings
        self.sizes = (ctypes.c_size_t * count)()
        self._buffers: dict[int, tuple] = {}     # code -> (pointer, size, buffer kept alive) the FMU reads

    def read(self, channel: Channel) -> list[int]:
        return [self.strings.encode(ctypes.string_at(pointer, size).hex() if pointer else "")
                for pointer, size in zip(channel.values, self.sizes)]

    def write(self, channel: Channel, codes: np.ndarray) -> None:
        for index, code in enumerate(codes):
            found = self._buffers.get(int(code))
            if found is None:
                data = bytes.fromhex(self.strings.texts[int(code)])
                buffer = (ctypes.c_uint8 * max(1, len(data))).from_buffer_copy(data or b"\0")
                found = self._buffers[int(code)] = (ctypes.cast(buffer, ctypes.POINTER(ctypes.c_uint8)), len(data),
                                                    buffer)
            channel.values[index], self.sizes[index] = found[0], found[1]


def group_by_type(ports: list[Port], position_of: Callable[[Port], int],
                  ports_of_variable: Callable[[Port], list[Port]]) -> dict[str, tuple[list[int], list[int]]]:
    """type -> (value references, positions of every value), variables in the order of their first
    port; an array brings all its elements, each at position_of(element)."""
    grouped: dict[str, tuple[list[int], list[int]]] = {}
    seen: set[int] = set()
    for port in ports:
        if id(port.variable) in seen:
            continue
        seen.add(id(port.variable))
        vrs, positions = grouped.setdefault(port.type, ([], []))
        vrs.append(port.valueReference)
        positions.extend(position_of(element) for element in ports_of_variable(port))
    return grouped


def build_channels(fmu, types: dict[str, tuple], arguments: Callable, ports: list[Port],
                   position_of: Callable[[Port], int], ports_of_variable: Callable[[Port], list[Port]],
                   getter: bool, strings: StringTable, current: np.ndarray) -> list[Channel]:
    """The FMU's calls for `ports`, one channel per FMI type. types: type -> (ctypes value type, getter
    name, setter name); arguments(component, vrs, values, count, codec): the call's arguments. A
    Float64 channel whose values sit in one stretch of the exchange vector `current`, in order,
    passes that stretch itself (in place: no copy per call; every output of an FMU recorded in
    declared order is one such stretch)."""
    component = ctypes.c_void_p(fmu.component)
    channels = []
    for type_name, (vrs, where) in group_by_type(ports, position_of, ports_of_variable).items():
        value_type, get_name, set_name = types[type_name]
        positions = np.array(where, dtype=int)
        first, count = int(positions[0]), len(positions)
        in_place = value_type is ctypes.c_double and np.array_equal(positions, np.arange(first, first + count))
        # as_ctypes keeps `current` alive as long as the channel refers to its memory
        values = np.ctypeslib.as_ctypes(current[first:first + count]) if in_place else (value_type * count)()
        codec = (StringCodec(strings) if type_name == "String"
                 else BinaryCodec(strings, count) if type_name == "Binary" else None)
        name = get_name if getter else set_name
        references = (ctypes.c_uint * len(vrs))(*vrs)
        channels.append(Channel(
            vrs=references,
            values=values,
            view=None if codec is not None else np.ctypeslib.as_array(values),
            positions=positions,
            call=raw_function(fmu, name),
            function=name,
            arguments=arguments(component, references, values, count, codec),
            codec=codec,
            in_place=in_place,
        ))
    return channels


class Adapter:
    """What an FMI version's adapter shares: its FMU's ports, channels and release. A subclass sets
    `version`, `types` (type -> ctypes value type, getter name, setter name) and `arguments`, and
    loads, initialises and steps its FMU."""

    version = ""
    types: dict[str, tuple] = {}

    def __init__(self, owner: InstanceReport, description) -> None:
        self.owner = owner                  # what the master hears of its instance, and all the adapter asks of it
        self.description = description
        self.ports: dict[str, Port] = ports_of(description)
        self._elements: dict[int, list[Port]] = {}
        for port in self.ports.values():
            self._elements.setdefault(id(port.variable), []).append(port)
        self.fmu = None
        self.component: ctypes.c_void_p | None = None
        self._do_step: Callable | None = None
        #: set before load for a logged run: fmpy's fmiCallLogger, given every FMI call (master.fmi_call_log)
        self.call_logger: Callable[[str], None] | None = None

    def _new_fmu(self, fmu_class, unzip_dir: str):
        """fmpy's FMU object of this FMU's version for the extracted FMU, named as the instance."""
        return fmu_class(guid=self.description.guid, unzipDirectory=unzip_dir, instanceName=self.owner.name,
                         modelIdentifier=self.description.coSimulation.modelIdentifier,
                         fmiCallLogger=self.call_logger)

    def element_ports(self, port: Port) -> list[Port]:
        """The ports of the variable that `port` belongs to (all elements of an array)."""
        return self._elements[id(port.variable)]

    @staticmethod
    def arguments(component, vrs, values, count: int, codec) -> tuple:
        """A get or set call's ctypes arguments (build_channels)."""
        raise NotImplementedError

    def channels(self, ports: list[Port], position_of: Callable[[Port], int], getter: bool, strings: StringTable,
                 current: np.ndarray) -> list[Channel]:
        return build_channels(self.fmu, self.types, self.arguments, ports, position_of, self.element_ports,
                              getter, strings, current)

    def release(self) -> None:
        """Terminate and free the instance, the second also when the first fails."""
        terminate_and_free(self.fmu)
