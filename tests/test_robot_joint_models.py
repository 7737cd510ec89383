"""Joint damping, Coulomb friction and actuator limits of a robot: the plant's stiff damping, the
controller's nominal damping and friction, its clipping with anti-windup, and what the run reports.

The math is checked against what it promises (the decay-rate bound against numpy's eigenvalues, the
held-torque gain against the exact velocity change of a damped joint, the anti-windup against the
integrals it stops); the robot's native FMUs against its Python FMUs at drawn damping, friction and
limits, bit for bit; the arms of example-robot-data whose URDF states damping and friction, or whose
default motion asks more than an actuator gives, in the slow set.
"""
from __future__ import annotations

import math
import random
from pathlib import Path

import numpy as np
import pytest

from fmu_probe import main as probe
from helpers import SingleFmu
from robot_urdfs import MIXED_ARM
from test_robot_native_fmus import _fmpy_logger_restored, build, closed_loops_agree, mixed, scenario  # noqa: F401
from armcosim.controller_fmu.control_law import FoNftsmLaw
from armcosim.controller_fmu.gains import JointGains, LawSettings
from armcosim.controller_fmu.nominal_robot import RobotNominal, held_torque_gains
from armcosim.master.cosimulation import Master
from armcosim.robot_model.disturbance import ExternalDisturbance
from armcosim.plant_fmu.newton_euler_plant import NewtonEulerPlant, divergence_cause
from armcosim.plant_fmu.robot_plant import (DAMPING_STEP_LIMIT, MAX_STIFF_SUBSTEPS, STICKING_TIME, RobotPlant,
                                            damping_stiffness, stick_slip_friction, stiff_substeps)
from armcosim.robot_model.urdf_reader import load_urdf
from armcosim.robot_model.dynamics import inertia_and_bias, inertia_matrix
from armcosim.robot_model.parameters import middle_of_limits
from armcosim.study.metrics import JointMetrics, TorqueLimit, metrics_table, torque_limit_report

#: example-robot-data's URDFs, copied into the tests with the package's licence.
ROBOT_DATA = Path(__file__).parent / "data" / "example_robot_data" / "robots"


@pytest.fixture(scope="module")
def arm(tmp_path_factory):
    urdf = tmp_path_factory.mktemp("urdf") / "mixed.urdf"
    urdf.write_text(MIXED_ARM)
    return load_urdf(urdf)


# ----- the plant: RK4 sub-steps from the damping's stiffest mode ------------------------------------------
def test_damping_stiffness_bounds_the_fastest_decay_rate(arm):
    """keep sum D_i (M^-1)_ii is at least the largest eigenvalue of keep M^-1 D (RK4's stability needs
    that one), and at most n times it (the bound does not over-substep by more than that)."""
    rng = random.Random(29)
    for _ in range(20):
        q = [rng.uniform(-1.0, 1.0) for _ in range(arm.n)]
        damping = [rng.choice([0.0, rng.uniform(0.0, 50.0)]) for _ in range(arm.n)]
        keep = rng.uniform(0.7, 1.0)
        bound = damping_stiffness(arm, q, keep, damping)
        largest = max(np.linalg.eigvals(keep * np.linalg.solve(np.array(inertia_matrix(arm, q)),
                                                               np.diag(damping))).real)
        assert largest * (1 - 1e-12) <= bound <= arm.n * largest * (1 + 1e-12) + 1e-300
    assert damping_stiffness(arm, [0.0] * arm.n, 0.9, [0.0] * arm.n) == 0.0     # no damping: M0 not formed


def test_stiff_substeps_keep_h_lambda_at_the_limit_and_the_given_count_otherwise():
    assert stiff_substeps(0.0, 1e-3, 1) == 1                    # no damping: the parameter as given
    assert stiff_substeps(500.0, 1e-3, 1) == 1                  # h lambda = 0.5: stable and accurate already
    assert stiff_substeps(1.5e4, 1e-3, 1) == 15                 # the xArm7's wrist: 1 ms / 15 -> h lambda = 1
    assert stiff_substeps(1.5e4, 1e-3, 40) == 40                # more asked for: kept
    assert 1e-3 / stiff_substeps(1.23e4, 1e-3, 1) * 1.23e4 <= DAMPING_STEP_LIMIT
    assert stiff_substeps(1e12, 1e-3, 1) == MAX_STIFF_SUBSTEPS


