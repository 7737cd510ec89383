"""The C twin of robot_model/dynamics.py (native/models/robot/robot_dynamics.c) against the Python, bit for bit.

robot_dynamics.c is compiled here as a shared library with the native FMUs' flags (C99, -Wall
-Wextra -Werror -Wpedantic, -ffp-contract=off) and called through ctypes at random states of every
shipped robot and of a made-up chain with prismatic joints and tilted joint origins (which the
shipped arms lack). Every comparison is of the doubles' bits: the C performs the Python's
floating-point operations in the same order, so any difference is a defect, however small.
"""
from __future__ import annotations

import dataclasses
import math
import random
import struct

import pytest

from armcosim.builder.native import NativeBuildError, require_tools
from armcosim.builder.robot_native import RobotDynamicsLibrary, compile_robot_dynamics
from armcosim.robot_model import dynamics
from armcosim.robot_model.description import RobotDescription
from armcosim.robot_model.urdf_reader import load_urdf
from armcosim.robots import SHIPPED, shipped_robot

STATES = 25


def bits(values) -> list[bytes]:
    """The bytes of every double (nested lists flattened): == on these is bit identity, -0.0 and NaN included."""
    if isinstance(values, (int, float)):
        return [struct.pack("<d", values)]
    return [b for v in values for b in bits(v)]


def shipped_robots() -> list[RobotDescription]:
    return [load_urdf(shipped_robot(name)) for name in SHIPPED]


def rotation(roll: float, pitch: float, yaw: float) -> tuple[float, ...]:
    """Rz(yaw) Ry(pitch) Rx(roll), row-major (any proper rotation does here)."""
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch),
                              math.cos(yaw), math.sin(yaw))
    return (cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,
            sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,
            -sp, cp * sr, cp * cr)


def made_up_chain(rng: random.Random, n: int = 5) -> RobotDescription:
    """A chain with every joint type, tilted origins and full inertia tensors (positive definite)."""
    template = shipped_robots()[0]
    axes, inertias = [], []
    for _ in range(n):
        a = [rng.gauss(0.0, 1.0) for _ in range(3)]
        norm = math.sqrt(sum(x * x for x in a))
        axes.append(tuple(x / norm for x in a))
        d = [rng.uniform(0.02, 0.2) for _ in range(3)]
        off = [rng.uniform(-0.005, 0.005) for _ in range(3)]
        inertias.append((d[0], off[0], off[1], d[1], off[2], d[2]))
    return dataclasses.replace(
        template, name="made_up", joint_names=tuple(f"j{i}" for i in range(n)),
        joint_types=tuple("prismatic" if i % 2 else "revolute" for i in range(n)),
        origin_rotation=tuple(rotation(*(rng.uniform(-3.0, 3.0) for _ in range(3))) for _ in range(n)),
        origin_translation=tuple(tuple(rng.uniform(-0.4, 0.4) for _ in range(3)) for _ in range(n)),
        axis=tuple(axes), mass=tuple(rng.uniform(0.5, 4.0) for _ in range(n)),
        com=tuple(tuple(rng.uniform(-0.1, 0.1) for _ in range(3)) for _ in range(n)), inertia=tuple(inertias),
        lower=(-math.inf,) * n, upper=(math.inf,) * n, effort=(math.inf,) * n, velocity=(math.inf,) * n,
        damping=(0.0,) * n, friction=(0.0,) * n, gravity=9.81)


@pytest.fixture(scope="module")
def library(tmp_path_factory):
    try:
        require_tools()
    except NativeBuildError as missing:
        pytest.skip(str(missing))
    return compile_robot_dynamics(tmp_path_factory.mktemp("robot_dynamics") / "robot_dynamics.so")


def robots_under_test() -> list[RobotDescription]:
    # the last with rotor inertia (armature) on some joints: M's diagonal, tau and the energy take it
    return [*shipped_robots(), made_up_chain(random.Random(23)),
            dataclasses.replace(made_up_chain(random.Random(29)), name="made_up_armature",
                                armature=(0.1, 0.0, 0.3, 0.05, 0.2))]


@pytest.mark.parametrize("robot", robots_under_test(), ids=lambda r: r.name)
def test_every_function_is_bit_identical_at_random_states(library, robot):
    c = RobotDynamicsLibrary(library, robot)
    rng = random.Random(robot.name)
    for _ in range(STATES):
        q = [rng.uniform(-math.pi, math.pi) for _ in range(robot.n)]
        dq = [rng.uniform(-3.0, 3.0) for _ in range(robot.n)]
        ddq = [rng.uniform(-10.0, 10.0) for _ in range(robot.n)]
        tau = [rng.uniform(-50.0, 50.0) for _ in range(robot.n)]
        assert bits(c.inverse_dynamics(q, dq, ddq)) == bits(dynamics.inverse_dynamics(robot, q, dq, ddq))
        assert bits(c.bias_forces(q, dq)) == bits(dynamics.bias_forces(robot, q, dq))
        assert bits(c.gravity_forces(q)) == bits(dynamics.gravity_forces(robot, q))
        matrix = dynamics.inertia_matrix(robot, q)
        assert bits(c.inertia_matrix(q)) == bits(matrix)
        assert bits(c.cholesky_solve(matrix, tau)) == bits(dynamics.cholesky_solve(matrix, tau))
        assert bits(c.forward_dynamics(q, dq, tau)) == bits(dynamics.forward_dynamics(robot, q, dq, tau))
        assert bits(c.kinetic_energy(q, dq)) == bits(dynamics.kinetic_energy(robot, q, dq))
        assert bits(c.potential_energy(q)) == bits(dynamics.potential_energy(robot, q))


def test_the_comparison_sees_a_last_bit_difference(library):
    """The test above can fail: one ulp more on one link's mass changes some output's bits."""
    robot = shipped_robots()[0]
    heavier = dataclasses.replace(robot, mass=(math.nextafter(robot.mass[0], math.inf), *robot.mass[1:]))
    q, dq = [0.3] * robot.n, [0.7] * robot.n
    assert bits(RobotDynamicsLibrary(library, heavier).bias_forces(q, dq)) != bits(dynamics.bias_forces(robot, q, dq))
