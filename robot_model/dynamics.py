"""Rigid-body dynamics of a serial manipulator, M(q) ddq + C(q, dq) dq + G(q) = tau.

Featherstone's algorithms in joint frames (Rigid Body Dynamics Algorithms, 2008): the recursive
Newton-Euler algorithm (RNEA, ch. 5.3) for inverse dynamics and the bias C dq + G, the composite
rigid body algorithm (CRBA, ch. 6.2) for M, and a Cholesky solve of M ddq = tau - C dq - G for the
forward dynamics. Gravity acts along -z of the root link, entered as an upward acceleration of the
base (the RNEA's usual trick).

Plain floats and lists, every sum written out in a fixed order and no fused or compensated
arithmetic (no math.fsum, no numpy): native/models/robot/robot_dynamics.c repeats each operation and
gives the same bits. Frame i is joint i's moving frame; E_i (row-major 3x3) maps its coordinates
into frame i-1's and p_i is its origin in frame i-1 (joint_transforms). The per-joint constants
come from RobotDescription.joint_constants (description.joint_constants_of).

`functions` (math by default) is where cos, sin and sqrt come from: straight_line.py passes its
recording, which notes them, to write these functions out for one description (compiled_dynamics.py).
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from .description import RobotDescription

#: Per joint: E (9 floats, row-major) and p (3 floats) at the current q.
Frames = list[tuple[tuple[float, ...], tuple[float, float, float]]]


class NotPositiveDefinite(ValueError):
    """The matrix given to the Cholesky factorisation is not positive definite (its pivot `index`)."""

    def __init__(self, index: int, pivot: float):
        super().__init__(f"matrix not positive definite: pivot {index} is {pivot!r}")
        self.index = index


def joint_transforms(constants: Sequence[tuple], q: Sequence[float], functions: Any = math) -> Frames:
    """(E_i, p_i) of every joint: revolute E = U + cos q V + sin q W, p = p0; prismatic E = R0, p = p0 + q u."""
    frames = []
    for i in range(len(constants)):
        revolute, big_u, big_v, big_w, r0, (p0x, p0y, p0z), _a, (ux, uy, uz) = constants[i][:8]
        qi = q[i]
        if revolute:
            c = functions.cos(qi)
            s = functions.sin(qi)
            u0, u1, u2, u3, u4, u5, u6, u7, u8 = big_u
            v0, v1, v2, v3, v4, v5, v6, v7, v8 = big_v
            w0, w1, w2, w3, w4, w5, w6, w7, w8 = big_w
            frames.append(((u0 + c * v0 + s * w0, u1 + c * v1 + s * w1, u2 + c * v2 + s * w2,
                            u3 + c * v3 + s * w3, u4 + c * v4 + s * w4, u5 + c * v5 + s * w5,
                            u6 + c * v6 + s * w6, u7 + c * v7 + s * w7, u8 + c * v8 + s * w8), (p0x, p0y, p0z)))
        else:
            frames.append((r0, (p0x + qi * ux, p0y + qi * uy, p0z + qi * uz)))
    return frames


def inverse_dynamics(robot: RobotDescription, q: Sequence[float], dq: Sequence[float],
                     ddq: Sequence[float]) -> list[float]:
    """tau = M(q) ddq + C(q, dq) dq + G(q) by the RNEA, gravity included (and the rotor inertia's
    armature ddq)."""
    constants = robot.joint_constants
    tau = _newton_euler(constants, joint_transforms(constants, q), dq, ddq, robot.gravity)
    if robot.armature:
        tau = [t + a * x if a != 0.0 else t for t, a, x in zip(tau, robot.armature, ddq)]
    return tau


def bias_forces(robot: RobotDescription, q: Sequence[float], dq: Sequence[float]) -> list[float]:
    """C(q, dq) dq + G(q): the RNEA with ddq = 0."""
    return inverse_dynamics(robot, q, dq, [0.0] * robot.n)


def gravity_forces(robot: RobotDescription, q: Sequence[float]) -> list[float]:
    """G(q): the RNEA with dq = ddq = 0."""
    zeros = [0.0] * robot.n
    return inverse_dynamics(robot, q, zeros, zeros)


def inertia_matrix(robot: RobotDescription, q: Sequence[float], functions: Any = math) -> list[list[float]]:
    """M(q) by the CRBA, symmetric n x n (with the rotor inertia on its diagonal)."""
    constants = robot.joint_constants
    return _with_armature(robot, _composite_inertia_matrix(constants, joint_transforms(constants, q, functions)))


def _with_armature(robot: RobotDescription, matrix: list[list[float]]) -> list[list[float]]:
    """The rigid bodies' M with each joint's rotor inertia (armature) added to its diagonal entry."""
    for i, armature in enumerate(robot.armature):
        if armature != 0.0:
            matrix[i][i] += armature
    return matrix


def forward_dynamics(robot: RobotDescription, q: Sequence[float], dq: Sequence[float],
                     tau: Sequence[float], functions: Any = math) -> list[float]:
    """ddq from M(q) ddq = tau - C(q, dq) dq - G(q), by a Cholesky solve (rigid bodies only: the
    plant adds joint damping and friction to tau itself)."""
    constants = robot.joint_constants
    frames = joint_transforms(constants, q, functions)
    n = len(constants)
    bias = _newton_euler(constants, frames, dq, [0.0] * n, robot.gravity)
    return cholesky_solve(_with_armature(robot, _composite_inertia_matrix(constants, frames)),
                          [tau[i] - bias[i] for i in range(n)], functions)


def inertia_and_bias(robot: RobotDescription, q: Sequence[float], dq: Sequence[float], functions: Any = math
                     ) -> tuple[list[list[float]], list[float]]:
    """(M(q), C(q, dq) dq + G(q)) from one set of joint transforms: inertia_matrix and bias_forces
    in one pass, the same numbers (the controller's M0 and h0, the plant's feedthrough)."""
    constants = robot.joint_constants
    frames = joint_transforms(constants, q, functions)
    return (_with_armature(robot, _composite_inertia_matrix(constants, frames)),
            _newton_euler(constants, frames, dq, [0.0] * len(constants), robot.gravity))


def factored_inertia_and_bias(robot: RobotDescription, q: Sequence[float], dq: Sequence[float], functions: Any = math
                              ) -> tuple[list[list[float]], list[float]]:
    """(the Cholesky factor of M(q), C(q, dq) dq + G(q)): cholesky_factor of inertia_and_bias's M (what
    every acceleration at (q, dq) needs, whatever the torque; NotPositiveDefinite as there)."""
    inertia, bias = inertia_and_bias(robot, q, dq, functions)
    return cholesky_factor(inertia, functions), bias


def _newton_euler(constants: Sequence[tuple], frames: Frames, dq: Sequence[float], ddq: Sequence[float],
                  gravity: float) -> list[float]:
    """The RNEA: velocities and accelerations root to tip, then body forces tip to root."""
    n = len(constants)
    wx = wy = wz = 0.0          # angular velocity of the parent frame, in its coordinates
    dwx = dwy = dwz = 0.0       # its angular acceleration
    ax = ay = 0.0               # acceleration of its origin; the base accelerates up at g
    az = gravity
    forces = []
    for i in range(n):
        revolute, _u, _v, _w, _r, _p, (sx, sy, sz), _uu, m, (hx, hy, hz), (ixx, ixy, ixz, iyy, iyz, izz) = constants[i]
        (e0, e1, e2, e3, e4, e5, e6, e7, e8), (px, py, pz) = frames[i]
        # acceleration of origin i in the parent's coordinates: a + dw x p + w x (w x p)
        tx = wy * pz - wz * py
        ty = wz * px - wx * pz
        tz = wx * py - wy * px
        bx = ax + (dwy * pz - dwz * py) + (wy * tz - wz * ty)
        by = ay + (dwz * px - dwx * pz) + (wz * tx - wx * tz)
        bz = az + (dwx * py - dwy * px) + (wx * ty - wy * tx)
        # into frame i: E^T
        wx, wy, wz = e0 * wx + e3 * wy + e6 * wz, e1 * wx + e4 * wy + e7 * wz, e2 * wx + e5 * wy + e8 * wz
        dwx, dwy, dwz = (e0 * dwx + e3 * dwy + e6 * dwz, e1 * dwx + e4 * dwy + e7 * dwz,
                         e2 * dwx + e5 * dwy + e8 * dwz)
        ax, ay, az = e0 * bx + e3 * by + e6 * bz, e1 * bx + e4 * by + e7 * bz, e2 * bx + e5 * by + e8 * bz
        qd = dq[i]
        qdd = ddq[i]
        if revolute:
            # dw_i = E^T dw + (E^T w) x s qd + s qdd,  w_i = E^T w + s qd
            dwx = dwx + (wy * sz - wz * sy) * qd + sx * qdd
            dwy = dwy + (wz * sx - wx * sz) * qd + sy * qdd
            dwz = dwz + (wx * sy - wy * sx) * qd + sz * qdd
            wx = wx + sx * qd
            wy = wy + sy * qd
            wz = wz + sz * qd
        else:
            # a_i = E^T b + 2 w_i x s qd + s qdd
            ax = ax + 2.0 * (wy * sz - wz * sy) * qd + sx * qdd
            ay = ay + 2.0 * (wz * sx - wx * sz) * qd + sy * qdd
            az = az + 2.0 * (wx * sy - wy * sx) * qd + sz * qdd
        # body force about origin i: f = m a + dw x h + w x (w x h),  n = Io dw + w x (Io w) + h x a
        tx = wy * hz - wz * hy
        ty = wz * hx - wx * hz
        tz = wx * hy - wy * hx
        fx = m * ax + (dwy * hz - dwz * hy) + (wy * tz - wz * ty)
        fy = m * ay + (dwz * hx - dwx * hz) + (wz * tx - wx * tz)
        fz = m * az + (dwx * hy - dwy * hx) + (wx * ty - wy * tx)
        lx = ixx * wx + ixy * wy + ixz * wz
        ly = ixy * wx + iyy * wy + iyz * wz
        lz = ixz * wx + iyz * wy + izz * wz
        nx = (ixx * dwx + ixy * dwy + ixz * dwz) + (wy * lz - wz * ly) + (hy * az - hz * ay)
        ny = (ixy * dwx + iyy * dwy + iyz * dwz) + (wz * lx - wx * lz) + (hz * ax - hx * az)
        nz = (ixz * dwx + iyz * dwy + izz * dwz) + (wx * ly - wy * lx) + (hx * ay - hy * ax)
        forces.append((fx, fy, fz, nx, ny, nz))
    tau = [0.0] * n
    cfx = cfy = cfz = cnx = cny = cnz = 0.0     # the child's force and moment in frame i's coordinates
    for i in range(n - 1, -1, -1):
        own = forces[i]
        fx = own[0] + cfx
        fy = own[1] + cfy
        fz = own[2] + cfz
        nx = own[3] + cnx
        ny = own[4] + cny
        nz = own[5] + cnz
        sx, sy, sz = constants[i][6]
        tau[i] = (sx * nx + sy * ny + sz * nz) if constants[i][0] else (sx * fx + sy * fy + sz * fz)
        # into the parent's coordinates: f' = E f, n' = E n + p x f'
        (e0, e1, e2, e3, e4, e5, e6, e7, e8), (px, py, pz) = frames[i]
        cfx = e0 * fx + e1 * fy + e2 * fz
        cfy = e3 * fx + e4 * fy + e5 * fz
        cfz = e6 * fx + e7 * fy + e8 * fz
        cnx = (e0 * nx + e1 * ny + e2 * nz) + (py * cfz - pz * cfy)
        cny = (e3 * nx + e4 * ny + e5 * nz) + (pz * cfx - px * cfz)
        cnz = (e6 * nx + e7 * ny + e8 * nz) + (px * cfy - py * cfx)
    return tau


def _composite_inertia_matrix(constants: Sequence[tuple], frames: Frames) -> list[list[float]]:
    """The CRBA: composite inertias tip to root, then M_ij = S_j . (X_ji* I^c_i S_i)."""
    n = len(constants)
    # composite body of joint i about origin i: m, h (3), I (ixx ixy ixz iyy iyz izz)
    composite = [[c[8], *c[9], *c[10]] for c in constants]
    for i in range(n - 1, 0, -1):
        m, hx, hy, hz, jxx, jxy, jxz, jyy, jyz, jzz = composite[i]
        (e0, e1, e2, e3, e4, e5, e6, e7, e8), (px, py, pz) = frames[i]
        # h into the parent's coordinates: r = E h
        rx = e0 * hx + e1 * hy + e2 * hz
        ry = e3 * hx + e4 * hy + e5 * hz
        rz = e6 * hx + e7 * hy + e8 * hz
        # E J E^T: first B = E J (rows of E times the symmetric J), then B E^T (upper triangle)
        b0 = e0 * jxx + e1 * jxy + e2 * jxz
        b1 = e0 * jxy + e1 * jyy + e2 * jyz
        b2 = e0 * jxz + e1 * jyz + e2 * jzz
        b3 = e3 * jxx + e4 * jxy + e5 * jxz
        b4 = e3 * jxy + e4 * jyy + e5 * jyz
        b5 = e3 * jxz + e4 * jyz + e5 * jzz
        b6 = e6 * jxx + e7 * jxy + e8 * jxz
        b7 = e6 * jxy + e7 * jyy + e8 * jyz
        b8 = e6 * jxz + e7 * jyz + e8 * jzz
        # shifted to the parent's origin: + 2 (r.p) 1 - p r^T - r p^T + m (|p|^2 1 - p p^T)
        rp2 = 2.0 * (rx * px + ry * py + rz * pz)
        pp = px * px + py * py + pz * pz
        parent = composite[i - 1]
        parent[0] += m
        parent[1] += rx + m * px
        parent[2] += ry + m * py
        parent[3] += rz + m * pz
        parent[4] += (b0 * e0 + b1 * e1 + b2 * e2) + (rp2 - 2.0 * (px * rx)) + m * (pp - px * px)
        parent[5] += (b0 * e3 + b1 * e4 + b2 * e5) - (px * ry + rx * py) - m * (px * py)
        parent[6] += (b0 * e6 + b1 * e7 + b2 * e8) - (px * rz + rx * pz) - m * (px * pz)
        parent[7] += (b3 * e3 + b4 * e4 + b5 * e5) + (rp2 - 2.0 * (py * ry)) + m * (pp - py * py)
        parent[8] += (b3 * e6 + b4 * e7 + b5 * e8) - (py * rz + ry * pz) - m * (py * pz)
        parent[9] += (b6 * e6 + b7 * e7 + b8 * e8) + (rp2 - 2.0 * (pz * rz)) + m * (pp - pz * pz)
    matrix = [[0.0] * n for _ in range(n)]
    axes = [c[6] for c in constants]
    revolute = [c[0] for c in constants]
    for i in range(n):
        m, hx, hy, hz, jxx, jxy, jxz, jyy, jyz, jzz = composite[i]
        sx, sy, sz = axes[i]
        if revolute[i]:
            # S = (s, 0): f = s x h, n = J s
            fx, fy, fz = sy * hz - sz * hy, sz * hx - sx * hz, sx * hy - sy * hx
            nx = jxx * sx + jxy * sy + jxz * sz
            ny = jxy * sx + jyy * sy + jyz * sz
            nz = jxz * sx + jyz * sy + jzz * sz
            matrix[i][i] = sx * nx + sy * ny + sz * nz
        else:
            # S = (0, s): f = m s, n = h x s
            fx, fy, fz = m * sx, m * sy, m * sz
            nx, ny, nz = hy * sz - hz * sy, hz * sx - hx * sz, hx * sy - hy * sx
            matrix[i][i] = sx * fx + sy * fy + sz * fz
        row = matrix[i]
        for j in range(i - 1, -1, -1):
            (e0, e1, e2, e3, e4, e5, e6, e7, e8), (px, py, pz) = frames[j + 1]
            gx = e0 * fx + e1 * fy + e2 * fz
            gy = e3 * fx + e4 * fy + e5 * fz
            gz = e6 * fx + e7 * fy + e8 * fz
            nx, ny, nz = ((e0 * nx + e1 * ny + e2 * nz) + (py * gz - pz * gy),
                          (e3 * nx + e4 * ny + e5 * nz) + (pz * gx - px * gz),
                          (e6 * nx + e7 * ny + e8 * nz) + (px * gy - py * gx))
            fx, fy, fz = gx, gy, gz
            tx, ty, tz = axes[j]
            value = (tx * nx + ty * ny + tz * nz) if revolute[j] else (tx * fx + ty * fy + tz * fz)
            row[j] = value
            matrix[j][i] = value
    return matrix


def cholesky_factor(matrix: Sequence[Sequence[float]], functions: Any = math) -> list[list[float]]:
    """The lower triangular L with L L^T = matrix (its lower triangle is read)."""
    n = len(matrix)
    lower = [[0.0] * n for _ in range(n)]
    for j in range(n):
        row_j = lower[j]
        s = matrix[j][j]
        for k in range(j):
            s -= row_j[k] * row_j[k]
        if not s > 0.0:
            raise NotPositiveDefinite(j, s)
        d = functions.sqrt(s)
        row_j[j] = d
        for i in range(j + 1, n):
            row_i = lower[i]
            s = matrix[i][j]
            for k in range(j):
                s -= row_i[k] * row_j[k]
            row_i[j] = s / d
    return lower


def cholesky_solve(matrix: Sequence[Sequence[float]], rhs: Sequence[float], functions: Any = math) -> list[float]:
    """x with matrix x = rhs, for a symmetric positive definite matrix: L y = rhs, then L^T x = y."""
    return cholesky_substitute(cholesky_factor(matrix, functions), rhs)


def cholesky_substitute(lower: Sequence[Sequence[float]], rhs: Sequence[float]) -> list[float]:
    """x with L L^T x = rhs for the factor L of cholesky_factor (several right-hand sides of one
    matrix: one factorisation, the same numbers as cholesky_solve of each)."""
    n = len(lower)
    y = [0.0] * n
    for i in range(n):
        row = lower[i]
        s = rhs[i]
        for k in range(i):
            s -= row[k] * y[k]
        y[i] = s / row[i]
    x = y                       # overwritten from the last entry up: x[i] needs y[i] and x[i+1:] only
    for i in range(n - 1, -1, -1):
        s = y[i]
        for k in range(i + 1, n):
            s -= lower[k][i] * x[k]
        x[i] = s / lower[i][i]
    return x


def matrix_product(matrix: Sequence[Sequence[float]], x: Sequence[float]) -> list[float]:
    """matrix x, each row summed left to right from its first product (M0 times an acceleration)."""
    product = []
    for row in matrix:
        total = row[0] * x[0]
        for j in range(1, len(x)):
            total += row[j] * x[j]
        product.append(total)
    return product


def kinetic_energy(robot: RobotDescription, q: Sequence[float], dq: Sequence[float]) -> float:
    """Sum over the bodies of 1/2 (m v.v + 2 v.(w x h) + w.Io w), from the body velocities (not from M)."""
    constants = robot.joint_constants
    frames = joint_transforms(constants, q)
    wx = wy = wz = vx = vy = vz = 0.0
    energy = 0.0
    for i in range(len(constants)):
        revolute, _u, _v, _w, _r, _p, (sx, sy, sz), _uu, m, (hx, hy, hz), (ixx, ixy, ixz, iyy, iyz, izz) = constants[i]
        (e0, e1, e2, e3, e4, e5, e6, e7, e8), (px, py, pz) = frames[i]
        bx = vx + (wy * pz - wz * py)
        by = vy + (wz * px - wx * pz)
        bz = vz + (wx * py - wy * px)
        wx, wy, wz = e0 * wx + e3 * wy + e6 * wz, e1 * wx + e4 * wy + e7 * wz, e2 * wx + e5 * wy + e8 * wz
        vx, vy, vz = e0 * bx + e3 * by + e6 * bz, e1 * bx + e4 * by + e7 * bz, e2 * bx + e5 * by + e8 * bz
        if revolute:
            wx, wy, wz = wx + sx * dq[i], wy + sy * dq[i], wz + sz * dq[i]
        else:
            vx, vy, vz = vx + sx * dq[i], vy + sy * dq[i], vz + sz * dq[i]
        lx = ixx * wx + ixy * wy + ixz * wz
        ly = ixy * wx + iyy * wy + iyz * wz
        lz = ixz * wx + iyz * wy + izz * wz
        cross = vx * (wy * hz - wz * hy) + vy * (wz * hx - wx * hz) + vz * (wx * hy - wy * hx)
        energy += 0.5 * (m * (vx * vx + vy * vy + vz * vz) + 2.0 * cross + (wx * lx + wy * ly + wz * lz))
        if robot.armature and robot.armature[i] != 0.0:
            energy += 0.5 * robot.armature[i] * (dq[i] * dq[i])                         # the rotor's
    return energy


def potential_energy(robot: RobotDescription, q: Sequence[float]) -> float:
    """g times the sum of m z_com over the bodies, z up in the root link (zero at its origin)."""
    constants = robot.joint_constants
    frames = joint_transforms(constants, q)
    r0, r1, r2 = 0.0, 0.0, 1.0      # third row of the rotation from frame i to the root
    height = 0.0                    # z of origin i in the root
    total = 0.0
    for i in range(len(constants)):
        m, (hx, hy, hz) = constants[i][8], constants[i][9]
        (e0, e1, e2, e3, e4, e5, e6, e7, e8), (px, py, pz) = frames[i]
        height += r0 * px + r1 * py + r2 * pz
        r0, r1, r2 = r0 * e0 + r1 * e3 + r2 * e6, r0 * e1 + r1 * e4 + r2 * e7, r0 * e2 + r1 * e5 + r2 * e8
        total += m * height + (r0 * hx + r1 * hy + r2 * hz)
    return robot.gravity * total
