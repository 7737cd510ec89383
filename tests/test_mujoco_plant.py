"""The MuJoCo plant (plant_fmu.mujoco_plant, docs/robots.md) against the Newton-Euler plant, through
the plant interface and through FMI calls.

MuJoCo's forward dynamics (its own URDF reader, its own composite-rigid-body and recursive
Newton-Euler code) and robot_model's compute the same rigid-body equations in a different order of
floating-point operations: they agree to a few hundred ulps of the largest acceleration, so the
tolerance is 1e-12 relative (measured: 1.7e-13 on the UR5e, 1e-14 on the others). The extras that
the controller does not model are each checked against the equation that defines them.
"""
from __future__ import annotations

import math
import random
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from armcosim.builder.pythonfmu_build import ensure_recipe_built
from armcosim.builder.robot_fmus import robot_recipes
from armcosim.cli.main import main
from armcosim.plant_fmu.mujoco_plant import PAYLOAD_CENTRE, PAYLOAD_INERTIA, MujocoPlantKind
from armcosim.plant_fmu.newton_euler_plant import NewtonEulerKind
from armcosim.robot_model.urdf_reader import load_urdf
from armcosim.robot_model.dynamics import cholesky_solve, inertia_and_bias
from armcosim.robot_model.mujoco_model import robot_mjcf
from armcosim.robots import shipped_robot

from helpers import SingleFmu

ROBOTS = ("panda", "ur5e", "two_link_paper")
RELATIVE = 1e-12          # see the module's docstring


def plants(name: str, **changes: float):
    """(robot, MuJoCo plant, Newton-Euler plant) of a shipped robot with every default but `changes`
    (model_error 0 and the disturbance off unless given)."""
    path = shipped_robot(name)
    robot = load_urdf(path)
    mjcf = robot_mjcf(path, robot)
    mujoco_kind, newton_kind = MujocoPlantKind(robot, lambda: mjcf), NewtonEulerKind(robot)
    values = {spec.name: spec.default for spec in (*newton_kind.specs, *mujoco_kind.specs)}
    values["model_error"] = 0.0
    for i in range(1, robot.n + 1):
        values[f"disturbance_offset[{i}]"] = values[f"disturbance_amplitude[{i}]"] = 0.0
    values.update(changes)
    mujoco_plant, problems = mujoco_kind.build(values)
    assert problems == []
    newton_plant, problems = newton_kind.build(values)
    assert problems == []
    return robot, mujoco_plant, newton_plant


def random_cases(n: int, count: int, seed: int = 7):
    rng = random.Random(seed)
    for _ in range(count):
        yield (tuple(rng.uniform(-math.pi, math.pi) for _ in range(n)) + tuple(rng.uniform(-2.0, 2.0) for _ in range(n)),
               [rng.uniform(-20.0, 20.0) for _ in range(n)])


def relative(a, b) -> float:
    return float(np.max(np.abs(np.subtract(a, b))) / np.max(np.abs(b)))


@pytest.mark.parametrize("name", ROBOTS)
def test_mujoco_accelerations_and_one_step_equal_the_newton_euler_plant(name):
    robot, mujoco_plant, newton_plant = plants(name)
    for state, tau in random_cases(robot.n, 100):
        ddq, d, _ = mujoco_plant.feedthrough(mujoco_plant.hold(tau), 0.25, state, tau)
        expected, expected_d, first = newton_plant.feedthrough(newton_plant.hold(tau), 0.25, state, tau)
        assert relative(ddq, expected) < RELATIVE
        assert np.max(np.abs(d)) < RELATIVE * np.max(np.abs(expected))   # d = ddq - M0^-1 (tau - C0 dq - G0) = 0 here
        stepped = mujoco_plant.integrate(mujoco_plant.hold(tau), 0.25, state, 1e-3, 1, None)
        assert relative(stepped, newton_plant.integrate(newton_plant.hold(tau), 0.25, state, 1e-3, 1, first)) < RELATIVE


