"""The general dynamics of robot_model against checks nobody here wrote.

1. Pinocchio (a rigid-body library written elsewhere, reading the same URDF files with its own
   parser) at random states for every shipped robot and a mixed test arm: M, C dq + G, G, the
   inverse dynamics and the forward dynamics.
2. The paper's arm as a URDF, through the general path, against the closed form (robot_model.closed_form).
3. The energy balance: over one simulated second of RK4, the change of kinetic plus potential
   energy equals the work of the torques (zero unforced, tau0 . (q(T) - q(0)) for a constant tau0).
"""
from __future__ import annotations

import math
import random
from dataclasses import replace

import numpy as np
import pinocchio
import pytest
from pinocchio_reference import configuration, full_mass_matrix, pinocchio_model
from robot_urdfs import MIXED_ARM, panda_with_hand, random_chain_urdf

from armcosim.robot_model import closed_form
from armcosim.robot_model import dynamics
from armcosim.robot_model.description import RobotDescription
from armcosim.robot_model.urdf_reader import load_urdf
from armcosim.robots import SHIPPED, shipped_robot

ROBOTS = [*SHIPPED, "mixed"]


def _urdf_text(name: str) -> str:
    return MIXED_ARM if name == "mixed" else shipped_robot(name).read_text()


def _random_state(robot: RobotDescription, rng: np.random.Generator) -> tuple[np.ndarray, ...]:
    """A configuration inside the joint limits (within +-pi where there are none), speeds, accelerations."""
    lower = np.maximum(robot.lower, -math.pi)
    upper = np.minimum(robot.upper, math.pi)
    return (rng.uniform(lower, upper), rng.uniform(-2.0, 2.0, robot.n), rng.uniform(-5.0, 5.0, robot.n))


def _relative(ours, reference) -> float:
    reference = np.asarray(reference)
    return float(np.max(np.abs(np.asarray(ours) - reference)) / np.max(np.abs(reference)))


@pytest.mark.parametrize("name", ROBOTS)
def test_dynamics_match_pinocchio_at_random_states(name):
    robot = load_urdf(_urdf_text(name))
    model = pinocchio_model(_urdf_text(name), robot)
    data = model.createData()
    rng = np.random.default_rng(23)
    for _ in range(25):
        q, dq, ddq = _random_state(robot, rng)
        qp = configuration(model, q)
        args = (list(q), list(dq))
        mass_matrix = full_mass_matrix(model, data, qp)
        bias = pinocchio.nonLinearEffects(model, data, qp, dq)
        gravity = pinocchio.computeGeneralizedGravity(model, data, qp)
        tau = pinocchio.rnea(model, data, qp, dq, ddq)
        # Both are double precision with other operation orders: they agree to a few hundred ulp of
        # the largest entry (measured up to 1e-13); 1e-11 leaves room and still fails any real error.
        assert _relative(dynamics.inertia_matrix(robot, q), mass_matrix) < 1e-11
        assert _relative(dynamics.bias_forces(robot, *args), bias) < 1e-11
        assert _relative(dynamics.gravity_forces(robot, list(q)), gravity) < 1e-11
        assert _relative(dynamics.inverse_dynamics(robot, *args, list(ddq)), tau) < 1e-11
        # The forward dynamics: the Cholesky solve against Pinocchio's ABA for the same torque; the
        # solve magnifies rounding by M's condition number (up to ~1e4 for the Panda): 1e-9.
        assert _relative(dynamics.forward_dynamics(robot, *args, list(tau)),
                         pinocchio.aba(model, data, qp, dq, tau)) < 1e-9
        pinocchio.computeKineticEnergy(model, data, qp, dq)
        pinocchio.computePotentialEnergy(model, data, qp)
        scale = abs(data.kinetic_energy) + abs(data.potential_energy)
        assert abs(dynamics.kinetic_energy(robot, *args) - data.kinetic_energy) < 1e-12 * scale
        assert abs(dynamics.potential_energy(robot, list(q)) - data.potential_energy) < 1e-12 * scale


def test_paper_arm_through_the_general_path_equals_the_closed_form():
    robot = load_urdf(shipped_robot("two_link_paper"))
    arm = closed_form.ArmParameters()
    assert robot.gravity == arm.g
    weightless = replace(robot, gravity=0.0)
    rng = random.Random(6)
    for _ in range(200):
        q = [rng.uniform(-math.pi, math.pi) for _ in range(2)]
        dq = [rng.uniform(-5.0, 5.0) for _ in range(2)]
        m11, m12, m22 = closed_form.inertia_matrix(arm, q[1])
        c11, c12, c21, c22 = closed_form.coriolis_matrix(arm, q[1], dq[0], dq[1])
        coriolis = (c11 * dq[0] + c12 * dq[1], c21 * dq[0] + c22 * dq[1])
        gravity = closed_form.gravity_vector(arm, q[0], q[1])
        # Within 1e-12 relative (the two differ in rounding only). C dq is the
        # bias of the same arm without gravity.
        assert _relative(dynamics.inertia_matrix(robot, q), [[m11, m12], [m12, m22]]) < 1e-12
        assert _relative(dynamics.bias_forces(weightless, q, dq), coriolis) < 1e-12
        assert _relative(dynamics.gravity_forces(robot, q), gravity) < 1e-12


