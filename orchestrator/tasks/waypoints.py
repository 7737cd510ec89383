"""Joint waypoints as a time-parametrised, jerk-limited motion (ruckig), sampled into a table.

From each waypoint to the next ruckig plans the time-optimal motion under the velocity,
acceleration and jerk limits (all joints arriving together), at rest at every waypoint, or, with
`pass_through = true`, passing the inner waypoints at a velocity (`via_velocities`) with zero
acceleration. A `time` column asks each waypoint at that time: the segment then takes exactly that
long (ruckig's minimum duration), refused when the limits need longer. ruckig's plan is a cubic in
time between the instants where a joint's jerk changes (its profile's phase boundaries): the table's
knots are those instants, so each interval's quintic, matching the plan's position, velocity and
acceleration at both ends (trajectory_fmu.table), is that cubic, and the table is the plan up to rounding.
"""
from __future__ import annotations

import math
from collections.abc import Sequence

from armcosim.robot_model.description import RobotDescription
from armcosim.trajectory_fmu.table import TableReference

from .limits import MotionLimits
from .motion_file import MotionError, MotionFile

#: Phase boundaries closer than this (s) are one knot: a quintic over a sliver would divide by its
#: length to the fifth power, and the motion over 1 us with a bounded jerk moves by under 1e-17 rad.
MIN_KNOT_GAP = 1e-6
#: How much longer than asked a segment may come out of the planner (s): its rounding, not a limit.
DURATION_TOLERANCE = 1e-9


def joint_columns(motion: MotionFile, robot: RobotDescription) -> list[int]:
    """The column of each joint, root to tip: the header names the description's joints or q1..qn."""
    names = robot.joint_names
    generic = tuple(f"q{i}" for i in range(1, robot.n + 1))
    for scheme in (names, generic):
        if set(motion.columns) & set(scheme):
            missing = [name for name in scheme if name not in motion.columns]
            unknown = [name for name in motion.columns if name not in scheme]
            if missing:
                raise MotionError(f"{motion.path}: no column for joint(s) {', '.join(missing)} (the header names "
                                  f"{', '.join(motion.columns)})")
            if unknown:
                raise MotionError(f"{motion.path}: column(s) {', '.join(unknown)} name no joint of {robot.name} "
                                  f"({', '.join(scheme)})")
            return [motion.columns.index(name) for name in scheme]
    raise MotionError(f"{motion.path}: the header ({', '.join(motion.columns)}) names no joint of {robot.name}: "
                      f"give {', '.join(names)} (or {', '.join(generic)})")


def check_in_limits(robot: RobotDescription, positions: Sequence[Sequence[float]], where) -> None:
    """Every waypoint inside [lower, upper] of each joint; where(row) names the row."""
    for k, row in enumerate(positions):
        for i, value in enumerate(row):
            if not robot.lower[i] <= value <= robot.upper[i]:
                raise MotionError(f"{where(k)}: {robot.joint_names[i]} = {value!r} is outside the joint's limits "
                                  f"[{robot.lower[i]:g}, {robot.upper[i]:g}]")


def via_velocities(positions: Sequence[Sequence[float]], velocity: Sequence[float]) -> list[list[float]]:
    """Per waypoint the velocity a pass-through motion has there: 0 at the first and last, and where a
    joint turns back or stops; else half the joint's velocity limit in the direction it moves, reduced
    to the smaller of the neighbouring distances per half second so that short moves stay short."""
    out = [[0.0] * len(velocity) for _ in positions]
    for k in range(1, len(positions) - 1):
        for i, limit in enumerate(velocity):
            before, after = positions[k][i] - positions[k - 1][i], positions[k + 1][i] - positions[k][i]
            if before * after > 0.0:
                out[k][i] = math.copysign(min(0.5 * limit, 2.0 * min(abs(before), abs(after))), after)
    return out