def test_model_error_scales_masses_and_inertias_as_in_the_newton_euler_plant():
    robot, mujoco_plant, newton_plant = plants("panda", model_error=0.2)
    for state, tau in random_cases(robot.n, 30, seed=3):
        ddq, d, _ = mujoco_plant.feedthrough(mujoco_plant.hold(tau), 0.0, state, tau)
        expected, expected_d, _ = newton_plant.feedthrough(newton_plant.hold(tau), 0.0, state, tau)
        assert relative(ddq, expected) < RELATIVE
        assert relative(d, expected_d) < 1e-10     # a difference of two accelerations: the ulps of each add up


def test_armature_adds_rotor_inertia_on_the_diagonal_of_the_inertia_matrix():
    armature = [0.3, 0.2, 0.1, 0.1, 0.05, 0.05, 0.02]
    robot, mujoco_plant, _ = plants("panda", **{f"armature[{i + 1}]": a for i, a in enumerate(armature)})
    for state, tau in random_cases(robot.n, 20, seed=5):
        inertia, bias = inertia_and_bias(robot, state[:7], state[7:])
        for i in range(7):
            inertia[i][i] += armature[i]
        expected = cholesky_solve(inertia, [t - b for t, b in zip(tau, bias)])
        assert relative(mujoco_plant.feedthrough(tau, 0.0, state, tau)[0], expected) < RELATIVE


def test_torque_limit_is_the_motors_forcerange():
    effort = {f"effort[{i}]": 2.0 for i in range(1, 8)}
    robot, limited, _ = plants("panda", limit_torque=1, **effort)
    _, free, _ = plants("panda")
    state = (0.1,) * 7 + (0.0,) * 7
    big = [50.0, -50.0, 1.5, 50.0, -50.0, 50.0, -1.0]
    clamped = [2.0, -2.0, 1.5, 2.0, -2.0, 2.0, -1.0]
    assert limited.feedthrough(big, 0.0, state, big)[0] == pytest.approx(free.feedthrough(clamped, 0.0, state, clamped)[0],
                                                                         rel=1e-14, abs=1e-14)


def gravity_torque(robot, q):
    return inertia_and_bias(robot, q, [0.0] * robot.n)[1]


def test_dry_friction_slows_the_arm_below_the_frictionloss_to_a_creep():
    """frictionloss is MuJoCo's soft friction constraint: at rest with the gravity compensated and
    0.5 N.m more on each joint than needed, below a friction loss of 2 N.m, the arm creeps (the
    constraint's softness, MuJoCo's default solref and solimp): in 0.1 s under a twentieth of the
    way it goes without the friction (measured: 0.012 rad against 0.56 rad)."""
    robot, sticking, _ = plants("panda", **{f"frictionloss[{i}]": 2.0 for i in range(1, 8)})
    _, free, _ = plants("panda")
    q = [0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.7]
    tau = [g + 0.5 for g in gravity_torque(robot, q)]
    travel = []
    for plant in (sticking, free):
        state = (*q, *(0.0,) * 7)
        for k in range(100):
            state = plant.integrate(plant.hold(tau), k * 1e-3, state, 1e-3, 1, None)
        travel.append(max(abs(a - b) for a, b in zip(state[:7], q)))
    assert travel[1] > 0.1 and travel[0] < travel[1] / 20


def test_joint_limits_stop_the_joint_at_the_descriptions_limit():
    robot, limited, _ = plants("panda", joint_limits=1)
    _, free, _ = plants("panda")
    q = [0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.7]
    tau = gravity_torque(robot, q)
    tau[6] += 2.0                                       # joint 7 (upper limit 2.8973 rad) driven up
    ends = []
    for plant in (limited, free):
        state = (*q, *(0.0,) * 7)
        for k in range(1500):
            state = plant.integrate(plant.hold(tau), k * 1e-3, state, 1e-3, 1, None)
        ends.append(state[6])
    assert ends[1] > robot.upper[6] + 1.0               # free: far beyond its limit in 1.5 s
    assert abs(ends[0] - robot.upper[6]) < 0.05         # held at the limit (a soft constraint: some penetration)


