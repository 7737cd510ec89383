"""A serial manipulator as the dynamics need it, read and checked from a URDF file (issue 23).

`load_urdf` reads the description with the standard library's XML parser, with document type
declarations and entities refused (a URDF needs neither; refusing them closes the entity-expansion
and external-entity attacks, which is all defusedxml would add), and checks it: a serial chain of
revolute, continuous and prismatic joints from the root link to the tip, no floating or planar
joint, no mimic joint among the actuated ones, positive link masses and positive definite inertias.
Every refusal is a RobotDescriptionError naming the element.

The result, RobotDescription, keeps per actuated joint the fixed transform from the previous
joint's frame, the axis, and the rigid body the joint moves (its child link with everything fixed
or locked to it), all in joint frames; the per-step algorithms in dynamics.py read the constants it
precomputes once (`joint_constants`), plain floats in a fixed order that the C twin
(native/models/robot/robot_dynamics.c) reproduces operation for operation.
"""
from __future__ import annotations

import logging
import math
import xml.etree.ElementTree as ElementTree
from xml.parsers import expat
from dataclasses import MISSING, dataclass, fields, replace
from functools import cached_property
from pathlib import Path
from typing import Any, Mapping, Sequence

from .dynamics import NotPositiveDefinite, cholesky_factor, inertia_matrix

Vector3 = tuple[float, float, float]
#: 3x3 rotation, row-major.
Rotation = tuple[float, float, float, float, float, float, float, float, float]
#: Symmetric inertia tensor (ixx, ixy, ixz, iyy, iyz, izz).
Inertia6 = tuple[float, float, float, float, float, float]

IDENTITY: Rotation = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
ZERO3: Vector3 = (0.0, 0.0, 0.0)
JOINT_TYPES = ("revolute", "prismatic")
#: URDF joint types a serial manipulator may contain; continuous is a revolute joint without limits.
MOVABLE_URDF_TYPES = ("revolute", "continuous", "prismatic")
AXIS_TOLERANCE = 1e-9      # |axis| - 1 allowed in a description built by hand (load_urdf normalises)
#: The largest robot description read (bytes): published arm URDFs are tens of KB (meshes are other
#: files), so this bounds the work of a hostile input without refusing any real one.
MAX_DESCRIPTION_BYTES = 16 * 1024 * 1024
#: Where a description read as the user means it, not as written, says so (the CLI prints warnings).
_LOG = logging.getLogger("armcosim.robot_model")


class RobotDescriptionError(ValueError):
    """A robot description refused, with the element (link, joint, attribute) that is wrong."""


@dataclass(frozen=True)
class RobotDescription:
    """The constant data of a serial manipulator: per actuated joint, root to tip (issue 23, item 2)."""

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
        if not _is_rotation(self.origin_rotation[i]):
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

        The plant's true arm is the nominal one over 1 - model_error (issue 23, item 3).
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
    def joint_constants(self) -> tuple[tuple, ...]:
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


def joint_constants_of(robot: RobotDescription, i: int) -> tuple:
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
    return (robot.joint_types[i] == "revolute", big_u, big_v, big_w, r, robot.origin_translation[i],
            robot.axis[i], u, m, h, io)


def is_positive_definite(inertia: Sequence[float]) -> bool:
    """Sylvester's criterion for the symmetric (ixx, ixy, ixz, iyy, iyz, izz)."""
    ixx, ixy, ixz, iyy, iyz, izz = inertia
    minor2 = ixx * iyy - ixy * ixy
    det = ixx * (iyy * izz - iyz * iyz) - ixy * (ixy * izz - iyz * ixz) + ixz * (ixy * iyz - iyy * ixz)
    return ixx > 0.0 and minor2 > 0.0 and det > 0.0


def _is_rotation(r: Sequence[float]) -> bool:
    product = _matmul(r, _transpose(r))
    return all(abs(product[k] - IDENTITY[k]) <= 1e-9 for k in range(9)) and _determinant(r) > 0.0


# --- small 3x3 helpers for reading (the per-step paths inline their own arithmetic) -------------

def _matmul(a: Sequence[float], b: Sequence[float]) -> Rotation:
    return tuple(a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j]
                 for i in range(3) for j in range(3))


