"""Robots from MJCF (robot_model.mjcf_reader) and xacro (robot_model.xacro_reader), and the rotor
inertia (armature) in the Newton-Euler model, against MuJoCo and Pinocchio, which read the same
files with their own parsers (docs/robot-model.md).

Tolerances: two rigid-body codes computing the same equations in another order of operations
agree to a few hundred ulps of the largest term, so 1e-12 relative.
"""
from __future__ import annotations

import csv
import math
import random
from dataclasses import replace
from pathlib import Path

import mujoco
import numpy as np
import pinocchio
import pytest

from armcosim.cli.main import main
from armcosim.robot_model.description import RobotDescriptionError
from armcosim.robot_model.urdf_reader import load_urdf
from armcosim.robot_model.dynamics import forward_dynamics, inertia_matrix, inverse_dynamics
from armcosim.robot_model.mjcf_reader import load_mjcf
from armcosim.robot_model.mujoco_model import robot_mjcf
from armcosim.robot_model.xacro_reader import expand_xacro
from armcosim.robots import shipped_robot

from pinocchio_reference import configuration, pinocchio_model

RELATIVE = 1e-12

#: An MJCF arm in the style of MuJoCo Menagerie's: defaults classes, inertias from capsule geoms,
#: armature and damping on the joints, motors with force ranges, a hand with a finger (a slide joint
#: left out of the arm) and a free-floating object beside it (not part of the chain).
MENAGERIE_STYLE = """<mujoco model="capsule_arm">
  <compiler angle="radian" autolimits="true"/>
  <option gravity="0 0 -9.81"/>
  <default>
    <default class="arm">
      <joint damping="0.4" armature="0.05" frictionloss="0.2"/>
      <geom type="capsule" density="1200"/>
    </default>
  </default>
  <worldbody>
    <body name="base" pos="0 0 0.1">
      <body name="link1" childclass="arm">
        <joint name="j1" axis="0 0 1" range="-2.9 2.9"/>
        <geom fromto="0 0 0 0 0 0.3" size="0.05"/>
        <body name="link2" pos="0 0 0.3" quat="0.7071067811865476 0.7071067811865476 0 0">
          <joint name="j2" axis="0 0 1" range="-1.8 1.8" armature="0.08"/>
          <geom fromto="0 0 0 0.35 0 0" size="0.04"/>
          <body name="link3" pos="0.35 0 0">
            <joint name="j3" axis="0 0 1" range="-2.5 2.5"/>
            <geom fromto="0 0 0 0.3 0 0" size="0.03"/>
            <body name="hand" pos="0.3 0 0" euler="0.3 0.2 0.1">
              <inertial pos="0.02 0 0" mass="0.6" diaginertia="0.001 0.0012 0.0008"/>
              <body name="finger" pos="0.05 0 0">
                <joint name="finger_joint" type="slide" axis="0 1 0" range="0 0.04"/>
                <geom type="box" size="0.01 0.01 0.02" mass="0.05"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
    <body name="object" pos="1 0 0">
      <freejoint name="object_free"/>
      <geom type="sphere" size="0.05" mass="0.2"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="m1" joint="j1" ctrlrange="-1 1" gear="1" forcerange="-80 80"/>
    <motor name="m2" joint="j2" gear="1" forcerange="-60 60"/>
  </actuator>
</mujoco>
"""


def random_cases(n: int, count: int, seed: int = 5):
    rng = random.Random(seed)
    for _ in range(count):
        yield ([rng.uniform(-2.0, 2.0) for _ in range(n)], [rng.uniform(-2.0, 2.0) for _ in range(n)],
               [rng.uniform(-10.0, 10.0) for _ in range(n)])


def relative(a, b) -> float:
    return float(np.max(np.abs(np.subtract(a, b))) / np.max(np.abs(b)))


