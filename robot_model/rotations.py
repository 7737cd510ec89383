"""3x3 rotations (row-major 9-tuples) and symmetric inertia tensors, as a robot description needs them.

Plain floats, every sum written out: what reading a description (urdf_reader) and checking one
(description) share. The per-step paths of dynamics.py inline their own arithmetic.
"""
from __future__ import annotations

import math
from collections.abc import Sequence

Vector3 = tuple[float, float, float]
#: 3x3 rotation, row-major.
Rotation = tuple[float, float, float, float, float, float, float, float, float]
#: Symmetric inertia tensor (ixx, ixy, ixz, iyy, iyz, izz).
Inertia6 = tuple[float, float, float, float, float, float]

IDENTITY: Rotation = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
ZERO3: Vector3 = (0.0, 0.0, 0.0)


def is_positive_definite(inertia: Sequence[float]) -> bool:
    """Sylvester's criterion for the symmetric (ixx, ixy, ixz, iyy, iyz, izz)."""
    ixx, ixy, ixz, iyy, iyz, izz = inertia
    minor2 = ixx * iyy - ixy * ixy
    det = ixx * (iyy * izz - iyz * iyz) - ixy * (ixy * izz - iyz * ixz) + ixz * (ixy * iyz - iyy * ixz)
    return ixx > 0.0 and minor2 > 0.0 and det > 0.0


def is_rotation(r: Sequence[float]) -> bool:
    """r is orthonormal (to 1e-9) with determinant > 0."""
    product = matmul3(r, transpose3(r))
    return all(abs(product[k] - IDENTITY[k]) <= 1e-9 for k in range(9)) and determinant3(r) > 0.0



def matmul3(a: Sequence[float], b: Sequence[float]) -> Rotation:
    return tuple(a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j]
                 for i in range(3) for j in range(3))


def transpose3(a: Sequence[float]) -> Rotation:
    return (a[0], a[3], a[6], a[1], a[4], a[7], a[2], a[5], a[8])


def rotate3(r: Sequence[float], v: Sequence[float]) -> Vector3:
    return (r[0] * v[0] + r[1] * v[1] + r[2] * v[2], r[3] * v[0] + r[4] * v[1] + r[5] * v[2],
            r[6] * v[0] + r[7] * v[1] + r[8] * v[2])


def determinant3(r: Sequence[float]) -> float:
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



def rotate_inertia(r: Sequence[float], inertia: Sequence[float]) -> Inertia6:
    """R I R^T of a symmetric tensor."""
    ixx, ixy, ixz, iyy, iyz, izz = inertia
    full = (ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz)
    out = matmul3(matmul3(r, full), transpose3(r))
    return (out[0], out[1], out[2], out[4], out[5], out[8])
