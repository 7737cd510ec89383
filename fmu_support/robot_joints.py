"""The joint signals of a robot's slaves labelled by the joint's URDF name and in its type's units."""
from __future__ import annotations

from ..robot_model.description import RobotDescription
from ..robot_model.joint_labels import joint_label, joint_unit


class RobotJointElements:
    """Mixin before an ArmcosimSlave base: each element q[i], tau[i], ... of a joint signal is described
    as 'joint i, NAME' and declared in the unit of joint i's type. `self.robot` must be set before the
    signals are registered."""

    robot: RobotDescription

    def element_label(self, index: int) -> str:
        return joint_label(self.robot, index)

    def element_unit(self, unit: str, index: int) -> str:
        return joint_unit(self.robot, index, unit)
