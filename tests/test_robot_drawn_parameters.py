"""The robot FMUs at drawn values of every parameter, not only the description's defaults.

Every body parameter (mass[i], com_x[i] .. com_z[i], ixx[i] .. izz[i]), gravity g, the plant's
damping[i] and friction[i] are drawn at random, all at once and each its own value, so that a
parameter read into the wrong entry (com_y into com_z), or not read at all (g), changes the numbers:

- the plant's ddq against Pinocchio's articulated-body algorithm on the same URDF, each body's
  pinocchio.Inertia built from the drawn mass, centre and tensor (Pinocchio's own meaning of the
  entries: a library written elsewhere);
- the controller's first torque, at zero tracking error and zero velocity (every error term of the
  law is zero, the observer's estimate starts at 0), is the nominal model's M0(q) ddq_ref + G0(q):
  against Pinocchio's RNEA with the drawn bodies and gravity;
- the native twins, plant and controller, against the Python FMUs at the same drawn values, to the bit.
"""
from __future__ import annotations

import math
import random

import numpy as np
import pinocchio
import pytest

from helpers import SingleFmu
from pinocchio_reference import configuration, pinocchio_model
from robot_urdfs import MIXED_ARM

from armcosim.builder.robot_fmus import ensure_robot_built
from armcosim.builder.robot_native import robot_native_built
from armcosim.robot_model.rotations import is_positive_definite, rpy_rotation
from armcosim.robot_model.urdf_reader import load_urdf
from armcosim.robot_model.parameters import COM_NAMES, INERTIA_NAMES

PREFIX = "Drawn"


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    robot = load_urdf(MIXED_ARM)
    folder = tmp_path_factory.mktemp("drawn")
    python = [path for path, _ in ensure_robot_built(folder, robot, PREFIX)]
    native = [path for path, _ in robot_native_built(robot, python, folder / "native")]
    return robot, python, native


def drawn_bodies(robot, rng: random.Random) -> dict[str, float]:
    """g and every body parameter drawn: mass 0.5 to 1.5 times the description's, centres moved by up
    to 5 cm, tensors R diag(a, b, c) R^T with a random rotation and moments 0.5 to 1.5 times the
    description's mean moment (positive definite, every entry its own value)."""
    values = {"g": rng.uniform(4.0, 14.0)}
    for i in range(robot.n):
        values[f"mass[{i + 1}]"] = robot.mass[i] * rng.uniform(0.5, 1.5)
        for k, name in enumerate(COM_NAMES):
            values[f"{name}[{i + 1}]"] = robot.com[i][k] + rng.uniform(-0.05, 0.05)
        mean = (robot.inertia[i][0] + robot.inertia[i][3] + robot.inertia[i][5]) / 3.0
        rotation = np.array(rpy_rotation(*(rng.uniform(-math.pi, math.pi) for _ in range(3)))).reshape(3, 3)
        tensor = rotation @ np.diag([mean * rng.uniform(0.5, 1.5) for _ in range(3)]) @ rotation.T
        entries = (tensor[0, 0], tensor[0, 1], tensor[0, 2], tensor[1, 1], tensor[1, 2], tensor[2, 2])
        assert is_positive_definite(entries)
        values.update({f"{name}[{i + 1}]": float(x) for name, x in zip(INERTIA_NAMES, entries)})
    return values


def drawn_model(robot, values: dict[str, float]) -> pinocchio.Model:
    """Pinocchio's model of the description with the drawn bodies and gravity."""
    model = pinocchio_model(MIXED_ARM, robot)
    model.gravity.linear[:] = [0.0, 0.0, -values["g"]]
    for i in range(robot.n):
        ixx, ixy, ixz, iyy, iyz, izz = (values[f"{name}[{i + 1}]"] for name in INERTIA_NAMES)
        tensor = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        centre = np.array([values[f"{name}[{i + 1}]"] for name in COM_NAMES])
        model.inertias[i + 1] = pinocchio.Inertia(values[f"mass[{i + 1}]"], centre, tensor)
    return model


def drawn_state(robot, rng: random.Random) -> tuple[list[float], list[float], list[float]]:
    n = robot.n
    return ([rng.uniform(max(-1.0, robot.lower[i]), min(1.0, robot.upper[i])) for i in range(n)],
            [rng.uniform(-min(1.0, robot.velocity[i]), min(1.0, robot.velocity[i])) for i in range(n)],
            [rng.uniform(-10.0, 10.0) for _ in range(n)])


