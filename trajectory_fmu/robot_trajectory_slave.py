"""RobotTrajectory: the sine reference for a robot description's n joints, inside its joint limits (thin adapter).

The builder defines one subclass per robot in the FMU's slave module (its model identifier, e.g.
Ur5eTrajectory) whose `robot_json` holds the description. Variables and parameters as
SineTrajectory's, one per joint; the defaults keep q_ref inside [lower, upper] (docs/robots.md).
"""
from __future__ import annotations

import json

from ..robot_model.default_motion import default_motion
from ..robot_model.description import RobotDescription
from ..robot_model.joint_labels import RobotJointElements, labelled_joint_specs
from ..robot_model.parameters import ANGULAR_FREQUENCY
from .sine import SineReference
from .sine_trajectory_slave import SineTrajectory, trajectory_parameters


def robot_reference(robot: RobotDescription) -> SineReference:
    """The default reference of a robot: about its start pose, inside its limits, within its effort limits
    (default_motion: the amplitude scaled down where the torque it needs would not fit)."""
    n, motion = robot.n, default_motion(robot)
    return SineReference(amplitude=motion.amplitude, angular_frequency=(ANGULAR_FREQUENCY,) * n,
                         phase=(0.0,) * n, offset=motion.offset)


class RobotTrajectory(RobotJointElements, SineTrajectory):
    robot_json = ""                              # set by the builder's subclass: the robot it drives
    description = "Sinusoidal joint reference inside a robot's joint limits, q_ref = offset + amplitude " \
                  "sin(w t + phase), and its derivatives"

    def declare(self) -> None:
        robot = self.robot = RobotDescription.from_dict(json.loads(self.robot_json))
        self.n, self.reference = robot.n, robot_reference(robot)
        self.specs = labelled_joint_specs(robot, trajectory_parameters(self.reference), ("amplitude", "offset"))
