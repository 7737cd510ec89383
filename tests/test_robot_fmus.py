"""The FMUs of a robot description (docs/robots.md), through FMI calls, against the plain math.

The plant's feedthrough is checked against a second formulation of the true arm (the nominal
robot's masses and inertias scaled by 1 / (1 - model_error), robot_model's RobotDescription.scaled,
with the friction added to the torque), the adapters against the math modules they wrap, and the
command line for what it writes and refuses. The closed loops of the shipped robots are slow tests.
"""
from __future__ import annotations

import math
import random
import re
from pathlib import Path

import numpy as np
import pytest

from armcosim.builder.robot_fmus import ensure_robot_built, robot_file_names, robot_fmu_folder
from armcosim.cli.main import main
from armcosim.controller_fmu.control_law import FoNftsmLaw
from armcosim.controller_fmu.gains import JointGains, LawSettings
from armcosim.controller_fmu.nominal_robot import RobotNominal
from armcosim.controller_fmu.robot_gains import NO_EFFORT_LIMIT
from armcosim.master.cosimulation import Master
from armcosim.application.scenario_files import load_scenario
from armcosim.plant_fmu.integrator import integrate_fixed_step
from armcosim.plant_fmu.robot_parameters import robot_plant_from_values, robot_plant_parameters
from armcosim.plant_fmu.robot_plant import stiff_substeps
from armcosim.robot_model.urdf_reader import load_urdf
from armcosim.robot_model.dynamics import forward_dynamics
from armcosim.robot_scenario import RobotBases
from armcosim.robots import shipped_robot
from armcosim.trajectory_fmu.robot_trajectory_slave import robot_reference

from helpers import PAPER, ROOT, SingleFmu
from robot_urdfs import MIXED_ARM


def build_robot(capsys, urdf: Path, fmu_dir: Path, *options: str) -> list[Path]:
    """`armcosim build --robot URDF`: the paths it prints, one a line (`built: PATH`)."""
    capsys.readouterr()
    assert main(["build", "--robot", str(urdf), "--fmu-dir", str(fmu_dir), *options]) == 0
    return [Path(line.removeprefix("built: ")) for line in capsys.readouterr().out.splitlines()
            if line.startswith("built: ")]


@pytest.fixture(scope="module")
def mixed(tmp_path_factory):
    """The 3-joint test arm of robot_urdfs (prismatic joint, skewed axes, damping 0.5 and friction 0.1
    on j1) and the folder its FMUs are built in (once for this module, by the command line)."""
    folder = tmp_path_factory.mktemp("mixed")
    urdf = folder / "mixed.urdf"
    urdf.write_text(MIXED_ARM)
    fmu_dir = folder / "fmus"
    robot, prefix = RobotBases().load(urdf, None, None, urdf)          # as `build --robot` reads it
    ensure_robot_built(fmu_dir, robot, prefix)
    return robot, fmu_dir


def test_build_prints_every_fmu_it_wrote_and_names_them_after_the_robot(capsys, tmp_path):
    paths = build_robot(capsys, shipped_robot("two_link_paper"), tmp_path)
    folder = robot_fmu_folder(tmp_path, load_urdf(shipped_robot("two_link_paper")), "TwoLinkPaper")
    assert paths == [folder / name for name in ("TwoLinkPaperArm.fmu", "TwoLinkPaperController.fmu",
                                                "TwoLinkPaperTrajectory.fmu")]
    assert folder.parent == tmp_path / "robots" and all(path.is_file() for path in paths)
    # --joints: the second joint locked at 0, one actuated joint; --name: another prefix, another folder.
    paths = build_robot(capsys, shipped_robot("two_link_paper"), tmp_path, "--joints", "joint1", "--name", "Shoulder")
    assert [path.name for path in paths] == list(robot_file_names("Shoulder"))
    assert paths[0].parent.name.startswith("Shoulder-") and paths[0].parent.parent == tmp_path / "robots"
    with SingleFmu(paths[0]) as plant:
        assert plant.description.coSimulation.modelIdentifier == "ShoulderArm"
        assert "q[1]" in plant.variables and "q[2]" not in plant.variables


