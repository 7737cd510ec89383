"""The parameters of a robot's plant FMU (docs/robots.md) with defaults from its description."""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

from ..parameter_table.parameter_spec import ParameterSpec, vector_specs, vector_value
from ..robot_model.default_motion import default_motion
from ..robot_model.description import RobotDescription
from ..robot_model.joint_labels import labelled_joint_specs
from ..robot_model.parameters import inertial_parameters, robot_from_values, start_pose
from ..robot_model.disturbance import ExternalDisturbance
from .parameters import PLANT_PARAMETERS
from .robot_plant import RobotPlant

#: The torque limit where the description gives none (N.m or N): in effect no limit.
NO_EFFORT_LIMIT = 1e9
_SHARED = {spec.name: spec for spec in PLANT_PARAMETERS}


def robot_plant_parameters(robot: RobotDescription) -> tuple[ParameterSpec, ...]:
    """Every parameter of the robot's plant FMU, in the order the FMU declares them."""
    n = robot.n
    effort = [effort if math.isfinite(effort) else NO_EFFORT_LIMIT for effort in robot.effort]
    motion = default_motion(robot)
    return labelled_joint_specs(robot, inertial_parameters(robot) + (
        _SHARED["model_error"],
        *vector_specs("damping", n, robot.damping, "Viscous joint damping of the true arm", unit="N.m.s/rad",
                      minimum=0.0),
        *vector_specs("friction", n, robot.friction, "Coulomb joint friction of the true arm", unit="N.m",
                      minimum=0.0),
        *vector_specs("disturbance_offset", n, motion.disturbance_offset,
                      "External disturbance offset (default: the constant torque closest to 1 rad/s2 on every joint along the default motion)", unit="N.m"),
        *vector_specs("disturbance_amplitude", n, motion.disturbance_amplitude,
                      "External disturbance amplitude (default: half the offset, 0.5 rad/s2 on every joint along the default motion)", unit="N.m"),
        *vector_specs("disturbance_frequency", n, [1.0] * n, "External disturbance frequency", unit="Hz",
                      minimum=0.0),
        *start_specs(robot),
        dataclasses.replace(_SHARED["substeps"], description="RK4 sub-steps per communication step, at least "
                            "(more where the joint damping is stiff: robot_plant.stiff_substeps)"),
        ParameterSpec("limit_torque", 0, "1: clamp tau[i] to +-effort[i] before it acts; 0: no limit",
                      minimum=0, maximum=1, integer=True),
        *vector_specs("effort", n, effort, "Torque limit applied when limit_torque = 1 (the description's "
                      f"effort limit; {NO_EFFORT_LIMIT:g} where it gives none)", unit="N.m", minimum=0.0,
                      minimum_open=True),
    ), JOINT_QUANTITIES)


#: The plant's parameters in a joint's own units (rad or m, N.m or N, ...).
JOINT_QUANTITIES = ("q0", "dq0", "damping", "friction", "disturbance_offset", "disturbance_amplitude", "effort")


def start_specs(robot: RobotDescription) -> list[ParameterSpec]:
    """q0[i] (default start_pose: the middle of the limits where the motion fits the effort limits)
    within the joint's position limits, dq0[i] (0) within its velocity limit: a start outside them is
    refused before the run, naming joint, value and range."""
    start = start_pose(robot)
    return ([ParameterSpec(f"q0[{i + 1}]", start[i], f"Initial joint position, within the joint's limits "
                           f"(joint {i + 1})", unit="rad", minimum=robot.lower[i], maximum=robot.upper[i])
             for i in range(robot.n)] +
            [ParameterSpec(f"dq0[{i + 1}]", 0.0, f"Initial joint velocity, within the joint's velocity limit "
                           f"(joint {i + 1})", unit="rad/s", minimum=-robot.velocity[i], maximum=robot.velocity[i])
             for i in range(robot.n)])


def robot_plant_from_values(robot: RobotDescription, values: Mapping[str, float]) -> RobotPlant:
    """The RobotPlant that robot_plant_parameters values describe (RobotDescriptionError: a body that is not physical)."""
    n = robot.n
    return RobotPlant(
        robot=robot_from_values(robot, values),
        model_error=float(values["model_error"]),
        disturbance=ExternalDisturbance(offset=vector_value(values, "disturbance_offset", n),
                                        amplitude=vector_value(values, "disturbance_amplitude", n),
                                        frequency=vector_value(values, "disturbance_frequency", n)),
        damping=vector_value(values, "damping", n),
        friction=vector_value(values, "friction", n),
        effort=vector_value(values, "effort", n),
        limit_torque=bool(values["limit_torque"]),
    )