def test_a_divergence_names_the_damping_or_the_torque():
    assert "lower damping[i]" in divergence_cause(1e9, 1e-3, MAX_STIFF_SUBSTEPS)
    assert "substeps" in divergence_cause(0.0, 1e-3, 1) and "tau" in divergence_cause(0.0, 1e-3, 1)


def test_a_plant_with_damping_stiff_for_rk4_at_1_ms_follows_the_exact_decay(arm, tmp_path):
    """Joint 3 (a light link) with damping 1000 decays at ~1.9e4 1/s: plain RK4 at 1 ms (h lambda ~ 19,
    above 2.785) would blow up within a few steps. The plant takes enough sub-steps: its
    state after 20 ms agrees with a run at 0.1 ms steps (ten times finer) to 1e-6 (rad, rad/s; measured
    3e-8: RK4's error at h lambda = 1 decays with the fast mode itself, gravity's slow motion is
    integrated to far better), where an unstable RK4 would be off by orders of magnitude."""
    from armcosim.builder.robot_fmus import ensure_robot_built, robot_file_names
    ensure_robot_built(tmp_path, arm, "Stiff")
    plant = tmp_path / robot_file_names("Stiff")[0]
    damping = {"damping[1]": 0.0, "damping[2]": 0.0, "damping[3]": 1000.0, "dq0[3]": 1.0, "dq0[1]": 0.5}
    assert 1e-3 * damping_stiffness(arm, middle_of_limits(arm), 0.9, [0.0, 0.0, 1000.0]) > 2.785 * 5
    runs = []
    for h in (1e-3, 1e-4):
        with SingleFmu(plant, damping) as fmu:
            fmu.set_values({f"tau[{i}]": 0.0 for i in (1, 2, 3)})
            for k in range(round(0.02 / h)):
                fmu.step(k * h, h)
            runs.append(fmu.get("q[1]", "q[2]", "q[3]", "dq[1]", "dq[2]", "dq[3]"))
    coarse, fine = runs
    assert all(math.isfinite(x) for x in coarse)
    assert max(abs(a - b) for a, b in zip(coarse, fine)) < 1e-6
    assert abs(coarse[5]) < 0.5                      # joint 3's velocity decayed from 1 rad/s (not a frozen state)


def test_a_damping_too_stiff_even_for_the_most_sub_steps_is_named_by_both_twins(mixed):
    """damping[3] = 1e9 N.m.s/rad: h lambda ~ 2e3 per sub-step even at 10000 of them. Both plants refuse
    the step saying the damping is too stiff and what to change."""
    robot, prefix, python, native = mixed
    from armcosim.builder.robot_fmus import robot_file_names
    case = {"parameters": {"damping[3]": 1e9, "dq0[3]": 1.0}, "steps": 2}
    for folder in (python, native):
        report = probe(str(folder / robot_file_names(prefix)[0]), case)
        errors = [text for status, text in report["messages"] if status >= 2]      # discard or worse
        assert any("the state diverged" in e and "the joint damping is too stiff for the step" in e
                   and "lower damping[i]" in e for e in errors), errors


# ----- the controller's nominal damping and friction --------------------------------------------------------
def test_held_torque_gain_gives_a_damped_joint_the_velocity_change_asked_for():
    """Over a held interval, M ddq = M phi a - D (dq - dq_k) moves dq by phi a (1 - e^-x) / lambda
    (x = lambda h): phi makes that h a exactly, for mild and stiff damping; phi -> 1 without."""
    for inverse_inertia, damping in ((1.0, 1e-9), (20.0, 0.05), (800.0, 2.0), (5000.0, 10.0)):
        h = 1e-3
        (phi,) = held_torque_gains([[1.0 / inverse_inertia]], [damping], h)
        rate = damping * inverse_inertia
        change = phi * -math.expm1(-rate * h) / rate          # 1 - e^-x without cancellation
        assert change == pytest.approx(h, rel=1e-12)
    assert held_torque_gains([[2.0]], [0.0], 1e-3) == [1.0]


