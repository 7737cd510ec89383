"""Arms nobody here wrote: the serial arms of example-robot-data, from their URDF files as they come
(tests/data/example_robot_data), read, checked against Pinocchio, given their default scenario, and
run for its 10 s on the Python and the native FMUs (the runs behind the slow marker).
"""
from __future__ import annotations

import json
import logging
import math
import random
import re

import numpy as np
import pinocchio
import pytest

from pinocchio_reference import configuration, full_mass_matrix, pinocchio_model
from robot_urdfs import DAMPED_ARMS, EXAMPLE_ROBOT_ARMS, MIXED_ARM, example_robot_file
from helpers import ROOT

from armcosim.builder.pythonfmu_build import ensure_recipe_built
from armcosim.builder.robot_fmus import ensure_robot_built, robot_recipes
from armcosim.cli.main import main
from armcosim.master.cosimulation import Master
from armcosim.application.scenario_files import load_scenario
from armcosim.robot_model.default_motion import MOTION_SAMPLES, default_motion
from armcosim.robot_model.dynamics import forward_dynamics, inertia_matrix
from armcosim.robot_model.urdf_reader import load_urdf
from armcosim.robot_model.parameters import (ANGULAR_FREQUENCY, EFFORT_SHARE, RANGE_SHARE, VELOCITY_SHARE,
                                              estimate_load, middle_of_limits, reference_amplitudes, start_pose)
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


def motion_poses(robot, motion):
    """The poses default_motion fits the disturbance at: offset + amplitude sin of 32 phases over a period."""
    return [[o + a * math.sin(2.0 * math.pi * k / MOTION_SAMPLES) for o, a in zip(motion.offset, motion.amplitude)]
            for k in range(MOTION_SAMPLES)]


def test_default_disturbance_is_the_papers_acceleration_fitted_along_the_default_motion(tmp_path):
    # The plant FMU's declared defaults against their formula, with Pinocchio's M: q0[i] the middle
    # of the limits, disturbance_offset T the least-squares solution of M(q_k)^-1 T = (1, ..., 1) rad/s2
    # over the default motion's poses q_k, amplitude T / 2: the paper's 1 + 0.5 sin(2 pi t) as an
    # acceleration on every joint as nearly as one constant torque gives it. The Kinova's start pose
    # turns joints 2, 3 and 5 by 1.8 to 3.1 rad: the fit about the pose at 0 is another torque.
    from fmpy import read_model_description

    file, robot = example_robot("kinova")
    plant, _ = ensure_recipe_built(robot_recipes(robot, "Kinova")[0], tmp_path)
    starts = {v.name: float(v.start) for v in read_model_description(str(plant)).modelVariables
              if v.causality == "parameter" and v.type == "Real"}
    n = robot.n
    q0 = [starts[f"q0[{i}]"] for i in range(1, n + 1)]
    assert q0 == list(start_pose(robot)) == list(middle_of_limits(robot))
    model = pinocchio_model(file.read_text(), robot)
    data = model.createData()

    def fitted(poses):
        inverses = [np.linalg.inv(full_mass_matrix(model, data, configuration(model, q))) for q in poses]
        return np.linalg.lstsq(np.vstack(inverses), np.ones(n * len(poses)), rcond=None)[0]

    motion = default_motion(robot)
    theirs = fitted(motion_poses(robot, motion))
    offset = np.array([starts[f"disturbance_offset[{i}]"] for i in range(1, n + 1)])
    amplitude = np.array([starts[f"disturbance_amplitude[{i}]"] for i in range(1, n + 1)])
    # normal equations (ours) against an SVD solve (numpy's): the normal matrix squares M's condition
    # (about 1e3 here), so agreement to 1e-9 relative, not to rounding
    assert np.max(np.abs(offset - theirs)) <= 1e-9 * np.max(np.abs(theirs))
    assert np.array_equal(amplitude, offset * 0.5)
    about_zero = fitted([[a * math.sin(2.0 * math.pi * k / MOTION_SAMPLES) for a in motion.amplitude]
                         for k in range(MOTION_SAMPLES)])
    assert np.max(np.abs(offset - about_zero)) > 1e-2 * np.max(np.abs(theirs))          # q0 matters here


@pytest.mark.parametrize("name", list(EXAMPLE_ROBOT_ARMS))
def test_the_default_disturbance_stays_near_the_papers_acceleration_all_along_the_motion(name):
    # The rule's point: M0(q)^-1 T, the lumped disturbance the observer must reject, stays within
    # 2.5 rad/s2 (the paper's peak 1.5 and the fit's residual) on every joint at every pose of the
    # motion. M0(q0) (1, ..., 1), exact at the start pose alone, gave the xArm7's joint 3 up to 50
    # rad/s2 a few tenths of a radian away (joints 1 and 3 nearly coaxial at the start).
    _, robot = example_robot(name)
    motion = default_motion(robot)
    for q in motion_poses(robot, motion):
        lumped = np.linalg.solve(np.array(inertia_matrix(robot, q)), np.array(motion.disturbance_offset))
        assert np.max(np.abs(lumped)) <= 2.5
    if name == "xarm7":
        at_start = np.array(inertia_matrix(robot, list(motion.offset))) @ np.ones(robot.n)
        worst = max(np.max(np.abs(np.linalg.solve(np.array(inertia_matrix(robot, q)), at_start)))
                    for q in motion_poses(robot, motion))
        assert worst > 40.0