def vector(name: str, values, n: int) -> dict[str, float]:
    return {f"{name}[{i}]": float(x) for i, x in zip(range(1, n + 1), values)}


def test_plant_at_drawn_bodies_gravity_damping_and_friction_is_pinocchios_arm(fmus):
    # Agreement to rounding, as the plant against Pinocchio at the defaults (test_robot_fmus.py):
    # 1e-11 relative to the largest |ddq| leaves room for M's conditioning with drawn tensors; a
    # parameter read into another entry, or gravity ignored, moves ddq by 1e-3 relative or more.
    robot, python, _ = fmus
    rng = random.Random(2029)
    n = robot.n
    for case in range(4):
        values = drawn_bodies(robot, rng)
        damping = [rng.uniform(0.0, 2.0) for _ in range(n)]
        friction = [rng.uniform(0.0, 1.0) for _ in range(n)]
        q, dq, tau = drawn_state(robot, rng)
        parameters = {**values, "model_error": 0.0, **vector("damping", damping, n),
                      **vector("friction", friction, n), **vector("q0", q, n), **vector("dq0", dq, n),
                      **vector("disturbance_offset", [0.0] * n, n), **vector("disturbance_amplitude", [0.0] * n, n)}
        with SingleFmu(python[0], parameters) as plant:
            plant.set_values(vector("tau", tau, n))
            ddq = np.array(plant.get(*[f"ddq[{i}]" for i in range(1, n + 1)]))
        model = drawn_model(robot, values)
        force = [t - c * v - f * math.copysign(1.0, v) for t, v, c, f in zip(tau, dq, damping, friction)]
        theirs = pinocchio.aba(model, model.createData(), configuration(model, q), np.array(dq), np.array(force))
        relative = np.max(np.abs(ddq - theirs)) / np.max(np.abs(theirs))
        assert relative <= 1e-11, f"case {case}: plant ddq against Pinocchio's ABA, relative {relative:.1e}"


def test_controller_nominal_model_at_drawn_bodies_and_gravity_is_pinocchios(fmus):
    # At q = q_ref, dq = dq_ref = 0 every error term of eq. 29 is zero and d_hat(0) = 0, so the first
    # torque is M0(q) ddq_ref + G0(q) (controller_fmu/control_law.py): Pinocchio's RNEA with the drawn
    # bodies and g, to rounding (1e-11 relative to the largest |tau|). The nominal damping and friction
    # are set to 0 (the paper's model: M0, C0, G0 alone; a damped joint's held-torque gain would scale
    # its acceleration), the torque is not clipped.
    robot, python, _ = fmus
    rng = random.Random(31)
    n = robot.n
    for case in range(4):
        values = drawn_bodies(robot, rng)
        q, _, _ = drawn_state(robot, rng)
        ddq_ref = [rng.uniform(-1.0, 1.0) for _ in range(n)]
        rigid = {**values, **vector("nominal_damping", [0.0] * n, n), **vector("nominal_friction", [0.0] * n, n),
                 "clip_torque": 0}
        with SingleFmu(python[1], rigid) as controller:
            controller.set_values({**vector("q", q, n), **vector("q_ref", q, n), **vector("dq", [0.0] * n, n),
                                   **vector("dq_ref", [0.0] * n, n), **vector("ddq_ref", ddq_ref, n)})
            controller.step(0.0, 0.001)
            tau = np.array(controller.get(*[f"tau[{i}]" for i in range(1, n + 1)]))
        model = drawn_model(robot, values)
        theirs = pinocchio.rnea(model, model.createData(), configuration(model, q), np.zeros(n), np.array(ddq_ref))
        relative = np.max(np.abs(tau - theirs)) / np.max(np.abs(theirs))
        assert relative <= 1e-11, f"case {case}: controller tau against Pinocchio's RNEA, relative {relative:.1e}"