FLOATING = MIXED_ARM.replace('<joint name="anchor" type="fixed">', '<joint name="anchor" type="floating">')


@pytest.mark.parametrize("text, options, named", [
    (FLOATING, [], "anchor"),                                   # a floating base
    (MIXED_ARM, ["--joints", "j1,j9"], "j9"),                   # a --joints name the description lacks
    (MIXED_ARM, ["--name", "9lives"], "9lives"),                # a prefix that is no model identifier
    (MIXED_ARM, ["--name", "FoNftsm"], "FoNftsmController.fmu"),  # a prefix that would replace a paper FMU
])
def test_build_refuses_bad_input_with_exit_2_naming_the_element_and_writes_nothing(capsys, tmp_path, text, options,
                                                                                  named):
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(text)
    fmu_dir = tmp_path / "fmus"
    assert main(["build", "--robot", str(urdf), "--fmu-dir", str(fmu_dir), *options]) == 2
    assert named in capsys.readouterr().err
    assert not fmu_dir.exists()


def random_state(robot, rng: random.Random) -> tuple[list[float], list[float], list[float]]:
    """q, dq and tau drawn within the joints' limits (the plant refuses a start outside them)."""
    n = robot.n
    return ([rng.uniform(max(-1.0, robot.lower[i]), min(1.0, robot.upper[i])) for i in range(n)],
            [rng.uniform(-min(2.0, robot.velocity[i]), min(2.0, robot.velocity[i])) for i in range(n)],
            [rng.uniform(-20.0, 20.0) for _ in range(n)])


def plant_values(robot, **changes) -> dict:
    values = {spec.name: spec.default for spec in robot_plant_parameters(robot)}
    values.update(changes)
    return values


def test_plant_feedthrough_is_the_true_arm_scaled_by_the_model_error(mixed):
    # ddq[i] through FMI at random states against forward dynamics of the true arm written the
    # other way: masses and inertias over 1 - model_error (RobotDescription.scaled), the friction
    # of the true arm and tau_d(0) = offset added to the torque. The two differ by rounding only
    # (the FMU multiplies the torque by 1 - model_error instead): 1e-12 relative to the largest
    # |ddq| is a few hundred ulps of the terms summed.
    robot, fmu_dir = mixed
    rng = random.Random(23)
    error = 0.2
    for _ in range(4):
        q, dq, tau = random_state(robot, rng)
        parameters = {"model_error": error, **{f"q0[{i}]": x for i, x in enumerate(q, 1)},
                      **{f"dq0[{i}]": x for i, x in enumerate(dq, 1)}}
        with SingleFmu(fmu_dir / "MixedArm.fmu", parameters) as plant:
            plant.set_values({f"tau[{i}]": x for i, x in enumerate(tau, 1)})
            ddq = plant.get(*[f"ddq[{i}]" for i in range(1, robot.n + 1)])
            d = plant.get(*[f"d[{i}]" for i in range(1, robot.n + 1)])
        values = plant_values(robot)
        offset = [values[f"disturbance_offset[{i}]"] for i in range(1, robot.n + 1)]
        force = [t + o - c * v - f * math.copysign(1.0, v)
                 for t, o, v, c, f in zip(tau, offset, dq, robot.damping, robot.friction)]
        expected = forward_dynamics(robot.scaled(1.0 / (1.0 - error)), q, dq, force)
        scale = max(map(abs, expected))
        assert np.max(np.abs(np.subtract(ddq, expected))) <= 1e-12 * scale
        # d: what the nominal model does not explain of ddq, for the torque as given
        assert d == pytest.approx(np.subtract(ddq, forward_dynamics(robot, q, dq, tau)), abs=1e-12 * scale)
    assert robot.damping[0] == 0.5 and robot.friction[0] == 0.1      # the friction terms were in play