def mujoco_accelerations(model: mujoco.MjModel, names, q, dq, tau) -> np.ndarray:
    """MuJoCo's own forward dynamics of a compiled model, tau applied: rigid bodies and armature
    (forward_dynamics' part; the plant adds damping and friction itself), so contacts, limits, dry
    friction and the damping's passive force off."""
    off = mujoco.mjtDisableBit
    model.opt.disableflags |= off.mjDSBL_CONTACT | off.mjDSBL_LIMIT | off.mjDSBL_FRICTIONLOSS | off.mjDSBL_DAMPER
    data = mujoco.MjData(model)
    dofs = [model.joint(name).dofadr[0] for name in names]
    for i, name in enumerate(names):
        data.qpos[model.joint(name).qposadr[0]] = q[i]
        data.qvel[dofs[i]] = dq[i]
        data.qfrc_applied[dofs[i]] = tau[i]
    mujoco.mj_forward(model, data)
    return data.qacc[dofs]


@pytest.fixture()
def menagerie_style(tmp_path) -> Path:
    path = tmp_path / "capsule_arm.xml"
    path.write_text(MENAGERIE_STYLE)
    return path


def test_mjcf_arm_reads_as_mujoco_compiles_it_with_armature_damping_and_force_ranges(menagerie_style):
    robot = load_mjcf(menagerie_style, ["j1", "j2", "j3"])
    assert robot.name == "capsule_arm" and robot.joint_names == ("j1", "j2", "j3")
    assert robot.armature == (0.05, 0.08, 0.05) and robot.damping == (0.4, 0.4, 0.4)
    assert robot.friction == (0.2, 0.2, 0.2)                     # frictionloss, read as Coulomb friction
    assert robot.effort == (80.0, 60.0, math.inf) and robot.lower == (-2.9, -1.8, -2.5)
    spec = mujoco.MjSpec.from_file(str(menagerie_style))
    for joint in list(spec.joints):
        if joint.name not in robot.joint_names:
            spec.delete(joint)                                   # the finger fixed, the object welded
    model = spec.compile()
    for q, dq, tau in random_cases(3, 100):
        assert relative(forward_dynamics(robot, q, dq, tau), mujoco_accelerations(model, robot.joint_names, q, dq, tau)) \
            < RELATIVE


@pytest.mark.parametrize("name", ["panda", "ur5e", "two_link_paper"])
def test_an_mjcf_written_from_a_shipped_urdf_reads_as_the_same_robot(tmp_path, name):
    urdf = shipped_robot(name)
    robot = load_urdf(urdf)
    mjcf = tmp_path / f"{name}.xml"
    mjcf.write_text(robot_mjcf(urdf, robot))
    again = load_mjcf(mjcf)
    assert (again.name, again.joint_names, again.lower, again.upper, again.effort, again.gravity) == \
        (robot.name, robot.joint_names, robot.lower, robot.upper, robot.effort, robot.gravity)
    for q, dq, tau in random_cases(robot.n, 50):
        assert relative(forward_dynamics(again, q, dq, tau), forward_dynamics(robot, q, dq, tau)) < RELATIVE


@pytest.mark.slow                 # two plants built and run for the Panda: about 17 s
def test_the_mjcf_of_the_panda_runs_as_the_urdf_on_both_plants(tmp_path):
    """`armcosim run --robot panda.xml` (MuJoCo wrote it from the shipped URDF) against `--robot panda`,
    0.5 s of the closed loop on each plant: q within 1e-12 rad (measured over 10 s: 2e-16 and 4e-16)."""
    urdf = shipped_robot("panda")
    mjcf = tmp_path / "panda.xml"
    mjcf.write_text(robot_mjcf(urdf, load_urdf(urdf)))
    runs = {}
    for label, robot, plant in (("urdf", "panda", "newton-euler"), ("mjcf", str(mjcf), "newton-euler"),
                                ("urdf-mj", "panda", "mujoco"), ("mjcf-mj", str(mjcf), "mujoco")):
        out = tmp_path / label
        assert main(["run", "--robot", robot, "--plant", plant, "--stop", "0.5", "--figures", "none",
                     "--fmu-dir", str(tmp_path / label / "fmus"), "--out", str(out)]) == 0
        with open(out / "result.csv") as file:
            rows = csv.reader(file)
            header = next(rows)
            columns = [i for i, c in enumerate(header) if c.startswith("plant.q[")]
            runs[label] = np.array([[float(row[i]) for i in columns] for row in rows])
    assert np.max(np.abs(runs["urdf"] - runs["mjcf"])) < 1e-12
    assert np.max(np.abs(runs["urdf-mj"] - runs["mjcf-mj"])) < 1e-12


