"""A robot's nominal inertial parameters as FMU parameters, and the defaults its joint limits give.

The plant and the controller FMUs of a robot both declare the body of every joint as parameters
(mass[i], com_x[i] .. com_z[i], ixx[i] .. izz[i], in joint i's frame) and gravity g, with the
description's values as defaults, so that a toolchain can set its own estimate; the kinematics
(origins, axes) stay constants of the FMU (docs/robots.md).
"""
from __future__ import annotations

import functools
import math
from dataclasses import replace
from collections.abc import Mapping, Sequence

from ..parameter_table.parameter_spec import ParameterSpec, vector_specs, vector_value
from .description import RobotDescription
from .dynamics import gravity_forces, inertia_matrix

COM_NAMES = ("com_x", "com_y", "com_z")
INERTIA_NAMES = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
#: |reference amplitude| at most this (rad or m) where the limits allow more (docs/robots.md).
REFERENCE_AMPLITUDE = 0.5
#: The share of a joint's range [lower, upper] that the default reference sweeps (0.4: 80 % of the half range).
RANGE_SHARE = 0.4
#: The share of a joint's velocity limit that the default reference's peak speed may reach.
VELOCITY_SHARE = 0.8
#: The default reference's angular frequency (rad/s): slower than the paper's 3 rad/s, so that the
#: reference asks torques within a real arm's effort limits (docs/robots.md).
ANGULAR_FREQUENCY = 1.0
#: The default disturbance, the paper's 1 + 0.5 sin(2 pi t) read as a joint acceleration (rad/s2) on
#: every joint along the default motion (default_motion.fitted_disturbance_torque, docs/robots.md).
DISTURBANCE_OFFSET = 1.0            # rad/s2
DISTURBANCE_AMPLITUDE = 0.5         # rad/s2
#: The share of a joint's effort limit the default motion may ask at its start pose (estimate_load)
#: before the start pose leaves the middle of the ranges for one that asks less (start_pose).
EFFORT_SHARE = 0.8
#: The offsets start_pose tries per joint, evenly over where the reference stays inside the limits.
_OFFSET_CANDIDATES = 13


def inertial_parameters(robot: RobotDescription) -> tuple[ParameterSpec, ...]:
    """mass[i], com_x[i] .. com_z[i], ixx[i] .. izz[i] and g with the description's values as defaults."""
    n = robot.n
    specs = list(vector_specs("mass", n, robot.mass, "Nominal mass of the body joint i moves", unit="kg",
                              minimum=0.0))
    for k, name in enumerate(COM_NAMES):
        specs += vector_specs(name, n, [c[k] for c in robot.com],
                              f"Nominal centre of mass, {name[-1]} in joint i's frame", unit="m")
    for k, name in enumerate(INERTIA_NAMES):
        specs += vector_specs(name, n, [inertia[k] for inertia in robot.inertia],
                              f"Nominal inertia {name} about the centre of mass, joint i's frame", unit="kg.m2")
    specs.append(ParameterSpec("g", robot.gravity, "Gravitational acceleration along -z of the root link",
                               unit="m/s2", minimum=0.0))
    return tuple(specs)


def robot_from_values(robot: RobotDescription, values: Mapping[str, float]) -> RobotDescription:
    """The description with the bodies and gravity of inertial_parameters values (checked again:
    a RobotDescriptionError names the joint whose body is not physical)."""
    n = robot.n
    coms = [vector_value(values, name, n) for name in COM_NAMES]
    inertias = [vector_value(values, name, n) for name in INERTIA_NAMES]
    return replace(robot, mass=vector_value(values, "mass", n),
                   com=tuple(tuple(c[i] for c in coms) for i in range(n)),
                   inertia=tuple(tuple(x[i] for x in inertias) for i in range(n)),
                   gravity=float(values["g"]))


def middle_of_limits(robot: RobotDescription) -> tuple[float, ...]:
    """Per joint the middle of [lower, upper], 0 where a limit is absent: the default start and offset."""
    return tuple((lower + upper) / 2.0 if math.isfinite(lower) and math.isfinite(upper) else 0.0
                 for lower, upper in zip(robot.lower, robot.upper))


def reference_amplitudes(robot: RobotDescription) -> tuple[float, ...]:
    """Per joint min(REFERENCE_AMPLITUDE, RANGE_SHARE (upper - lower), VELOCITY_SHARE velocity / ANGULAR_FREQUENCY):
    about the middle, inside the position limits, at a peak speed inside the velocity limit (an absent
    limit bounds nothing)."""
    return tuple(min(REFERENCE_AMPLITUDE, RANGE_SHARE * (upper - lower) if math.isfinite(upper - lower) else math.inf,
                     VELOCITY_SHARE * velocity / ANGULAR_FREQUENCY)
                 for lower, upper, velocity in zip(robot.lower, robot.upper, robot.velocity))


def estimate_load(robot: RobotDescription, pose: Sequence[float]) -> list[float]:
    """Per joint the share of its effort limit the default motion about `pose` asks, estimated as
    |G_i| + sum_j |M_ij| (A_j w^2 + offset + amplitude of the disturbance) + D_i A_i w + F_i over
    effort_i: gravity, the reference's and the disturbance's accelerations through M at their
    peaks, and the joint's damping and friction at the reference's peak speed (0 without a limit)."""
    inertia, gravity = inertia_matrix(robot, list(pose)), gravity_forces(robot, list(pose))
    amplitudes = reference_amplitudes(robot)
    acceleration = [a * ANGULAR_FREQUENCY * ANGULAR_FREQUENCY + DISTURBANCE_OFFSET + DISTURBANCE_AMPLITUDE
                    for a in amplitudes]
    return [(abs(gravity[i]) + sum(abs(inertia[i][j]) * acceleration[j] for j in range(robot.n))
             + robot.damping[i] * amplitudes[i] * ANGULAR_FREQUENCY + robot.friction[i]) / robot.effort[i]
            if math.isfinite(robot.effort[i]) else 0.0 for i in range(robot.n)]


@functools.lru_cache(maxsize=16)          # the plant, its disturbance and the trajectory all ask
def start_pose(robot: RobotDescription) -> tuple[float, ...]:
    """The default start pose, the default reference's offset: the middle of each joint's range
    (middle_of_limits) where the motion about it asks at most EFFORT_SHARE of every joint's effort
    limit (estimate_load); else, joint by joint from the root, twice over, the offset among
    _OFFSET_CANDIDATES, spread over where the reference stays a twentieth of the range inside the
    limits (an unlimited joint: over [-pi, pi]), that lowers the worst share most. Deterministic:
    the same description gives the same pose."""
    pose = list(middle_of_limits(robot))
    worst = max(estimate_load(robot, pose))
    if worst <= EFFORT_SHARE:
        return tuple(pose)
    amplitudes = reference_amplitudes(robot)
    for _ in range(2):
        for i in range(robot.n):
            lower, upper = robot.lower[i], robot.upper[i]
            if math.isfinite(upper - lower):
                margin = amplitudes[i] + 0.05 * (upper - lower)
                low, high = lower + margin, upper - margin
            else:
                low, high = -math.pi, math.pi
            for k in range(_OFFSET_CANDIDATES):
                trial = list(pose)
                trial[i] = low + (high - low) * k / (_OFFSET_CANDIDATES - 1)
                share = max(estimate_load(robot, trial))
                if share < worst:
                    pose, worst = trial, share
    return tuple(pose)