@pytest.mark.parametrize("name", list(EXAMPLE_ROBOT_ARMS))
def test_the_default_motion_fits_the_effort_limits_scaled_down_only_where_it_must(name):
    # The torque the default motion needs, Pinocchio's RNEA along it plus the damping and friction the
    # file states and the disturbance's peak, within EFFORT_SHARE of every effort limit; the amplitude
    # is scaled only where the unscaled motion needs more (TALOS's left arm: its shoulder, arm_left_2,
    # needs 1.0 of its 22.3 N.m at the full amplitude), by the largest 0.9^k that fits.
    file, robot = example_robot(name)
    model = pinocchio_model(file.read_text(), robot)
    data = model.createData()
    motion = default_motion(robot)

    def peak_share(scale):
        peak = np.zeros(robot.n)
        for k in range(MOTION_SAMPLES):
            phase = 2.0 * math.pi * k / MOTION_SAMPLES
            amplitude = scale * np.array(reference_amplitudes(robot))
            q = np.array(motion.offset) + amplitude * math.sin(phase)
            dq, ddq = amplitude * math.cos(phase), -amplitude * math.sin(phase)
            tau = pinocchio.rnea(model, data, configuration(model, q), dq, ddq)
            peak = np.maximum(peak, np.abs(tau + np.array(robot.damping) * dq))
        effort = np.array(robot.effort)
        need = peak + np.array(robot.friction) + 1.5 * np.abs(np.array(motion.disturbance_offset))
        return np.max(np.where(np.isfinite(effort), need / effort, 0.0))

    assert motion.fits and peak_share(motion.scale) <= EFFORT_SHARE
    assert peak_share(motion.scale) == pytest.approx(max(motion.peak_share), rel=1e-9)
    if name == "talos_left_arm":
        assert motion.scale == pytest.approx(0.9 ** 5) and peak_share(1.0) > 1.0
        # the larger scale fails with its own disturbance fit too (default_motion refits per scale)
        assert peak_share(motion.scale / 0.9) > EFFORT_SHARE
    else:
        assert motion.scale == 1.0 and motion.amplitude == reference_amplitudes(robot)


# Slow (it builds TALOS's arm FMUs for a 0.01 s run): the scaling itself (0.9^5, the worst joint) is
# checked without FMUs in the default run by test_the_default_motion_fits_the_effort_limits_scaled_down_only_where_it_must.
@pytest.mark.slow
def test_a_scaled_default_motion_is_said_in_the_output_and_run_json(tmp_path, capsys):
    file, joints = example_robot_file("talos_left_arm")
    out = tmp_path / "out"
    code = main(["run", "--robot", str(file), "--joints", ",".join(joints), "--stop", "0.01", "--figures", "none",
                 "--fmu-dir", str(tmp_path / "fmus"), "--out", str(out)])
    said = capsys.readouterr()
    assert code == 0, said.err
    assert "the default reference's amplitude is scaled by 0.59" in said.err
    assert "joint 1 (arm_left_2_joint) needs 16.8 N.m of its 22.32 N.m" in said.err
    record = json.loads((out / "run.json").read_text())["scenario"]["default_motion"]
    assert record["amplitude_scale"] == pytest.approx(0.9 ** 5) and record["fits"] is True
    assert record["effort_share_allowed"] == EFFORT_SHARE and record["worst_joint_name"] == "arm_left_2_joint"
    assert record["worst_share"] <= EFFORT_SHARE
    used = json.loads((out / "run.json").read_text())["scenario"]["instances"]["trajectory"]["parameters_used"]
    _, robot = example_robot("talos_left_arm")
    assert used["amplitude[1]"] == pytest.approx(0.9 ** 5 * reference_amplitudes(robot)[0])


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
    documented = re.search(r"\(`(error: instance 'plant', parameter 'q0\[2\]'.*?)`\)",
                           (ROOT / "docs" / "robots.md").read_text(), re.S).group(1)
    assert " ".join(documented.split()) in said      # docs/robots.md quotes this refusal as printed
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
    documented = next(line for line in (ROOT / "docs" / "robots.md").read_text().splitlines()
                      if line.startswith("joint 2 (shoulder_lift): position left its limits"))
    assert documented in said.out.splitlines()        # docs/robots.md shows this run's line as printed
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


@pytest.mark.slow
@pytest.mark.parametrize("native", [False, True], ids=["python", "native"])
@pytest.mark.parametrize("name", list(EXAMPLE_ROBOT_ARMS))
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
