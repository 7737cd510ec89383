"""A robot scenario on a motion: `[robot] reference = "MOTION.csv"` (or `run --robot R --reference M`).

The robot's default scenario (armcosim.robot_scenario) with its trajectory instance on the motion's
trajectory FMU, the plant starting at the motion's first position at rest, and the run stopping at the
motion's end (rounded up to a whole millisecond, the default step); the scenario file may override each.
"""
from __future__ import annotations

import math
from pathlib import Path

from armcosim.builder.robot_fmus import motion_file_name
from armcosim.master.scenario import ScenarioError, shown
from armcosim.robot_model.description import RobotDescription

from .limits import LIMIT_KEYS
from .motion import Motion, load_motion
from .motion_file import MotionError


def motion_scenario(base: dict, robot: RobotDescription, prefix: str, urdf: Path, table: dict, path: Path) -> Motion:
    """Read the motion of the [robot] table (reference, tool, limits) and set it into the base data."""
    reference, tool, limits = table.get("reference"), table.get("tool"), table.get("limits", {})
    if not isinstance(reference, str):
        raise ScenarioError(f"{path}: robot.reference = {shown(reference)} must be a motion file's name")
    if tool is not None and not isinstance(tool, str):
        raise ScenarioError(f"{path}: robot.tool = {shown(tool)} must be a link's name")
    if not isinstance(limits, dict) or not set(limits) <= set(LIMIT_KEYS):
        raise ScenarioError(f"{path}: robot.limits = {shown(limits)} must be a table of {', '.join(LIMIT_KEYS)}")
    file = Path(reference) if Path(reference).is_absolute() else Path(path).parent / reference
    try:
        motion = load_motion(file, robot, urdf, tool, limits)
    except MotionError as error:
        raise ScenarioError(str(error)) from None
    step = base["simulation"]["step_size"]
    base["simulation"]["stop_time"] = max(step, math.ceil(motion.end_time / step - 1e-6) * step)
    base["instances"]["trajectory"]["fmu"] = motion_file_name(prefix, motion.name)
    base["instances"]["plant"]["parameters"] = {f"q0[{i}]": q for i, q in enumerate(motion.start, start=1)}
    return motion
