"""RobotArm: the true manipulator of a robot description as an FMI 2.0 co-simulation slave (thin adapter).

The builder defines one subclass per robot in the FMU's slave module (its model identifier, e.g.
Ur5eArm) whose `robot_json` holds the description (RobotDescription.to_dict as JSON): the FMU
carries its robot, no path to a URDF file. The plant slave over the Newton-Euler plant of that
description (newton_euler_plant); variables as TwoLinkArm's, one per joint (docs/robots.md).
"""
from __future__ import annotations

import json

from ..robot_model.description import RobotDescription
from ..robot_model.joint_labels import RobotJointElements
from .newton_euler_plant import NewtonEulerKind
from .plant_slave import PlantSlave


class RobotArm(RobotJointElements, PlantSlave):
    robot_json = ""                              # set by the builder's subclass: the robot it simulates
    description = "Serial manipulator from a robot description: nominal arm with relative model error, " \
                  "joint friction, external disturbance, RK4 with torque held"

    def plant_kind(self) -> NewtonEulerKind:
        self.robot = RobotDescription.from_dict(json.loads(self.robot_json))
        return NewtonEulerKind(self.robot)