def _transpose(a: Sequence[float]) -> Rotation:
    return (a[0], a[3], a[6], a[1], a[4], a[7], a[2], a[5], a[8])


def _rotate(r: Sequence[float], v: Sequence[float]) -> Vector3:
    return (r[0] * v[0] + r[1] * v[1] + r[2] * v[2], r[3] * v[0] + r[4] * v[1] + r[5] * v[2],
            r[6] * v[0] + r[7] * v[1] + r[8] * v[2])


def _determinant(r: Sequence[float]) -> float:
    return (r[0] * (r[4] * r[8] - r[5] * r[7]) - r[1] * (r[3] * r[8] - r[5] * r[6])
            + r[2] * (r[3] * r[7] - r[4] * r[6]))


def rpy_rotation(roll: float, pitch: float, yaw: float) -> Rotation:
    """URDF's fixed-axis roll-pitch-yaw: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return (cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,
            sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,
            -sp, cp * sr, cp * cr)


@dataclass(frozen=True)
class _Transform:
    """A rigid transform: rotation (row-major) and translation, x_parent = R x_child + t."""

    rotation: Rotation = IDENTITY
    translation: Vector3 = ZERO3

    def then(self, other: _Transform) -> _Transform:
        """self followed by other (other expressed in self's child frame)."""
        if other.rotation == IDENTITY and other.translation == ZERO3:
            return self
        if self.rotation == IDENTITY and self.translation == ZERO3:
            return other
        moved = _rotate(self.rotation, other.translation)
        return _Transform(_matmul(self.rotation, other.rotation),
                          (self.translation[0] + moved[0], self.translation[1] + moved[1],
                           self.translation[2] + moved[2]))


@dataclass(frozen=True)
class _Inertial:
    """A link's <inertial>, in the link frame: mass, centre, inertia about the centre."""

    mass: float
    com: Vector3
    inertia: Inertia6
    problem: str = ""      # why the body is not physical (a refusal where it moves), "" when it is


@dataclass(frozen=True)
class _Joint:
    name: str
    kind: str
    parent: str
    child: str
    origin: _Transform
    axis: Vector3
    limits: tuple[float, float, float, float]     # lower, upper, effort, velocity
    damping: float
    friction: float
    mimic: str | None
    range_unknown: bool = False     # lower = upper given (exporters' "unknown"): read as no position limits


# --- reading the XML --------------------------------------------------------------------------

def _parse_xml(text: str | bytes, where: str) -> ElementTree.Element:
    """The document's root element; a DTD or an entity declaration is refused before it is used.

    pyexpat drives ElementTree's TreeBuilder directly, so that its declaration handlers can refuse.
    """
    builder = ElementTree.TreeBuilder()
    parser = expat.ParserCreate()

    def refuse(*_args: object) -> None:
        raise RobotDescriptionError(f"{where}: document type declarations and entities are refused "
                                    "(a URDF needs neither)")

    parser.StartDoctypeDeclHandler = refuse
    parser.EntityDeclHandler = refuse
    parser.UnparsedEntityDeclHandler = refuse
    parser.ExternalEntityRefHandler = refuse
    parser.SetParamEntityParsing(expat.XML_PARAM_ENTITY_PARSING_NEVER)
    parser.StartElementHandler = builder.start
    parser.EndElementHandler = builder.end
    parser.CharacterDataHandler = builder.data
    try:
        parser.Parse(text, True)
    except expat.ExpatError as error:
        raise RobotDescriptionError(f"{where}: not well-formed XML ({expat.errors.messages[error.code]}, "
                                    f"line {error.lineno})") from None
    return builder.close()


def _numbers(element: ElementTree.Element | None, attribute: str, count: int, default: Sequence[float],
             where: str) -> tuple[float, ...]:
    if element is None or element.get(attribute) is None:
        return tuple(default)
    text = element.get(attribute, "")
    try:
        values = tuple(float(x) for x in text.split())
    except ValueError:
        values = ()
    if len(values) != count or not all(math.isfinite(x) for x in values):
        wanted = "a finite number" if count == 1 else f"{count} finite numbers"
        raise RobotDescriptionError(f"{where}: {element.tag} {attribute}={text!r} must be {wanted}")
    return values


def _number(element: ElementTree.Element | None, attribute: str, default: float, where: str) -> float:
    return _numbers(element, attribute, 1, (default,), where)[0]


def _origin(element: ElementTree.Element, where: str) -> _Transform:
    origin = element.find("origin")
    xyz = _numbers(origin, "xyz", 3, ZERO3, where)
    rpy = _numbers(origin, "rpy", 3, ZERO3, where)
    rotation = IDENTITY if rpy == ZERO3 else rpy_rotation(*rpy)
    return _Transform(rotation, xyz)


def _read_inertial(link: ElementTree.Element) -> _Inertial | None:
    where = f"link {link.get('name')}"
    inertial = link.find("inertial")
    if inertial is None:
        return None
    mass_element = inertial.find("mass")
    if mass_element is None or mass_element.get("value") is None:
        raise RobotDescriptionError(f"{where}: <inertial> without <mass value=...>")
    mass = _number(mass_element, "value", 0.0, where)
    tensor = inertial.find("inertia")
    if tensor is None:
        raise RobotDescriptionError(f"{where}: <inertial> without <inertia>")
    names = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    missing = [name for name in names if tensor.get(name) is None]
    if missing:
        raise RobotDescriptionError(f"{where}: <inertia> lacks {', '.join(missing)}")
    values = tuple(_number(tensor, name, 0.0, where) for name in names)
    # Published descriptions write a frame link as mass 0 with a zero tensor, and a tip or sensor
    # as a point mass (a zero tensor): both are physical. Any other zero or negative mass, and any
    # other tensor that is not positive definite, is refused (issue 23, item 11).
    # Whether the body is physical matters only where it moves: _description refuses the problem of
    # a link that an actuated joint moves and warns of one fixed to the base (it enters no dynamics).
    point = not any(values)
    if mass == 0.0 and point:
        return None
    problem = ""
    if mass <= 0.0:
        problem = (f"{where}: mass = {mass!r} must be > 0 (a massless frame link has no <inertial>, or mass 0 "
                   "and a zero inertia)")
    elif not point and not is_positive_definite(values):
        problem = f"{where}: inertia (ixx ixy ixz iyy iyz izz) = {values} is not positive definite"
    frame = _origin(inertial, where)
    inertia = values if frame.rotation == IDENTITY else _rotate_inertia(frame.rotation, values)
    return _Inertial(mass, frame.translation, inertia, problem)


def _read_joint(element: ElementTree.Element) -> _Joint:
    name = element.get("name")
    where = f"joint {name}"
    if not name:
        raise RobotDescriptionError("a <joint> has no name")
    kind = element.get("type", "")
    if kind == "floating":
        raise RobotDescriptionError(f"{where}: a floating joint (a floating base) is refused: the robot's base "
                                    "must be fixed")
    if kind == "planar":
        raise RobotDescriptionError(f"{where}: a planar joint is refused: only revolute, continuous and "
                                    "prismatic joints move, on a fixed base")
    if kind not in (*MOVABLE_URDF_TYPES, "fixed"):
        raise RobotDescriptionError(f"{where}: unknown joint type {kind!r} (known: revolute, continuous, "
                                    "prismatic, fixed)")
    links = []
    for tag in ("parent", "child"):
        link = element.find(tag)
        if link is None or not link.get("link"):
            raise RobotDescriptionError(f"{where}: no <{tag} link=...>")
        links.append(link.get("link"))
    axis = _numbers(element.find("axis"), "xyz", 3, (1.0, 0.0, 0.0), where)
    norm = math.sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2])
    if kind != "fixed" and norm == 0.0:
        raise RobotDescriptionError(f"{where}: axis xyz='0 0 0' has no direction")
    if kind != "fixed" and norm != 1.0:
        axis = (axis[0] / norm, axis[1] / norm, axis[2] / norm)
    limit = element.find("limit")
    lower = _number(limit, "lower", -math.inf, where) if kind != "continuous" else -math.inf
    upper = _number(limit, "upper", math.inf, where) if kind != "continuous" else math.inf
    if lower > upper:
        raise RobotDescriptionError(f"{where}: limit lower={lower!r} exceeds upper={upper!r}")
    range_unknown = lower == upper and kind in ("revolute", "prismatic")
    if range_unknown:
        # A movable joint with no range: exporters (SolidWorks' URDF exporter) write lower = upper = 0
        # for "not given", as they write effort and velocity 0 below; read as no position limits
        # (_description warns where the joint is actuated).
        lower, upper = -math.inf, math.inf
    bounds = []
    for attribute in ("effort", "velocity"):
        value = _number(limit, attribute, math.inf, where)
        if value < 0.0:
            raise RobotDescriptionError(f"{where}: limit {attribute}={value!r} must be >= 0")
        bounds.append(math.inf if value == 0.0 else value)       # 0: not given (some exporters write it)
    dynamics = element.find("dynamics")
    damping = _number(dynamics, "damping", 0.0, where)
    friction = _number(dynamics, "friction", 0.0, where)
    for label, value in (("damping", damping), ("friction", friction)):
        if value < 0.0:
            raise RobotDescriptionError(f"{where}: dynamics {label}={value!r} must be >= 0")
    mimic = element.find("mimic")
    return _Joint(name, kind, links[0], links[1], _origin(element, where), axis,
                  (lower, upper, bounds[0], bounds[1]), damping, friction,
                  None if mimic is None else mimic.get("joint", "?"),
                  range_unknown)


