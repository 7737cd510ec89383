"""RobotController: the paper's controllers 1 to 4 for a robot description's n joints (thin adapter).

The builder defines one subclass per robot in the FMU's slave module (its model identifier, e.g.
Ur5eController) whose `robot_json` holds the description. The law, the observer and the variables
are the paper controller's (FoNftsmController), one per joint; every gain is a parameter per joint
(m1[i], ...), and the nominal model M0, C0, G0 comes from the description by the CRBA and the RNEA,
its bodies and gravity being parameters (docs/robots.md). Beside the paper controller's parameters:
the nominal joint damping and friction (nominal_damping[i], nominal_friction[i], friction_smoothing)
and the actuator limits (clip_torque, tau_max[i]); a clipped joint's tau[i] is +-tau_max[i] exactly,
which is how a run sees that its demand exceeded the limit (study.metrics).
"""
from __future__ import annotations

import json

from ..parameter_table.parameter_spec import check_values, vector_value
from ..robot_model.joint_labels import RobotJointElements
from ..robot_model.description import RobotDescription, RobotDescriptionError
from ..robot_model.parameters import robot_from_values
from .control_law import FoNftsmLaw, initial_output
from .fo_nftsm_controller_slave import FoNftsmController
from .gains import joint_gain_problems
from .nominal_robot import RobotNominal
from .robot_gains import law_gains_from_values, robot_controller_parameters


class RobotController(RobotJointElements, FoNftsmController):
    robot_json = ""                              # set by the builder's subclass: the robot it controls
    description = ("Adaptive fractional-order non-singular fast terminal sliding mode controller with an "
                   "adaptive fixed-time sliding-mode disturbance observer for a serial manipulator "
                   "(controllers 1-4 of the paper, n joints)")

    def declare(self) -> None:
        self.robot = RobotDescription.from_dict(json.loads(self.robot_json))
        self.n = self.robot.n
        self.specs = robot_controller_parameters(self.robot)

    def initialize(self) -> list[str]:
        values = self.parameter_values
        problems = check_values(self.specs, values)
        if problems:
            return problems
        n = self.n
        settings, joints = law_gains_from_values(values, n)
        problems = settings.problems() + joint_gain_problems(joints, self.n)
        if problems:
            return problems
        try:
            nominal = RobotNominal(robot_from_values(self.robot, values), vector_value(values, "nominal_damping", n),
                                   vector_value(values, "nominal_friction", n), float(values["friction_smoothing"]),
                                   int(values["feedforward_velocity"]), int(values["held_torque_gain"]))
        except RobotDescriptionError as error:
            return [f"the nominal robot is not physical: {error}"]
        limit = vector_value(values, "tau_max", n) if values["clip_torque"] else None
        self.law = FoNftsmLaw(settings, nominal, joints, limit)
        self.output = initial_output(joints)
        return []
