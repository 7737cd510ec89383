"""A thin base for the armcosim pythonfmu slaves: declared units and ranges, guarded callbacks.

pythonfmu 0.7.0 writes only `start` for a variable, no UnitDefinitions, no InitialUnknowns and no
dependencies (docs/fmi-notes.md). This base records unit/min/max and the direct dependencies of each
output, and completes the model description in `to_xml`: units with their SI base units,
ModelStructure with each output's dependencies and InitialUnknowns, and the paper's default
experiment (0 to 10 s at 1 ms). It also keeps Python exceptions from escaping an FMI callback (an escaping exception
becomes fmi2Fatal and later crashes the host, docs/fmi-notes.md). A refused step (the slave's
problem, a time jump, any step after an error) is logged with status discard in the category
logStepRefused and returns False, which pythonfmu reports as fmi2Discard with fmi2Terminated true:
every FMI 2.0 host ends the simulation there instead of retrying. A refusal at initialisation is
logged with status error (pythonfmu ignores what exit_initialization_mode returns) and every later
step is refused. fmi2GetFMUstate/SetFMUstate and serialization carry the whole internal state as JSON.

It also checks the call order (fmu_support/call_order.py: the native glue's states and messages): a
call the state machine forbids (a step before initialisation, a set after fmi2Terminate) does
nothing, is logged with status error and stops the instance. armcosim's own FMI 2.0 wrapper
(native/python_wrapper) checks the call order and the value references itself before it calls the
slave, and makes an error the slave logs the call's status (fmi2Error). pythonfmu's and pythonfmu3's
wrappers return OK from every get, set and lifecycle call whatever the slave does (only an exception
changes that, to fatal, which corrupts the host), so there such an error reaches the host as the
logged message and as the refusal (discard) of every later step (docs/fmi-notes.md).

No instance refers to itself (the getters and setters registered here hold a weak proxy): the
wrapper's fmi2FreeInstance drops the last reference and the instance is freed there and then,
without waiting for Python's cycle collector.
"""
from __future__ import annotations

import json
import math
import sys
import traceback
import weakref
from functools import partial
from pathlib import Path
from collections.abc import Callable, Iterable, Sequence
from xml.etree.ElementTree import Element, SubElement

from pythonfmu import DefaultExperiment, Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.enums import Fmi2Status
from pythonfmu._version import __version__ as PYTHONFMU_VERSION

from ..parameter_table.parameter_spec import ParameterSpec
from .call_order import FMI2_NAMES, GETTABLE, INITIALIZATION, INSTANTIATED, SETTABLE, STEP, TERMINATED, CallOrder
from .log_categories import STEP_REFUSED_CATEGORY
from .release import ARMCOSIM_VERSION

AUTHOR = "armcosim developers"
GENERATION_TOOL = f"armcosim {ARMCOSIM_VERSION} (PythonFMU {PYTHONFMU_VERSION})"
_STATE_PROBLEM = "armcosim_state_problem"      # key of a state that could not be saved or read
_EPSILON = sys.float_info.epsilon
#: The derived units the slaves use, in SI base units (FMI 2.0 BaseUnit; rad is a base unit there).
_DERIVED_UNITS = {"N": {"kg": 1, "m": 1, "s": -2}, "Hz": {"s": -1}}
_BASE_SYMBOLS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