def _rotate_inertia(r: Sequence[float], inertia: Sequence[float]) -> Inertia6:
    """R I R^T of a symmetric tensor."""
    ixx, ixy, ixz, iyy, iyz, izz = inertia
    full = (ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz)
    out = _matmul(_matmul(r, full), _transpose(r))
    return (out[0], out[1], out[2], out[4], out[5], out[8])


# --- the chain ---------------------------------------------------------------------------------

def load_urdf(source: str | Path, joints: Sequence[str] | None = None) -> RobotDescription:
    """The serial manipulator of a URDF file (a Path, a file name, or the XML text itself).

    joints names the actuated joints (default: every revolute, continuous and prismatic joint); the
    other movable joints are locked at position 0 and their links ride on their parent link.
    """
    if isinstance(source, Path) or not str(source).lstrip().startswith("<"):
        path = Path(source)
        where = str(path)
        try:
            size = path.stat().st_size
            if size > MAX_DESCRIPTION_BYTES:
                raise RobotDescriptionError(f"{where}: {size} bytes, over the {MAX_DESCRIPTION_BYTES} bytes "
                                            "a robot description may have")
            text = path.read_bytes()          # expat honours the file's own encoding declaration
        except OSError as error:
            raise RobotDescriptionError(f"{where}: cannot read the robot description ({error.strerror})") from None
    else:
        text, where = str(source), "URDF text"
        if len(text) > MAX_DESCRIPTION_BYTES:
            raise RobotDescriptionError(f"{where}: {len(text)} characters, over the {MAX_DESCRIPTION_BYTES} "
                                        "a robot description may have")
    root = _parse_xml(text, where)
    if root.tag != "robot":
        raise RobotDescriptionError(f"{where}: the root element is <{root.tag}>, not <robot>")
    return _build(root, joints, where)


