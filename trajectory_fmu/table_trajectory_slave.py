"""TableTrajectory: a robot's joint reference from a table computed at build time (thin adapter).

The builder defines one subclass per motion in the FMU's slave module (its model identifier, e.g.
PandaPickPlaceTrajectory) whose `reference_json` holds the table (trajectory_fmu.table) and
`robot_json` the robot. Outputs as SineTrajectory's, one per joint; no parameters: the motion is the
FMU's (docs/tasks.md). After doStep(t, h) the outputs are the reference at t + h.
"""
from __future__ import annotations

import json

from ..robot_model.description import RobotDescription
from .sine_trajectory_slave import SineTrajectory
from .table import TableReference


class TableTrajectory(SineTrajectory):
    robot_json = ""                              # set by the builder's subclass: the robot it drives
    reference_json = ""                          # set by the builder's subclass: the motion's table
    description = "Joint reference from a table of quintic segments computed when the FMU was built " \
                  "(a user's waypoints, recorded motion or tool path), and its derivatives"

    def declare(self) -> None:
        robot = RobotDescription.from_dict(json.loads(self.robot_json))
        self.reference = TableReference.from_json(self.reference_json)
        self.n, self.specs = robot.n, ()

    def initialize(self) -> list[str]:
        self.time = self.start_time
        return []