def test_nominal_without_damping_or_friction_is_the_rigid_model_to_the_bit(arm):
    """nominal_damping = nominal_friction = 0: the paper's M0, C0 dq + G0, products and solves exactly."""
    nominal = RobotNominal(arm, (0.0,) * arm.n, (0.0,) * arm.n)
    q, dq, dq_ref, b = [0.3, 0.1, -0.4], [0.5, -0.2, 0.7], [0.1, 0.2, 0.3], [1.0, -2.0, 0.5]
    inertia, bias = nominal.inertia_and_bias(q, dq, dq_ref, 1e-3)
    assert (inertia, bias) == inertia_and_bias(arm, q, dq)
    assert nominal.solve(inertia, b) == RobotNominal(arm).solve(inertia, b)
    assert nominal.multiply(inertia, b) == RobotNominal(arm).multiply(inertia, b)


@pytest.mark.parametrize("feedforward", [1, 0])
def test_nominal_damping_and_friction_enter_the_bias_at_the_chosen_velocity(arm, feedforward):
    damping, friction, eps = (0.5, 0.0, 2.0), (0.1, 0.3, 0.0), 0.01
    nominal = RobotNominal(arm, damping, friction, eps, feedforward)
    q, dq, dq_ref = [0.3, 0.1, -0.4], [0.5, -0.2, 0.007], [0.1, -0.004, 0.3]
    inertia, bias = nominal.inertia_and_bias(q, dq, dq_ref, 1e-3)
    _, rigid = inertia_and_bias(arm, q, dq)
    w = dq_ref if feedforward else dq
    for i in range(arm.n):
        assert bias[i] - rigid[i] == pytest.approx(damping[i] * w[i] + friction[i] * math.tanh(w[i] / eps), abs=1e-15)
    # the observer's model undoes the held-torque gain: M0^-1 (M0 (phi x)) / phi = x
    x = [1.0, -0.5, 2.0]
    assert nominal.solve(inertia, nominal.multiply(inertia, x)) == pytest.approx(x, rel=1e-12)
    plain = RobotNominal(arm, damping, friction, eps, feedforward, held_torque_gain=0).inertia_and_bias(q, dq, dq_ref, 1e-3)
    assert plain == (inertia.matrix, bias)                           # held_torque_gain = 0: M0 as it is
    assert inertia.hold[1] == 1.0 and inertia.hold[0] > 1.0 and inertia.hold[2] > 1.0


# ----- the plant: Coulomb friction that sticks ----------------------------------------------------------------
def _friction_plant(arm, friction):
    n = arm.n
    return NewtonEulerPlant(RobotPlant(arm, 0.0, ExternalDisturbance((0.0,) * n, (0.0,) * n, (0.0,) * n),
                                       (0.0,) * n, tuple(friction), (1e9,) * n))


def _held_run(plant, q0, dq0, tau, steps, step=1e-3):
    state, states = (*q0, *dq0), []
    held = plant.hold(tau)
    for k in range(steps):
        state = plant.integrate(held, k * step, state, step, 1, None)
        states.append(state)
    return states


def test_a_joint_pushed_below_its_friction_limit_sticks_and_above_it_slides(arm):
    """At rest under gravity compensated plus 0.6 N.m on joint 2 with 1 N.m of friction: the friction
    takes the 0.6 N.m and the arm stays (velocity 0 to rounding; a sign(dq) friction chatters there at
    |M^-1 F| h per step). With 1.6 N.m the joint slides: the friction gives the limit, 1 N.m, so the
    joint accelerates as under 0.6 N.m without friction (to the RK4 error of 0.05 s: 1e-6 relative)."""
    q0 = [0.3, -0.2, 0.4]
    gravity = inertia_and_bias(arm, q0, [0.0] * arm.n)[1]
    friction = _friction_plant(arm, [0.0, 1.0, 0.0])
    stuck = _held_run(friction, q0, [0.0] * arm.n, [gravity[0], gravity[1] + 0.6, gravity[2]], 200)
    assert max(abs(v) for s in stuck for v in s[arm.n:]) < 1e-12
    assert max(abs(a - b) for a, b in zip(stuck[-1][:arm.n], q0)) < 1e-12
    slides = _held_run(friction, q0, [0.0] * arm.n, [gravity[0], gravity[1] + 1.6, gravity[2]], 50)[-1]
    free = _held_run(_friction_plant(arm, [0.0] * arm.n), q0, [0.0] * arm.n,
                     [gravity[0], gravity[1] + 0.6, gravity[2]], 50)[-1]
    assert slides[arm.n + 1] > 0.0
    assert max(abs(a - b) for a, b in zip(slides, free)) < 1e-6 * max(abs(v) for v in free[arm.n:])