def _build(root: ElementTree.Element, selected: Sequence[str] | None, where: str) -> RobotDescription:
    robot_name = root.get("name") or "robot"
    links: dict[str, _Inertial | None] = {}
    for link in root.findall("link"):
        name = link.get("name")
        if not name:
            raise RobotDescriptionError(f"{where}: a <link> has no name")
        if name in links:
            raise RobotDescriptionError(f"link {name}: defined twice")
        links[name] = _read_inertial(link)
    joints: dict[str, _Joint] = {}
    parent_joint: dict[str, _Joint] = {}
    for element in root.findall("joint"):
        joint = _read_joint(element)
        if joint.name in joints:
            raise RobotDescriptionError(f"joint {joint.name}: defined twice")
        for link in (joint.parent, joint.child):
            if link not in links:
                raise RobotDescriptionError(f"joint {joint.name}: names the link {link!r}, which is not defined")
        if joint.child in parent_joint:
            raise RobotDescriptionError(f"link {joint.child}: child of both joint {parent_joint[joint.child].name} "
                                        f"and joint {joint.name}: not a tree")
        joints[joint.name] = joint
        parent_joint[joint.child] = joint
    if not links:
        raise RobotDescriptionError(f"{where}: robot {robot_name} has no <link>")
    roots = [name for name in links if name not in parent_joint]
    if len(roots) != 1:
        raise RobotDescriptionError(f"{where}: not a serial chain: {len(roots)} root links "
                                    f"({', '.join(roots) or 'every link has a parent: a loop'}), one expected")
    base = roots[0]
    order = _links_root_first(joints, base)
    reached = set(order)
    cut = [name for name in links if name not in reached]
    if cut:
        raise RobotDescriptionError(f"link {cut[0]}: not connected to the root link {base} (a loop of joints)")
    actuated = _actuated_joints(joints, parent_joint, selected, base, where)
    return _description(robot_name, root, links, parent_joint, actuated, order)


