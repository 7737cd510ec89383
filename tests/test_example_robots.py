"""Arms nobody here wrote: the serial arms of example-robot-data, from their URDF files as they come
(tests/data/example_robot_data), read, checked against Pinocchio, given their default scenario, and
run for its 10 s on the Python and the native FMUs (the runs behind the slow marker).
"""
from __future__ import annotations

import json
import logging
import math
import random

import numpy as np
import pinocchio
import pytest

from pinocchio_reference import configuration, full_mass_matrix, pinocchio_model
from robot_urdfs import DAMPED_ARMS, EXAMPLE_ROBOT_ARMS, MIXED_ARM, example_robot_file

from armcosim.builder.pythonfmu_build import ensure_recipe_built
from armcosim.builder.robot_fmus import ensure_robot_built, robot_recipes
from armcosim.cli.main import main
from armcosim.master.cosimulation import Master
from armcosim.master.scenario import load_scenario
from armcosim.robot_model.urdf_reader import load_urdf
from armcosim.robot_model.dynamics import forward_dynamics, inertia_matrix
from armcosim.robot_model.parameters import (ANGULAR_FREQUENCY, EFFORT_SHARE, RANGE_SHARE, VELOCITY_SHARE,
                                              estimate_load, middle_of_limits, start_pose)
from armcosim.robot_scenario import RobotBases
from armcosim.trajectory_fmu.robot_trajectory_slave import robot_reference


def example_robot(name: str):
    file, joints = example_robot_file(name)
    return file, load_urdf(file, joints)


@pytest.mark.parametrize("name", list(EXAMPLE_ROBOT_ARMS))
def test_every_example_arm_loads_and_its_dynamics_are_pinocchios(name):
    # M and ddq at random states against Pinocchio on the same file (its own parser), the joints not
    # chosen locked at 0. Different algorithms, so agreement to rounding: 1e-11 relative to the largest
    # entry leaves room for M's conditioning (a Kinova wrist of 8e-4 kg.m2 under a 1.5 kg.m2 shoulder).
    file, robot = example_robot(name)
    model = pinocchio_model(file.read_text(), robot)
    data = model.createData()
    rng = random.Random(3)
    for _ in range(3):
        q = [rng.uniform(max(-1.0, lo), min(1.0, hi)) for lo, hi in zip(robot.lower, robot.upper)]
        dq = [rng.uniform(-1.0, 1.0) for _ in q]
        tau = [rng.uniform(-5.0, 5.0) for _ in q]
        qp = configuration(model, q)
        theirs = full_mass_matrix(model, data, qp)
        ours = np.array(inertia_matrix(robot, q))
        assert np.max(np.abs(ours - theirs)) <= 1e-11 * np.max(np.abs(theirs))
        ddq = pinocchio.aba(model, data, qp, np.array(dq), np.array(tau))
        assert np.max(np.abs(np.array(forward_dynamics(robot, q, dq, tau)) - ddq)) <= 1e-11 * np.max(np.abs(ddq))


def test_links_fixed_to_the_base_are_not_checked_for_a_physical_body_but_named(caplog):
    # The Tiago's two antennas, bolted to the base, have tensors that are not positive definite; no
    # chosen joint moves them, so they enter no dynamics: the arm loads, a warning names each one.
    with caplog.at_level(logging.WARNING, logger="armcosim.robot_model"):
        _, robot = example_robot("tiago_arm")
    assert robot.n == 7
    warned = " ".join(record.getMessage() for record in caplog.records)
    assert "base_antenna_left_link" in warned and "base_antenna_right_link" in warned
    assert "not positive definite" in warned and "fixed to the base" in warned
    # the same tensor on a link an actuated joint moves is still refused
    bad = MIXED_ARM.replace('ixx="0.003" ixy="0" ixz="0.0002" iyy="0.012"', 'ixx="0.003" ixy="0.05" ixz="0.0002" iyy="0.012"')
    assert bad != MIXED_ARM
    with pytest.raises(ValueError, match="link c: inertia .* is not positive definite"):
        load_urdf(bad)


def test_a_range_of_zero_width_reads_as_no_limits():
    # SolidWorks' exporter writes lower = upper = 0 (and effort = velocity = 0) for "not given": a
    # joint that could not move would be no joint. The double pendulum's joints read as unlimited.
    _, robot = example_robot("double_pendulum")
    assert robot.lower == (-math.inf, -math.inf) and robot.upper == (math.inf, math.inf)
    assert robot.velocity == (math.inf, math.inf) and robot.effort == (math.inf, math.inf)


