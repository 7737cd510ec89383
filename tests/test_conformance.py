"""Every kind of FMU armcosim builds, put through the call sequences the FMI standard forbids.

Kinds: the paper's three FMUs as pythonfmu (FMI 2.0), pythonfmu3 (FMI 3.0), native FMI 2.0 and
native FMI 3.0 FMUs, and a robot's three and its task FMUs (a motion's table trajectory, the joint
sensor) as pythonfmu and native FMI 2.0 FMUs (the 3-joint arm of robot_urdfs) and as pythonfmu3 and
native FMI 3.0 FMUs (its two revolute joints: an FMI 3.0 array has one unit; the native ones in the
slow set), and that arm's plant stepped by MuJoCo as pythonfmu, pythonfmu3 and native FMI 2.0 FMUs. Every call goes through tests/conformance_host.py
(fmpy's raw ctypes functions), and every status is checked against what the standard asks:

- step before initialisation, step or set after fmi*Terminate, a step with h <= 0: fmi*Error;
- a get or set of an unknown value reference, an FMI 3.0 set or get whose nValues is not the sum
  of its variables' sizes, NULL arrays or a NULL instance (where the standard lets the FMU check):
  fmi*Error, nothing written (the plant's torque never becomes NaN); a NULL instance name or a
  wrong GUID / token: no instance;
- a time jump, a step after any error or refusal, a step the model refuses: fmi*Discard, logged
  with status discard in the category logStepRefused, and the FMU asks to end the simulation
  (fmi2Terminated / terminateSimulation true), with the same text in every kind.

The Python FMUs carry armcosim's own wrapper (native/python_wrapper, builder/python_wrapper.py) in place
of pythonfmu's and pythonfmu3's binaries, and are held to all of it, as the native FMUs are: every kind
gets the same statuses and texts. tests/test_python_fmu_wrapper.py checks pythonfmu's binary, kept
where no C compiler is found, the old way.
"""
from __future__ import annotations

import ctypes
import math
from pathlib import Path

import pytest

from conformance_host import DISCARD, ERROR, NO_SUCH_VR, OK, RawHost
from armcosim.builder.python_wrapper import SETTINGS_ENTRY as WRAPPER_SETTINGS
from armcosim.fmu_support.log_categories import STEP_REFUSED_CATEGORY

H = 1e-3                                   # the paper's step and the controller's sample period
PAPER = ("TwoLinkArm", "FoNftsmController", "SineTrajectory")
ROBOT = ("MixedArm", "MixedController", "MixedTrajectory")
TASK = ("MixedWaveTrajectory", "MixedSensor")          # a motion's table trajectory, the joint sensor
ROBOT3 = ("RevArm", "RevController", "RevTrajectory")   # FMI 3.0: the arm's two revolute joints (one unit)
TASK3 = ("RevWaveTrajectory", "RevSensor")
MUJOCO = ("RevMujocoArm",)                              # the revolute arm's plant stepped by MuJoCo


#: kind -> (fixture giving its folder, subfolder, FMU names, native?)
KINDS = {
    "paper-python-fmi2": ("fmu_dir", "", PAPER, False),
    "paper-native-fmi2": ("native_fmu_dir", "", PAPER, True),
    "paper-python-fmi3": ("python_fmi3_dir", "", PAPER, False),
    "paper-native-fmi3": ("native_fmi3_dir", "", PAPER, True),
    "robot-python-fmi2": ("robot_fmu_dir", "", ROBOT, False),
    "robot-native-fmi2": ("robot_fmu_dir", "native", ROBOT, True),
    "robot-python-fmi3": ("robot_fmi3_dir", "fmi3", ROBOT3, False),
    "task-python-fmi2": ("task_fmu_dir", "", TASK, False),
    "task-python-fmi3": ("robot_fmi3_dir", "fmi3", TASK3, False),
    "task-native-fmi2": ("task_fmu_dir", "native", TASK, True),
    "robot-native-fmi3": ("native_fmi3_robot_dir", "", ROBOT3, True),
    "task-native-fmi3": ("native_fmi3_robot_dir", "", TASK3, True),
    "mujoco-python-fmi2": ("mujoco_fmu_dir", "", MUJOCO, False),
    "mujoco-python-fmi3": ("mujoco_fmu_dir", "fmi3", MUJOCO, False),
    "mujoco-native-fmi2": ("mujoco_fmu_dir", "native", MUJOCO, True),
}
#: kinds in the slow set: five more C builds, for the FMI 3.0 glue that paper-native-fmi3 runs by default
SLOW_KINDS = {"robot-native-fmi3", "task-native-fmi3"}
FMUS = [pytest.param(kind, name, id=f"{kind}-{name}", marks=[pytest.mark.slow] if kind in SLOW_KINDS else [])
        for kind, (_, _, names, _) in KINDS.items() for name in names]