def test_plant_torque_limit_clamps_the_torque_to_the_effort_limit(mixed):
    robot, fmu_dir = mixed
    q, dq = [0.3, 0.05, -0.4], [0.2, -0.1, 0.5]
    state = {**{f"q0[{i}]": x for i, x in enumerate(q, 1)}, **{f"dq0[{i}]": x for i, x in enumerate(dq, 1)}}
    tau = [80.0, -300.0, 5.0]           # beyond j1's 50 N.m and j2's 200 N, inside j3's (no limit: 1e9)
    accelerations = {}
    for limit in (0, 1):
        with SingleFmu(fmu_dir / "MixedArm.fmu", {**state, "limit_torque": limit}) as plant:
            plant.set_values({f"tau[{i}]": x for i, x in enumerate(tau, 1)})
            accelerations[limit] = plant.get("ddq[1]", "ddq[2]", "ddq[3]")
    plain = robot_plant_from_values(robot, plant_values(robot, **state))
    assert accelerations[0] == plain.acceleration(0.0, q, dq, tau)
    assert accelerations[1] == plain.acceleration(0.0, q, dq, [50.0, -200.0, 5.0])
    assert accelerations[0] != accelerations[1]


def test_plant_steps_are_rk4_of_the_plain_math_to_the_bit(mixed):
    # An adapter check: 20 steps of 1 ms with 2 substeps and a torque changed every step.
    robot, fmu_dir = mixed
    h, state = 1e-3, (0.1, 0.0, -0.2, 0.0, 0.3, 0.1)
    changes = {"substeps": 2, **{f"q0[{i}]": state[i - 1] for i in range(1, 4)},
               **{f"dq0[{i}]": state[i + 2] for i in range(1, 4)}}
    plain = robot_plant_from_values(robot, plant_values(robot, **changes))
    with SingleFmu(fmu_dir / "MixedArm.fmu", changes) as plant:
        for k in range(20):
            tau = [10.0 * math.sin(k), 5.0, -2.0 + 0.1 * k]
            plant.set_values({f"tau[{i}]": x for i, x in enumerate(tau, 1)})
            plant.step(k * h, h)
            state = integrate_fixed_step(plain.held_torque_derivative(tau), k * h, state, h, 2)
            assert tuple(plant.get("q[1]", "q[2]", "q[3]", "dq[1]", "dq[2]", "dq[3]")) == state


def test_fmus_of_two_robots_share_a_folder_and_a_process(mixed):
    # The paper arm's plant built into the mixed arm's folder: both open in this process at once, each
    # with its own model identifier and private code, and each steps as its own plain math (to the bit).
    robot, fmu_dir = mixed
    paper_arm = load_urdf(shipped_robot("two_link_paper"))
    ensure_robot_built(fmu_dir, paper_arm, "TwoLinkPaper")
    h, plants = 1e-3, {"MixedArm.fmu": robot, "TwoLinkPaperArm.fmu": paper_arm}
    opened = {name: SingleFmu(fmu_dir / name) for name in plants}
    try:
        identifiers = {fmu.description.coSimulation.modelIdentifier for fmu in opened.values()}
        assert identifiers == {"MixedArm", "TwoLinkPaperArm"}
        states = {}
        for name, description in plants.items():
            values = plant_values(description)
            n = description.n
            states[name] = (robot_plant_from_values(description, values),
                            tuple(values[f"q0[{i}]"] for i in range(1, n + 1)) + (0.0,) * n)
        for k in range(5):
            for name, fmu in opened.items():          # interleaved: one process, two robots
                plain, state = states[name]
                tau = [1.0 + k] * plain.robot.n
                fmu.set_values({f"tau[{i}]": x for i, x in enumerate(tau, 1)})
                fmu.step(k * h, h)
                # the plant's own sub-steps: the mixed arm's friction counts its sticking mode as stiffness
                substeps = stiff_substeps(plain.stiffness(state[:plain.robot.n]), h, 1)
                state = integrate_fixed_step(plain.held_torque_derivative(tau), k * h, state, h, substeps)
                states[name] = (plain, state)
                assert tuple(fmu.get(*[f"q[{i}]" for i in range(1, plain.robot.n + 1)])) == state[:plain.robot.n]
    finally:
        for fmu in opened.values():
            fmu.close()