def _rk4_energy_change(robot: RobotDescription, tau: list[float], q0: list[float], dq0: list[float],
                       step: float, duration: float = 1.0) -> tuple[float, float, list[float], float]:
    """(E(T) - E(0), the torques' work tau . (q(T) - q(0)), q(T), the largest kinetic energy)."""
    n = robot.n

    def rate(q, dq):
        return dq, dynamics.forward_dynamics(robot, q, dq, tau)

    def energy(q, dq):
        return dynamics.kinetic_energy(robot, q, dq) + dynamics.potential_energy(robot, q)

    q, dq = list(q0), list(dq0)
    start = energy(q, dq)
    peak = dynamics.kinetic_energy(robot, q, dq)
    for _ in range(round(duration / step)):
        k1q, k1v = rate(q, dq)
        k2q, k2v = rate([q[i] + 0.5 * step * k1q[i] for i in range(n)], [dq[i] + 0.5 * step * k1v[i] for i in range(n)])
        k3q, k3v = rate([q[i] + 0.5 * step * k2q[i] for i in range(n)], [dq[i] + 0.5 * step * k2v[i] for i in range(n)])
        k4q, k4v = rate([q[i] + step * k3q[i] for i in range(n)], [dq[i] + step * k3v[i] for i in range(n)])
        q = [q[i] + step / 6.0 * (k1q[i] + 2.0 * k2q[i] + 2.0 * k3q[i] + k4q[i]) for i in range(n)]
        dq = [dq[i] + step / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]) for i in range(n)]
        peak = max(peak, dynamics.kinetic_energy(robot, q, dq))
    work = sum(tau[i] * (q[i] - q0[i]) for i in range(n))
    return energy(q, dq) - start, work, q, peak


@pytest.mark.parametrize("name", SHIPPED)          # the mixed arm is checked against Pinocchio above
@pytest.mark.parametrize("forced", [False, True], ids=["unforced", "constant-torque"])
def test_energy_balance_over_one_second(name, forced):
    """The undamped arm set moving at a random pose (with a constant torque: the work is tau0 . dq)."""
    robot = load_urdf(_urdf_text(name))
    rng = np.random.default_rng(7)
    q0, _, _ = _random_state(robot, rng)
    dq0 = list(rng.uniform(-1.0, 1.0, robot.n))
    holding = dynamics.gravity_forces(robot, list(q0))
    tau = [0.5 * holding[i] if forced else 0.0 for i in range(robot.n)]     # half the start pose's G
    change, work, q_end, peak = _rk4_energy_change(robot, tau, list(q0), dq0, step=1e-3)
    # RK4's global error is O(h^4): at h = 1 ms the balance was measured to hold within 2e-8 of the
    # peak kinetic energy (the Panda; 1e-11 for the paper's arm), and halving h cut it 16-fold, so
    # what remains is the integrator's. 1e-7 of the peak: a wrong term of M, C or G (a sign, a
    # missed parallel-axis shift) breaks the balance by 1e-3 or more.
    assert peak > 1.0e-3, "the arm must move for the balance to mean something"
    assert abs(change - work) < 1e-7 * peak, (change, work, peak)
    if forced:
        assert abs(work) > 0.1 * peak, "the torque must do work"


def test_a_published_style_arm_with_a_hand_matches_pinocchio_with_the_fingers_locked():
    """Locked branches, a mimic finger, a zero <inertial> frame and a point mass, against Pinocchio's
    own reduction (buildReducedModel with the fingers at 0)."""
    text = panda_with_hand(shipped_robot("panda").read_text())
    arm = [f"panda_joint{i}" for i in range(1, 8)]
    robot = load_urdf(text, joints=arm)
    model = pinocchio_model(text, robot)                  # the fingers locked at 0 by Pinocchio itself
    data = model.createData()
    assert robot.mass[6] == pytest.approx(0.735522 + 0.73 + 0.015 + 0.015 + 0.05)
    rng = np.random.default_rng(5)
    for _ in range(10):
        q, dq, ddq = _random_state(robot, rng)
        assert _relative(dynamics.inverse_dynamics(robot, list(q), list(dq), list(ddq)),
                         pinocchio.rnea(model, data, q, dq, ddq)) < 1e-11          # as above
        assert _relative(dynamics.inertia_matrix(robot, list(q)), full_mass_matrix(model, data, q)) < 1e-11


def test_random_chains_with_locked_joints_match_pinocchio():
    """40 random chains (1 to 7 movable joints of every kind, skewed axes, turned inertia frames,
    fixed links), each with a random subset of its joints actuated and the rest locked at 0."""
    rng = np.random.default_rng(2023)
    for _ in range(40):
        count = int(rng.integers(1, 8))
        text = random_chain_urdf(rng, count)
        names = [f"j{i}" for i in range(1, count + 1)]
        chosen = sorted(rng.choice(names, size=int(rng.integers(1, count + 1)), replace=False),
                        key=names.index)
        robot = load_urdf(text, joints=chosen)
        model = pinocchio_model(text, robot)
        data = model.createData()
        q, dq, ddq = _random_state(robot, rng)
        qp = configuration(model, q)
        assert _relative(dynamics.inertia_matrix(robot, list(q)), full_mass_matrix(model, data, qp)) < 1e-11, text
        tau = pinocchio.rnea(model, data, qp, dq, ddq)
        assert _relative(dynamics.inverse_dynamics(robot, list(q), list(dq), list(ddq)), tau) < 1e-11, text
        assert _relative(dynamics.forward_dynamics(robot, list(q), list(dq), list(tau)), ddq) < 1e-9, text


def test_inertia_and_bias_is_the_two_functions_in_one_pass():
    robot = load_urdf(MIXED_ARM)
    q, dq = [0.4, 0.1, -1.3], [1.0, -0.5, 2.0]
    assert dynamics.inertia_and_bias(robot, q, dq) == (dynamics.inertia_matrix(robot, q),
                                                       dynamics.bias_forces(robot, q, dq))
