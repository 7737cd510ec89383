"""How a robot's per-joint quantities are labelled: the joint's number beside its URDF name, in the
unit of the joint's type (a prismatic joint moves in m and takes a force in N, a revolute joint
turns in rad and takes a torque in N.m).

The robot FMUs declare every per-joint variable and parameter with these labels and units, and the
run's tables and figures name the joints the same way (docs/robots.md).
"""
from __future__ import annotations

import re
from dataclasses import replace
from collections.abc import Collection, Iterable

from ..parameter_table.parameter_spec import ParameterSpec
from .description import RobotDescription

#: A revolute joint's unit of a quantity and a prismatic joint's unit of the same quantity.
PRISMATIC_UNITS = {"rad": "m", "rad/s": "m/s", "rad/s2": "m/s2", "rad/s3": "m/s3", "N.m": "N",
                   "N.m.s/rad": "N.s/m"}
_ELEMENT = re.compile(r"^(?P<base>[A-Za-z_]\w*)\[(?P<index>\d+)\]$")


def joint_unit(robot: RobotDescription, index: int, unit: str) -> str:
    """`unit` (a revolute joint's) for joint `index` (0-based) of the robot: m for rad, N for N.m, ...
    where the joint is prismatic."""
    return PRISMATIC_UNITS.get(unit, unit) if robot.joint_types[index] == "prismatic" else unit


def joint_label(robot: RobotDescription, index: int) -> str:
    """'joint 2, shoulder_lift_joint' for joint index 1 (0-based): its number and its URDF name."""
    return f"joint {index + 1}, {robot.joint_names[index]}"


def labelled_joint_specs(robot: RobotDescription, specs: Iterable[ParameterSpec],
                         joint_quantities: Collection[str]) -> tuple[ParameterSpec, ...]:
    """specs with every per-joint element base[i] described by joint_label, and those of
    `joint_quantities` (positions, velocities, forces of the joint) in joint_unit."""
    out = []
    for spec in specs:
        element = _ELEMENT.match(spec.name)
        if element is not None:
            index = int(element.group("index")) - 1
            unit = joint_unit(robot, index, spec.unit) if element.group("base") in joint_quantities else spec.unit
            spec = replace(spec, unit=unit, description=spec.description.replace(
                f"(joint {index + 1})", f"({joint_label(robot, index)})"))
        out.append(spec)
    return tuple(out)


class RobotJointElements:
    """Mixin before a slave base class that registers joint signals (fmu_support.slave_base's
    element_label and element_unit): each element q[i], tau[i], ... described as 'joint i, NAME' and
    declared in the unit of joint i's type. `self.robot` must be set before the signals are registered."""

    robot: RobotDescription

    def element_label(self, index: int) -> str:
        return joint_label(self.robot, index)

    def element_unit(self, unit: str, index: int) -> str:
        return joint_unit(self.robot, index, unit)