NATIVE_FMUS = [p for p in FMUS if KINDS[p.values[0]][3]]
#: every kind: the native FMUs' glue and the Python FMUs' wrapper are armcosim's C (where a compiler was found)
STANDARD_FMUS = FMUS
FMI3_FMUS = [p for p in FMUS if p.values[0].endswith("fmi3")]


@pytest.fixture
def host(request, kind, name):
    fixture, subfolder, _, _ = KINDS[kind]
    folder = Path(request.getfixturevalue(fixture)) / subfolder
    opened = RawHost(folder / f"{name}.fmu")
    opened.native = KINDS[kind][3]
    # armcosim's wrapper in a Python FMU: its settings file beside the slave script
    opened.standard = opened.native or (Path(opened.unzip_dir) / WRAPPER_SETTINGS).is_file()
    yield opened
    opened.close()


def refused_in_every_way(host: RawHost, status: int, terminate: bool, text: str | None = None) -> None:
    """A refused step: discard, the FMU asks to end the run, the refusal logged as a discard in logStepRefused."""
    assert (status, terminate) == (DISCARD, True), host.messages
    refusals = [m for m in host.messages if m[1] == STEP_REFUSED_CATEGORY]
    assert refusals and all(logged == DISCARD for logged, _, _ in refusals), host.messages
    if text is not None:
        assert refusals[-1][2] == text


def error_status(host: RawHost) -> int:
    """What a forbidden get, set or lifecycle call returns: fmi*Error from armcosim's glue and wrapper."""
    assert host.standard, f"{host.path.name} carries no armcosim wrapper (was a C compiler found?)"
    return ERROR


def step_error_status(host: RawHost) -> int:
    """What a forbidden doStep returns: fmi*Error."""
    return error_status(host)


def an_input(host: RawHost):
    inputs = host.of_causality("input")
    return max(inputs, key=lambda v: v.size) if inputs else None


# ----- call order ---------------------------------------------------------------------------------
@pytest.mark.parametrize("kind, name", FMUS)
def test_a_step_before_initialisation_is_an_error_and_stops_the_instance(host):
    assert host.instantiate()
    status, _ = host.step(0.0, H)
    assert status == step_error_status(host)
    assert any("DoStep must not be called in state" in text for _, _, text in host.messages), host.messages
    # initialised afterwards, the instance still refuses to step: it reported an error
    assert host.enter_initialization() in (OK, ERROR) and host.exit_initialization() in (OK, ERROR)
    status, terminate = host.step(0.0, H)
    refused_in_every_way(host, status, terminate, "step at t = 0.0 refused: an earlier error stopped this instance")


@pytest.mark.parametrize("kind, name", FMUS)
def test_a_set_and_a_step_after_terminate_are_errors_and_change_nothing(host):
    host.initialize()
    assert host.step(0.0, H) == (OK, False)
    assert host.terminate() == OK
    variable = an_input(host) or host.of_causality("parameter")[0]
    before = host.get([variable.vr], variable.size)
    assert before[0] == OK
    assert host.set([variable.vr], [0.25] * variable.size) == error_status(host)
    assert any("Set" in text and "must not be called in state" in text for text in host.logged(ERROR))
    after = host.get([variable.vr], variable.size)
    assert repr(after) == repr(before)             # nothing was set (repr: NaN equals NaN)
    status, _ = host.step(H, H)
    assert status == step_error_status(host)


