"""An armcosim slave as an FMI 3.0 co-simulation slave for pythonfmu3: a thin adapter around the
FMI 2.0 slave class, so both FMUs run the same Python, call for call.

The FMI 3.0 variables are those of fmi3_description (joint signals as Float64 arrays sized by
n_joints, each array at the value reference of its first FMI 2.0 element); a get or set of FMI 3.0
value references becomes one get_real / set_real (get_integer / set_integer) of the FMI 2.0 value
references of their elements on the FMI 2.0 slave, which keeps its fast paths (all outputs, all
inputs in declared order) and its containment of every exception. Its log messages (its log()
writes into this slave's queue), FMU state and lifecycle pass through; its refusals (a logged error,
a refused step: fmi3Discard with terminateSimulation) stay its own.

armcosim's own FMI 3.0 wrapper (native/python_wrapper/fmi3_python.c), the FMU's binary where a C
compiler was found, checks the token, the pointers, nValues, value references and the call order
before it calls this slave, passes startTime to setup_experiment, and makes an error this slave
logs the call's status. What pythonfmu3 0.3.4's own wrapper, kept without a compiler, lets a Python
slave do (its C++ source ships in the pythonfmu3 package, pythonfmu-export/src): doStep returns the status and terminateSimulation of the slave's
Fmi3StepResult, so a step the state machine forbids (before initialisation, after fmi3Terminate)
or with a time or step that is not finite and positive returns fmi3Error here, as in the native
FMUs, and a refused step fmi3Discard with terminateSimulation true. Every get and set returns fmi3OK
whatever the slave does (an exception becomes fmi3Fatal and frees the slave under the wrapper), so
a set with nValues other than the sum of its variables' sizes, an unknown value reference or a call
out of order writes nothing, is logged with status error and stops the instance: every later step
is refused. A get's nValues never reaches Python (the wrapper copies nValues items of the returned
list), nor does the instantiation token: those only armcosim's C checks (docs/fmi-notes.md).
"""
from __future__ import annotations

import ctypes
import math
import weakref

from pythonfmu3 import Fmi3Slave
from pythonfmu3._version import __version__ as PYTHONFMU3_VERSION
from pythonfmu3.enums import Fmi3Status
from pythonfmu3.fmi3slave import Fmi3StepResult

from .call_order import FMI3_NAMES, GETTABLE, INITIALIZATION, INSTANTIATED, SETTABLE, STEP, TERMINATED, CallOrder
from .fmi3_description import fmi3_model_description, fmi3_variables, joint_count
from .release import ARMCOSIM_VERSION
from .slave_base import ArmcosimSlave, exception_text

_REFUSED = Fmi3StepResult(status=Fmi3Status.discard, terminateSimulation=True)
_ERROR = Fmi3StepResult(status=Fmi3Status.error)

GENERATION_TOOL = f"armcosim {ARMCOSIM_VERSION} (PythonFMU3 {PYTHONFMU3_VERSION}, around the FMI 2.0 slave)"


