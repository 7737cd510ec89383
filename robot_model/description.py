"""A serial manipulator as the dynamics need it: the model, whatever file it was read from.

RobotDescription keeps per actuated joint the fixed transform from the previous joint's frame, the
axis, and the rigid body the joint moves (its child link with everything fixed or locked to it), all
in joint frames, and checks that the numbers give a robot; the per-step algorithms in dynamics.py
read the constants it precomputes once (`joint_constants`), plain floats in a fixed order that the C
twin (native/models/robot/robot_dynamics.c) reproduces operation for operation.

The readers stand apart from the model and each build one RobotDescription: urdf_reader (URDF),
mjcf_reader (MJCF, through MuJoCo's compiler) and xacro_reader (xacro, expanded to URDF first).
"""
from __future__ import annotations

import math
from dataclasses import MISSING, dataclass, fields, replace
from functools import cached_property
from typing import Any, NamedTuple
from collections.abc import Mapping

from .rotations import Inertia6, Rotation, Vector3, is_positive_definite, is_rotation

#: The joint types of the model (a URDF's continuous joint is a revolute one without limits).
JOINT_TYPES = ("revolute", "prismatic")
AXIS_TOLERANCE = 1e-9      # |axis| - 1 allowed in a description built by hand (load_urdf normalises)


class JointConstants(NamedTuple):
    """What every dynamics step reads of one joint, computed once (joint_constants_of); a tuple, so the
    per-step code unpacks it positionally in this order."""

    revolute: bool
    big_u: Rotation            # U = u a^T
    big_v: Rotation            # V = R0 - U
    big_w: Rotation            # W = R0 [a]x
    origin_rotation: Rotation  # R0
    origin_translation: Vector3  # p
    axis: Vector3              # a, in the joint's own frame
    parent_axis: Vector3       # u = R0 a, in the parent's frame
    mass: float                # m
    first_moment: Vector3      # h = m c
    origin_inertia: Inertia6   # Io, about the joint frame's origin


class RobotDescriptionError(ValueError):
    """A robot description refused, with the element (link, joint, attribute) that is wrong."""