def test_friction_stops_a_sliding_joint_and_never_reverses_it(arm):
    """Joint 2 moving at 0.05 rad/s with gravity compensated: its 1 N.m of friction stops it (Coulomb:
    velocity to 0 and no further) instead of kicking it backwards when sign(dq) flips inside a step,
    as RK4 stages of sign(dq) did (the Z1 wrist's 0.76 rad/s kicks)."""
    q0 = [0.3, -0.2, 0.4]
    gravity = inertia_and_bias(arm, q0, [0.0] * arm.n)[1]
    states = _held_run(_friction_plant(arm, [0.0, 1.0, 0.0]), q0, [0.0, 0.05, 0.0], gravity, 300)
    velocities = [s[arm.n + 1] for s in states]
    assert min(velocities) > -1e-9 and velocities[-1] < 1e-9 and velocities[0] < 0.05


def test_stick_slip_friction_holds_coupled_joints_or_slides_at_the_limit():
    """Two coupled joints, both sticking: the friction forces solve M0^-1 f = -(v / T + a) together
    (what holds both at rest, 1e-12 relative after the fixed sweeps); pushed harder, each force stops
    at its limit; a joint without friction gets none."""
    response = [[0.5, -0.3, 0.1], None, [0.1, 0.2, 0.4]]            # columns 1 and 3 of an M0^-1
    velocity, sliding = [1e-4, 0.0, -2e-4], [0.3, 5.0, -0.2]
    force = stick_slip_friction([10.0, 0.0, 10.0], velocity, sliding, response)
    for i in (0, 2):
        achieved = response[0][i] * force[0] + response[2][i] * force[2]
        assert math.isclose(achieved, -(velocity[i] / STICKING_TIME + sliding[i]), rel_tol=1e-12)
    assert force[1] == 0.0
    sliding_hard = [300.0, 0.0, -0.2]
    force = stick_slip_friction([1.0, 0.0, 1.0], velocity, sliding_hard, response)
    assert force[0] == -1.0 and abs(force[2]) <= 1.0


# ----- clipping with anti-windup ----------------------------------------------------------------------------
def _law_run(arm, limit, samples=60):
    law = FoNftsmLaw(LawSettings(), RobotNominal(arm), (JointGains(),) * arm.n, limit)
    outputs, states = [], []
    for k in range(samples):
        t = k * 1e-3
        q, dq = [0.2 * math.sin(3 * t), 0.01, -0.1], [0.6 * math.cos(3 * t), 0.0, 0.05]
        outputs.append(law.step(1e-3, q, dq, [0.8, 0.05, 0.2], [0.0, 0.01, 0.0], [0.0, 0.0, 0.1]))
        states.append((law.k1_hat[0], law.k3_hat[0], law.switching_integral[0],
                       law.observer.state.disturbance_estimate[0], law.observer.state.switching_gain[0],
                       law.k1_hat[2], law.observer.state.disturbance_estimate[2]))
    return outputs, states


def test_a_clipped_joint_holds_its_limit_and_stops_adapting_and_estimating(arm):
    """Joint 1 asks far more than 0.5 N.m (a 0.6 rad error): its torque is +-0.5 exactly, and from its
    first clipped sample its k1_hat, k3_hat, switching integral, and (over the clipped intervals) d_hat
    and b3_hat stay; joint 3, not clipped, adapts and estimates on."""
    outputs, states = _law_run(arm, [0.5, 1e9, 1e9])
    assert all(abs(o.torque[0]) == 0.5 for o in outputs[1:])
    assert len({s[:5] for s in states[2:]}) == 1                  # joint 1: nothing integrates
    assert len({s[5:] for s in states[2:]}) > 1                   # joint 3: its adaptation and observer move
    unlimited, _ = _law_run(arm, None)
    assert max(abs(o.torque[0]) for o in unlimited) > 5.0        # the demand that was clipped


def test_a_limit_never_reached_changes_nothing_to_the_bit(arm):
    clipped, _ = _law_run(arm, [1e9] * arm.n)
    unlimited, _ = _law_run(arm, None)
    assert clipped == unlimited