@pytest.mark.parametrize("name", list(EXAMPLE_ROBOT_ARMS))
def test_default_reference_stays_inside_position_velocity_and_effort_limits(name):
    # q_ref = offset + A sin(w t): A <= RANGE_SHARE of the range and A w <= VELOCITY_SHARE of the
    # velocity limit; the offset (the start pose) the middle of the range where the motion there asks
    # at most EFFORT_SHARE of every effort limit (estimate_load), else a pose that asks less, the
    # reference a twentieth of the range inside each limit. Baxter's arm and TALOS's ask more in
    # the middle (gravity on their shoulders: 1.12 and 1.15 of the limit) and start elsewhere.
    _, robot = example_robot(name)
    reference = robot_reference(robot)
    middle = middle_of_limits(robot)
    moved = max(estimate_load(robot, middle)) > EFFORT_SHARE
    assert moved == (name in ("baxter_left", "talos_left_arm"))
    assert reference.offset == start_pose(robot)
    if moved:
        assert max(estimate_load(robot, reference.offset)) < max(estimate_load(robot, middle))
        assert max(estimate_load(robot, reference.offset)) <= EFFORT_SHARE
    else:
        assert reference.offset == middle
    for i in range(robot.n):
        amplitude, offset = reference.amplitude[i], reference.offset[i]
        assert reference.angular_frequency[i] == ANGULAR_FREQUENCY and 0.0 < amplitude <= 0.5
        span = robot.upper[i] - robot.lower[i]
        if math.isfinite(span):
            assert amplitude <= RANGE_SHARE * span
            assert robot.lower[i] + 0.05 * span - 1e-12 <= offset - amplitude
            assert offset + amplitude <= robot.upper[i] - 0.05 * span + 1e-12
        assert amplitude * ANGULAR_FREQUENCY <= VELOCITY_SHARE * robot.velocity[i]


def test_default_disturbance_is_the_papers_acceleration_times_m0_at_the_start_pose(tmp_path):
    # The plant FMU's declared defaults against their formula, with Pinocchio's M: q0[i] the middle
    # of the limits and disturbance_offset = M0(q0) 1 rad/s2, amplitude M0(q0) 0.5 rad/s2 on every
    # joint (so M0^-1 tau_d is the paper's 1 + 0.5 sin(2 pi t) rad/s2 on each joint at the start).
    # The Kinova's start pose turns joints 2, 3 and 5 by 1.8 to 3.1 rad: M0 there is not M0 at 0.
    from fmpy import read_model_description

    file, robot = example_robot("kinova")
    plant, _ = ensure_recipe_built(robot_recipes(robot, "Kinova")[0], tmp_path)
    starts = {v.name: float(v.start) for v in read_model_description(str(plant)).modelVariables
              if v.causality == "parameter" and v.type == "Real"}
    n = robot.n
    q0 = [starts[f"q0[{i}]"] for i in range(1, n + 1)]
    assert q0 == list(start_pose(robot)) == list(middle_of_limits(robot))
    model = pinocchio_model(file.read_text(), robot)
    inertia = full_mass_matrix(model, model.createData(), configuration(model, q0))
    at_zero = full_mass_matrix(model, model.createData(), configuration(model, [0.0] * n))
    offset = np.array([starts[f"disturbance_offset[{i}]"] for i in range(1, n + 1)])
    amplitude = np.array([starts[f"disturbance_amplitude[{i}]"] for i in range(1, n + 1)])
    scale = np.max(np.abs(inertia.sum(axis=1)))
    assert np.max(np.abs(offset - inertia @ np.ones(n))) <= 1e-12 * scale
    assert np.max(np.abs(amplitude - inertia @ np.full(n, 0.5))) <= 1e-12 * scale
    assert np.max(np.abs(offset - at_zero @ np.ones(n))) > 1e-2 * scale          # q0 matters here
    # the lumped disturbance at the start is the paper's acceleration on every joint
    assert np.linalg.solve(inertia, offset + amplitude) == pytest.approx(np.full(n, 1.5), rel=1e-9)


@pytest.fixture(scope="module")
def so100_fmus(tmp_path_factory):
    return tmp_path_factory.mktemp("so100")


