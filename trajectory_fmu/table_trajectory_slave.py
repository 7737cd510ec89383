"""TableTrajectory: a robot's joint reference from a table computed at build time (thin adapter).

The builder defines one subclass per motion in the FMU's slave module (its model identifier, e.g.
PandaPickPlaceTrajectory) whose `reference_json` holds the table (trajectory_fmu.table) and
`robot_json` the robot. Outputs as SineTrajectory's, one per joint; one parameter, `delay`: the
reference at t is the table's at t - delay (docs/tasks.md). After doStep(t, h) the outputs are the
reference at t + h.
"""
from __future__ import annotations

import json

from ..parameter_table.parameter_spec import ParameterSpec, check_values

from ..robot_model.description import RobotDescription
from .reference import JointReference
from .sine_trajectory_slave import SineTrajectory
from .table import TableReference


TABLE_PARAMETERS = (ParameterSpec("delay", 0.0, "How long after the table's times the motion runs: the "
                                               "reference at t is the table's at t - delay", unit="s",
                                    minimum=0.0),)


class TableTrajectory(SineTrajectory):
    robot_json = ""                              # set by the builder's subclass: the robot it drives
    reference_json = ""                          # set by the builder's subclass: the motion's table
    description = "Joint reference from a table of quintic segments computed when the FMU was built " \
                  "(a user's waypoints, recorded motion or tool path), and its derivatives"

    def declare(self) -> None:
        robot = RobotDescription.from_dict(json.loads(self.robot_json))
        self.reference: JointReference = TableReference.from_json(self.reference_json)
        self.n, self.specs, self.delay = robot.n, TABLE_PARAMETERS, 0.0

    def initialize(self) -> list[str]:
        problems = check_values(self.specs, self.parameter_values)
        if problems:
            return problems
        self.delay = float(self.parameter_values["delay"])
        self.time = self.start_time
        return []

    def compute_outputs(self) -> list[float]:
        position, velocity, acceleration = self.reference.evaluate(self.time - self.delay)
        return [*position, *velocity, *acceleration]