def test_payload_from_its_time_on_is_the_last_body_with_the_payload_rigidly_added():
    """The payload's effect against the Newton-Euler plant of a description whose last body carries it
    (mass added, centre and inertia combined by the parallel-axis theorem)."""
    mass, centre, principal = 2.0, (0.05, -0.02, 0.1), (0.01, 0.02, 0.015)
    payload = {"payload_mass": mass, "payload_time": 0.5, **dict(zip(PAYLOAD_CENTRE, centre)),
               **dict(zip(PAYLOAD_INERTIA, principal))}
    robot, carrying, plain = plants("panda", **payload)
    last = robot.n - 1
    total = robot.mass[last] + mass
    joined = [(robot.mass[last] * a + mass * b) / total for a, b in zip(robot.com[last], centre)]
    inertia = np.zeros((3, 3))
    ixx, ixy, ixz, iyy, iyz, izz = robot.inertia[last]
    for m, c, own in ((robot.mass[last], robot.com[last], [[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]),
                      (mass, centre, np.diag(principal))):
        r = np.subtract(c, joined)
        inertia += np.asarray(own) + m * (np.dot(r, r) * np.eye(3) - np.outer(r, r))
    from dataclasses import replace
    loaded = replace(robot, mass=robot.mass[:last] + (total,), com=robot.com[:last] + (tuple(joined),),
                     inertia=robot.inertia[:last] + ((inertia[0, 0], inertia[0, 1], inertia[0, 2], inertia[1, 1],
                                                      inertia[1, 2], inertia[2, 2]),))
    for state, tau in random_cases(robot.n, 10, seed=11):
        before = carrying.feedthrough(tau, 0.49, state, tau)[0]
        assert relative(before, plain.feedthrough(plain.hold(tau), 0.49, state, tau)[0]) < RELATIVE
        inertia_matrix, bias = inertia_and_bias(loaded, state[:7], state[7:])
        expected = cholesky_solve(inertia_matrix, [t - b for t, b in zip(tau, bias)])
        assert relative(carrying.feedthrough(tau, 0.5, state, tau)[0], expected) < 1e-11   # + an eigen decomposition


# ----- through FMI ------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def plant_fmus(tmp_path_factory):
    """name -> (MuJoCo plant FMU, Newton-Euler plant FMU) of each shipped robot."""
    folder = tmp_path_factory.mktemp("mujoco")
    built = {}
    for name in ROBOTS:
        path = shipped_robot(name)
        robot = load_urdf(path)
        mujoco_recipe = robot_recipes(robot, f"M{name.title().replace('_', '')}", "mujoco", path)[0]
        newton_recipe = robot_recipes(robot, f"N{name.title().replace('_', '')}")[0]
        built[name] = (ensure_recipe_built(mujoco_recipe, folder)[0], ensure_recipe_built(newton_recipe, folder)[0])
    return built


@pytest.mark.parametrize("name", ROBOTS)
def test_mujoco_plant_fmu_steps_as_the_newton_euler_plant_fmu(plant_fmus, name):
    robot = load_urdf(shipped_robot(name))
    n = robot.n
    for state, tau in random_cases(n, 3, seed=13):
        # the start within the joint's limits (the plant refuses one outside): [-pi, pi] mapped onto them
        state = tuple(lo + (x + math.pi) / (2.0 * math.pi) * (hi - lo) if math.isfinite(hi - lo) else x
                      for x, lo, hi in zip(state[:n], robot.lower, robot.upper)) + state[n:]
        parameters = {"model_error": 0.0, **{f"q0[{i + 1}]": state[i] for i in range(n)},
                      **{f"dq0[{i + 1}]": state[n + i] for i in range(n)},
                      **{f"disturbance_{kind}[{i}]": 0.0 for kind in ("offset", "amplitude") for i in range(1, n + 1)}}
        outputs = [f"{base}[{i}]" for base in ("q", "dq", "ddq") for i in range(1, n + 1)]
        results = []
        for path in plant_fmus[name]:
            with SingleFmu(path, parameters) as fmu:
                fmu.set_values({f"tau[{i + 1}]": t for i, t in enumerate(tau)})
                before = fmu.get(*outputs)
                fmu.step(0.0, 1e-3)
                results.append((before, fmu.get(*outputs[:2 * n])))
        (mujoco_before, mujoco_after), (newton_before, newton_after) = results
        assert relative(mujoco_before[2 * n:], newton_before[2 * n:]) < RELATIVE     # ddq
        assert relative(mujoco_after, newton_after) < RELATIVE                       # q, dq one step on


def test_mujoco_plant_fmu_validates_and_runs_in_fmpy_alone(plant_fmus):
    path = plant_fmus["panda"][0]
    assert validate_fmu(str(path)) == []
    result = simulate_fmu(str(path), stop_time=0.2, output_interval=1e-3, start_values={"integrator": 2})
    assert len(result) == 201 and np.all(np.isfinite(result["q[2]"]))
    assert abs(result["q[2]"][-1] - result["q[2]"][0]) > 1e-3        # no torque: the Panda falls under gravity


def test_integrators_agree_to_their_order_on_a_falling_arm(plant_fmus):
    """Euler and implicitfast are first-order: after 0.2 s of free fall (1 ms steps) they stay within a
    few mrad of RK4, which is what their O(h) error allows; RK4 is the default."""
    path = plant_fmus["panda"][0]
    ends = [simulate_fmu(str(path), stop_time=0.2, output_interval=1e-3, start_values={"integrator": k})["q[2]"][-1]
            for k in (0, 1, 2)]
    assert 0 < abs(ends[1] - ends[0]) < 5e-3 and 0 < abs(ends[2] - ends[0]) < 5e-3


def test_without_mujoco_the_mujoco_plant_is_refused_with_exit_2(monkeypatch, capsys, tmp_path):
    monkeypatch.setitem(sys.modules, "mujoco", None)          # import mujoco raises ImportError
    assert main(["build", "--robot", "panda", "--plant", "mujoco", "--fmu-dir", str(tmp_path)]) == 2
    assert "pip install 'armcosim[mujoco]'" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())


