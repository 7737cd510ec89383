"""A robot's native FMUs (`armcosim build --robot FILE --native`) against its pythonfmu FMUs, bit for bit.

The native plant, controller and trajectory run the Python FMUs' floating-point operations in the
same order (robot_dynamics.c, robot_plant.c and the paper controller's C for n joints), so every
comparison is exact (==): the plant's feedthrough ddq and d at random states, torques and bodies,
closed loops through armcosim's master, and the refusal of a body that is not physical, with the
same message. The default run uses a 3-joint arm with a prismatic joint, a skewed axis and folded
links (tests/robot_urdfs.py's MIXED_ARM); the shipped UR5e and Panda, and two robots' sources linked
into one program, run in the slow set.
"""
from __future__ import annotations

import dataclasses
import math
import random
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from fmu_probe import main as probe
from helpers import SingleFmu, use_fmpy_printer
from robot_urdfs import MIXED_ARM
from test_hosts import link_into_one_program
from test_native_fmus import _assert_same_result
from armcosim.builder.native import NativeBuildError, require_tools
from armcosim.builder.robot_fmus import robot_file_names
from armcosim.builder.robot_native import MAX_JOINTS, check_joint_count, ensure_robot_native_built
from armcosim.master.cosimulation import Master
from armcosim.application.scenario_files import scenario_from_data
from armcosim.robot_model.urdf_reader import load_urdf
from armcosim.robot_scenario import robot_scenario_data
from armcosim.robots import shipped_robot


@pytest.fixture(autouse=True)
def _fmpy_logger_restored():
    yield
    use_fmpy_printer()


def build(directory: Path, robot, prefix: str) -> tuple[Path, Path]:
    """(pythonfmu folder, native folder) of the robot's FMUs, built into `directory`."""
    try:
        require_tools()
    except NativeBuildError as missing:
        pytest.skip(str(missing))
    ensure_robot_native_built(directory, robot, prefix, force=True)
    return directory, directory / "native"


@pytest.fixture(scope="module")
def mixed(tmp_path_factory):
    urdf = tmp_path_factory.mktemp("urdf") / "mixed.urdf"
    urdf.write_text(MIXED_ARM)
    robot = load_urdf(urdf)
    return (robot, "Mixed", *build(tmp_path_factory.mktemp("mixed_fmus"), robot, "Mixed"))


def scenario(robot, prefix: str, fmu_dir: Path, native: bool, stop: float, *overrides: str):
    data = robot_scenario_data(prefix, robot.n)
    data["simulation"]["stop_time"] = stop
    if native:
        for spec in data["instances"].values():
            spec["fmu"] = f"native/{spec['fmu']}"
    return scenario_from_data(data, fmu_dir / f"{prefix}.toml", fmu_dir).with_overrides(list(overrides))


def closed_loops_agree(robot, prefix, fmu_dir, stop, *overrides):
    expected = Master(scenario(robot, prefix, fmu_dir, False, stop, *overrides)).run()
    got = Master(scenario(robot, prefix, fmu_dir, True, stop, *overrides)).run()
    _assert_same_result(expected, got)
    return got


def test_the_native_fmus_declare_what_the_python_ones_do(mixed):
    robot, prefix, python, native = mixed
    for name in robot_file_names(prefix):
        p, c = (read_model_description(str(folder / name)) for folder in (python, native))
        keys = ("name", "valueReference", "causality", "variability", "start", "min", "max", "description")
        assert [[getattr(v, k) for k in keys] for v in c.modelVariables] == \
               [[getattr(v, k) for k in keys] for v in p.modelVariables]
        assert c.coSimulation.modelIdentifier == p.coSimulation.modelIdentifier == name[:-4]
        assert validate_fmu(str(native / name)) == []
        with zipfile.ZipFile(native / name) as archive:     # the robot compiled in, no URDF, no Python
            names = archive.namelist()
            assert "sources/robot_description.h" in names
            assert not [n for n in names if n.endswith((".py", ".urdf", ".json"))]


def test_plant_feedthrough_is_bit_identical_at_random_states_torques_and_bodies(mixed):
    robot, prefix, python, native = mixed
    plant = robot_file_names(prefix)[0]
    n, rng = robot.n, random.Random(23)
    outputs = [f"{base}[{i}]" for base in ("ddq", "d") for i in range(1, n + 1)]
    for case in range(6):
        parameters = {f"q0[{i}]": rng.uniform(max(-1.0, robot.lower[i - 1]), min(1.0, robot.upper[i - 1]))
                      for i in range(1, n + 1)}         # within the limits: the plant refuses a start outside
        parameters.update({f"dq0[{i}]": rng.uniform(-min(2.0, robot.velocity[i - 1]), min(2.0, robot.velocity[i - 1]))
                           for i in range(1, n + 1)})
        parameters.update({f"mass[{i}]": robot.mass[i - 1] * rng.uniform(0.7, 1.3) for i in range(1, n + 1)})
        parameters.update({"model_error": rng.uniform(0.0, 0.3), "damping[1]": rng.uniform(0.0, 2.0),
                           "friction[2]": rng.uniform(0.0, 1.0), "com_x[3]": rng.uniform(-0.1, 0.1)})
        if case % 2:                                      # the torque limit, clamping some joints
            parameters.update({"limit_torque": 1, **{f"effort[{i}]": 5.0 for i in range(1, n + 1)}})
        torques = [{f"tau[{i}]": rng.uniform(-20.0, 20.0) for i in range(1, n + 1)} for _ in range(3)]
        got = []
        for folder in (python, native):
            with SingleFmu(folder / plant, parameters) as fmu:
                seen = []
                for t, tau in enumerate(torques):
                    fmu.set_values(tau)
                    seen.append(fmu.get(*outputs))        # at the state of this communication point
                    fmu.step(0.001 * t, 0.001)
                seen.append(fmu.get(*(f"q[{i}]" for i in range(1, n + 1))))
                got.append(seen)
        assert got[1] == got[0], f"case {case}: native {got[1]} != Python {got[0]}"
        assert all(math.isfinite(x) and x != 0.0 for x in got[0][0])   # real accelerations and disturbances