class ArmcosimSlave(Fmi2Slave):
    """Common FMI glue: typed registration, parameter tables, XML completion, error containment."""

    author = AUTHOR
    version = ARMCOSIM_VERSION
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=0.001)   # Section V
    log_categories = {**Fmi2Slave.log_categories, STEP_REFUSED_CATEGORY:
                      "A refused doStep (fmi2Discard with fmi2Terminated true): the model cannot go on"}

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        drop_repeated_path_entries()
        self.call_order = CallOrder(FMI2_NAMES)
        self._describing = False     # True while to_xml reads the start values (no FMI call order then)
        self._attributes: dict[str, dict[str, str]] = {}
        self.parameter_values: dict[str, float] = {}
        self.failed = False          # set once a fatal problem was logged; every later step refuses
        self.start_time = 0.0
        self.next_time = 0.0         # where the last step ended: the next doStep's communication point
        # The fast paths of get_real / set_real (see there): value reference -> zero-argument
        # getter of a Real variable, and the Real inputs' values and value references.
        self._real_getters: dict[int, Callable[[], float]] = {}
        self.input_values: list[float] = []      # every Real input's value, in declared order
        self._input_vrs: list[int] = []          # the inputs' value references, in declared order
        self._output_vrs: list[int] = []         # the outputs' value references, in declared order
        self._dependencies: dict[str, tuple[str, ...]] = {}   # output -> inputs it depends on directly
        # Every output's value as last computed (output_values()); None: computed again when next
        # read. A slave sets it to None whenever something its outputs depend on changes.
        self._outputs: list[float] | None = None
        # CPython keeps an instance's attributes inline (fast to read) up to 29 of them; pythonfmu's
        # base sets 13 of these: a slave with more reads each one through a dictionary, every call.

    # ----- registration -------------------------------------------------------------------
    def register_parameters(self, specs: Iterable[ParameterSpec]) -> None:
        """Declare each spec as a fixed parameter whose value lands in self.parameter_values."""
        me = weakref.proxy(self)             # no reference cycle: the instance dies with its last reference
        for spec in specs:
            self.parameter_values[spec.name] = spec.default
            kind = Integer if spec.integer else Real
            variable = kind(
                spec.name,
                causality=Fmi2Causality.parameter,
                variability=Fmi2Variability.fixed,
                description=f"{spec.description}; allowed {spec.range_text()}",
                getter=lambda name=spec.name: me.parameter_values[name],
                setter=lambda value, name=spec.name: me._set_parameter(name, value),
            )
            self.register_variable(variable)
            if kind is Real:
                self._real_getters[variable.value_reference] = variable.getter
            attributes = {}
            if spec.unit:
                attributes["unit"] = spec.unit
            if math.isfinite(spec.minimum):
                attributes["min"] = _declared_bound(spec.minimum, spec.minimum_open, math.inf, spec.integer)
            if math.isfinite(spec.maximum):
                attributes["max"] = _declared_bound(spec.maximum, spec.maximum_open, -math.inf, spec.integer)
            self._attributes[spec.name] = attributes

    def register_inputs(self, base: str, count: int, unit: str, description: str) -> slice:
        """Declare base[1] .. base[count] as the next continuous Real inputs (start 0) of input_values.

        Returns where their values live: self.input_values[returned slice].
        """
        first = len(self.input_values)
        me = weakref.proxy(self)
        for index in range(count):
            position = len(self.input_values)
            self.input_values.append(0.0)
            variable = Real(
                f"{base}[{index + 1}]", causality=Fmi2Causality.input,
                variability=Fmi2Variability.continuous, description=f"{description} ({self.element_label(index)})",
                getter=partial(self.input_values.__getitem__, position),
                setter=lambda value, i=position: me._set_input(i, value))
            self._register_element(unit=self.element_unit(unit, index), variable=variable)
            self._input_vrs.append(variable.value_reference)
        return slice(first, len(self.input_values))

    def register_outputs(self, base: str, count: int, unit: str, description: str,
                         depends_on: tuple[str, ...] = (), sampled: bool = False) -> None:
        """Declare base[1] .. base[count] as the next Real outputs of output_values().

        depends_on: the inputs whose current value the outputs depend on directly (direct
        feedthrough), written to ModelStructure; none by default. sampled: the outputs change only
        at communication points and are held in between (FMI variability discrete), otherwise
        continuous."""
        me = weakref.proxy(self)
        for index in range(count):
            position = len(self._output_vrs)      # this output's place in output_values()
            variable = Real(
                f"{base}[{index + 1}]", causality=Fmi2Causality.output,
                variability=Fmi2Variability.discrete if sampled else Fmi2Variability.continuous,
                initial=Fmi2Initial.calculated, description=f"{description} ({self.element_label(index)})",
                getter=lambda position=position: me.output_values()[position])
            self._register_element(unit=self.element_unit(unit, index), variable=variable)
            self._output_vrs.append(variable.value_reference)
            self._dependencies[variable.name] = tuple(depends_on)

    def element_label(self, index: int) -> str:
        """What a joint signal's element index (0-based) is called in its description: 'joint 1'
        (a robot's slaves add the joint's name)."""
        return f"joint {index + 1}"

    def element_unit(self, unit: str, index: int) -> str:
        """The unit of element index of a joint signal declared in `unit` (a robot's slaves: the
        unit of the joint's type)."""
        return unit

    def output_values(self) -> list[float]:
        """Every output's current value, in the order the outputs were registered.

        Computed by compute_outputs() once after each change (outputs_changed) and the same list
        until the next: reading the outputs allocates nothing and computes nothing twice. The list
        is the slave's own; pythonfmu copies it into the master's buffer, no caller may modify it.
        """
        outputs = self._outputs
        if outputs is None:
            outputs = self._outputs = self.compute_outputs()
        return outputs

    def compute_outputs(self) -> list[float]:
        """Every output's value from the slave's state, in the order the outputs were registered."""
        raise NotImplementedError

    def _register_element(self, variable: Real, unit: str) -> None:
        self.register_variable(variable)
        self._attributes[variable.name] = {"unit": unit} if unit else {}
        self._real_getters[variable.value_reference] = variable.getter

    # ----- value exchange: the calls a master makes every step ---------------------------------
    # pythonfmu's get_real / set_real look up each variable, check its type and call its getter or
    # setter one value at a time. These take the same values through tables built at registration;
    # a master setting every input in declared order (armcosim's does, every step) gets one slice copy.
    # Any value reference outside the tables (not a Real, unknown, or a parameter being set) goes
    # to pythonfmu's own method, which sets what it can and raises its TypeError naming the value
    # reference, as before. A master reading all outputs in declared order (armcosim's does, every
    # step) gets output_values() itself: the outputs are computed once, not once per variable.
    # Each first compares the call order's state with the allowed ones (out_of_order's answer when they
    # hold, without its call). Every get and set is contained: pythonfmu can report nothing but an
    # exception, which takes its fatal path and corrupts the host's heap (docs/fmi-notes.md). So a
    # failing call logs the cause with status error, marks the instance failed (every later step
    # refuses: fmi2Discard), and returns a value of the right type per reference (NaN, 0, false, "")
    # so the wrapper's conversion holds.
    def get_real(self, vrs: list[int]) -> list[float]:
        if self.call_order.state not in GETTABLE and self.out_of_order("fmi2GetReal", GETTABLE):
            return [math.nan] * len(vrs)
        try:
            if vrs == self._output_vrs:             # output_values(), written out: the hot path
                values = self._outputs
                if values is None:
                    values = self._outputs = self.compute_outputs()
            else:
                getters = self._real_getters
                try:
                    values = [getters[vr]() for vr in vrs]
                except KeyError:
                    values = super().get_real(vrs)
            if len(values) != len(vrs):
                raise ValueError(f"{len(values)} values for {len(vrs)} value references")
            return values
        except Exception:  # noqa: BLE001 - nothing may escape into the FMI wrapper
            return self._failed_get("fmi2GetReal", vrs, math.nan)

    def set_real(self, vrs: list[int], values: list[float]) -> None:
        if self.call_order.state not in SETTABLE and self.out_of_order("fmi2SetReal", SETTABLE):
            return
        try:
            if vrs == self._input_vrs:            # every input in declared order: one slice copy
                self.input_values[:] = values
                self.inputs_changed()
                return
            inputs = self._input_vrs
            try:
                targets = [inputs.index(vr) for vr in vrs]
            except ValueError:                    # parameters (their setters check) or a wrong reference
                super().set_real(vrs, values)
                return
            stored = self.input_values
            for position, value in zip(targets, values):
                stored[position] = value
            self.inputs_changed()
        except Exception:  # noqa: BLE001 - nothing may escape into the FMI wrapper
            self._failed_call("fmi2SetReal", vrs)

    def get_integer(self, vrs: list[int]) -> list[int]:
        return self._contained_get("fmi2GetInteger", vrs, 0, super().get_integer)

    def get_boolean(self, vrs: list[int]) -> list[bool]:
        return self._contained_get("fmi2GetBoolean", vrs, False, super().get_boolean)

    def get_string(self, vrs: list[int]) -> list[str]:
        return self._contained_get("fmi2GetString", vrs, "", super().get_string)

    def set_integer(self, vrs: list[int], values: list[int]) -> None:
        self._contained_call("fmi2SetInteger", vrs, super().set_integer, vrs, values)

    def set_boolean(self, vrs: list[int], values: list[bool]) -> None:
        self._contained_call("fmi2SetBoolean", vrs, super().set_boolean, vrs, values)

    def set_string(self, vrs: list[int], values: list[str]) -> None:
        self._contained_call("fmi2SetString", vrs, super().set_string, vrs, values)

    def out_of_order(self, function: str, allowed: tuple[str, ...]) -> bool:
        """True (the failure logged, the instance stopped) when the state machine forbids `function` now."""
        if self._describing:
            return False
        problem = self.call_order.problem(function, allowed)
        if problem:
            self.fail(problem)
        return problem is not None

    def _contained_get(self, function: str, vrs: list[int], fallback, getter: Callable) -> list:
        if self.out_of_order(function, GETTABLE):
            return [fallback] * len(vrs)
        try:
            values = getter(vrs)
            if len(values) != len(vrs):
                raise ValueError(f"{len(values)} values for {len(vrs)} value references")
            return values
        except Exception:  # noqa: BLE001 - nothing may escape into the FMI wrapper
            return self._failed_get(function, vrs, fallback)

    def _contained_call(self, function: str, vrs, call: Callable, *arguments) -> None:
        if self.out_of_order(function, SETTABLE):
            return
        try:
            call(*arguments)
        except Exception:  # noqa: BLE001 - nothing may escape into the FMI wrapper
            self._failed_call(function, vrs)

    def _failed_get(self, function: str, vrs: list[int], fallback) -> list:
        self._failed_call(function, vrs)
        try:
            return [fallback] * len(vrs)
        except Exception:  # noqa: BLE001 - vrs is built by the wrapper; this cannot fail in practice
            return []

    def _failed_call(self, function: str, vrs) -> None:
        try:
            references = ", ".join(map(str, vrs))
        except Exception:  # noqa: BLE001
            references = "?"
        self.fail(f"{function} of value reference(s) {references} failed: {exception_text()}")

    def _set_parameter(self, name: str, value: float) -> None:
        if self.initialized:
            # docs/fmi-notes.md: nothing stops a master from setting a fixed parameter after initialisation.
            self.log(f"parameter {name} is fixed after initialisation; the new value {value!r} is "
                     f"ignored (it keeps {self.parameter_values[name]!r})", Fmi2Status.warning)
            return
        self.parameter_values[name] = value
        self.outputs_changed()            # before initialisation some outputs show parameters (q0)

    def _set_input(self, position: int, value: float) -> None:
        self.input_values[position] = value
        self.inputs_changed()

    def inputs_changed(self) -> None:
        """Hook for slaves whose outputs depend directly on inputs."""

    def outputs_changed(self) -> None:
        """What the outputs are computed from has moved (a step, a restored state, new settings): they
        are computed again by compute_outputs() when next read (output_values keeps them till then)."""
        self._outputs = None

    @property
    def initialized(self) -> bool:
        return getattr(self, "_initialized", False)

    # ----- lifecycle ------------------------------------------------------------------------
    def setup_experiment(self, start_time: float, stop_time=None, tolerance=None) -> None:
        if self.out_of_order("fmi2SetupExperiment", (INSTANTIATED,)):
            return
        try:
            self.start_time = self.next_time = float(start_time)
        except Exception:  # noqa: BLE001 - nothing may escape into the FMI wrapper
            self.fail(f"fmi2SetupExperiment failed: {exception_text()}")

    def enter_initialization_mode(self) -> None:
        """The model is built at exit_initialization_mode; here only the state changes."""
        if not self.out_of_order("fmi2EnterInitializationMode", (INSTANTIATED,)):
            self.call_order.state = INITIALIZATION

    def terminate(self) -> None:
        if self.out_of_order("fmi2Terminate", (STEP,)):
            return
        self.call_order.state = TERMINATED
        try:
            self.finish()
        except Exception:  # noqa: BLE001 - nothing may escape into the FMI wrapper
            self.log(f"fmi2Terminate failed: {exception_text()}", Fmi2Status.error)

    def finish(self) -> None:
        """Hook for slaves with something to release at fmi2Terminate."""

    def exit_initialization_mode(self) -> None:
        if self.out_of_order("fmi2ExitInitializationMode", (INITIALIZATION,)):
            return
        self.call_order.state = STEP
        try:
            problems = self.initialize()
        except Exception:  # noqa: BLE001 - nothing may escape into the FMI wrapper
            problems = [f"initialisation failed: {exception_text()}"]
        self._initialized = True
        self.outputs_changed()
        self.next_time = self.start_time
        if problems:
            self.fail(f"refusing to run: {'; '.join(problems)}")

    def initialize(self) -> list[str]:
        """Build the model from the parameters; return the problems that prevent running."""
        return []

    def do_step(self, current_time: float, step_size: float) -> bool:
        # the allowed state first: the calls every step makes check it without a call (the same answer)
        problem = None if self.call_order.state == STEP else self.call_order.problem("fmi2DoStep", (STEP,))
        if problem:                               # pythonfmu can return no fmi2Error: a refusal
            self.refuse(problem)
            return False
        if self.failed:
            self.refuse(f"step at t = {current_time!r} refused: an earlier error stopped this instance")
            return False
        expected = self.next_time
        try:
            if abs(current_time - expected) <= time_tolerance(expected, step_size) and 0.0 < step_size < math.inf:
                problem = self.step(current_time, step_size)
            else:
                problem = self._time_problem(current_time, step_size)
        except Exception:  # noqa: BLE001 - nothing may escape into the FMI wrapper
            problem = f"unexpected failure: {exception_text()}"
        if problem:
            self.refuse(f"step at t = {current_time!r}, h = {step_size!r} refused: {problem}")
            return False
        self.next_time = current_time + step_size
        return True

    def _time_problem(self, current_time: float, step_size: float) -> str:
        """Why (t, h) cannot be the next step (the native glue's checks and texts): a time or step that
        is not finite and positive, or a point away from where the last step ended."""
        if not (math.isfinite(current_time) and step_size > 0.0 and math.isfinite(step_size)):
            return (f"currentCommunicationPoint = {current_time!r} must be finite and communicationStepSize = "
                    f"{step_size!r} finite and > 0")
        return f"the communication point must be t = {self.next_time!r}, where the last step ended (no time jumps)"

    def step(self, current_time: float, step_size: float) -> str | None:
        """Advance over [current_time, current_time + step_size]; return a problem or None."""
        raise NotImplementedError

    def fail(self, message: str, status: Fmi2Status = Fmi2Status.error) -> None:
        """Log `message` with `status`; every later step is refused."""
        self.failed = True
        self.outputs_changed()            # a failed plant shows no feedthrough accelerations
        self.log(message, status, STEP_REFUSED_CATEGORY if status == Fmi2Status.discard else None)

    def refuse(self, message: str) -> None:
        """A refused doStep: fmi2Discard (pythonfmu then reports fmi2Terminated), logged as such."""
        self.fail(message, Fmi2Status.discard)

    def log(self, msg: str, status: Fmi2Status = Fmi2Status.ok, category=None, debug=None) -> None:
        # FMI 2.0 hands the message to the logger as a printf format (fmpy's proxy and pythonfmu's
        # cppfmu logger both call vsnprintf on it): a bare % in a value or traceback would be read as
        # a conversion and could crash the host, so it is escaped.
        super().log(msg.replace("%", "%%"), status, category)

    # ----- FMU state: fmi2GetFMUstate / SetFMUstate / (de)serialization ----------------------
    # pythonfmu's default state is the registered variables only (docs/fmi-notes.md), which loses every
    # internal buffer. Here the state is everything needed to continue identically, as plain JSON
    # types (floats round-trip exactly through json, which writes repr): the parameters, the
    # lifecycle flags and what the slave's model_state() returns. pythonfmu serializes the state
    # object with json.dumps and keeps it alive as the fmi2FMUstate, so it must share nothing
    # mutable with the live instance.
    def model_state(self) -> dict:
        """The slave's time, held inputs and internal model state, as JSON types."""
        return {}

    def restore_model_state(self, state: dict) -> None:
        """Undo model_state(); the model is rebuilt by initialize() first if the saved one was initialised."""

    def _get_fmu_state(self) -> dict:
        try:
            state = {"model": self.modelName, "parameters": self.parameter_values,
                     "initialized": self.initialized, "failed": self.failed, "start_time": self.start_time,
                     "next_time": self.next_time, "state": self.model_state()}
            return json.loads(json.dumps(state))     # a detached copy, and proof that it serializes
        except Exception:  # noqa: BLE001 - nothing may escape into the FMI wrapper
            problem = f"could not save the FMU state: {exception_text()}"
            self.log(problem, Fmi2Status.error)
            return {_STATE_PROBLEM: problem}

    def _set_fmu_state(self, state: dict) -> None:
        # A state comes from fmi2GetFMUstate or fmi2DeSerializeFMUstate of any bytes, so it is checked
        # against the shape this slave produces before any of it is applied; a state that does not
        # fit is refused (logged with status error, the instance marked failed) and the instance
        # keeps its own state. A state that fits but cannot be applied is rolled back the same way.
        try:
            problem = self._state_problem(state)
            if problem is None:
                saved = self._get_fmu_state()
                try:
                    self._apply_fmu_state(state)
                except Exception:  # noqa: BLE001 - roll back, then report
                    problem = f"it could not be applied: {exception_text()}"
                    self._apply_fmu_state(saved)
        except Exception:  # noqa: BLE001 - nothing may escape into the FMI wrapper
            problem = exception_text()
        if problem:
            self.fail(f"could not restore the FMU state: {problem}")

    def _state_problem(self, state) -> str | None:
        """Why `state` is not a state of this slave, or None. The model part is compared with the
        model_state() this slave has after initialize() with the state's parameters."""
        if not isinstance(state, dict):
            return f"the state is a {type(state).__name__}, not a dict"
        if _STATE_PROBLEM in state:
            return str(state[_STATE_PROBLEM])
        expected = {"model", "parameters", "initialized", "failed", "start_time", "next_time", "state"}
        if set(state) != expected:
            return f"the state has the keys {sorted(map(str, state))}, expected {sorted(expected)}"
        if state["model"] != self.modelName:
            return f"the state belongs to {state['model']!r}, not to {self.modelName!r}"
        parameters = state["parameters"]
        if not isinstance(parameters, dict) or set(parameters) != set(self.parameter_values):
            return "its parameters are not this FMU's parameters"
        for name, value in parameters.items():
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                return f"parameter {name} = {value!r} is not a number"
        if not isinstance(state["initialized"], bool) or not isinstance(state["failed"], bool):
            return "initialized and failed must be true or false"
        for key in ("start_time", "next_time"):
            if isinstance(state[key], bool) or not isinstance(state[key], (int, float)) or not math.isfinite(state[key]):
                return f"{key} = {state[key]!r} is not a finite number"
        saved = self._get_fmu_state()
        try:
            self.parameter_values = dict(parameters)
            if state["initialized"]:
                problems = self.initialize()
                if problems:
                    return f"its parameters do not initialise: {'; '.join(problems)}"
            template = json.loads(json.dumps(self.model_state()))
        finally:
            self._apply_fmu_state(saved)
        return _shape_problem(state["state"], template, "state")

    def _apply_fmu_state(self, state: dict) -> None:
        self.parameter_values = dict(state["parameters"])
        self.start_time = float(state["start_time"])
        self.next_time = float(state["next_time"])
        self._initialized = False
        if state["initialized"]:
            rebuilt = self.initialize()
            if rebuilt:
                raise ValueError("; ".join(rebuilt))
        self.restore_model_state(state["state"])
        self._initialized = bool(state["initialized"])
        self.call_order.state = STEP if self._initialized else INSTANTIATED
        self.failed = bool(state["failed"])
        self.outputs_changed()

    @staticmethod
    def _fmu_state_to_bytes(state: dict) -> bytes:
        try:
            return json.dumps(state).encode("utf-8")
        except Exception as error:  # noqa: BLE001 - nothing may escape into the FMI wrapper
            return json.dumps({_STATE_PROBLEM: f"the state could not be serialized: {error!r}"}).encode("utf-8")

    @staticmethod
    def _fmu_state_from_bytes(state: bytes) -> dict:
        try:
            return json.loads(state.decode("utf-8"))
        except Exception as error:  # noqa: BLE001 - reported by _set_fmu_state, which can log
            return {_STATE_PROBLEM: f"the serialized state is not readable: {error!r}"}

    # ----- model description ----------------------------------------------------------------
    def to_xml(self, model_options: dict[str, str] | None = None) -> Element:
        self._describing = True          # pythonfmu reads every start value through get_*: no FMI call
        try:
            root = super().to_xml({} if model_options is None else model_options)
        finally:
            self._describing = False
        root.set("generationTool", GENERATION_TOOL)
        variables = root.find("ModelVariables")
        units = set()
        for node in variables:
            attributes = self._attributes.get(node.get("name"), {})
            typed = node[0]
            for key, value in attributes.items():
                typed.set(key, value)
            if typed.tag == "Real" and typed.get("start") is not None:
                # pythonfmu writes start with 16 significant digits (l2 = 4/3 as 1.333333333333333);
                # repr is the start value itself, so another tool (the native FMUs' build too) starts
                # from exactly the default this slave starts from.
                typed.set("start", repr(float(self.vars[int(node.get("valueReference"))].getter())))
            if "unit" in attributes:
                units.add(attributes["unit"])
        if units:
            definitions = Element("UnitDefinitions")
            for unit in sorted(units):
                SubElement(SubElement(definitions, "Unit", {"name": unit}), "BaseUnit", base_unit(unit))
            root.insert(list(root).index(root.find("CoSimulation")) + 1, definitions)
        self._complete_model_structure(root)
        return root

    def _complete_model_structure(self, root: Element) -> None:
        """Outputs with their direct dependencies; InitialUnknowns with theirs (FMI 2.0 section 2.2.8).

        An output depends on the inputs of register_outputs(depends_on=...). At initialisation the
        knowns are the inputs and the variables with initial="exact" (the parameters): an initial
        output is declared to depend on its feedthrough inputs and on every parameter, a safe
        superset (the initial torque depends on k1_hat0, the initial state on q0, ...).
        """
        variables = root.find("ModelVariables")
        index = {node.get("name"): position for position, node in enumerate(variables, start=1)}
        parameters = [position for position, node in enumerate(variables, start=1)
                      if node.get("causality") == "parameter"]
        structure = root.find("ModelStructure")
        outputs = structure.find("Outputs")
        if outputs is None:
            return
        initial = SubElement(structure, "InitialUnknowns")
        by_index = {position: name for name, position in index.items()}
        for unknown in outputs:
            inputs = sorted(index[name] for name in self._dependencies.get(by_index[int(unknown.get("index"))], ()))
            unknown.set("dependencies", " ".join(map(str, inputs)))
            SubElement(initial, "Unknown", {"index": unknown.get("index"),
                                            "dependencies": " ".join(map(str, sorted(inputs + parameters)))})


