"""The parameters of a robot's controller FMU: the law's settings, every gain per joint, the nominal
robot (its bodies, joint damping and friction) and the actuator limits."""
from __future__ import annotations

import math
from collections.abc import Mapping

from ..parameter_table.parameter_spec import ParameterSpec, vector_specs
from ..robot_model.description import RobotDescription
from ..robot_model.joint_labels import labelled_joint_specs
from ..robot_model.parameters import inertial_parameters
from .gains import CONTROLLER_PARAMETERS, LAW_SETTING_PARAMETERS, PER_JOINT_GAINS, JointGains, LawSettings
from .nominal_robot import FRICTION_SMOOTHING

#: The torque limit where the description gives none (N.m or N): in effect no limit (as the plant's).
NO_EFFORT_LIMIT = 1e9

_PAPER = {spec.name: spec for spec in CONTROLLER_PARAMETERS}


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
    n = robot.n
    effort = [effort if math.isfinite(effort) else NO_EFFORT_LIMIT for effort in robot.effort]
    return LAW_SETTING_PARAMETERS + labelled_joint_specs(robot, per_joint_specs(n) + inertial_parameters(robot) + (
        *vector_specs("nominal_damping", n, robot.damping, "Viscous joint damping D0 of the nominal model, "
                      "compensated as D0 w, w = dq_ref or dq: feedforward_velocity (default: the description's; 0: the "
                      "paper's model)", unit="N.m.s/rad",
                      minimum=0.0),
        *vector_specs("nominal_friction", n, robot.friction, "Coulomb joint friction F0 of the nominal model, "
                      "compensated as F0 tanh(w / friction_smoothing) (default: the description's; 0: the "
                      "paper's model)", unit="N.m", minimum=0.0),
        ParameterSpec("friction_smoothing", FRICTION_SMOOTHING, "Velocity eps of the nominal friction's "
                      "tanh(w / eps) (0.76 F0 at |w| = eps)", unit="rad/s", minimum=0.0, minimum_open=True),
        ParameterSpec("feedforward_velocity", 1, "Velocity the nominal damping and friction are compensated at: "
                      "1 the reference dq_ref (feedforward: breaks away when the motion asks, and the arm's own "
                      "damping pulls dq to dq_ref), 0 the measured dq",
                      minimum=0, maximum=1, integer=True),
        ParameterSpec("held_torque_gain", 1, "1: scale a damped joint's commanded acceleration by "
                      "phi = x / (1 - e^-x), x = D0_i (M0^-1)_ii h, the velocity a held torque gives it over a "
                      "sample (and the observer's model back by 1/phi); 0: M0 as it is", minimum=0, maximum=1,
                      integer=True),
        ParameterSpec("clip_torque", 1, "1: clip tau[i] to +-tau_max[i], with anti-windup (no adaptation or "
                      "observer integration of a joint while it is clipped); 0: the paper's unlimited torque",
                      minimum=0, maximum=1, integer=True),
        *vector_specs("tau_max", n, effort, "Actuator limit the torque is clipped to when clip_torque = 1 (the "
                      f"description's effort limit; {NO_EFFORT_LIMIT:g} where it gives none)", unit="N.m",
                      minimum=0.0, minimum_open=True),
    ), JOINT_QUANTITIES)


#: The controller's parameters in a joint's own units (rad or m, N.m or N, ...).
JOINT_QUANTITIES = ("d_hat0", "nominal_damping", "nominal_friction", "tau_max")


def law_gains_from_values(values: Mapping[str, float], n: int) -> tuple[LawSettings, tuple[JointGains, ...]]:
    """(the law's settings, each joint's gains) of robot_controller_parameters values."""
    return LawSettings.from_values(values), tuple(JointGains.from_values(values, f"[{i}]") for i in range(1, n + 1))
