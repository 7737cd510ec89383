"""The URDF reader: a serial manipulator read and checked from a URDF file into a RobotDescription.

`load_urdf` reads the description with the standard library's XML parser, with document type
declarations and entities refused (description_file.parse_xml), and checks it: a serial chain of
revolute, continuous and prismatic joints from the root link to the tip, no floating or planar
joint, no mimic joint among the actuated ones, positive link masses and positive definite inertias.
Every refusal is a RobotDescriptionError naming the element. The actuated joints' frames and the
rigid bodies they move are gathered into joint frames, the form RobotDescription keeps (the MJCF
reader builds the same from MuJoCo's compiled model).
"""
from __future__ import annotations

import logging
import math
import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass
from pathlib import Path
from collections.abc import Mapping, Sequence

from .description import RobotDescription, RobotDescriptionError
from .description_file import check_text_length, description_bytes, parse_xml
from .dynamics import NotPositiveDefinite, cholesky_factor, inertia_matrix
from .rotations import IDENTITY, ZERO3, Inertia6, Rotation, Vector3, is_positive_definite, matmul3, rotate3, \
    rotate_inertia, rpy_rotation

#: URDF joint types a serial manipulator may contain; continuous is a revolute joint without limits.
MOVABLE_URDF_TYPES = ("revolute", "continuous", "prismatic")
#: Where a description read as the user means it, not as written, says so (the CLI prints warnings).
_LOG = logging.getLogger("armcosim.robot_model")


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
        moved = rotate3(self.rotation, other.translation)
        return _Transform(matmul3(self.rotation, other.rotation),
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
    # other tensor that is not positive definite, is refused (no real body has it).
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
    inertia = values if frame.rotation == IDENTITY else rotate_inertia(frame.rotation, values)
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


# --- the chain ---------------------------------------------------------------------------------

def load_urdf(source: str | Path, joints: Sequence[str] | None = None) -> RobotDescription:
    """The serial manipulator of a URDF file (a Path, a file name, or the XML text itself).

    joints names the actuated joints (default: every revolute, continuous and prismatic joint); the
    other movable joints are locked at position 0 and their links ride on their parent link.
    """
    if isinstance(source, Path) or not str(source).lstrip().startswith("<"):
        where = str(source)
        text: str | bytes = description_bytes(Path(source), where)
    else:
        text, where = str(source), "URDF text"
        check_text_length(text, where)
    root = parse_xml(text, where)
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
    check_inertia_matrix(description)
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
        com = rotate3(frame.rotation, inertial.com)
        com = (com[0] + frame.translation[0], com[1] + frame.translation[1], com[2] + frame.translation[2])
        inertia = inertial.inertia if frame.rotation == IDENTITY else rotate_inertia(frame.rotation, inertial.inertia)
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


def check_inertia_matrix(robot: RobotDescription) -> None:
    """M(q = 0) must be positive definite: every joint must move some mass or inertia."""
    try:
        cholesky_factor(inertia_matrix(robot, [0.0] * robot.n))
    except NotPositiveDefinite as error:
        joint = robot.joint_names[error.index]
        raise RobotDescriptionError(f"joint {joint}: the links it moves carry no inertia about its axis "
                                    "(the inertia matrix is singular at q = 0)") from None