# ----- what a run reports -------------------------------------------------------------------------------------
def test_every_joint_whose_demand_reached_its_limit_is_reported_clipped_or_not():
    metrics = [JointMetrics(i, 0.1, 0.01, 1.0, peak, 0.1, 0.5, 0.5) for i, peak in ((1, 20.0), (2, 50.0), (3, 58.9))]
    limits = [TorqueLimit(1, "plant.tau[1]", 50.0, 50.0), TorqueLimit(2, "plant.tau[2]", 50.0, 50.0),
              TorqueLimit(3, "plant.tau[3]", 50.0, None)]
    report = torque_limit_report(metrics, limits)
    assert [(r["exceeded"], r["clipped"]) for r in report] == [(False, False), (True, True), (True, False)]
    table = metrics_table(metrics, 10.0, 0.02, limits=limits)
    assert "effort (N.m)" in table.splitlines()[0]
    assert "! joint 2 (plant.tau[2])" in table and "clipped to it" in table
    assert "! joint 3 (plant.tau[3])" in table and "not clipped" in table and "! joint 1" not in table
    assert "effort" not in metrics_table(metrics, 10.0, 0.02)        # no limits (the paper): the table as before


# ----- the native twins at drawn damping, friction and limits ------------------------------------------------
@pytest.mark.parametrize("seed", range(3))
def test_native_twins_agree_at_drawn_damping_friction_and_limits(mixed, seed):
    """Every joint model parameter drawn: the plant's damping (joint 3 stiff enough for sub-steps at
    1 ms in one case), friction (up to 5 N.m in the third case: joints that stick and slide, the
    coupled stick-slip solve), model error; the controller's nominal damping and friction, their smoothing and
    velocity (reference or measured), and a torque limit that clips joint 1: the closed loop's every
    output equal."""
    robot, prefix, python, _ = mixed
    rng = random.Random(2900 + seed)
    # seed 0: joint 3 stiff, compensated at dq_ref; seed 1: mild damping compensated at the measured dq
    # (a stiff damping compensated at the measured dq is no working loop: docs/robots.md)
    stiff = rng.uniform(600.0, 1000.0) if seed == 0 else rng.uniform(0.0, 2.0)
    overrides = ["simulation.algorithm=jacobi", f"plant.damping[3]={stiff!r}",
                 "plant.model_error=" + repr(rng.uniform(0.0, 0.2)),
                 "controller.friction_smoothing=" + repr(rng.uniform(1e-4, 0.1)),
                 f"controller.feedforward_velocity={seed % 2}", f"controller.held_torque_gain={1 - seed % 2}",
                 "controller.clip_torque=1",
                 "controller.tau_max[1]=" + repr(rng.uniform(0.5, 2.0))]
    for i in (1, 2):
        overrides.append(f"plant.damping[{i}]=" + repr(rng.uniform(0.0, 2.0)))
    for i in (1, 2, 3):               # the controller's estimates within 20 % of the plant's (a loop that works)
        overrides += [f"plant.friction[{i}]=" + repr(rng.uniform(0.0, 0.5 if seed < 2 else 5.0)),
                      f"controller.nominal_friction[{i}]=" + repr(rng.uniform(0.0, 0.5))]
    overrides += [f"controller.nominal_damping[3]={stiff * rng.uniform(0.8, 1.2)!r}",
                  "controller.nominal_damping[1]=" + repr(rng.uniform(0.0, 2.0))]
    got = closed_loops_agree(robot, prefix, python, 0.3, *overrides)
    limit = float(next(o for o in overrides if o.startswith("controller.tau_max[1]=")).split("=")[1])
    assert np.max(np.abs(got.column("controller.tau[1]"))) == limit          # joint 1 was clipped


# ----- arms nobody here wrote, with the damping, friction and limits their URDFs state (slow) ------------------
def _native_run(tmp_path, file: str, joints, prefix: str, *overrides: str):
    robot = load_urdf(ROBOT_DATA / file, joints)
    python, _ = build(tmp_path, robot, prefix)
    result = Master(scenario(robot, prefix, python, True, 10.0, *overrides)).run()
    time = result.times
    rmse = [float(np.sqrt(np.mean(result.column(f"controller.e[{i}]")[time > 2.0] ** 2))) for i in range(1, robot.n + 1)]
    return robot, result, rmse


