"""Forward kinematics, the geometric Jacobian and damped-least-squares inverse kinematics of a link.

Plain math on the joint frames of dynamics.joint_transforms: frame i is joint i's moving frame, E_i
maps its coordinates into frame i-1's and p_i is its origin there, so a link fixed to frame j at
(R_t, p_t) is at R = E_1 ... E_j R_t, o = p_1 + E_1 (p_2 + ... + E_j p_t) in the root frame. A tool
link is any link riding on an actuated joint's frame through fixed (or locked) joints (`tool_frame`
reads those from the URDF). Used when a motion is built (armcosim.tasks), never inside an FMU.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from collections.abc import Sequence

import numpy as np

from .description import RobotDescription, RobotDescriptionError
from .description_file import description_bytes, parse_xml
from .dynamics import joint_transforms
from .rotations import IDENTITY, ZERO3, rpy_rotation


@dataclass(frozen=True)
class ToolFrame:
    """A link fixed to actuated joint `joint`'s frame (0-based) at rotation (row-major) and translation."""

    link: str
    joint: int
    rotation: tuple[float, ...] = IDENTITY
    translation: tuple[float, float, float] = ZERO3


def _compose(ra: Sequence[float], pa: Sequence[float], rb: Sequence[float], pb: Sequence[float]):
    a, b = np.reshape(ra, (3, 3)), np.reshape(rb, (3, 3))
    return a @ b, np.asarray(pa) + a @ np.asarray(pb)


def link_frames(robot: RobotDescription, q: Sequence[float]) -> list[tuple[np.ndarray, np.ndarray]]:
    """(R_0i, o_i) of every actuated joint's frame in the root frame."""
    rotation, origin = np.eye(3), np.zeros(3)
    frames = []
    for e, p in joint_transforms(robot.joint_constants, q):
        rotation, origin = rotation @ np.reshape(e, (3, 3)), origin + rotation @ np.asarray(p)
        frames.append((rotation, origin))
    return frames


