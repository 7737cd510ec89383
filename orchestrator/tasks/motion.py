"""A motion file read into the table a trajectory FMU carries: one reader per kind of motion."""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from armcosim.robot_model.description import RobotDescription, RobotDescriptionError
from armcosim.robot_model.kinematics import ToolFrame, tool_frame
from armcosim.trajectory_fmu.table import TableReference

from .limits import per_joint, motion_limits
from .motion_file import MotionError, read_motion_file


@dataclass(frozen=True)
class Motion:
    """A robot's motion, ready to be carried by a trajectory FMU."""

    name: str                          # from the file's name: names the FMU
    kind: str                          # waypoints | recorded | poses
    table: TableReference
    fit_error: float                   # the table's largest deviation from the planned motion (rad); 0: exact
    tool: ToolFrame | None             # poses: the tool link whose position error the run reports
    source: Path

    @property
    def start(self) -> tuple[float, ...]:
        """The joint positions the motion starts from (the plant starts there, at rest)."""
        return self.table.first

    @property
    def end_time(self) -> float:
        return self.table.end_time


def load_motion(path: Path, robot: RobotDescription, urdf: Path, tool: str | None = None,
                limits: dict | None = None) -> Motion:
    """The motion of the file for the robot (read from `urdf`); tool: the link of tool poses (default:
    the file's `tool` option, else the chain's last link); limits: --limits, over the file's."""
    from .waypoints import joint_columns, plan_waypoints

    motion = read_motion_file(path)
    options, limits = motion.options, dict(limits or {})
    pass_through = options.get("pass_through", False)
    if not isinstance(pass_through, bool):
        raise MotionError(f"{path}: pass_through = {pass_through!r} must be true or false")
    if motion.kind != "poses" and (tool is not None or "tool" in options):
        raise MotionError(f"{path}: a tool link (--tool, # tool = ...) goes with tool poses, not with "
                          f"{motion.kind} (the columns x, y, z, roll, pitch, yaw make tool poses)")
    if motion.kind == "recorded" and "pass_through" in options:
        raise MotionError(f"{path}: pass_through goes with waypoints and tool poses: a recorded motion is "
                          "followed as recorded")
    if motion.kind == "recorded":
        from .recorded import recorded_table

        columns = joint_columns(motion, robot)
        velocity = tuple(min(pair) for pair in zip(robot.velocity, per_joint(
            limits.get("velocity", options.get("velocity", math.inf)), "velocity", str(path), robot.n)))
        return Motion(Path(path).stem, motion.kind, recorded_table(motion, robot, columns, velocity), 0.0, None,
                      Path(path))
    plan_limits = motion_limits(robot, options, limits, str(path))
    frame = None
    if motion.kind == "poses":
        from .poses import pose_waypoints

        link = tool if tool is not None else options.get("tool")
        if link is not None and not isinstance(link, str):
            raise MotionError(f"{path}: tool = {link!r} must be a link's name")
        try:
            frame = tool_frame(urdf, robot, link)
        except RobotDescriptionError as error:
            raise MotionError(str(error)) from None
        positions = pose_waypoints(motion, robot, frame)
    else:
        columns = joint_columns(motion, robot)
        positions = [tuple(row[c] for c in columns) for row in motion.rows]
    table, fit_error = plan_waypoints(robot, positions, motion.times, plan_limits, pass_through, motion.where)
    return Motion(Path(path).stem, motion.kind, table, fit_error, frame, Path(path))
