"""Tool poses (x, y, z in m, roll, pitch, yaw in rad, of a link in the root frame) as joint waypoints:
inverse kinematics of each pose by damped least squares from the previous solution (the first from
the middle of the joint ranges), an unreachable pose refused with its row named."""
from __future__ import annotations

from armcosim.robot_model.description import RobotDescription
from armcosim.robot_model.kinematics import ToolFrame, pose_rotation, solve_ik
from armcosim.robot_model.parameters import middle_of_limits

from .motion_file import POSE_COLUMNS, MotionError, MotionFile

#: An IK solution is accepted when the tool is within this of the pose (m, and rad for the rotation).
POSE_TOLERANCE = 1e-6


def pose_waypoints(motion: MotionFile, robot: RobotDescription, tool: ToolFrame) -> list[tuple[float, ...]]:
    """The joint positions of every pose row, inside the joint limits."""
    unknown = [name for name in motion.columns if name not in POSE_COLUMNS]
    missing = [name for name in POSE_COLUMNS if name not in motion.columns]
    if missing or unknown:
        raise MotionError(f"{motion.path}: tool poses need the columns {', '.join(POSE_COLUMNS)} (and an optional "
                          f"time); " + (f"missing {', '.join(missing)}" if missing else f"unknown {', '.join(unknown)}"))
    index = [motion.columns.index(name) for name in POSE_COLUMNS]
    start, waypoints = middle_of_limits(robot), []
    for k, row in enumerate(motion.rows):
        x, y, z, roll, pitch, yaw = (row[i] for i in index)
        solution = solve_ik(robot, tool, (x, y, z), pose_rotation(roll, pitch, yaw), start)
        if not solution.converged and (solution.position_error > POSE_TOLERANCE
                                       or solution.rotation_error > POSE_TOLERANCE):
            raise MotionError(f"{motion.where(k)}: the pose of {tool.link} is unreachable inside the joint limits "
                              f"(the closest found is {solution.position_error * 1e3:.3g} mm and "
                              f"{solution.rotation_error:.3g} rad away)")
        waypoints.append(solution.q)
        start = solution.q
    return waypoints