def tool_pose(robot: RobotDescription, tool: ToolFrame, q: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    """(R, o) of the tool link in the root frame at joint positions q."""
    rotation, origin = link_frames(robot, q)[tool.joint]
    return _compose(rotation, origin, tool.rotation, tool.translation)


def tool_jacobian(robot: RobotDescription, tool: ToolFrame, q: Sequence[float]) -> np.ndarray:
    """The 6 x n geometric Jacobian of the tool link (rows: linear velocity, then angular), root frame."""
    frames = link_frames(robot, q)
    _, tip = _compose(*frames[tool.joint], tool.rotation, tool.translation)
    jacobian = np.zeros((6, robot.n))
    for i in range(tool.joint + 1):
        rotation, origin = frames[i]
        axis = rotation @ np.asarray(robot.axis[i])
        if robot.joint_types[i] == "revolute":
            jacobian[:3, i], jacobian[3:, i] = np.cross(axis, tip - origin), axis
        else:
            jacobian[:3, i] = axis
    return jacobian


def rotation_error(target: np.ndarray, actual: np.ndarray) -> np.ndarray:
    """The rotation vector (axis times angle, root frame) that turns `actual` into `target`."""
    r = target @ actual.T
    cosine = max(-1.0, min(1.0, (np.trace(r) - 1.0) / 2.0))
    angle = math.acos(cosine)
    skew = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    if angle < 1e-9:
        return 0.5 * skew
    if math.pi - angle < 1e-6:                   # near a half turn R = 2 a a^T - I: a from (R + I) / 2
        outer = (r + r.T + 2.0 * np.eye(3)) / 4.0
        k = int(np.argmax(np.diag(outer)))
        return angle * outer[:, k] / math.sqrt(outer[k, k])
    return angle / (2.0 * math.sin(angle)) * skew


#: The largest joint change of one IK iteration (rad or m): the linearisation holds over it.
MAX_IK_STEP = 0.2


@dataclass(frozen=True)
class IkSolution:
    q: tuple[float, ...]
    position_error: float          # m
    rotation_error: float          # rad
    converged: bool


def solve_ik(robot: RobotDescription, tool: ToolFrame, position: Sequence[float], rotation: np.ndarray,
             start: Sequence[float], tolerance: float = 1e-9, damping: float = 0.02,
             iterations: int = 300) -> IkSolution:
    """Joint positions inside the limits that put the tool at (position, rotation), by damped least
    squares from `start` (dq = J^T (J J^T + damping^2 I)^-1 error, clamped into the limits each
    iteration); converged when both errors are below `tolerance` (m, rad)."""
    lower, upper = np.asarray(robot.lower), np.asarray(robot.upper)
    q = np.clip(np.asarray(start, dtype=float), lower, upper)
    target = np.asarray(position, dtype=float)
    position_error = rotation_error_norm = math.inf
    for _ in range(iterations):
        actual_rotation, actual_position = tool_pose(robot, tool, q)
        error = np.concatenate([target - actual_position, rotation_error(rotation, actual_rotation)])
        position_error, rotation_error_norm = float(np.linalg.norm(error[:3])), float(np.linalg.norm(error[3:]))
        if position_error < tolerance and rotation_error_norm < tolerance:
            return IkSolution(tuple(map(float, q)), position_error, rotation_error_norm, True)
        jacobian = tool_jacobian(robot, tool, q)
        step = jacobian.T @ np.linalg.solve(jacobian @ jacobian.T + damping ** 2 * np.eye(6), error)
        largest = float(np.max(np.abs(step)))
        if largest > MAX_IK_STEP:                # far from the target: a short step in that direction
            step = step * (MAX_IK_STEP / largest)
        q = np.clip(q + step, lower, upper)
    return IkSolution(tuple(map(float, q)), position_error, rotation_error_norm, False)


def pose_rotation(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """URDF's rpy convention: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    return np.reshape(rpy_rotation(roll, pitch, yaw), (3, 3))


def tool_frame(urdf: Path, robot: RobotDescription, link: str | None = None) -> ToolFrame:
    """The tool link `link` of the URDF file (default: the chain's last link, found by following the
    single child joint from the last actuated joint's link): the actuated joint it rides on and its
    fixed offset, through fixed joints and joints locked at 0."""
    root = parse_xml(description_bytes(Path(urdf), str(urdf)), str(urdf))
    joints = {}                                  # child link -> (joint name, parent link, R, p)
    children: dict[str, list[str]] = {}
    for joint in root.findall("joint"):
        parent, child = joint.find("parent"), joint.find("child")
        if parent is None or child is None:
            continue
        origin = joint.find("origin")
        xyz = tuple(float(x) for x in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split())
        rpy = tuple(float(x) for x in (origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split())
        joints[child.get("link")] = (joint.get("name"), parent.get("link"), rpy_rotation(*rpy), xyz)
        children.setdefault(parent.get("link"), []).append(child.get("link"))
    actuated = {name: i for i, name in enumerate(robot.joint_names)}
    links = {child: actuated[name] for child, (name, *_rest) in joints.items() if name in actuated}
    if link is None:
        link = next(child for child, j in links.items() if j == robot.n - 1)
        while len(children.get(link, [])) == 1:
            link = children[link][0]
    if link not in joints and link not in children:
        raise RobotDescriptionError(f"--tool {link!r}: {urdf} has no such link")
    rotation, translation, current = np.eye(3), np.zeros(3), link
    while current not in links:                  # up through fixed and locked joints
        if current not in joints:
            raise RobotDescriptionError(f"--tool {link!r}: the link does not move with any actuated joint "
                                        f"({', '.join(robot.joint_names)})")
        _name, parent, r, p = joints[current]
        rotation, translation = _compose(r, p, rotation, translation)
        current = parent
    return ToolFrame(link, links[current], tuple(map(float, rotation.ravel())), tuple(map(float, translation)))