def test_a_scenario_names_its_plant_and_an_unknown_plant_is_refused(capsys, tmp_path):
    scenario = tmp_path / "arm.toml"
    scenario.write_text('base = "robot"\n[robot]\ndescription = "panda"\nplant = "bullet"\n')
    assert main(["run", str(scenario), "--fmu-dir", str(tmp_path), "--figures", "none"]) == 2
    assert "robot.plant = 'bullet': give one of newton-euler, mujoco" in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.parametrize("name", ["panda", "ur5e"])
def test_closed_loop_on_mujoco_follows_the_newton_euler_closed_loop(tmp_path, name):
    """The shipped scenario on both plants (model error and disturbance on), 10 s: q within 2e-6 rad.
    Not 1e-12: MuJoCo holds an applied force over its step, so the time-varying disturbance enters
    as its Simpson mean over the step where RK4 samples it at its stages, an O(h^3) difference per
    step in position that the sliding-mode controller carries on (docs/robots.md gives the numbers)."""
    import csv
    runs = {}
    for scenario in (name, f"{name}-mujoco"):
        assert main(["run", scenario, "--fmu-dir", str(tmp_path / "fmus"), "--figures", "none",
                     "--out", str(tmp_path / scenario)]) == 0
        with open(tmp_path / scenario / "result.csv") as file:
            rows = csv.reader(file)
            header = next(rows)
            runs[scenario] = (header, np.array([[float(x) for x in row] for row in rows]))
    header, newton = runs[name]
    columns = [i for i, column in enumerate(header) if column.startswith("plant.q[")]
    assert np.max(np.abs(newton[:, columns] - runs[f"{name}-mujoco"][1][:, columns])) < 2e-6


def test_fmi3_version_of_the_mujoco_plant_validates_and_gives_the_fmi2_numbers(plant_fmus, tmp_path):
    path = shipped_robot("panda")
    recipe = robot_recipes(load_urdf(path), "MPanda", "mujoco", path)[0]
    fmi3, _ = ensure_recipe_built(recipe, tmp_path, fmi3=True)
    assert validate_fmu(str(fmi3)) == []
    runs = [simulate_fmu(str(fmu), stop_time=0.2, output_interval=1e-3)          # falling under gravity
            for fmu in (fmi3, plant_fmus["panda"][0])]
    assert np.max(np.abs(runs[0]["q"][:, 1] - runs[1]["q[2]"])) < 1e-12      # the same slave behind both