@dataclass(frozen=True)
class RobotDescription:
    """The constant data of a serial manipulator: per actuated joint, root to tip."""

    name: str
    joint_names: tuple[str, ...]
    joint_types: tuple[str, ...]
    origin_rotation: tuple[Rotation, ...]
    origin_translation: tuple[Vector3, ...]
    axis: tuple[Vector3, ...]
    mass: tuple[float, ...]
    com: tuple[Vector3, ...]
    inertia: tuple[Inertia6, ...]
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    effort: tuple[float, ...]
    velocity: tuple[float, ...]
    damping: tuple[float, ...]
    friction: tuple[float, ...]
    gravity: float = 9.81
    source: str = ""
    #: Rotor inertia reflected to each joint (kg.m2 or kg), added to M's diagonal; () for none (a
    #: URDF has none; an MJCF model's joints may give it).
    armature: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        problems = self.problems()
        if problems:
            raise RobotDescriptionError("; ".join(problems))

    @property
    def n(self) -> int:
        """The number of actuated joints."""
        return len(self.joint_names)

    def problems(self) -> list[str]:
        """Why these numbers give no robot (empty when they do), each naming the joint."""
        n = len(self.joint_names)
        if n == 0:
            return [f"robot {self.name}: no actuated joint"]
        found = [f"robot {self.name}: {f.name} has {len(getattr(self, f.name))} entries for {n} joints"
                 for f in fields(self) if f.name not in ("name", "joint_names", "gravity", "source")
                 and len(getattr(self, f.name)) != n and not (f.name == "armature" and not self.armature)]
        if found:
            return found
        sizes = {"origin_rotation": 9, "origin_translation": 3, "axis": 3, "com": 3, "inertia": 6}
        found = [f"joint {self.joint_names[i]}: {name} has {len(getattr(self, name)[i])} numbers, not {size}"
                 for name, size in sizes.items() for i in range(n) if len(getattr(self, name)[i]) != size]
        if found:
            return found
        if len(set(self.joint_names)) != n:
            found.append(f"robot {self.name}: joint names repeat: {', '.join(self.joint_names)}")
        if not (math.isfinite(self.gravity) and self.gravity >= 0.0):
            found.append(f"robot {self.name}: gravity = {self.gravity!r} must be finite and >= 0")
        for i, joint in enumerate(self.joint_names):
            found += [f"joint {joint}: {text}" for text in self._joint_problems(i)]
        return found

    def _joint_problems(self, i: int) -> list[str]:
        found = []
        if self.joint_types[i] not in JOINT_TYPES:
            found.append(f"type {self.joint_types[i]!r} is not one of {', '.join(JOINT_TYPES)}")
        numbers = {"origin rotation": self.origin_rotation[i], "origin translation": self.origin_translation[i],
                   "axis": self.axis[i], "centre of mass": self.com[i], "inertia": self.inertia[i]}
        for label, values in numbers.items():
            if not all(math.isfinite(x) for x in values):
                found.append(f"{label} {tuple(values)} is not finite")
        if found:
            return found
        norm = math.sqrt(sum(x * x for x in self.axis[i]))
        if abs(norm - 1.0) > AXIS_TOLERANCE:
            found.append(f"axis {tuple(self.axis[i])} is not a unit vector (length {norm!r})")
        if not is_rotation(self.origin_rotation[i]):
            found.append(f"origin rotation {tuple(self.origin_rotation[i])} is not a rotation matrix")
        mass = self.mass[i]
        if not (math.isfinite(mass) and mass >= 0.0):
            found.append(f"mass = {mass!r} must be finite and >= 0")
        elif mass > 0.0 and any(self.inertia[i]) and not is_positive_definite(self.inertia[i]):
            found.append(f"inertia {tuple(self.inertia[i])} is not positive definite (nor zero: a point mass)")
        elif mass == 0.0 and any(self.inertia[i]):
            found.append(f"inertia {tuple(self.inertia[i])} of a body without mass must be zero")
        if not self.lower[i] <= self.upper[i]:
            found.append(f"lower limit {self.lower[i]!r} exceeds upper limit {self.upper[i]!r}")
        for label, value in (("effort", self.effort[i]), ("velocity", self.velocity[i])):
            if not value > 0.0:
                found.append(f"{label} limit = {value!r} must be > 0 (inf: none)")
        for label, value in (("damping", self.damping[i]), ("friction", self.friction[i]),
                             *((("armature", self.armature[i]),) if self.armature else ())):
            if not (math.isfinite(value) and value >= 0.0):
                found.append(f"{label} = {value!r} must be finite and >= 0")
        return found

    def scaled(self, factor: float) -> RobotDescription:
        """The same robot with every mass and inertia (and rotor inertia) times factor (centres kept):
        M, C, G scale by factor.

        The plant's true arm is the nominal one over 1 - model_error (the error of the controller's model).
        """
        if not (math.isfinite(factor) and factor > 0.0):
            raise RobotDescriptionError(f"robot {self.name}: scale factor = {factor!r} must be finite and > 0")
        return replace(self, mass=tuple(m * factor for m in self.mass),
                       inertia=tuple(tuple(x * factor for x in row) for row in self.inertia),
                       armature=tuple(a * factor for a in self.armature))

    def to_dict(self) -> dict[str, Any]:
        """The description as JSON-able values (absent limits, +-inf, as None)."""
        out: dict[str, Any] = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "armature" and not value:
                continue                      # none: the description as it was written before armature
            if f.name in _LIMITS:
                out[f.name] = [None if math.isinf(x) else x for x in value]
            elif isinstance(value, tuple):
                out[f.name] = [list(x) if isinstance(x, tuple) else x for x in value]
            else:
                out[f.name] = value
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> RobotDescription:
        """The description that to_dict wrote (checked again)."""
        missing = [f.name for f in fields(cls) if f.name not in data and f.default is MISSING]
        unknown = sorted(set(data) - {f.name for f in fields(cls)})
        if missing or unknown:
            raise RobotDescriptionError(f"robot description: missing {missing}, unknown {unknown}")
        values: dict[str, Any] = {}
        for f in fields(cls):
            if f.name in data:
                try:
                    values[f.name] = _field_value(f.name, data[f.name])
                except (TypeError, ValueError):
                    raise RobotDescriptionError(f"robot description: {f.name} = {data[f.name]!r} is not "
                                                "what to_dict writes") from None
        return cls(**values)

    @cached_property
    def joint_constants(self) -> tuple[JointConstants, ...]:
        """Per joint, what every dynamics step reads; computed once (see joint_constants_of)."""
        return tuple(joint_constants_of(self, i) for i in range(self.n))