def test_a_start_outside_the_joint_limits_is_refused_naming_the_joint(so100_fmus, tmp_path, capsys):
    file, _ = example_robot("so100")
    code = main(["run", "--robot", str(file), "--set", "plant.q0[2]=3.6", "--stop", "0.01", "--figures", "none",
                 "--fmu-dir", str(so100_fmus), "--out", str(tmp_path / "out")])
    said = capsys.readouterr().err
    assert code == 2, said
    assert "q0[2]" in said and "shoulder_lift" in said and "3.6" in said and "[0, 3.5]" in said
    assert not (tmp_path / "out" / "result.csv").exists()


def test_a_run_that_leaves_the_limits_reports_joint_how_far_and_when(so100_fmus, tmp_path, capsys):
    # The SO-100's shoulder lift in [0, 3.5] rad, its reference 1.75 - 1.8 sin t: below the lower
    # limit from asin(1.75 / 1.8) = 1.33 s, deepest (-0.05 rad) at pi / 2; its speed 1.8 rad/s at the
    # start against a limit of 1 rad/s. The arm tracks to about 1e-4 rad there, hence the tolerances.
    file, _ = example_robot("so100")
    out = tmp_path / "out"
    code = main(["run", "--robot", str(file), "--set", "trajectory.amplitude[2]=1.8", "--set",
                 "trajectory.phase[2]=3.141592653589793", "--set", "trajectory.offset[2]=1.75",
                 "--set", "plant.q0[2]=1.75", "--stop", "2", "--figures", "none", "--fmu-dir", str(so100_fmus),
                 "--out", str(out)])
    said = capsys.readouterr()
    assert code == 0, said.err
    run = json.loads((out / "run.json").read_text())
    assert run["joints"][1] == {"joint": 2, "name": "shoulder_lift", "unit": "rad"}
    record = {j["joint"]: j for j in run["joint_limits"]}
    shoulder = record[2]
    assert shoulder["name"] == "shoulder_lift" and (shoulder["lower"], shoulder["upper"]) == (0.0, 3.5)
    excursion = shoulder["position_excursion"]
    assert excursion["beyond"] == pytest.approx(0.05, abs=2e-3)
    assert excursion["worst_value"] == pytest.approx(-0.05, abs=2e-3)
    assert excursion["worst_time"] == pytest.approx(math.pi / 2, abs=0.02)
    assert excursion["first_time"] == pytest.approx(math.asin(1.75 / 1.8), abs=0.02)
    # the reference's speed is 1.8 rad/s at t = 0; the arm, starting at rest, overshoots it catching up
    speeding = shoulder["velocity_excursion"]
    assert speeding["beyond"] >= 0.8 - 0.05 and speeding["first_time"] < 0.1 and speeding["worst_time"] < 0.5
    assert all(record[j]["position_excursion"] is None for j in (1, 3, 4, 5, 6))
    assert "joint 2 (shoulder_lift): position left its limits [0, 3.5] rad by up to" in said.out
    assert "\n2 shoulder_lift " in said.out          # the table's row names the joint


def default_run(name: str, fmu_dir, native: bool):
    """The arm's default scenario (10 s) on its Python or native FMUs, run in this process."""
    file, joints = example_robot_file(name)
    prefix = "".join(word.capitalize() for word in name.split("_"))
    lines = ['base = "robot"', "[robot]", f"description = {json.dumps(str(file))}", f'name = "{prefix}"']
    if joints:
        lines.append(f"joints = {json.dumps(list(joints))}")
    if native:
        for instance, suffix in (("plant", "Arm"), ("controller", "Controller"), ("trajectory", "Trajectory")):
            lines += [f"[instances.{instance}]", f'fmu = "native/{prefix}{suffix}.fmu"']
    scenario_file = fmu_dir / f"{name}.toml"
    scenario_file.write_text("\n".join(lines) + "\n")
    bases = RobotBases()
    scenario = load_scenario(scenario_file, fmu_dir=fmu_dir, generated=bases.generated)
    for robot, robot_name in bases.robots:
        if native:
            from armcosim.builder.robot_native import ensure_robot_native_built
            ensure_robot_native_built(fmu_dir, robot, robot_name)
        else:
            ensure_robot_built(fmu_dir, robot, robot_name)
    return bases.robots[0][0], Master(scenario).run()


#: The arms that miss the target today, each with what was measured (docs/robots.md): the test
#: fails (strict xfail) the day one of them tracks, so the list and the docs cannot go stale.
NOT_TRACKING_YET = {
    "xarm7": "joint 3 misses (2.3e-3 rad after 2 s): the default disturbance M0(q0) times the paper's "
             "acceleration, coupled through the arm's inertia (3e-6 rad with the disturbance off)",
    "talos_left_arm": "the default motion needs more than the arm's effort limits: every joint is clipped "
                      "and the arm is lost at about 1.4 s",
}


