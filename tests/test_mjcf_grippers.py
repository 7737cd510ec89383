"""An MJCF arm with a gripper, as published models have them (MuJoCo Menagerie's Panda: a fixed
tendon over the two fingers, a joint equality that mirrors one in the other, an actuator on the
tendon; other grippers close a linkage with connect equalities): with `--joints` naming the arm's
joints, the fingers are locked at the model's reference pose and the tendons and equalities that
couple only them go with them (robot_model.mujoco_model.off_the_arm), so the arm reads, builds, runs
and tracks on both plants. A tendon or an equality that couples the chosen joints is still refused,
naming it."""
from __future__ import annotations

import pytest

import armcosim
from armcosim.master.descriptions import model_description
from armcosim.robot_model.description import RobotDescriptionError
from armcosim.robot_model.mjcf_reader import load_mjcf

#: Two hinges and a hand with two slide fingers whose linkage closes through a connect equality.
GRIPPER_ARM = """<mujoco model="gripper_arm">
  <compiler angle="radian" autolimits="true"/>
  <default>
    <joint damping="0.5" armature="0.02"/>
    <default class="finger"><joint type="slide" axis="0 1 0" range="0 0.04" damping="2"/></default>
  </default>
  <worldbody>
    <body name="link1" pos="0 0 0.1">
      <inertial pos="0 0 0.15" mass="2.0" diaginertia="0.02 0.02 0.004"/>
      <joint name="j1" axis="0 0 1" range="-2.9 2.9"/>
      <body name="link2" pos="0 0 0.3" quat="0.7071067811865476 0.7071067811865476 0 0">
        <inertial pos="0.15 0 0" mass="1.5" diaginertia="0.003 0.015 0.015"/>
        <joint name="j2" axis="0 0 1" range="-1.8 1.8"/>
        <body name="hand" pos="0.3 0 0">
          <inertial pos="0.03 0 0" mass="0.5" diaginertia="0.001 0.001 0.001"/>
          <body name="left" pos="0.06 0.01 0">
            <inertial pos="0 0 0" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
            <joint name="left_finger" class="finger"/>
            <site name="left_tip" pos="0.02 0 0"/>
          </body>
          <body name="right" pos="0.06 -0.01 0" quat="0 0 0 1">
            <inertial pos="0 0 0" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
            <joint name="right_finger" class="finger"/>
          </body>
          <body name="link_bar" pos="0.04 0 0">
            <inertial pos="0 0 0" mass="0.01" diaginertia="1e-6 1e-6 1e-6"/>
            <joint name="bar" axis="0 0 1"/>
            <site name="bar_end" pos="0.02 0.01 0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <tendon>
    <fixed name="split"><joint joint="left_finger" coef="0.5"/><joint joint="right_finger" coef="0.5"/></fixed>
  </tendon>
  <equality>
    <joint name="mirror" joint1="left_finger" joint2="right_finger"/>
    <connect name="linkage" site1="left_tip" site2="bar_end"/>
  </equality>
  <actuator>
    <motor name="m1" joint="j1" forcerange="-40 40"/>
    <motor name="m2" joint="j2" forcerange="-30 30"/>
    <general name="grip" tendon="split" forcerange="-20 20" gainprm="1" biasprm="0 -100 -10"/>
  </actuator>
</mujoco>
"""
ARM = ["j1", "j2"]


def test_the_fingers_tendon_and_equalities_go_with_the_fingers(tmp_path):
    # The hand and both fingers (and the bar) ride on link2 once the fingers are locked: the second
    # joint moves 1.5 + 0.5 + 0.05 + 0.05 + 0.01 kg, and the armature of both joints is kept.
    (tmp_path / "arm.xml").write_text(GRIPPER_ARM)
    robot = load_mjcf(tmp_path / "arm.xml", ARM)
    assert robot.joint_names == ("j1", "j2")
    assert robot.mass[1] == pytest.approx(2.11, rel=1e-12)
    assert robot.armature == (0.02, 0.02) and robot.effort == (40.0, 30.0)


@pytest.mark.parametrize("change, element", [
    # a tendon over an arm joint and a finger couples the arm
    (('<joint joint="right_finger" coef="0.5"/></fixed>', '<joint joint="j2" coef="0.5"/></fixed>'),
     "tendon split: it couples the arm's joints .its joint j2"),
    # a connect equality from the hand to the world closes a loop through the arm's joints
    (('<connect name="linkage" site1="left_tip" site2="bar_end"/>',
      '<connect name="anchor" body1="hand" body2="world" anchor="0 0 0"/>'), "equality anchor: it couples the arm's"),
    # a joint equality between an arm joint and a finger
    (('<joint name="mirror" joint1="left_finger" joint2="right_finger"/>',
      '<joint name="mirror" joint1="j2" joint2="right_finger"/>'), "equality mirror: it couples the arm's"),
])
def test_a_coupling_of_the_arms_joints_is_still_refused_naming_it(tmp_path, change, element):
    (tmp_path / "arm.xml").write_text(GRIPPER_ARM.replace(*change))
    with pytest.raises(RobotDescriptionError, match=element):
        load_mjcf(tmp_path / "arm.xml", ARM)


def test_the_default_joints_take_the_fingers_and_are_refused_naming_the_tendon(tmp_path):
    (tmp_path / "arm.xml").write_text(GRIPPER_ARM)
    with pytest.raises(RobotDescriptionError, match="tendon split: it couples the arm's joints .its joint left_finger"):
        load_mjcf(tmp_path / "arm.xml")


@pytest.mark.parametrize("plant", ["newton-euler", "mujoco"])
def test_the_arm_of_a_gripper_model_runs_and_tracks_on_both_plants(tmp_path, plant):
    # The default scenario of the arm (its sine, the fitted disturbance, model error 0.1) tracks as
    # the shipped robots do (5e-6 rad after the 2 s transient): measured 6.0e-6 rad on MuJoCo, so
    # 2e-5 fails if the locked fingers' mass or the hand went missing from either plant or model.
    (tmp_path / "arm.xml").write_text(GRIPPER_ARM)
    (tmp_path / "arm.toml").write_text(f'base = "robot"\n[robot]\ndescription = "arm.xml"\njoints = {ARM!r}\n'
                                       f'plant = "{plant}"\n'.replace("'", '"'))
    result = armcosim.run(tmp_path / "arm.toml", stop=2.5, fmu_dir=tmp_path / "fmus")
    metrics = result.metrics(band=0.02)
    assert len(metrics) == 2
    assert max(joint.rmse_after_transient for joint in metrics) < 2e-5
    # both plants label their joint signals with the joint's name, which the run's table shows
    plant_fmu = next((tmp_path / "fmus").rglob("GripperArmMujocoArm.fmu" if plant == "mujoco" else "GripperArmArm.fmu"))
    described = {v.name: v.description for v in model_description(plant_fmu).modelVariables}
    assert "(joint 2, j2)" in described["q[2]"]
