"""The limits a motion is planned within: the description's velocity limits, and acceleration and
jerk limits from the motion file or the command line (the command line wins)."""
from __future__ import annotations

import math
from dataclasses import dataclass

from armcosim.robot_model.description import RobotDescription

from .motion_file import MotionError

#: The keys of --limits KEY=VALUE,... and of the motion file's options that set a limit.
LIMIT_KEYS = ("velocity", "acceleration", "jerk")


@dataclass(frozen=True)
class MotionLimits:
    velocity: tuple[float, ...]        # rad/s (m/s for a prismatic joint), per joint
    acceleration: tuple[float, ...]    # rad/s2
    jerk: tuple[float, ...]            # rad/s3


def parse_limits(text: str) -> dict[str, float]:
    """--limits acceleration=4,jerk=40 (velocity=... lowers the description's velocity limits)."""
    limits = {}
    for part in text.split(","):
        key, equals, value = part.partition("=")
        key = key.strip()
        if key not in LIMIT_KEYS or not equals:
            raise MotionError(f"--limits {text!r}: give KEY=VALUE pairs separated by commas, KEY one of "
                              f"{', '.join(LIMIT_KEYS)}")
        try:
            limits[key] = float(value)
        except ValueError:
            raise MotionError(f"--limits {key}={value.strip()!r} is not a number") from None
    return limits


def per_joint(value: object, key: str, where: str, n: int) -> tuple[float, ...]:
    """A limit as n numbers > 0 (one number: the same for every joint); a velocity may be inf."""
    values = value if isinstance(value, list) else [value] * n
    if len(values) != n:
        raise MotionError(f"{where}: {key} has {len(values)} values for {n} joints (give one, or one per joint)")
    out = []
    for v in values:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or math.isnan(v) or not v > 0 or \
                (math.isinf(v) and key != "velocity"):
            raise MotionError(f"{where}: {key} = {v!r} must be a finite number > 0")
        out.append(float(v))
    return tuple(out)


def motion_limits(robot: RobotDescription, file_options: dict, given: dict, where: str) -> MotionLimits:
    """The limits of a planned motion; refused when a limit is missing, zero, negative or not finite."""
    values = {}
    for key in LIMIT_KEYS:
        source = "--limits" if key in given else where
        value = given.get(key, file_options.get(key))
        if value is None:
            if key == "velocity":
                continue
            raise MotionError(f"{where}: no {key} limit: state it in the file (# {key} = ...) or on the command "
                              f"line (--limits {key}=...), in rad/s{2 if key == 'acceleration' else 3}")
        values[key] = per_joint(value, key, source, robot.n)
    velocity = tuple(min(pair) for pair in zip(robot.velocity, values.get("velocity", robot.velocity)))
    for i, v in enumerate(velocity):
        if not (math.isfinite(v) and v > 0):
            raise MotionError(f"{where}: joint {robot.joint_names[i]} has no velocity limit in the description: "
                              "give one (# velocity = ... or --limits velocity=...)")
    return MotionLimits(velocity, values["acceleration"], values["jerk"])