def test_a_torque_mujoco_would_zero_is_refused_as_divergence_not_stepped_with_no_torque(tmp_path, monkeypatch):
    """MuJoCo sets a motor whose control exceeds 1e10 to 0 with only a warning: the plant must refuse
    the step instead of stepping the arm without that torque, and write no MUJOCO_LOG.TXT into the
    working directory (MuJoCo's default warning handler does)."""
    monkeypatch.chdir(tmp_path)
    robot, plant, _ = plants("panda")
    assert all(math.isnan(x) for x in plant.feedthrough([2e10] * 7, 0.0, (0.1,) * 7 + (0.0,) * 7, [2e10] * 7)[0])
    tau = [0.0, 2e10, 0.0, 0.0, 0.0, 0.0, 0.0]
    stepped = plant.integrate(plant.hold(tau), 0.0, (0.1,) * 7 + (0.0,) * 7, 1e-3, 1, None)
    assert all(math.isnan(x) for x in stepped)
    assert not any(math.isnan(x) for x in plant.integrate(plant.hold([1.0] * 7), 0.0, (0.1,) * 7 + (0.0,) * 7,
                                                             1e-3, 1, None))
    assert list(tmp_path.iterdir()) == []


def test_panda_mujoco_through_export_ssp_runs_in_libcosim_as_in_our_jacobi_master(tmp_path):
    """libcosim (the Open Simulation Platform's master) on the SSP export of panda-mujoco: q equal to
    the bit to `armcosim run --algorithm jacobi` (libcosim steps every FMU from the outputs of t_k; the
    step 2^-9 s keeps its integer-nanosecond times exact: tests/test_ssp_libcosim.py says why)."""
    import csv
    from test_ssp_libcosim import EXACT_STEP, run_in_libcosim
    common = ["--fmu-dir", str(tmp_path / "fmus"), "--stop", "0.25", "--step", repr(EXACT_STEP)]
    assert main(["export-ssp", "panda-mujoco", *common, "-o", str(tmp_path / "panda.ssp")]) == 0
    assert main(["run", "panda-mujoco", *common, "--algorithm", "jacobi", "--figures", "none",
                 "--out", str(tmp_path / "ours")]) == 0
    names = [f"plant.q[{i}]" for i in range(1, 8)]
    theirs = run_in_libcosim(tmp_path / "panda.ssp", names, 0.25)
    with open(tmp_path / "ours" / "result.csv") as file:
        rows = csv.reader(file)
        header = next(rows)
        ours = np.array([[float(row[header.index(name)]) for name in names] for row in rows])
    assert ours.shape == (129, 7)
    assert np.array_equal(ours, np.array([theirs[name] for name in names]).T)


def test_fmu_state_restored_continues_as_the_original_run(plant_fmus):
    """The MuJoCo plant's FMU state is (tau, q, dq, t), as the other plants' (MuJoCo's warm start is
    cleared every step and the payload follows from t): a run restored from a saved state repeats the
    original's steps to the bit, across the payload's pick-up."""
    names = [f"q[{i}]" for i in range(1, 8)] + [f"ddq[{i}]" for i in range(1, 8)]
    with SingleFmu(plant_fmus["panda"][0], {"payload_mass": 2.0, "payload_time": 0.012, "frictionloss[2]": 0.5,
                                            "joint_limits": 1}) as fmu:
        fmu.set(**{"tau[2]": 5.0})
        for k in range(10):
            fmu.step(k * 1e-3, 1e-3)
        saved = fmu.fmu.getFMUState()
        first = []
        for k in range(10, 15):
            fmu.step(k * 1e-3, 1e-3)
            first.append(fmu.get(*names))
        fmu.fmu.setFMUState(saved)
        again = []
        for k in range(10, 15):
            fmu.step(k * 1e-3, 1e-3)
            again.append(fmu.get(*names))
        fmu.fmu.freeFMUState(saved)
    assert again == first


def test_a_run_on_mujoco_gets_its_own_results_folder():
    from armcosim.application.run_options import RunOptions
    assert RunOptions(robot=Path("robots/panda.urdf"), plant="mujoco").folder_name() == "panda-mujoco"
    assert RunOptions(robot=Path("robots/panda.urdf")).folder_name() == "panda"
    assert RunOptions(robot=Path("arm.urdf.xacro")).folder_name() == "arm"
