"""MujocoArm: a robot description's true manipulator stepped by MuJoCo, as an FMI 2.0 co-simulation
slave (thin adapter): the plant slave over mujoco_plant.MujocoPlantKind.

The builder defines one subclass per robot (its model identifier, e.g. PandaMujocoArm) whose
`robot_json` holds the description and whose FMU carries the robot's MJCF as resources/MJCF_FILE
(robot_model.mujoco_model.robot_mjcf). Variables as RobotArm's, less the nominal bodies, plus the
MuJoCo parameters (docs/robots.md). The host's Python needs the mujoco package.
"""
from __future__ import annotations

import json
from pathlib import Path

from ..robot_model.description import RobotDescription
from ..robot_model.joint_labels import RobotJointElements
from ..robot_model.mujoco_model import MJCF_FILE
from .mujoco_plant import MujocoPlantKind
from .plant_slave import PlantSlave


class MujocoArm(RobotJointElements, PlantSlave):       # signals labelled "joint i, NAME" as RobotArm's
    robot_json = ""                              # set by the builder's subclass: the robot it simulates
    description = "Serial manipulator from a robot description stepped by MuJoCo: the description's bodies " \
                  "with relative model error, joint friction, external disturbance, rotor inertia, dry " \
                  "friction, joint limits and a payload as parameters"

    def plant_kind(self) -> MujocoPlantKind:
        self.robot = RobotDescription.from_dict(json.loads(self.robot_json))
        # pythonfmu's builder instantiates the slave without the FMU's resources: the MJCF is read
        # when the model is built (initialisation), from the resources folder the host gives.
        return MujocoPlantKind(self.robot, lambda: (Path(self.resources) / MJCF_FILE).read_text())
