"""Rigid-body dynamics of the planar two-link arm, M(q) ddq + C(q, dq) dq + G(q) = tau.

The paper's reference [33] is not given; paper note 9 resolves it to the two-link model of
Liu Jinkun's sliding-mode textbook, parameterised by p1..p5 and g. This module is the one source of
truth for M, C and G: the plant integrates a scaled copy of it (the true model), the controller uses
it with the nominal parameters (M0, C0, G0).

Everything is plain floats: for two joints, tuples beat numpy's per-call cost by an order of
magnitude, and the closed-form 2x2 solve is as readable as a library call.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

Vector2 = tuple[float, float]
#: Symmetric 2x2 matrix stored as (m11, m12, m22).
Symmetric2 = tuple[float, float, float]
#: General 2x2 matrix stored row-major as (c11, c12, c21, c22).
Matrix2 = tuple[float, float, float, float]


@dataclass(frozen=True)
class ArmParameters:
    """Lumped inertial parameters of the textbook arm (kg m^2 and kg m) and gravity (m/s^2)."""

    p1: float = 2.9
    p2: float = 0.76
    p3: float = 0.87
    p4: float = 3.04
    p5: float = 0.87
    g: float = 9.8

    def problems(self) -> list[str]:
        """Readable reasons why these parameters give no physical arm (empty when they do)."""
        found = []
        for name in ("p1", "p2", "p3", "p4", "p5", "g"):
            value = getattr(self, name)
            if not math.isfinite(value):
                found.append(f"{name} = {value!r} is not finite")
        for name in ("p1", "p2"):
            if getattr(self, name) <= 0.0:
                found.append(f"{name} = {getattr(self, name)!r} must be > 0")
        # M is positive definite for every q2 iff p1 p2 > p3^2 (det M = p1 p2 - p3^2 cos^2 q2).
        if self.p1 > 0 and self.p2 > 0 and self.p1 * self.p2 <= self.p3 ** 2:
            found.append(f"p1 p2 = {self.p1 * self.p2!r} must exceed p3^2 = {self.p3 ** 2!r} "
                         "for a positive definite inertia matrix")
        return found


def inertia_matrix(arm: ArmParameters, q2: float) -> Symmetric2:
    """M(q) of eq. 6, depending on the elbow angle only."""
    c2 = math.cos(q2)
    m12 = arm.p2 + arm.p3 * c2
    return (arm.p1 + arm.p2 + 2.0 * arm.p3 * c2, m12, arm.p2)


def coriolis_matrix(arm: ArmParameters, q2: float, dq1: float, dq2: float) -> Matrix2:
    """C(q, dq) of eq. 6 in the Christoffel form, so that dM/dt - 2C is skew-symmetric."""
    h = arm.p3 * math.sin(q2)
    return (-h * dq2, -h * (dq1 + dq2), h * dq1, 0.0)


def gravity_vector(arm: ArmParameters, q1: float, q2: float) -> Vector2:
    """G(q) of eq. 6."""
    c12 = math.cos(q1 + q2)
    return (arm.p4 * arm.g * math.cos(q1) + arm.p5 * arm.g * c12, arm.p5 * arm.g * c12)


def bias_torque(arm: ArmParameters, q: Vector2, dq: Vector2) -> Vector2:
    """C(q, dq) dq + G(q): the torque that holds the arm at zero acceleration."""
    c11, c12, c21, c22 = coriolis_matrix(arm, q[1], dq[0], dq[1])
    g1, g2 = gravity_vector(arm, q[0], q[1])
    return (c11 * dq[0] + c12 * dq[1] + g1, c21 * dq[0] + c22 * dq[1] + g2)


def multiply_symmetric(m: Symmetric2, x: Vector2) -> Vector2:
    """M x for a symmetric 2x2 matrix."""
    return (m[0] * x[0] + m[1] * x[1], m[1] * x[0] + m[2] * x[1])


def solve_symmetric(m: Symmetric2, b: Vector2) -> Vector2:
    """M^-1 b by Cramer's rule (M is positive definite, so det > 0)."""
    det = m[0] * m[2] - m[1] * m[1]
    return ((m[2] * b[0] - m[1] * b[1]) / det, (m[0] * b[1] - m[1] * b[0]) / det)


def kinetic_energy(arm: ArmParameters, q: Vector2, dq: Vector2) -> float:
    """1/2 dq^T M(q) dq."""
    m_dq = multiply_symmetric(inertia_matrix(arm, q[1]), dq)
    return 0.5 * (dq[0] * m_dq[0] + dq[1] * m_dq[1])


def potential_energy(arm: ArmParameters, q: Vector2) -> float:
    """The potential whose gradient is G(q): g (p4 sin q1 + p5 sin(q1 + q2))."""
    return arm.g * (arm.p4 * math.sin(q[0]) + arm.p5 * math.sin(q[0] + q[1]))