def drop_repeated_path_entries() -> None:
    """pythonfmu's and pythonfmu3's wrappers put the FMU's resources folder at the front of sys.path
    at every instantiation and never take it out: after 10,000 instances sys.path has 10,000 entries
    more, which every later import walks. A repeated entry changes no import (the first one found
    wins), so the repeats are dropped."""
    seen: set = set()
    try:
        kept = [entry for entry in sys.path if not (entry in seen or seen.add(entry))]
    except TypeError:                 # an unhashable entry a host put there: sys.path is left as it is
        return
    if len(kept) != len(sys.path):
        sys.path[:] = kept


def base_unit(unit: str) -> dict[str, str]:
    """BaseUnit attributes of a unit written as products and one quotient of symbols with integer
    powers ("kg.m2", "rad/s2", "N.m"): {"kg": "1", "m": "2", "s": "-2"} for N.m."""
    numerator, _, denominator = unit.partition("/")
    exponents: dict[str, int] = {}
    for part, sign in ((numerator, 1), (denominator, -1)):
        for factor in filter(None, part.split(".")):
            symbol = factor.rstrip("0123456789")
            power = sign * int(factor[len(symbol):] or 1)
            if symbol in _DERIVED_UNITS:
                for base, exponent in _DERIVED_UNITS[symbol].items():
                    exponents[base] = exponents.get(base, 0) + power * exponent
            elif symbol in _BASE_SYMBOLS:
                exponents[symbol] = exponents.get(symbol, 0) + power
            else:
                raise ValueError(f"unit {unit!r}: {symbol!r} is neither an SI base unit nor one of {sorted(_DERIVED_UNITS)}")
    return {symbol: str(exponent) for symbol, exponent in exponents.items() if exponent}