def test_armature_in_the_newton_euler_model_equals_pinocchios_armature():
    text = shipped_robot("panda").read_text()
    plain = load_urdf(text)
    armature = (0.3, 0.25, 0.2, 0.15, 0.1, 0.05, 0.02)
    robot = replace(plain, armature=armature)
    model = pinocchio_model(text, robot)
    model.armature[:] = armature
    data = model.createData()
    for q, dq, tau in random_cases(7, 50, seed=9):
        qp = configuration(model, q)
        expected = pinocchio.aba(model, data, qp, np.array(dq), np.array(tau))
        assert relative(forward_dynamics(robot, q, dq, tau), expected) < RELATIVE
        ddq = list(expected)
        assert relative(inverse_dynamics(robot, q, dq, ddq), tau) < RELATIVE
    matrix = inertia_matrix(robot, [0.1] * 7)
    rigid = inertia_matrix(plain, [0.1] * 7)
    assert [matrix[i][i] - rigid[i][i] for i in range(7)] == pytest.approx(armature, rel=1e-12)


@pytest.mark.parametrize("change, joints, element", [
    (("", ""), ["j1", "object_free"], "joint object_free: a free joint"),
    (('<joint name="j3" axis="0 0 1" range="-2.5 2.5"/>', '<joint name="j3" type="ball"/>'), ["j1", "j3"],
     "joint j3: a ball joint"),
    (("</actuator>", '</actuator><tendon><fixed name="coupling"><joint joint="j1" coef="1"/>'
      '<joint joint="j2" coef="1"/></fixed></tendon>'), None, "tendon coupling"),
    (("</actuator>", '</actuator><equality><joint name="mimic" joint1="j2" joint2="j3"/></equality>'), None,
     "equality mimic"),
    (('<joint name="j2" axis="0 0 1" range="-1.8 1.8" armature="0.08"/>',
      '<joint name="j2" axis="0 0 1" range="-1.8 1.8" armature="0.08"/><joint name="j2b" axis="0 1 0"/>'),
     ["j1", "j2", "j2b"], "body link2: more than one actuated joint"),
    (('<body name="link1" childclass="arm">', '<body name="side"><joint name="side" axis="0 0 1"/>'
      '<geom type="sphere" size="0.02"/></body><body name="link1" childclass="arm">'),
     ["j1", "side"], "not one chain"),
    (('<joint name="j1" axis="0 0 1" range="-2.9 2.9"/>', '<joint name="j1" axis="0 0 1" stiffness="5"/>'),
     ["j1"], "joint j1: stiffness 5.0"),
    (('<option gravity="0 0 -9.81"/>', '<option gravity="0 -9.81 0"/>'), ["j1"], "is not along -z"),
])
def test_mjcf_refusals_name_the_element(tmp_path, change, joints, element):
    path = tmp_path / "arm.xml"
    path.write_text(MENAGERIE_STYLE.replace(*change) if change[0] else MENAGERIE_STYLE)
    with pytest.raises(RobotDescriptionError, match=element):
        load_mjcf(path, joints)


def test_an_mjcf_refusal_is_exit_2_on_the_command_line(tmp_path, capsys):
    path = tmp_path / "arm.xml"
    path.write_text(MENAGERIE_STYLE)
    assert main(["build", "--robot", str(path), "--joints", "j1,object_free", "--fmu-dir", str(tmp_path / "f")]) == 2
    assert "joint object_free: a free joint" in capsys.readouterr().err


# ----- xacro --------------------------------------------------------------------------------------

