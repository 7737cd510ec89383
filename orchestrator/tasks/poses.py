"""Tool poses (x, y, z in m, roll, pitch, yaw in rad, of a link in the root frame) as joint waypoints:
inverse kinematics of each pose by damped least squares from the previous solution (the first from
the middle of the joint ranges). When that does not converge, from RETRIES more starts spread over
the joint ranges (a fixed sequence: the same file gives the same motion), the solution nearest the
previous one taken; a pose none of them reaches is unreachable and refused with its row named."""
from __future__ import annotations

from armcosim.robot_model.description import RobotDescription
from armcosim.robot_model.kinematics import ToolFrame, pose_rotation, solve_ik
from armcosim.robot_model.parameters import middle_of_limits

from .motion_file import POSE_COLUMNS, MotionError, MotionFile

#: An IK solution is accepted when the tool is within this of the pose (m, and rad for the rotation).
POSE_TOLERANCE = 1e-6
#: Further starts tried for a pose the previous solution does not lead to.
RETRIES = 12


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
        solution = pose_solution(robot, tool, (x, y, z), pose_rotation(roll, pitch, yaw), start)
        if not reached(solution):
            raise MotionError(f"{motion.where(k)}: the pose of {tool.link} is unreachable inside the joint limits "
                              f"(the closest found is {solution.position_error * 1e3:.3g} mm and "
                              f"{solution.rotation_error:.3g} rad away)")
        waypoints.append(solution.q)
        start = solution.q
    return waypoints


def reached(solution) -> bool:
    return solution.position_error <= POSE_TOLERANCE and solution.rotation_error <= POSE_TOLERANCE


def pose_solution(robot: RobotDescription, tool: ToolFrame, position, rotation, previous):
    """The IK solution from `previous`, else the one nearest it from RETRIES starts spread over the
    ranges (infinite ranges taken as [-pi, pi]); the closest miss when none reaches the pose."""
    import numpy as np

    first = solve_ik(robot, tool, position, rotation, previous)
    if reached(first):
        return first
    lower = np.array([lo if np.isfinite(lo) else -np.pi for lo in robot.lower])
    upper = np.array([hi if np.isfinite(hi) else np.pi for hi in robot.upper])
    generator = np.random.default_rng(20240601)
    found, best = [], first
    for _ in range(RETRIES):
        solution = solve_ik(robot, tool, position, rotation, generator.uniform(lower, upper))
        if reached(solution):
            found.append(solution)
        elif solution.position_error < best.position_error:
            best = solution
    if not found:
        return best
    return min(found, key=lambda s: float(np.sum((np.asarray(s.q) - np.asarray(previous)) ** 2)))