def _declared_bound(bound: float, is_open: bool, inward: float, integer: bool) -> str:
    """The min or max attribute for a bound: an open bound becomes the nearest allowed value.

    FMI 2.0 has only closed min/max. Declaring an open bound such as l2 > 1 as min = 1 would tell
    every tool that 1 is allowed; declaring the first double inside it, nextafter(1, inf) =
    1.0000000000000002, describes exactly the same set of doubles as (1, 2), so any FMI tool (and the
    armcosim master, which reads nothing but min/max) refuses the endpoints before the run.
    repr keeps the 17 significant digits that this needs.
    """
    if integer:
        return str(int(bound) + (0 if not is_open else 1 if inward > 0 else -1))
    return repr(math.nextafter(bound, inward) if is_open else float(bound))


def _shape_problem(value, template, where: str) -> str | None:
    """Why `value` does not have the shape of `template` (JSON types), or None.

    A table keeps its keys; a list of numbers (a vector: inputs, gains) keeps its length; any other
    list (a history that grows, say) may have any length, each item shaped as the template's first;
    a number stands for any number (an integer template for an integer); None stands for anything
    (a part not built yet, e.g. before the first sample)."""
    if template is None:
        return None
    if isinstance(template, dict):
        if value is None:
            return None
        if not isinstance(value, dict) or set(value) != set(template):
            return f"{where} must be a table with the keys {sorted(template)}"
        for key in template:
            problem = _shape_problem(value[key], template[key], f"{where}.{key}")
            if problem:
                return problem
        return None
    if isinstance(template, list):
        if not isinstance(value, list):
            return f"{where} must be a list"
        vector = bool(template) and all(_is_number(item) for item in template)
        if vector and len(value) != len(template):
            return f"{where} must be a list of {len(template)} numbers"
        for index, item in enumerate(value if template else []):
            problem = _shape_problem(item, template[index] if vector else template[0], f"{where}[{index}]")
            if problem:
                return problem
        return None
    if isinstance(template, (bool, str)):
        return None if type(value) is type(template) else f"{where} = {value!r} must be a {type(template).__name__}"
    if isinstance(template, int):
        return None if _is_number(value) and isinstance(value, int) else f"{where} = {value!r} must be an integer"
    if isinstance(template, float):
        return None if _is_number(value) else f"{where} = {value!r} must be a number"
    return f"{where}: unexpected {type(template).__name__} in the slave's own state"


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def exception_text() -> str:
    """The exception being handled in one line: its type, message and the line that raised it."""
    kind, error, trace = sys.exc_info()
    frames = traceback.extract_tb(trace)
    where = f" ({Path(frames[-1].filename).name} line {frames[-1].lineno}, in {frames[-1].name})" if frames else ""
    return f"{kind.__name__}: {error}{where}" if kind else "no exception"


def time_tolerance(t: float, h: float) -> float:
    """How far a communication time may sit from the one expected (s), at time t with step h: the
    rounding hosts put into t_k and h_k = t_(k+1) - t_k (an ulp of t or two), never a real change.
    1e-9 of the step plus 16 eps |t| (16 to 32 ulps of t): grows with t, so runs of any length pass (3.1e-10 s at
    t = 1 day, h = 1 ms). The native glue's armcosim_time_tolerance is the same formula."""
    return 1e-9 * h + 16.0 * _EPSILON * abs(t)


def all_finite(values: Sequence[float]) -> bool:
    return all(map(math.isfinite, values))


def all_within(values: Sequence[float], limit: float) -> bool:
    """Every value finite and at most `limit` in magnitude, in one pass (a plain loop: the fastest)."""
    for value in values:
        if not abs(value) <= limit:           # NaN fails every comparison
            return False
    return True