def test_native_twins_equal_the_python_fmus_at_drawn_values_of_every_parameter(fmus):
    # The same drawn g, bodies, damping, friction, model error and disturbance into both plants and
    # both controllers: every output of three steps equal to the bit (a native FMU that read com_y[i]
    # into com_z[i], or ignored g, would differ in the first digits).
    robot, python, native = fmus
    rng = random.Random(7)
    n = robot.n
    for case in range(3):
        values = drawn_bodies(robot, rng)
        q, dq, _ = drawn_state(robot, rng)
        plant_values = {**values, "model_error": rng.uniform(0.0, 0.3),
                        **vector("damping", [rng.uniform(0.0, 2.0) for _ in range(n)], n),
                        **vector("friction", [rng.uniform(0.0, 1.0) for _ in range(n)], n),
                        **vector("disturbance_offset", [rng.uniform(-1.0, 1.0) for _ in range(n)], n),
                        **vector("disturbance_amplitude", [rng.uniform(0.0, 1.0) for _ in range(n)], n),
                        **vector("disturbance_frequency", [rng.uniform(0.5, 2.0) for _ in range(n)], n),
                        **vector("q0", q, n), **vector("dq0", dq, n)}
        inputs = [{**vector("q", drawn_state(robot, rng)[0], n), **vector("dq", drawn_state(robot, rng)[1], n),
                   **vector("q_ref", drawn_state(robot, rng)[0], n), **vector("dq_ref", [0.1] * n, n),
                   **vector("ddq_ref", [rng.uniform(-1.0, 1.0) for _ in range(n)], n)} for _ in range(3)]
        torques = [vector("tau", drawn_state(robot, rng)[2], n) for _ in range(3)]
        plant_outputs = [f"{base}[{i}]" for base in ("q", "dq", "ddq", "d") for i in range(1, n + 1)]
        controller_outputs = [f"{base}[{i}]" for base in ("tau", "s", "d_hat") for i in range(1, n + 1)]
        seen = []
        for plant_fmu, controller_fmu in ((python[0], python[1]), (native[0], native[1])):
            got = []
            with SingleFmu(plant_fmu, plant_values) as plant, SingleFmu(controller_fmu, values) as controller:
                for k in range(3):
                    plant.set_values(torques[k])
                    got.append(plant.get(*plant_outputs))
                    plant.step(0.001 * k, 0.001)
                    controller.set_values(inputs[k])
                    controller.step(0.001 * k, 0.001)
                    got.append(controller.get(*controller_outputs))
            seen.append(got)
        assert seen[1] == seen[0], f"case {case}: the native twins differ from the Python FMUs"
        assert all(math.isfinite(x) and x != 0.0 for x in seen[0][0][2 * n:])     # real accelerations


def test_a_prismatic_joint_is_declared_in_m_and_n_and_every_element_names_its_joint(fmus):
    # The mixed arm's j2 is prismatic: its position m, velocity m/s, force N, damping N.s/m, in the
    # plant and the controller (the Python FMUs; the native ones copy their descriptions); j1 and j3
    # revolute. Every per-joint element's description says "(joint i, NAME)".
    from fmpy import read_model_description

    robot, python, native = fmus
    expected = {"revolute": {"q": "rad", "dq": "rad/s", "ddq": "rad/s2", "tau": "N.m", "d": "rad/s2",
                             "damping": "N.m.s/rad", "friction": "N.m", "effort": "N.m", "q0": "rad",
                             "disturbance_offset": "N.m", "d_hat": "rad/s2", "e": "rad", "q_ref": "rad",
                             "dq_ref": "rad/s", "ddq_ref": "rad/s2", "d_hat0": "rad/s2", "amplitude": "rad",
                             "offset": "rad", "com_x": "m", "ixx": "kg.m2"},
                "prismatic": {"q": "m", "dq": "m/s", "ddq": "m/s2", "tau": "N", "d": "m/s2", "damping": "N.s/m",
                              "friction": "N", "effort": "N", "q0": "m", "disturbance_offset": "N", "d_hat": "m/s2",
                              "e": "m", "q_ref": "m", "dq_ref": "m/s", "ddq_ref": "m/s2", "d_hat0": "m/s2",
                              "amplitude": "m", "offset": "m", "com_x": "m", "ixx": "kg.m2"}}
    seen = set()
    for fmu in (*python, *native):
        for variable in read_model_description(str(fmu)).modelVariables:
            base, _, index = variable.name.partition("[")
            if not index:
                continue
            i = int(index.rstrip("]"))
            assert f"(joint {i}, {robot.joint_names[i - 1]})" in variable.description, variable.name
            unit = expected[robot.joint_types[i - 1]].get(base)
            if unit is not None:
                assert variable.unit == unit, (fmu.name, variable.name, variable.unit)
                seen.add(base)
    assert seen == set(expected["revolute"])
