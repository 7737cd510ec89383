"""The parameters of a robot's plant FMU (docs/robots.md) with defaults from its description."""
from __future__ import annotations

import dataclasses
import math
from typing import Mapping

from ..parameter_table.parameter_spec import ParameterSpec, vector_specs, vector_value
from ..robot_model.description import RobotDescription
from ..robot_model.dynamics import inertia_matrix
from ..robot_model.parameters import inertial_parameters, middle_of_limits, robot_from_values
from .disturbance import ExternalDisturbance
from .parameters import PLANT_PARAMETERS
from .robot_plant import RobotPlant

#: The default disturbance, scaled to the robot: the paper's 1 + 0.5 sin(2 pi t), read in rad/s2 and
#: times each joint's own inertia M0_ii at the start pose (N.m), so that it moves a light wrist as
#: much as a heavy shoulder (a share of the effort limit would shake a wrist of 3e-4 kg.m2 at
#: 2000 rad/s2; docs/robots.md).
DISTURBANCE_OFFSET = 1.0            # rad/s2
DISTURBANCE_AMPLITUDE = 0.5         # rad/s2
#: The torque limit where the description gives none (N.m or N): in effect no limit.
NO_EFFORT_LIMIT = 1e9
_SHARED = {spec.name: spec for spec in PLANT_PARAMETERS}


def _scaled_to_inertia(robot: RobotDescription, acceleration: float) -> list[float]:
    """acceleration M0_ii(q0) per joint, q0 the default start pose."""
    inertia = inertia_matrix(robot, middle_of_limits(robot))
    return [acceleration * inertia[i][i] for i in range(robot.n)]


def robot_plant_parameters(robot: RobotDescription) -> tuple[ParameterSpec, ...]:
    """Every parameter of the robot's plant FMU, in the order the FMU declares them."""
    n = robot.n
    effort = [effort if math.isfinite(effort) else NO_EFFORT_LIMIT for effort in robot.effort]
    return inertial_parameters(robot) + (
        _SHARED["model_error"],
        *vector_specs("damping", n, robot.damping, "Viscous joint damping of the true arm", unit="N.m.s/rad",
                      minimum=0.0),
        *vector_specs("friction", n, robot.friction, "Coulomb joint friction of the true arm", unit="N.m",
                      minimum=0.0),
        *vector_specs("disturbance_offset", n, _scaled_to_inertia(robot, DISTURBANCE_OFFSET),
                      "External disturbance offset (default: 1 rad/s2 times M0_ii at q0)", unit="N.m"),
        *vector_specs("disturbance_amplitude", n, _scaled_to_inertia(robot, DISTURBANCE_AMPLITUDE),
                      "External disturbance amplitude (default: 0.5 rad/s2 times M0_ii at q0)", unit="N.m"),
        *vector_specs("disturbance_frequency", n, [1.0] * n, "External disturbance frequency", unit="Hz",
                      minimum=0.0),
        *vector_specs("q0", n, middle_of_limits(robot), "Initial joint position", unit="rad"),
        *vector_specs("dq0", n, [0.0] * n, "Initial joint velocity", unit="rad/s"),
        dataclasses.replace(_SHARED["substeps"], description="RK4 sub-steps per communication step, at least "
                            "(more where the joint damping is stiff: robot_plant.stiff_substeps)"),
        ParameterSpec("limit_torque", 0, "1: clamp tau[i] to +-effort[i] before it acts; 0: no limit",
                      minimum=0, maximum=1, integer=True),
        *vector_specs("effort", n, effort, "Torque limit applied when limit_torque = 1 (the description's "
                      f"effort limit; {NO_EFFORT_LIMIT:g} where it gives none)", unit="N.m", minimum=0.0,
                      minimum_open=True),
    )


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
