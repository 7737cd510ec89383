"""A recorded motion (a `time` column and the joints) followed as recorded: the cubic spline through
the samples (scipy's CubicSpline, not-a-knot ends), twice continuously differentiable, its velocity and
acceleration the spline's derivatives; as a table its quintics are that spline's cubics."""
from __future__ import annotations

from armcosim.robot_model.description import RobotDescription
from armcosim.trajectory_fmu.table import TableReference

from .motion_file import MotionError, MotionFile
from .waypoints import check_in_limits

#: A spline velocity above the joint's limit by more than this share is refused: the recording asks more
#: than the description allows.
VELOCITY_MARGIN = 1e-9


def recorded_table(motion: MotionFile, robot: RobotDescription, columns: list[int],
                   velocity_limits: tuple[float, ...]) -> TableReference:
    """The table of the recorded motion; refused without a time column, with fewer than two rows, a
    sample outside the joint limits, or a spline velocity at a sample above the joint's velocity limit
    (the description's, or lower ones given)."""
    import numpy as np
    try:
        from scipy.interpolate import CubicSpline
    except ImportError:
        raise MotionError("interpolating a recorded motion needs scipy: pip install 'armcosim[tasks]'") from None

    if motion.times is None:
        raise MotionError(f"{motion.path}: a recorded motion needs a time column (s)")
    if len(motion.rows) < 2:
        raise MotionError(f"{motion.path}: a recorded motion needs two or more rows")
    if motion.times[0] < 0.0:
        raise MotionError(f"{motion.where(0)}: time = {motion.times[0]!r} is before the run's start (0 s)")
    positions = [[row[c] for c in columns] for row in motion.rows]
    check_in_limits(robot, positions, motion.where)
    spline = CubicSpline(np.asarray(motion.times), np.asarray(positions), axis=0)
    velocity, acceleration = spline(motion.times, 1), spline(motion.times, 2)
    for k, row in enumerate(velocity):
        for i, v in enumerate(row):
            if abs(v) > velocity_limits[i] * (1.0 + VELOCITY_MARGIN):
                raise MotionError(f"{motion.where(k)}: the recording moves {robot.joint_names[i]} at {v:.6g} "
                                  f"rad/s, over its velocity limit {velocity_limits[i]:g}")
    return TableReference.from_samples(list(motion.times), positions, velocity.tolist(), acceleration.tolist())