@pytest.mark.parametrize("kind, name", FMUS)
def test_initialisation_twice_is_an_error(host):
    host.initialize()
    assert host.enter_initialization() == error_status(host)
    assert any("EnterInitializationMode must not be called in state" in t for t in host.logged(ERROR)), host.messages


# ----- time ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("kind, name", FMUS)
def test_a_time_jump_is_refused_with_the_same_text_in_every_kind(host):
    host.initialize()
    assert host.step(0.0, H) == (OK, False)
    refused_in_every_way(host, *host.step(0.5, H), "step at t = 0.5, h = 0.001 refused: the communication point "
                         "must be t = 0.001, where the last step ended (no time jumps)")
    # and every later step, even one at the right time
    refused_in_every_way(host, *host.step(H, H), "step at t = 0.001 refused: an earlier error stopped this instance")


@pytest.mark.parametrize("kind, name", FMUS)
def test_the_run_starts_at_the_hosts_start_time(host):
    # startTime reaches the model (pythonfmu3's own wrapper dropped it: its FMUs started at t = 0 and
    # refused a first step at t = 1 s as a time jump); a step from t = 0 is then the time jump
    host.initialize(start=1.0)
    assert host.step(1.0, H) == (OK, False), host.messages
    assert host.step(1.0 + H, H) == (OK, False), host.messages
    refused_in_every_way(host, *host.step(0.0, H), "step at t = 0.0, h = 0.001 refused: the communication point "
                         f"must be t = {1.0 + H + H!r}, where the last step ended (no time jumps)")


@pytest.mark.parametrize("kind, name", FMUS)
def test_a_point_within_the_rounding_tolerance_is_no_time_jump(host):
    # t_1 computed as a host sums it, 1 ulp away from 0.001 (time_tolerance: 1e-9 h + 16 eps t)
    host.initialize()
    assert host.step(0.0, H) == (OK, False)
    assert host.step(math.nextafter(H, 1.0), H) == (OK, False), host.messages


@pytest.mark.parametrize("kind, name", FMUS)
@pytest.mark.parametrize("t, h", [(0.0, 0.0), (0.0, -H), (math.nan, H), (0.0, math.inf)])
def test_a_step_that_is_not_finite_and_positive_is_an_error(host, t, h):
    host.initialize()
    status, _ = host.step(t, h)
    assert status == step_error_status(host)
    assert any("must be finite and communicationStepSize" in text for _, _, text in host.messages), host.messages


@pytest.mark.parametrize("kind, name", [p for p in FMUS if "Controller" in p.values[1]])
def test_a_step_the_model_refuses_is_a_discard_that_ends_the_run(host):
    # the controller samples at its first step's period: a changed step is refused by the model itself
    host.initialize()
    assert host.step(0.0, H) == (OK, False)
    refused_in_every_way(host, *host.step(H, 2 * H))
    assert "the communication step changed from 0.001 to 0.002" in host.messages[-1][2], host.messages


# ----- value references and sizes -----------------------------------------------------------------
@pytest.mark.parametrize("kind, name", FMUS)
def test_an_unknown_value_reference_is_an_error_and_the_next_step_is_refused(host):
    host.initialize()
    status, values = host.get([NO_SUCH_VR], 1)
    assert status == error_status(host) and math.isnan(values[0])
    assert any(str(NO_SUCH_VR) in text for text in host.logged(ERROR)), host.messages
    refused_in_every_way(host, *host.step(0.0, H))


@pytest.mark.parametrize("kind, name", FMUS)
def test_a_set_of_an_unknown_value_reference_is_an_error_and_the_next_step_is_refused(host):
    host.initialize()
    assert host.set([NO_SUCH_VR], [1.0]) == error_status(host)
    assert any(str(NO_SUCH_VR) in text for text in host.logged(ERROR)), host.messages
    refused_in_every_way(host, *host.step(0.0, H))