def _ancestor_joints(link: str, parent_joint: Mapping[str, _Joint]) -> list[_Joint]:
    """The joints from the root down to `link`, root first."""
    chain = []
    while link in parent_joint:
        chain.append(parent_joint[link])
        link = parent_joint[link].parent
    return chain[::-1]


def _actuated_joints(joints: Mapping[str, _Joint], parent_joint: Mapping[str, _Joint],
                     selected: Sequence[str] | None, base: str, where: str) -> list[_Joint]:
    movable = [j for j in joints.values() if j.kind in MOVABLE_URDF_TYPES]
    if selected is None:
        chosen = movable
    else:
        names = list(selected)
        for name in names:
            if name not in joints:
                raise RobotDescriptionError(f"joint {name}: named in --joints but not in the description "
                                            f"(its movable joints: {', '.join(j.name for j in movable) or 'none'})")
            if joints[name].kind == "fixed":
                raise RobotDescriptionError(f"joint {name}: named in --joints but it is a fixed joint")
        repeated = sorted({name for name in names if names.count(name) > 1})
        if repeated:
            raise RobotDescriptionError(f"joint {repeated[0]}: named more than once in --joints")
        chosen = [joints[name] for name in names]
    if not chosen:
        raise RobotDescriptionError(f"{where}: no revolute, continuous or prismatic joint to actuate")
    chosen_names = {j.name for j in chosen}
    for joint in movable:
        if joint.mimic is None:
            continue
        if joint.name in chosen_names:
            raise RobotDescriptionError(f"joint {joint.name}: a mimic joint (it follows {joint.mimic}) is refused; "
                                        "leave it out of --joints to lock it")
        if joint.mimic in chosen_names:
            raise RobotDescriptionError(f"joint {joint.name}: mimics the actuated joint {joint.mimic}, so it "
                                        "cannot be locked; a mimic joint is refused")
    paths = {j.name: _ancestor_joints(j.child, parent_joint) for j in chosen}
    deepest = max(chosen, key=lambda j: len(paths[j.name]))
    on_path = [j for j in paths[deepest.name] if j.name in chosen_names]
    if len(on_path) != len(chosen):
        stray = next(j for j in chosen if j not in on_path)
        raise RobotDescriptionError(f"joint {stray.name}: not on the chain from {base} through joint "
                                    f"{deepest.name}: not a serial chain (the movable joints branch)")
    return on_path