def plan_waypoints(robot: RobotDescription, positions: Sequence[Sequence[float]], times: Sequence[float] | None,
                   limits: MotionLimits, pass_through: bool, where) -> tuple[TableReference, float]:
    """The table of the motion through `positions` (a row per waypoint, root to tip), from rest at the
    first; and the largest deviation of the table from the plan at the middle of its intervals (rad).
    where(row) names a waypoint's row in messages."""
    try:
        from ruckig import InputParameter, Result, Ruckig, Trajectory
    except ImportError:
        raise MotionError("planning a motion through waypoints needs ruckig: pip install 'armcosim[tasks]'") from None
    n = robot.n
    if len(positions) < 2:
        raise MotionError(f"{where(0)}: a motion needs two or more waypoints (the first is the start)")
    check_in_limits(robot, positions, where)
    velocities = via_velocities(positions, limits.velocity) if pass_through else [[0.0] * n for _ in positions]
    planner, start = Ruckig(n), 0.0 if times is None else times[0]
    if start < 0.0:
        raise MotionError(f"{where(0)}: time = {start!r} is before the run's start (0 s)")
    sample_times, sample_p, sample_v, sample_a, plans = [], [], [], [], []
    for k in range(len(positions) - 1):
        request = InputParameter(n)
        request.current_position, request.current_velocity = list(positions[k]), velocities[k]
        request.current_acceleration = [0.0] * n
        request.target_position, request.target_velocity = list(positions[k + 1]), velocities[k + 1]
        request.target_acceleration = [0.0] * n
        request.max_velocity, request.max_acceleration = list(limits.velocity), list(limits.acceleration)
        request.max_jerk = list(limits.jerk)
        request.min_position, request.max_position = list(robot.lower), list(robot.upper)
        asked = None if times is None else times[k + 1] - times[k]
        if asked is not None:
            request.minimum_duration = asked
        plan = Trajectory(n)
        result = planner.calculate(request, plan)
        if result not in (Result.Working, Result.Finished):
            raise MotionError(f"{where(k + 1)}: no motion from the waypoint before within the limits ({result.name})")
        if asked is not None and plan.duration > asked + DURATION_TOLERANCE:
            raise MotionError(f"{where(k + 1)}: time = {times[k + 1]!r} comes too soon: the limits need "
                              f"{plan.duration:.6g} s from the waypoint before, not {asked:.6g} s")
        duration = plan.duration
        knots = phase_boundaries(plan, duration)
        for m, local in enumerate(knots):
            if m == 0 and k > 0:                     # a segment's first knot is the last one's end
                continue
            p, v, a = plan.at_time(local)
            sample_times.append(start + local)
            sample_p.append(p if m else list(positions[k]))
            sample_v.append(v if m else velocities[k])
            sample_a.append(a if m else [0.0] * n)
        sample_p[-1], sample_v[-1], sample_a[-1] = list(positions[k + 1]), velocities[k + 1], [0.0] * n
        plans.append((start, duration, plan))
        start += duration
    table = TableReference.from_samples(sample_times, sample_p, sample_v, sample_a)
    return table, _fit_error(table, plans)


def phase_boundaries(plan, duration: float) -> list[float]:
    """0, every instant in (0, duration) where a joint's jerk changes, and duration, merged closer than
    MIN_KNOT_GAP: the plan is one cubic per joint between two of them."""
    instants = set()
    for profile in plan.profiles[0]:
        elapsed = 0.0
        for phase in (*profile.brake.t, *profile.accel.t, *profile.t):
            elapsed += phase
            instants.add(elapsed)
    knots = [0.0]
    for t in sorted(instants):
        if MIN_KNOT_GAP <= t <= duration - MIN_KNOT_GAP and t - knots[-1] >= MIN_KNOT_GAP:
            knots.append(t)
    return knots + [duration]


def _fit_error(table: TableReference, plans) -> float:
    """The largest |table - plan| of q over the middles of the table's intervals (rad)."""
    worst, knots = 0.0, table.knots
    for start, duration, plan in plans:
        for k in range(len(knots) - 1):
            middle = 0.5 * (knots[k] + knots[k + 1])
            if start <= middle <= start + duration:
                planned = plan.at_time(middle - start)[0]
                worst = max(worst, max(abs(a - b) for a, b in zip(table.evaluate(middle)[0], planned)))
    return worst
