"""The MuJoCo plant subdivides a communication step as the Newton-Euler plant does: where the joint
damping is stiff (keep sum_i D_i (M0^-1)_ii times the step above robot_plant.DAMPING_STEP_LIMIT),
MuJoCo's explicit RK4 takes as many steps as the Newton-Euler plant's RK4 sub-steps
(robot_plant.stiff_substeps), in Python and C alike. Published arms need it: the xArm7 and Z1 URDFs
of example-robot-data diverged on MuJoCo within the first steps, their light wrists damped."""
from __future__ import annotations

import pytest

import armcosim
from armcosim.plant_fmu.robot_plant import damping_stiffness
from armcosim.robot_model.parameters import start_pose
from armcosim.robot_model.urdf_reader import load_urdf

#: A light forearm on a damped elbow: 5 N.m.s/rad on about 1e-3 kg.m2, a mode at about 5e3 1/s, so
#: one RK4 step of 1 ms (h lambda = 5 > 2.785) blows up and five do not.
DAMPED_ELBOW = """<?xml version="1.0"?>
<robot name="damped_elbow">
  <link name="world"/>
  <link name="upper"><inertial><origin xyz="0.15 0 0"/><mass value="1.2"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="lower"><inertial><origin xyz="0.05 0 0"/><mass value="0.2"/>
    <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0005"/></inertial></link>
  <joint name="shoulder" type="revolute"><parent link="world"/><child link="upper"/><origin xyz="0 0 0.2"/>
    <axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="40" velocity="3"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="lower"/><origin xyz="0.3 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="20" velocity="3"/><dynamics damping="5"/></joint>
</robot>
"""


@pytest.fixture(scope="module")
def arm_folder(tmp_path_factory):
    """arm.urdf and, in fmus/, the FMUs its runs build: both tests run the Python MuJoCo plant, built once."""
    folder = tmp_path_factory.mktemp("damped_elbow")
    (folder / "arm.urdf").write_text(DAMPED_ELBOW)
    return folder


def test_a_stiff_damped_joint_runs_and_tracks_on_mujoco_as_on_the_newton_euler_plant(arm_folder, tmp_path):
    robot = load_urdf(arm_folder / "arm.urdf")
    stiffness = damping_stiffness(robot, start_pose(robot), 0.9, robot.damping)
    assert 1e-3 * stiffness > 2.785                   # beyond RK4's stability bound at one step of 1 ms
    worst = {}
    for plant in ("newton-euler", "mujoco"):
        (arm_folder / f"{plant}.toml").write_text(f'base = "robot"\n[robot]\ndescription = "arm.urdf"\nplant = "{plant}"\n')
        result = armcosim.run(arm_folder / f"{plant}.toml", stop=2.5, fmu_dir=arm_folder / "fmus")
        worst[plant] = max(joint.rmse_after_transient for joint in result.metrics(band=0.02))
    # The same physics with the same RK4 steps: the tracking errors agree to MuJoCo's own order of
    # operations (measured 3.4e-7 relative; 1e-5 allows for other libm and compilers). Before MuJoCo
    # took the sub-steps, its run diverged in the first steps (a CoSimulationError here).
    assert abs(worst["mujoco"] - worst["newton-euler"]) <= 1e-5 * worst["newton-euler"]


def test_the_native_mujoco_plant_takes_the_same_sub_steps(arm_folder, tmp_path):
    # The C twin subdivides with the same robot_damping_stiffness and robot_stiff_substeps: its
    # closed loop gives the Python MuJoCo plant's q (MuJoCo's own C in both; 1e-12 rad as the
    # native MuJoCo plant's other checks).
    import csv

    from armcosim.cli.main import main

    common = ["--robot", str(arm_folder / "arm.urdf"), "--plant", "mujoco", "--stop", "0.3", "--figures", "none",
              "--fmu-dir", str(arm_folder / "fmus")]
    assert main(["run", *common, "--python-fmus", "--out", str(tmp_path / "python")]) == 0
    assert main(["run", *common, "--native", "--out", str(tmp_path / "c")]) == 0
    rows = [list(csv.DictReader((tmp_path / side / "result.csv").open())) for side in ("python", "c")]
    assert len(rows[0]) == len(rows[1]) == 301
    assert max(abs(float(a[k]) - float(b[k])) for a, b in zip(*rows) for k in a if k.startswith("plant.q[")) <= 1e-12
