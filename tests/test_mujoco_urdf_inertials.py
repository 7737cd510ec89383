"""A URDF's bodies on the MuJoCo plant as load_urdf reads them: an <inertial> that no real body has
on a link fixed to the world (published descriptions have them: Tiago's antennas) enters no dynamics,
so load_urdf ignores it with a warning and the MuJoCo plant leaves it out (MuJoCo's compiler would
refuse it); one on a link the arm moves is refused before the run, naming the link and its principal
moments, since MuJoCo cannot step it (Tiago's arm_1_link breaks the triangle inequality A + B >= C)."""
from __future__ import annotations

import pytest

import armcosim
from armcosim.master.scenario import ScenarioError

TWO_LINKS = """<?xml version="1.0"?>
<robot name="antenna_arm">
  <link name="world"/>
  <link name="base"><inertial><mass value="3"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>
  <link name="antenna"><inertial><mass value="1e-6"/>
    <inertia ixx="2.371e-08" ixy="6.119e-08" ixz="1.179e-08" iyy="2.833e-08" iyz="7.74e-09" izz="3.849e-08"/></inertial></link>
  <link name="upper"><inertial><origin xyz="0.15 0 0"/><mass value="1.2"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="UPPER_IYY" iyz="0" izz="0.01"/></inertial></link>
  <link name="lower"><inertial><origin xyz="0.1 0 0"/><mass value="0.6"/>
    <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.003"/></inertial></link>
  <joint name="fix" type="fixed"><parent link="world"/><child link="base"/></joint>
  <joint name="antenna_mount" type="fixed"><parent link="base"/><child link="antenna"/><origin xyz="0 0.1 0.1"/></joint>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/><origin xyz="0 0 0.2"/>
    <axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="40" velocity="3"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="lower"/><origin xyz="0.3 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="20" velocity="3"/></joint>
</robot>
"""


def _scenario(tmp_path, iyy: str):
    (tmp_path / "arm.urdf").write_text(TWO_LINKS.replace("UPPER_IYY", iyy))
    (tmp_path / "arm.toml").write_text('base = "robot"\n[robot]\ndescription = "arm.urdf"\nplant = "mujoco"\n')
    return tmp_path / "arm.toml"


def test_a_non_physical_body_fixed_to_the_world_is_left_out_and_the_arm_tracks(tmp_path):
    # The antenna's tensor is not positive definite (Tiago's, as published): the MuJoCo plant builds
    # without it, and the default scenario tracks as the shipped robots do (5e-6 rad after 2 s;
    # 2e-5 leaves room for this small arm) on the Python MuJoCo plant.
    result = armcosim.run(_scenario(tmp_path, "0.01"), stop=2.5, fmu_dir=tmp_path / "fmus")
    assert max(joint.rmse_after_transient for joint in result.metrics(band=0.02)) < 2e-5


def test_a_non_physical_body_the_arm_moves_is_refused_naming_the_link(tmp_path):
    # iyy = 0.02 > ixx + izz = 0.011: no rigid body has these moments (load_urdf checks positive
    # definiteness only and reads it); MuJoCo cannot step it, so the build refuses it before the run.
    with pytest.raises(ScenarioError, match=r"link upper: its <inertial> is no rigid body MuJoCo takes .*"
                                            r"principal moments 0\.001, 0\.01, 0\.02"):
        armcosim.run(_scenario(tmp_path, "0.02"), stop=0.1, fmu_dir=tmp_path / "fmus")