@pytest.mark.parametrize("kind, name", [p for p in FMI3_FMUS if not p.values[1].endswith("Trajectory")])
@pytest.mark.parametrize("missing", [1, -1])
def test_an_fmi3_set_of_the_wrong_size_writes_nothing(host, missing):
    # an array of one value per joint (2: the paper's arm, the revolute test arm) set with one value
    # too few or too many: the plant's tau (the controller's q, the sensor's angle) stays 0, never NaN
    host.initialize()
    array = an_input(host)
    assert array.size == 2
    assert host.set([array.vr], [7.0] * (array.size - missing)) == error_status(host)
    assert any("nValues = " in t and f"does not match the variables' sizes ({array.size} values)" in t
               for t in host.logged(ERROR)), host.messages
    status, values = host.get([array.vr], array.size)
    assert status == OK and values[:array.size] == [0.0] * array.size, values
    refused_in_every_way(host, *host.step(0.0, H))


@pytest.mark.parametrize("kind, name", FMI3_FMUS)
@pytest.mark.parametrize("missing", [1, -1])
def test_an_fmi3_get_of_the_wrong_size_is_an_error_and_writes_nothing(host, missing):
    # an array of one value per joint read with one value too few or too many: armcosim's glue and
    # wrapper check nValues before anything is written (pythonfmu3's wrapper copied nValues items of
    # the slave's list, writing past the end)
    host.initialize()
    output = next(v for v in host.of_causality("output") if v.size == 2)
    status, values = host.get([output.vr], output.size - missing)
    assert status == ERROR and all(math.isnan(v) for v in values), values


# ----- NULL (where the standard lets an FMU check; pythonfmu's wrappers dereferenced every pointer) -------
@pytest.mark.parametrize("kind, name", STANDARD_FMUS)
def test_null_arguments_are_errors_where_the_standard_lets_the_fmu_check(host):
    host.initialize()
    output = host.of_causality("output")[0]
    null_references = ctypes.cast(None, ctypes.POINTER(ctypes.c_uint32))
    assert host.get([output.vr], output.size, vr_array=null_references)[0] == ERROR
    assert host.set([output.vr], [0.0] * output.size, vr_array=null_references) == ERROR
    assert host.get([output.vr], output.size, instance=None)[0] == ERROR
    assert host.step(0.0, H, instance=None)[0] == ERROR


@pytest.mark.parametrize("kind, name", STANDARD_FMUS)
def test_a_null_instance_name_gives_no_instance(host):
    # (pythonfmu's wrappers made a std::string of it)
    assert not host.instantiate(null_name=True)
    assert host.messages and "instanceName is NULL" in host.messages[-1][2], host.messages
    assert host.instantiate()


@pytest.mark.parametrize("kind, name", STANDARD_FMUS)
def test_a_wrong_instantiation_token_gives_no_instance(host):
    # (pythonfmu's wrappers passed no GUID or token to Python)
    assert not host.instantiate(token="{00000000-0000-0000-0000-000000000000}")
    assert host.messages and "does not match" in host.messages[-1][2], host.messages
    assert host.instantiate()


@pytest.mark.parametrize("kind, name", FMUS)
def test_a_refused_initialisation_refuses_every_step(host):
    # a parameter out of its declared range: every FMU refuses to run, fmi*Error from
    # exitInitializationMode (pythonfmu's wrappers ignored what exit_initialization_mode returns)
    parameter = host.of_causality("parameter")[0]
    assert host.instantiate()
    assert host.set([parameter.vr], [math.nan] * parameter.size) == OK
    assert host.enter_initialization() == OK
    assert host.exit_initialization() == error_status(host)
    assert any("refusing to run" in text for text in host.logged(ERROR)), host.messages
    refused_in_every_way(host, *host.step(0.0, H))