def test_controller_takes_gains_per_joint_and_its_own_nominal_model(mixed):
    # Per-joint gains and a nominal estimate of its own (a heavier first body) reach the law: the
    # FMU's torques equal FoNftsmLaw's with those joint gains and that nominal model, to the bit,
    # and differ from the defaults' (so the parameters are not ignored).
    robot, fmu_dir = mixed
    changes = {"m1[2]": 0.8, "k4[3]": 0.3, "b1[1]": 60.0, "mass[1]": 3.0, "variant": 1}
    from dataclasses import replace
    nominal = replace(robot, mass=(3.0, *robot.mass[1:]))
    settings, gains = LawSettings(), JointGains()
    joints = (replace(gains, b1=60.0), replace(gains, m1=0.8), replace(gains, k4=0.3))
    # the description's damping and friction in the nominal model, its effort limits clipping (the defaults)
    limits = [e if math.isfinite(e) else NO_EFFORT_LIMIT for e in robot.effort]
    law = FoNftsmLaw(settings, RobotNominal(nominal, robot.damping, robot.friction), joints, limits)
    default_law = FoNftsmLaw(settings, RobotNominal(robot, robot.damping, robot.friction), (gains,) * robot.n, limits)
    h = 1e-3
    with SingleFmu(fmu_dir / "MixedController.fmu", changes) as controller:
        for k in range(30):
            t = k * h
            inputs = {"q": [0.1 * math.sin(t), 0.02, -0.1], "dq": [0.1 * math.cos(t), 0.0, 0.05],
                      "q_ref": [0.3, 0.05, 0.2], "dq_ref": [0.0, 0.01, 0.0], "ddq_ref": [0.0, 0.0, 0.1]}
            controller.set_values({f"{name}[{i}]": x for name, xs in inputs.items() for i, x in enumerate(xs, 1)})
            controller.step(t, h)
            tau = controller.get("tau[1]", "tau[2]", "tau[3]")
            assert tuple(tau) == law.step(h, *inputs.values()).torque
            default_tau = default_law.step(h, *inputs.values()).torque
        assert all(a != b for a, b in zip(tau, default_tau))


@pytest.mark.parametrize("name", ["ur5e", "panda", "two_link_paper"])
def test_default_references_stay_inside_the_joint_limits(name):
    robot = load_urdf(shipped_robot(name))
    reference = robot_reference(robot)
    for t in np.linspace(0.0, 2 * math.pi, 200):       # one period at 1 rad/s
        position, _, _ = reference.evaluate(float(t))
        assert all(lower < x < upper for x, lower, upper in zip(position, robot.lower, robot.upper))
    # Panda's joint 4 lies in [-3.07, -0.07]: q = 0 would be outside, the middle is not.
    if name == "panda":
        assert reference.offset[3] == pytest.approx((-3.0718 - 0.0698) / 2)


def robot_run(scenario_file: Path, fmu_dir: Path, overrides: list[str] = ()):
    """Load a scenario with robot bases, build the robots' FMUs into fmu_dir, run it in this process."""
    bases = RobotBases()
    scenario = load_scenario(scenario_file, fmu_dir=fmu_dir, generated=bases.generated).with_overrides(list(overrides))
    for robot, prefix in bases.robots:
        ensure_robot_built(fmu_dir, robot, prefix)
    return Master(scenario).run()


PAPER_URDF_AGREEMENT = 1e-10     # rad: the paper arm's q through the general FMUs against the closed form's