_LIMITS = {"lower": -math.inf, "upper": math.inf, "effort": math.inf, "velocity": math.inf}


def _field_value(name: str, value: Any) -> Any:
    """One field of RobotDescription from its to_dict form."""
    if name in _LIMITS:
        return tuple(_LIMITS[name] if x is None else float(x) for x in value)
    if name in ("name", "source"):
        return str(value)
    if name == "gravity":
        return float(value)
    if name in ("joint_names", "joint_types"):
        return tuple(str(x) for x in value)
    if name in ("mass", "damping", "friction", "armature"):
        return tuple(float(x) for x in value)
    return tuple(tuple(float(x) for x in row) for row in value)


def joint_constants_of(robot: RobotDescription, i: int) -> JointConstants:
    """(revolute, U, V, W, R0, p, a, u, m, h, Io) of joint i, the constants of dynamics.py.

    The joint's rotation in its parent's frame is E(q) = R0 Rot(a, q). By Rodrigues,
    Rot(a, q) = cos q I + (1 - cos q) a a^T + sin q [a]x, so E = U + cos q V + sin q W with
    u = R0 a, U = u a^T, V = R0 - U, W = R0 [a]x (a prismatic joint: E = R0, translation p + q u).
    h = m c is the first moment and Io the inertia about the joint frame's origin,
    Io = Ic + m (|c|^2 I - c c^T). Every sum is written out left to right: the C twin repeats it.
    """
    r = robot.origin_rotation[i]
    ax, ay, az = robot.axis[i]
    u = (r[0] * ax + r[1] * ay + r[2] * az, r[3] * ax + r[4] * ay + r[5] * az, r[6] * ax + r[7] * ay + r[8] * az)
    big_u = (u[0] * ax, u[0] * ay, u[0] * az, u[1] * ax, u[1] * ay, u[1] * az, u[2] * ax, u[2] * ay, u[2] * az)
    big_v = tuple(r[k] - big_u[k] for k in range(9))
    # [a]x = ((0, -az, ay), (az, 0, -ax), (-ay, ax, 0)); W = R0 [a]x, row k of R0 times its columns
    skew = (0.0, -az, ay, az, 0.0, -ax, -ay, ax, 0.0)
    big_w = tuple(r[3 * row] * skew[col] + r[3 * row + 1] * skew[3 + col] + r[3 * row + 2] * skew[6 + col]
                  for row in range(3) for col in range(3))
    m = robot.mass[i]
    cx, cy, cz = robot.com[i]
    ixx, ixy, ixz, iyy, iyz, izz = robot.inertia[i]
    h = (m * cx, m * cy, m * cz)
    io = (ixx + m * (cy * cy + cz * cz), ixy - m * (cx * cy), ixz - m * (cx * cz),
          iyy + m * (cx * cx + cz * cz), iyz - m * (cy * cz), izz + m * (cx * cx + cy * cy))
    return JointConstants(robot.joint_types[i] == "revolute", big_u, big_v, big_w, r, robot.origin_translation[i],
                          robot.axis[i], u, m, h, io)