@pytest.mark.slow
def test_xarm7_with_its_damping_and_friction_runs_and_tracks(tmp_path):
    """The xArm7's URDF: damping 2 to 10 N.m.s/rad and friction 1 N.m on every joint, its wrist so light
    that RK4 at 1 ms was unstable (the run stopped at t = 0.002 s) and the rigid nominal model missed
    by 3.5 rad. Now 10 s at the defaults, joints 1, 2, 4-7 within 1e-3 rad RMSE after 2 s (measured
    3e-6 to 9.6e-4). Joint 3 misses by the default disturbance (M0(q0) times the paper's acceleration),
    not by its friction or damping: 2.3e-3 measured (3e-6 with the disturbance zeroed, 2.2e-3 with
    its friction zeroed), checked against 5e-3 (the 1e-3 target is not met there)."""
    _, result, rmse = _native_run(tmp_path, "xarm_description/urdf/xarm7.urdf", None, "Xarm7")
    assert result.rows == 10001
    assert max(rmse[:2] + rmse[3:]) < 1e-3 and rmse[2] < 5e-3, rmse


@pytest.mark.slow
def test_unitree_z1_with_its_damping_and_friction_runs_and_tracks(tmp_path):
    """The Z1's six arm joints: damping and friction 1-2 on each, its joint 6 a wrist where 1 N.m of
    friction is ~1300 rad/s2. 10 s without divergence, every joint within 1e-3 rad RMSE after 2 s
    (measured <= 3.7e-5). With the plant's friction as sign(dq) at the RK4 stages, joint 6 was kicked
    at every reversal (6.1e-3 rad): the stick-slip friction stops the joint at zero velocity instead."""
    joints = [f"joint{i}" for i in range(1, 7)]
    _, result, rmse = _native_run(tmp_path, "z1_description/urdf/z1.urdf", joints, "Z1")
    assert result.rows == 10001
    assert max(rmse) < 1e-3, rmse


@pytest.mark.slow
def test_unitree_z1_with_its_gripper_tracks(tmp_path):
    """The Z1 with its gripper joint (seven joints, the gripper's friction on a light jaw): every joint
    within 1e-3 rad RMSE after 2 s (measured <= 2.9e-4, on the gripper)."""
    joints = [f"joint{i}" for i in range(1, 7)] + ["jointGripper"]
    _, result, rmse = _native_run(tmp_path, "z1_description/urdf/z1.urdf", joints, "Z1Gripper")
    assert result.rows == 10001
    assert max(rmse) < 1e-3, rmse


@pytest.mark.slow
def test_baxter_left_arm_clipped_stays_within_its_limits_and_nothing_winds_up(tmp_path):
    """Baxter's motion about the middle of its ranges asks 58.9 N.m of its 50 N.m joint 2 (gravity; the
    default start pose avoids it, robot_model.parameters.start_pose, so it is set here). Clipped in the controller
    (the default), every torque stays within the effort limits, and the clipped joint's integrals stop:
    its k1_hat and k3_hat stay within 5 % of their start (8; measured 8.36; with the plant's limit and
    no anti-windup they reached 1.4e4). The joint that cannot get its torque sags while clipped and
    the others adapt to that (k_hat up to 79, |d_hat| up to 160 rad/s2 measured): bounded well below
    100 and 1000, against 1.4e4 and 4e7 before. Tracking there needs a feasible reference."""
    joints = ["left_s0", "left_s1", "left_e0", "left_e1", "left_w0", "left_w1", "left_w2"]
    middle = middle_of_limits(load_urdf(ROBOT_DATA / "baxter_description/urdf/baxter.urdf", joints))
    in_the_middle = [f"{name}[{i}]={x!r}" for i, x in enumerate(middle, start=1)
                     for name in ("plant.q0", "trajectory.offset")]
    robot, result, _ = _native_run(tmp_path, "baxter_description/urdf/baxter.urdf", joints, "BaxterLeft",
                                   *in_the_middle)
    assert result.rows == 10001
    for i in range(1, robot.n + 1):
        assert np.max(np.abs(result.column(f"controller.tau[{i}]"))) <= robot.effort[i - 1]
        for gain in ("k1_hat", "k3_hat"):
            assert np.max(result.column(f"controller.{gain}[{i}]")) < (8.0 * 1.05 if i == 2 else 100.0)
        assert np.max(np.abs(result.column(f"controller.d_hat[{i}]"))) < 1000.0
    assert np.max(np.abs(result.column("controller.tau[2]"))) == robot.effort[1]       # joint 2 was clipped