def _description(robot_name: str, root: ElementTree.Element, links: Mapping[str, _Inertial | None],
                 parent_joint: Mapping[str, _Joint], actuated: list[_Joint], order: list[str]) -> RobotDescription:
    actuated_names = {j.name for j in actuated}
    # The frame each link is rigidly attached to: the child frame of its nearest actuated ancestor
    # joint (or the root link), and the link's pose in that frame (locked joints at position 0).
    base = order[0]
    owner: dict[str, str | None] = {base: None}
    pose: dict[str, _Transform] = {base: _Transform()}
    for link in order[1:]:
        joint = parent_joint[link]
        if joint.name in actuated_names:
            owner[link], pose[link] = joint.name, _Transform()
        else:
            owner[link], pose[link] = owner[joint.parent], pose[joint.parent].then(joint.origin)
    per_joint: dict[str, list] = {key: [] for key in ("rotation", "translation", "mass", "com", "inertia")}
    for link, inertial in links.items():
        if inertial is not None and inertial.problem:
            if owner.get(link) is not None:
                raise RobotDescriptionError(inertial.problem)
            _LOG.warning("warning: %s; ignored: the link is fixed to the base (no actuated joint moves it), so it "
                         "enters no dynamics", inertial.problem)
    for joint in actuated:
        if joint.range_unknown:
            _LOG.warning("warning: joint %s: limit lower = upper read as no position limits (exporters write 0 0 for "
                         "unknown; a joint with no range could not move)", joint.name)
        origin = pose[joint.parent].then(joint.origin)
        per_joint["rotation"].append(origin.rotation)
        per_joint["translation"].append(origin.translation)
        parts = [(pose[link], links[link]) for link in links if owner.get(link) == joint.name
                 and links[link] is not None]
        mass, com, inertia = _rigid_body(parts)
        per_joint["mass"].append(mass)
        per_joint["com"].append(com)
        per_joint["inertia"].append(inertia)
    extension = root.find("armcosim")
    gravity = _number(extension, "gravity", 9.81, "element <armcosim>")
    description = RobotDescription(
        name=robot_name,
        joint_names=tuple(j.name for j in actuated),
        joint_types=tuple("prismatic" if j.kind == "prismatic" else "revolute" for j in actuated),
        origin_rotation=tuple(per_joint["rotation"]), origin_translation=tuple(per_joint["translation"]),
        axis=tuple(j.axis for j in actuated),
        mass=tuple(per_joint["mass"]), com=tuple(per_joint["com"]), inertia=tuple(per_joint["inertia"]),
        lower=tuple(j.limits[0] for j in actuated), upper=tuple(j.limits[1] for j in actuated),
        effort=tuple(j.limits[2] for j in actuated), velocity=tuple(j.limits[3] for j in actuated),
        damping=tuple(j.damping for j in actuated), friction=tuple(j.friction for j in actuated),
        gravity=gravity, source="" if extension is None else extension.get("source", ""))
    _check_inertia_matrix(description)
    return description


def _links_root_first(joints: Mapping[str, _Joint], base: str) -> list[str]:
    """Every link reachable from the root, each after its parent (depth first, in file order)."""
    children: dict[str, list[str]] = {}
    for joint in joints.values():
        children.setdefault(joint.parent, []).append(joint.child)
    order, stack = [], [base]
    while stack:
        link = stack.pop()
        order.append(link)
        stack.extend(reversed(children.get(link, [])))
    return order


def _rigid_body(parts: list[tuple[_Transform, _Inertial]]) -> tuple[float, Vector3, Inertia6]:
    """Mass, centre and inertia about the centre of links rigidly joined, in their common frame."""
    placed = []
    for frame, inertial in parts:
        com = _rotate(frame.rotation, inertial.com)
        com = (com[0] + frame.translation[0], com[1] + frame.translation[1], com[2] + frame.translation[2])
        inertia = inertial.inertia if frame.rotation == IDENTITY else _rotate_inertia(frame.rotation, inertial.inertia)
        placed.append((inertial.mass, com, inertia))
    if not placed:
        return 0.0, ZERO3, (0.0,) * 6
    if len(placed) == 1:
        return placed[0]
    mass = sum(m for m, _, _ in placed)
    centre = tuple(sum(m * c[k] for m, c, _ in placed) / mass for k in range(3))
    total = [0.0] * 6
    for m, c, inertia in placed:
        dx, dy, dz = c[0] - centre[0], c[1] - centre[1], c[2] - centre[2]
        shift = (dy * dy + dz * dz, -dx * dy, -dx * dz, dx * dx + dz * dz, -dy * dz, dx * dx + dy * dy)
        for k in range(6):
            total[k] += inertia[k] + m * shift[k]
    return mass, centre, tuple(total)


def _check_inertia_matrix(robot: RobotDescription) -> None:
    """M(q = 0) must be positive definite: every joint must move some mass or inertia."""
    try:
        cholesky_factor(inertia_matrix(robot, [0.0] * robot.n))
    except NotPositiveDefinite as error:
        joint = robot.joint_names[error.index]
        raise RobotDescriptionError(f"joint {joint}: the links it moves carry no inertia about its axis "
                                    "(the inertia matrix is singular at q = 0)") from None

