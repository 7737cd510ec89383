"""RobotArm: the true manipulator of a robot description as an FMI 2.0 co-simulation slave (thin adapter).

The builder defines one subclass per robot in the FMU's slave module (its model identifier, e.g.
Ur5eArm) whose `robot_json` holds the description (RobotDescription.to_dict as JSON): the FMU
carries its robot, no path to a URDF file. Variables as TwoLinkArm's, one per joint (docs/robots.md):
inputs tau[i]; outputs q[i], dq[i] (the state at the communication point) and ddq[i], d[i] (direct
feedthrough of every tau[j]), computed when first read after the state or the torque changed.
"""
from __future__ import annotations

import json
from math import isfinite

from ..fmu_support.parameter_spec import check_values, vector_value
from ..robot_model.joint_labels import RobotJointElements
from ..fmu_support.slave_base import all_within
from ..robot_model.description import RobotDescription, RobotDescriptionError
from ..robot_model.dynamics import NotPositiveDefinite
from .integrator import integrate_fixed_step
from .robot_parameters import robot_plant_from_values, robot_plant_parameters
from .robot_plant import DAMPING_STEP_LIMIT, stiff_substeps
from .plant_slave import DIVERGENCE_LIMIT, PlantSlave


class RobotArm(RobotJointElements, PlantSlave):
    robot_json = ""                              # set by the builder's subclass: the robot it simulates
    description = "Serial manipulator from a robot description: nominal arm with relative model error, " \
                  "joint friction, external disturbance, RK4 with torque held"

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.robot = RobotDescription.from_dict(json.loads(self.robot_json))
        n = self.n = self.robot.n
        self.specs = robot_plant_parameters(self.robot)
        self.state = (0.0,) * (2 * n)            # q_1..q_n, dq_1..dq_n
        self.time = 0.0
        self.plant = None
        self.substeps = 1
        self._held = None                        # (force, derivative) of the plant for the torque now held
        self._first = None                       # (time, state, derivative there) of the last feedthrough
        self.register_parameters(self.specs)
        self.register_inputs("tau", n, "N.m", "Joint torque")
        self.register_outputs("q", n, "rad", "Joint position")
        self.register_outputs("dq", n, "rad/s", "Joint velocity")
        torque = tuple(f"tau[{i}]" for i in range(1, n + 1))
        self.register_outputs("ddq", n, "rad/s2", "Joint acceleration", depends_on=torque)
        self.register_outputs("d", n, "rad/s2", "True lumped disturbance ddq - M0^-1 (tau - C0 dq - G0) "
                              "(diagnostic for the observer)", depends_on=torque)

    def initialize(self) -> list[str]:
        values = self.parameter_values
        problems = check_values(self.specs, values)
        if problems:
            return problems
        try:
            self.plant = robot_plant_from_values(self.robot, values)
        except RobotDescriptionError as error:
            return [f"the nominal robot is not physical: {error}"]
        self.substeps = int(values["substeps"])
        self._held = None
        self.state = vector_value(values, "q0", self.n) + vector_value(values, "dq0", self.n)
        self.time = self.start_time
        return []

    def inputs_changed(self) -> None:
        self._held = self._outputs = self._first = None

    def compute_outputs(self) -> list[float]:
        rest = [0.0] * (2 * self.n)
        if self.plant is None:        # before initialisation: the initial state from parameters, at rest
            values = self.parameter_values
            return [*vector_value(values, "q0", self.n), *vector_value(values, "dq0", self.n), *rest]
        if self.failed:
            return [*self.state, *rest]
        n, state = self.n, self.state
        force, _ = self._held_model()
        ddq, d = self.plant.feedthrough(self.time, state[:n], state[n:], self.input_values, force)
        # RK4's first stage of the coming step is this derivative: the step takes it (the same numbers)
        self._first = (self.time, state, (*state[n:], *ddq))
        return [*state, *ddq, *d]                                       # q, dq, ddq, d

    def _held_model(self):
        """(force, derivative) of the plant for the torque now held; built once per torque (step and
        feedthrough share them)."""
        if self._held is None:
            tau = self.input_values
            self._held = (self.plant.held_torque_force(tau), self.plant.held_torque_derivative(tau))
        return self._held

    def step(self, current_time: float, step_size: float) -> str | None:
        # current_time is where the last step ended (self.time): the base's do_step checks it.
        if not all(map(isfinite, self.input_values)):
            return f"torque input tau = {self.input_values!r} is not finite"
        known = self._first
        first = known[2] if known is not None and known[0] == current_time and known[1] is self.state else None
        stiffness = self.plant.stiffness(self.state[:self.n])
        substeps = stiff_substeps(stiffness, step_size, self.substeps)
        try:
            state = integrate_fixed_step(self._held_model()[1], current_time, self.state, step_size, substeps, first)
        except NotPositiveDefinite as error:          # an RK4 stage reached a state that is no longer finite
            return (f"the state diverged within the step from (q, dq) = {self.state!r} ({error})"
                    + divergence_cause(stiffness, step_size, substeps))
        if not all_within(state, DIVERGENCE_LIMIT):
            return f"the state diverged to (q, dq) = {state!r}" + divergence_cause(stiffness, step_size, substeps)
        self.state = state
        self.time = current_time + step_size
        self._outputs = self._first = None
        return None


def divergence_cause(stiffness: float, step: float, substeps: int) -> str:
    """What a diverged step most likely means, and the parameter to change."""
    if stiffness > 0.0 and step / substeps * stiffness > DAMPING_STEP_LIMIT:
        return (f"; the joint damping is too stiff for the step: its fastest mode decays at up to "
                f"{stiffness:.3g} 1/s, RK4 with {substeps} sub-steps of {step / substeps:.3g} s needs h lambda < 2.785: "
                "lower damping[i] on the light links or the communication step")
    return (f" after {substeps} RK4 sub-step(s) of {step / substeps:.3g} s; the likely cause is a torque input "
            "that grows without bound (a controller that lost the arm): check the controller's gains and "
            "tau, or raise substeps if the arm is stiff")
