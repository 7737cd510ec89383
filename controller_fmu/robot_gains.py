"""The parameters of a robot's controller FMU: the law's settings, every gain per joint, the nominal robot."""
from __future__ import annotations

from dataclasses import fields
from typing import Mapping

from ..parameter_table.parameter_spec import ParameterSpec, vector_specs
from ..robot_model.description import RobotDescription
from ..robot_model.joint_labels import labelled_joint_specs
from ..robot_model.parameters import inertial_parameters
from .gains import CONTROLLER_PARAMETERS, PER_JOINT_GAINS, ControllerGains

_PAPER = {spec.name: spec for spec in CONTROLLER_PARAMETERS}
#: The settings of the whole law (one value for every joint).
LAW_SETTINGS = tuple(spec for spec in CONTROLLER_PARAMETERS if spec.name not in PER_JOINT_GAINS)


def per_joint_specs(n: int) -> tuple[ParameterSpec, ...]:
    """m1[i], m2[i], ... for n joints: each with the paper's scalar as default and its range."""
    specs: list[ParameterSpec] = []
    for name in PER_JOINT_GAINS:
        paper = _PAPER[name]
        specs += vector_specs(name, n, [paper.default] * n, paper.description, unit=paper.unit,
                              minimum=paper.minimum, maximum=paper.maximum, minimum_open=paper.minimum_open,
                              maximum_open=paper.maximum_open, integer=paper.integer)
    return tuple(specs)


def robot_controller_parameters(robot: RobotDescription) -> tuple[ParameterSpec, ...]:
    """Every parameter of the robot's controller FMU, in the order the FMU declares them."""
    return LAW_SETTINGS + labelled_joint_specs(robot, per_joint_specs(robot.n) + inertial_parameters(robot),
                                               ("d_hat0",))


def law_gains_from_values(values: Mapping[str, float], n: int) -> tuple[ControllerGains, tuple[ControllerGains, ...]]:
    """(the law's settings, each joint's gains) of robot_controller_parameters values."""
    kinds = {f.name: type(f.default) for f in fields(ControllerGains)}
    settings = {spec.name: kinds[spec.name](values[spec.name]) for spec in LAW_SETTINGS}
    joints = tuple(ControllerGains(**settings, **{name: kinds[name](values[f"{name}[{i}]"]) for name in PER_JOINT_GAINS})
                   for i in range(1, n + 1))
    return ControllerGains(**settings), joints