@pytest.mark.slow
@pytest.mark.parametrize("native", [False, True], ids=["python", "native"])
@pytest.mark.parametrize("name", [
    pytest.param(name, marks=pytest.mark.xfail(strict=True, reason=NOT_TRACKING_YET[name]))
    if name in NOT_TRACKING_YET else name for name in EXAMPLE_ROBOT_ARMS])
def test_every_example_arm_tracks_its_default_reference(name, native, tmp_path):
    # The target: RMSE after 2 s at most 1e-3 rad on every joint, 10 s with model error 0.1 and the
    # default disturbance, the damping and friction the file states. The damped arms (DAMPED_ARMS)
    # need the plant that integrates stiff damping stably and the controller's nominal friction.
    robot, result = default_run(name, tmp_path, native)
    time = result.times
    assert time[-1] == pytest.approx(10.0)
    for i in range(1, robot.n + 1):
        error = result.column(f"trajectory.q_ref[{i}]") - result.column(f"plant.q[{i}]")
        rmse = float(np.sqrt(np.mean(error[time > 2.0] ** 2)))
        assert rmse <= 1e-3, f"{name} joint {i} ({robot.joint_names[i - 1]}): RMSE after 2 s {rmse:.2e}"
        # the controller clips to the effort limits by default: no torque beyond them
        assert np.max(np.abs(result.column(f"controller.tau[{i}]"))) <= robot.effort[i - 1]


def test_the_damped_arms_are_those_whose_file_states_damping():
    damped = {name for name in EXAMPLE_ROBOT_ARMS if any(example_robot(name)[1].friction)}
    assert damped == set(DAMPED_ARMS)


def test_fmi3_is_refused_for_an_arm_mixing_revolute_and_prismatic_joints(tmp_path, capsys):
    # An FMI 3.0 array has one unit: q of a revolute and a prismatic joint would be rad and m at once.
    urdf = tmp_path / "mixed.urdf"
    urdf.write_text(MIXED_ARM)
    assert main(["build", "--robot", str(urdf), "--fmi3", "--fmu-dir", str(tmp_path / "fmus")]) == 2
    said = capsys.readouterr().err
    assert "prismatic: j2" in said and "one unit" in said
    assert not (tmp_path / "fmus").exists()


@pytest.mark.slow
def test_fmi3_robot_fmus_python_and_native_give_the_fmi2_results_to_the_bit(tmp_path, capsys):
    # build --robot F --fmi3 [--native]: the same closed loop as the FMI 2.0 FMUs, every value of
    # result.csv equal, over 0.5 s of the SO-100's default scenario (6 joints).
    from armcosim.master.cosimulation import Master

    file, _ = example_robot("so100")
    fmus = tmp_path / "fmus"
    for options in ([], ["--fmi3"], ["--fmi3", "--native"]):
        assert main(["build", "--robot", str(file), *options, "--fmu-dir", str(fmus)]) == 0
    printed = capsys.readouterr().out
    from armcosim.builder.robot_fmus import robot_fmu_folder

    own = robot_fmu_folder(fmus, load_urdf(file), "SoArm100")          # the robot's own folder
    assert str(own / "fmi3" / "SoArm100Arm.fmu") in printed and str(own / "fmi3" / "native" / "SoArm100Arm.fmu") in printed
    results = []
    for folder in ("", "fmi3/", "fmi3/native/"):
        scenario_file = tmp_path / f"so100-{folder.replace('/', '-')}.toml"
        lines = ['base = "robot"', "[robot]", f"description = {json.dumps(str(file))}"]
        for instance, suffix in (("plant", "Arm"), ("controller", "Controller"), ("trajectory", "Trajectory")):
            lines += [f"[instances.{instance}]", f"fmu = {json.dumps(str(own / folder / f'SoArm100{suffix}.fmu'))}"]
        lines += ["[simulation]", "stop_time = 0.5"]
        scenario_file.write_text("\n".join(lines) + "\n")
        scenario = load_scenario(scenario_file, fmu_dir=fmus, generated=RobotBases().generated)
        results.append(Master(scenario).run())
    for other in results[1:]:
        assert other.names == results[0].names
        assert np.array_equal(other.times, results[0].times)
        for name in results[0].names:
            assert np.array_equal(other.column(name), results[0].column(name)), name