def paper_urdf_against_paper(fmu_dir: Path, stop: float) -> float:
    """Largest |q_urdf - q_paper| (rad) over `stop` s: paper-urdf.toml (general FMUs) against paper.toml."""
    stop_set = [f"simulation.stop_time={stop!r}"]
    general = robot_run(ROOT / "scenarios" / "paper-urdf.toml", fmu_dir, stop_set)
    closed_form = Master(load_scenario(PAPER, fmu_dir=fmu_dir).with_overrides(stop_set)).run()
    return max(float(np.max(np.abs(general.column(f"plant.q[{j}]") - closed_form.column(f"plant.q[{j}]"))))
               for j in (1, 2))


def test_the_paper_arm_through_the_general_fmus_tracks_as_the_closed_form(fmu_dir):
    # The paper's scenario through the n-joint FMUs of robots/two_link_paper.urdf (CRBA, RNEA and a
    # Cholesky solve instead of the closed form and Cramer's rule): the same closed loop but for
    # rounding. Over 1 s here (10 s in the slow test below): the sign flips of the switching term
    # may go another way for a rounding, moving tau by k4 M0 for one step, which the plant
    # integrates to under PAPER_URDF_AGREEMENT (measured: 6.8e-11 rad, over 1 s as over 10 s).
    assert paper_urdf_against_paper(fmu_dir, 1.0) <= PAPER_URDF_AGREEMENT


@pytest.mark.slow
def test_the_paper_arm_through_the_general_fmus_over_10_s(fmu_dir):
    assert paper_urdf_against_paper(fmu_dir, 10.0) <= PAPER_URDF_AGREEMENT


def test_the_paper_arms_agreement_is_one_figure_wherever_it_is_stated():
    # README, the scenario's description (what `armcosim scenarios` prints) and docs/robots.md state
    # the figure the two tests above check, and only that one
    figure = f"{PAPER_URDF_AGREEMENT:.0e}"
    texts = {"README.md": (ROOT / "README.md").read_text(), "docs/robots.md": (ROOT / "docs" / "robots.md").read_text(),
             "scenarios/paper-urdf.toml": (ROOT / "scenarios" / "paper-urdf.toml").read_text()}
    for name, text in texts.items():
        stated = [line for line in text.splitlines() if "paper-urdf" in line or "paper.toml's within" in line]
        figures = set(re.findall(r"\b\d+e-\d+\b", " ".join(stated)))
        assert figures == {figure}, (name, figures)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ur5e", "panda"])
def test_shipped_robots_track_their_reference_within_the_effort_limits(name, tmp_path):
    # The tracking a robot's defaults must give: RMSE after 2 s at most 1e-3 rad on every joint with model error 0.1 and
    # the disturbance scaled to the robot (the scenario's defaults), and |tau| after 0.5 s within
    # the description's effort limits.
    result = robot_run(ROOT / "scenarios" / f"{name}.toml", tmp_path)
    robot = load_urdf(shipped_robot(name))
    time = result.times
    for i in range(1, robot.n + 1):
        error = result.column(f"trajectory.q_ref[{i}]") - result.column(f"plant.q[{i}]")
        rmse = float(np.sqrt(np.mean(error[time > 2.0] ** 2)))
        assert rmse <= 1e-3, f"joint {i}: RMSE after 2 s {rmse}"
        peak = float(np.max(np.abs(result.column(f"controller.tau[{i}]")[time > 0.5])))
        assert peak <= robot.effort[i - 1], f"joint {i}: peak torque {peak} beyond {robot.effort[i - 1]}"


@pytest.mark.parametrize("name, outputs", [("MixedArm.fmu", ("q", "dq", "ddq", "d")),
                                           ("MixedController.fmu", ("tau", "d_hat", "k1_hat", "s_a"))])