LINK_MACRO = """<?xml version="1.0"?>
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:macro name="arm_link" params="name mass length">
    <link name="${name}">
      <inertial>
        <origin xyz="${length / 2} 0 0"/>
        <mass value="${mass}"/>
        <inertia ixx="0.001" ixy="0" ixz="0" iyy="${mass * length ** 2 / 12}" iyz="0" izz="${mass * length ** 2 / 12}"/>
      </inertial>
    </link>
  </xacro:macro>
</robot>
"""
XACRO_ARM = """<?xml version="1.0"?>
<robot name="xarm3" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="reach" default="0.4"/>
  <xacro:property name="reach" value="$(arg reach)"/>
  <xacro:include filename="$(find links)/urdf/link.xacro"/>
  <xacro:include filename="package://links/urdf/link.xacro"/>
  <link name="base"/>
  <xacro:arm_link name="upper" mass="2.0" length="${reach}"/>
  <xacro:arm_link name="fore" mass="1.0" length="${reach * 0.75}"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="50" velocity="3"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/><child link="fore"/><origin xyz="${reach} 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="30" velocity="3"/>
  </joint>
</robot>
"""


@pytest.fixture()
def xacro_arm(tmp_path) -> tuple[Path, Path]:
    package = tmp_path / "links_pkg"
    (package / "urdf").mkdir(parents=True)
    (package / "urdf" / "link.xacro").write_text(LINK_MACRO)
    arm = tmp_path / "arm.urdf.xacro"
    arm.write_text(XACRO_ARM)
    return arm, package


def test_xacro_expands_with_its_arguments_and_packages(xacro_arm):
    arm, package = xacro_arm
    robot = load_urdf(expand_xacro(arm, {"reach": "0.5"}, {"links": package}))
    assert robot.joint_names == ("shoulder", "elbow")
    assert robot.origin_translation[1] == (0.5, 0.0, 0.0)                   # reach:=0.5
    assert robot.com == ((0.25, 0.0, 0.0), (0.1875, 0.0, 0.0))              # length / 2 of 0.5 and 0.375
    assert robot.inertia[0][3] == pytest.approx(2.0 * 0.5 ** 2 / 12, rel=1e-15)
    assert load_urdf(expand_xacro(arm, {}, {"links": package})).origin_translation[1] == (0.4, 0.0, 0.0)


def test_xacro_refuses_an_unknown_package_and_a_file_that_eats_memory(xacro_arm, tmp_path):
    arm, _ = xacro_arm
    with pytest.raises(RobotDescriptionError, match="package 'links' is not known: give --package links=DIR"):
        expand_xacro(arm)
    bomb = tmp_path / "bomb.xacro"
    bomb.write_text('<robot name="b" xmlns:xacro="http://www.ros.org/wiki/xacro">'
                    '<xacro:property name="big" value="${\'x\' * 8 * 1024 ** 3}"/><link name="${big}"/></robot>')
    with pytest.raises(RobotDescriptionError, match="xacro could not expand it: .*Memory"):
        expand_xacro(bomb)


def test_build_from_xacro_keeps_the_expanded_urdf_beside_the_fmus(xacro_arm, tmp_path, capsys):
    arm, package = xacro_arm
    fmus = tmp_path / "fmus"
    assert main(["build", "--robot", str(arm), "--xacro-arg", "reach:=0.5", "--package", f"links={package}",
                 "--plant", "mujoco", "--fmu-dir", str(fmus)]) == 0
    assert sorted(path.name for path in fmus.iterdir() if not path.name.startswith(".")) == ["Xarm3.urdf", "robots"]
    folder, = (fmus / "robots").iterdir()                 # the FMUs in the description's own folder
    assert sorted(path.name for path in folder.iterdir() if not path.name.startswith(".")) == [   # .NAME.lock too
        "Xarm3Controller.fmu", "Xarm3MujocoArm.fmu", "Xarm3Trajectory.fmu"]
    assert load_urdf(fmus / "Xarm3.urdf").origin_translation[1] == (0.5, 0.0, 0.0)
    assert main(["build", "--robot", str(arm), "--fmu-dir", str(fmus)]) == 2       # no --package links=DIR
    assert "give --package links=DIR" in capsys.readouterr().err