def test_closed_loop_is_bit_identical_with_per_joint_settings(mixed):
    """Controller 3 with a 20-sample D^a window and joint 2's own gains, on a plant with friction and a
    torque limit: every output at every step equal."""
    robot, prefix, python, _ = mixed
    got = closed_loops_agree(robot, prefix, python, 0.3, "controller.variant=3", "controller.fo_memory_length=20",
                             "controller.m1[2]=0.8", "controller.k2[2]=0.3", "controller.mass[1]=2.2",
                             "plant.friction[1]=0.2", "plant.damping[3]=0.5", "plant.limit_torque=1",
                             "plant.effort[2]=30.0")
    assert np.max(np.abs(got.column("controller.tau[1]"))) > 1.0            # the loop works: real torques


def test_controller_state_serialized_mid_run_continues_bit_identically(mixed):
    """The whole state of the n-joint controller (observer, adaptive gains, a D^a window of n channels)
    serialized after 20 samples, restored in the same instance: the next 20 samples repeat exactly."""
    robot, prefix, _, native = mixed
    rng = random.Random(5)
    names = [f"{base}[{i}]" for base in ("q", "dq", "q_ref", "dq_ref", "ddq_ref") for i in range(1, robot.n + 1)]
    inputs = [dict(zip(names, (rng.uniform(-1.0, 1.0) for _ in names))) for _ in range(40)]
    outputs = [f"{base}[{i}]" for base in ("tau", "d_hat", "k1_hat", "s_a") for i in range(1, robot.n + 1)]
    with SingleFmu(native / robot_file_names(prefix)[1], {"fo_memory_length": 7, "m1[2]": 0.9}) as fmu:
        def run(first: int) -> list[list[float]]:
            seen = []
            for k in range(first, first + 20):
                fmu.set_values(inputs[k])
                fmu.step(0.001 * k, 0.001)
                seen.append(fmu.get(*outputs))
            return seen

        run(0)
        saved = fmu.fmu.serializeFMUstate(fmu.fmu.getFMUstate())
        once = run(20)
        fmu.fmu.setFMUstate(fmu.fmu.deSerializeFMUstate(saved))
        assert run(20) == once
        assert len(set(map(tuple, once))) == 20                              # the outputs move


def test_a_body_that_is_not_physical_is_refused_with_the_python_message(mixed):
    robot, prefix, python, native = mixed
    case = {"parameters": {"ixx[2]": -0.02}, "steps": 1}
    for name in robot_file_names(prefix)[:2]:                        # the plant and the controller
        reports = [probe(str(folder / name), case) for folder in (python, native)]
        errors = [[text for status, text in report["messages"] if status == 3] for report in reports]
        inertia = ", ".join(repr(x) for x in (-0.02, *robot.inertia[1][1:]))
        expected = (f"refusing to run: the nominal robot is not physical: joint {robot.joint_names[1]}: inertia "
                    f"({inertia}) is not positive definite (nor zero: a point mass)")
        assert errors[0][0] == errors[1][0] == expected
        assert reports[0]["steps"] == reports[1]["steps"] == [2]            # and every step discards
    controller = robot_file_names(prefix)[1]                          # a joint's own gains out of order
    reports = [probe(str(folder / controller), {"parameters": {"l1[2]": 1.2}, "steps": 1})
               for folder in (python, native)]
    errors = [[text for status, text in report["messages"] if status == 3][0] for report in reports]
    assert errors[0] == errors[1] == (f"refusing to run: joint 2: l1 = 1.2 must exceed l2 = {4.0 / 3.0!r} "
                                      "(eq. 10: lambda1 > lambda2)")


@pytest.mark.slow
def test_two_robots_native_sources_link_into_one_program(mixed, tmp_path):
    """The robot's FMUs and those of the same arm under another name (another prefix, another
    robot_description.h) compiled with a prefix each link into one program without a duplicate
    symbol, and step there exactly as their shared libraries do."""
    robot, prefix, _, native = mixed
    _, other = build(tmp_path / "fmus", robot, "Twin")
    link_into_one_program([*(native / name for name in robot_file_names(prefix)),
                           *(other / name for name in robot_file_names("Twin"))], tmp_path / "program")


def test_a_chain_too_long_for_the_native_fmus_is_refused_by_name(mixed):
    robot = mixed[0]
    long = dataclasses.replace(robot, name="snake", **{
        f.name: getattr(robot, f.name) * 6 for f in dataclasses.fields(robot)
        if f.name not in ("name", "gravity", "source", "joint_names")},
        joint_names=tuple(f"j{i}" for i in range(6 * robot.n)))
    with pytest.raises(NativeBuildError, match=f"robot 'snake' has 18 actuated joints; the native FMUs take 1 to "
                                               f"{MAX_JOINTS}"):
        check_joint_count(long)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ur5e", "panda"])
def test_shipped_robots_closed_loop_is_bit_identical(tmp_path, name):
    robot = load_urdf(shipped_robot(name))
    prefix = name.capitalize()
    python, _ = build(tmp_path, robot, prefix)
    got = closed_loops_agree(robot, prefix, python, 2.0)
    assert np.max(np.abs(got.column("controller.e[1]")[-500:])) < 0.01     # rad: the default loop tracks