class ArmcosimFmi3Slave(Fmi3Slave):
    """The FMI 3.0 face of `inner_class` (an armcosim FMI 2.0 slave class), built with its FMI 2.0
    model options `fmi2_options`; the FMU's script sets both."""

    inner_class: type = None
    fmi2_options: dict = {}

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.call_order = CallOrder(FMI3_NAMES)
        self.inner = self.inner_class(**kwargs)
        me = weakref.proxy(self)                 # no reference cycle between the two slaves
        self.inner.log = lambda *arguments, **options: me._log_inner(*arguments, **options)   # into this queue
        self.modelName = self.inner.modelName
        self.description = self.inner.description
        self.fmi2_description = self.inner.to_xml(dict(self.fmi2_options))
        self.variables = fmi3_variables(self.fmi2_description)
        self.joints = joint_count(self.variables)
        top = max(vr for variable in self.variables for vr in variable.vrs)
        self.joints_vr, self.time_vr = top + 1, top + 2
        self._elements = {kind: {v.vr: v.vrs for v in self.variables if v.type == kind}
                          for kind in ("Float64", "Int32")}
        self._flat: dict[tuple[str, tuple[int, ...]], list[int]] = {}    # (type, FMI 3.0 vrs) -> FMI 2.0 vrs
        self.time = 0.0

    def to_xml(self, model_options: dict[str, str] | None = None):
        return fmi3_model_description(self.fmi2_description, self.variables, str(self.guid), GENERATION_TOOL, {
            "needsExecutionTool": "true", "canBeInstantiatedOnlyOncePerProcess": "false",
            "canGetAndSetFMUState": "true", "canSerializeFMUState": "true", "hasEventMode": "false"})

    # ----- values: FMI 3.0 value references -> the FMI 2.0 slave's -----------------------------
    def _fmi2_references(self, kind: str, vrs) -> list[int] | None:
        """The FMI 2.0 value references of the elements of `vrs`, None if one is not a `kind` variable."""
        key = (kind, tuple(vrs))
        found = self._flat.get(key)
        if found is None:
            elements = self._elements[kind]
            if not all(vr in elements for vr in vrs):
                return None
            found = self._flat[key] = [element for vr in vrs for element in elements[vr]]
        return found

    def _out_of_order(self, function: str, allowed: tuple[str, ...]) -> bool:
        """True (logged with status error, the instance stopped) when the state machine forbids `function` now."""
        problem = self.call_order.problem(function, allowed)
        if problem:
            self.inner.fail(problem)
        return problem is not None

    def _wrong_size(self, function: str, references: list[int], values) -> bool:
        """True (logged with the native FMUs' text, the instance stopped) when a set's values do not
        fill its variables exactly: FMI 3.0 requires nValues to be the sum of the variables' sizes."""
        if len(values) == len(references):
            return False
        self.inner.fail(f"{function}: nValues = {len(values)} does not match the variables' sizes "
                        f"({len(references)} values)")
        return True

    def get_float64(self, vrs: list[int]) -> list[float]:
        if self._out_of_order("fmi3GetFloat64", GETTABLE):
            return [math.nan] * len(vrs)
        references = self._fmi2_references("Float64", vrs)
        if references is not None:
            return self.inner.get_real(references)
        if list(vrs) == [self.time_vr]:
            return [self.time]
        return self._refused("fmi3GetFloat64", vrs, math.nan)

    def set_float64(self, vrs: list[int], values: list[float]) -> None:
        if self._out_of_order("fmi3SetFloat64", SETTABLE):
            return
        references = self._fmi2_references("Float64", vrs)
        if references is None:
            self._refused("fmi3SetFloat64", vrs, None)
        elif not self._wrong_size("fmi3SetFloat64", references, values):
            self.inner.set_real(references, list(values))

    def get_int32(self, vrs: list[int]) -> list[int]:
        if self._out_of_order("fmi3GetInt32", GETTABLE):
            return [0] * len(vrs)
        references = self._fmi2_references("Int32", vrs)
        if references is None:
            return self._refused("fmi3GetInt32", vrs, 0)
        return self.inner.get_integer(references)

    def set_int32(self, vrs: list[int], values: list[int]) -> None:
        if self._out_of_order("fmi3SetInt32", SETTABLE):
            return
        references = self._fmi2_references("Int32", vrs)
        if references is None:
            self._refused("fmi3SetInt32", vrs, None)
        elif not self._wrong_size("fmi3SetInt32", references, values):
            self.inner.set_integer(references, list(values))

    def get_uint64(self, vrs: list[int]) -> list:
        if all(vr == self.joints_vr for vr in vrs):
            return [ctypes.c_uint64(self.joints) for _ in vrs]
        return self._refused("fmi3GetUInt64", vrs, ctypes.c_uint64(0))

    def set_uint64(self, vrs: list[int], values: list[int]) -> None:
        self._refused("fmi3SetUInt64", vrs, None, f"n_joints is {self.joints} in this build and cannot be changed")

    def get_int64(self, vrs: list[int]) -> list[int]:
        return self._refused("fmi3GetInt64", vrs, 0)

    def set_int64(self, vrs: list[int], values: list[int]) -> None:
        self._refused("fmi3SetInt64", vrs, None)

    def get_boolean(self, vrs: list[int]) -> list[bool]:
        return self._refused("fmi3GetBoolean", vrs, False)

    def set_boolean(self, vrs: list[int], values: list[bool]) -> None:
        self._refused("fmi3SetBoolean", vrs, None)

    def get_string(self, vrs: list[int]) -> list[str]:
        return self._refused("fmi3GetString", vrs, "")

    def set_string(self, vrs: list[int], values: list[str]) -> None:
        self._refused("fmi3SetString", vrs, None)

    def _log_inner(self, msg: str, status=Fmi3Status.ok, category=None, debug=None) -> None:
        """The FMI 2.0 slave's log(): the same message, as FMI 3.0 status (FMI 3.0 messages are no
        printf formats, so the FMI 2.0 slave's '%' escaping is left out)."""
        try:
            self.log(str(msg), Fmi3Status(int(status)), category)
        except Exception:  # noqa: BLE001 - nothing may escape into the FMI wrapper
            self.log(f"a log message was lost: {exception_text()}", Fmi3Status.error)

    def _refused(self, function: str, vrs, fallback, why: str = "") -> list:
        """A call this FMU has no variable for: logged as the FMI 2.0 slave logs a failed call."""
        try:
            self.inner.fail(f"{function} of value reference(s) {', '.join(map(str, vrs))} failed: "
                            f"{why or 'no variable of that type has such a value reference'}")
            return [fallback] * len(vrs)
        except Exception:  # noqa: BLE001 - nothing may escape into the FMI wrapper
            return []

    # ----- lifecycle, messages and state: the FMI 2.0 slave's ---------------------------------------
    # armcosim's wrapper calls setup_experiment with startTime at fmi3EnterInitializationMode;
    # pythonfmu3 0.3.4's own never does (its FMUs start at t = 0, a step from another start is
    # refused as a time jump).
    def setup_experiment(self, start_time: float) -> None:
        self.time = start_time
        self.inner.setup_experiment(start_time)

    def enter_initialization_mode(self) -> None:
        if not self._out_of_order("fmi3EnterInitializationMode", (INSTANTIATED,)):
            self.call_order.state = INITIALIZATION
            self.inner.enter_initialization_mode()

    def exit_initialization_mode(self) -> None:
        if not self._out_of_order("fmi3ExitInitializationMode", (INITIALIZATION,)):
            self.call_order.state = STEP
            self.inner.exit_initialization_mode()

    def do_step(self, current_time: float, step_size: float) -> Fmi3StepResult | bool:
        """True, or the refusal: fmi3Error for a call the standard forbids (out of order, a time or
        step that is not finite and positive: the native glue's checks), else fmi3Discard; both with
        terminateSimulation true."""
        if self._out_of_order("fmi3DoStep", (STEP,)):
            return _ERROR
        if not (math.isfinite(current_time) and 0.0 < step_size < math.inf):
            self.inner.fail(f"fmi3DoStep: currentCommunicationPoint = {current_time!r} must be finite and "
                            f"communicationStepSize = {step_size!r} finite and > 0")
            return _ERROR
        if not self.inner.do_step(current_time, step_size):
            return _REFUSED
        self.time = current_time + step_size
        return True

    def terminate(self) -> None:
        if not self._out_of_order("fmi3Terminate", (STEP,)):
            self.call_order.state = TERMINATED
            self.inner.terminate()

    def _get_fmu_state(self) -> dict:
        return {"time": self.time, "slave": self.inner._get_fmu_state()}

    def _set_fmu_state(self, state: dict) -> None:
        try:
            time, inner = float(state["time"]), state["slave"]
        except Exception:  # noqa: BLE001 - any malformed state is refused by the FMI 2.0 slave
            time, inner = self.time, state
        self.inner._set_fmu_state(inner)
        if not self.inner.failed:
            self.time = time
        self.call_order.state = self.inner.call_order.state

    # pythonfmu3 calls these without an instance: the FMI 2.0 slave's JSON (de)serialization itself.
    _fmu_state_to_bytes = staticmethod(ArmcosimSlave._fmu_state_to_bytes)
    _fmu_state_from_bytes = staticmethod(ArmcosimSlave._fmu_state_from_bytes)