def test_robot_fmu_state_restores_every_step_to_the_bit(mixed, name, outputs):
    # fmi2GetFMUstate after 5 steps, 5 steps more, fmi2SetFMUstate, the same 5 steps: the same outputs.
    robot, fmu_dir = mixed
    h = 1e-3
    names = [f"{base}[{i}]" for base in outputs for i in range(1, robot.n + 1)]

    def drive(fmu, k):
        if name == "MixedArm.fmu":
            fmu.set_values({f"tau[{i}]": 3.0 * math.sin(k + i) for i in range(1, robot.n + 1)})
        else:
            fmu.set_values({f"{base}[{i}]": 0.1 * math.cos(k + i) for base in ("q", "dq", "q_ref")
                            for i in range(1, robot.n + 1)})
        fmu.step(k * h, h)
        return fmu.get(*names)

    with SingleFmu(fmu_dir / name) as fmu:
        for k in range(5):
            drive(fmu, k)
        saved = fmu.fmu.getFMUState()
        first = [drive(fmu, k) for k in range(5, 10)]
        fmu.fmu.setFMUState(saved)
        again = [drive(fmu, k) for k in range(5, 10)]
        fmu.fmu.freeFMUState(saved)
    assert again == first and first[0] != first[-1]


@pytest.mark.parametrize("instance", ["plant", "controller"])
def test_a_nominal_body_that_is_not_physical_is_refused_at_initialisation(fmu_dir, instance):
    # ixx < 0: no rigid body has it; the FMU refuses its parameters, naming the joint, before any step.
    from armcosim.master.cosimulation import CoSimulationError

    with pytest.raises(CoSimulationError) as refused:
        robot_run(ROOT / "scenarios" / "paper-urdf.toml", fmu_dir,
                  [f"{instance}.ixx[2]=-0.5", "simulation.stop_time=0.01"])
    assert refused.value.stage == "initialisation"
    assert "not physical" in str(refused.value) and "joint2" in str(refused.value)


@pytest.mark.parametrize("name", ["ur5e", "panda"])
def test_plant_feedthrough_agrees_with_pinocchio(name, tmp_path):
    # The plant FMU of a shipped robot, its model error and disturbance set to zero, against the
    # articulated-body algorithm of Pinocchio (a library written elsewhere, its own URDF parser) at
    # random states and torques. Different algorithms, so agreement to rounding: measured 2e-16 to
    # 5e-16 relative to the largest |ddq|; 1e-12 leaves room for the conditioning of M (a Panda wrist
    # of 5e-3 kg.m2 against a shoulder of 2.5 kg.m2) and is far below the error of any wrong term.
    import pinocchio
    from pinocchio_reference import configuration, pinocchio_model

    from armcosim.builder.pythonfmu_build import ensure_recipe_built
    from armcosim.builder.robot_fmus import robot_prefix, robot_recipes

    urdf = shipped_robot(name)
    robot = load_urdf(urdf)
    plant_fmu, _ = ensure_recipe_built(robot_recipes(robot, robot_prefix(robot.name))[0], tmp_path)
    model = pinocchio_model(urdf.read_text(), robot)
    data = model.createData()
    rng = random.Random(7)
    quiet = {"model_error": 0.0, **{f"disturbance_{kind}[{i}]": 0.0 for kind in ("offset", "amplitude")
                                    for i in range(1, robot.n + 1)}}
    for _ in range(3):
        q, dq, tau = random_state(robot, rng)
        state = {**{f"q0[{i}]": x for i, x in enumerate(q, 1)}, **{f"dq0[{i}]": x for i, x in enumerate(dq, 1)}}
        with SingleFmu(plant_fmu, {**quiet, **state}) as plant:
            plant.set_values({f"tau[{i}]": x for i, x in enumerate(tau, 1)})
            ddq = np.array(plant.get(*[f"ddq[{i}]" for i in range(1, robot.n + 1)]))
        theirs = pinocchio.aba(model, data, configuration(model, q), np.array(dq), np.array(tau))
        relative = np.max(np.abs(ddq - theirs)) / np.max(np.abs(theirs))
        assert relative <= 1e-12, f"{name}: FMU ddq against Pinocchio's ABA, relative {relative:.1e}"
