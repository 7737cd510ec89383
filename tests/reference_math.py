"""Reference math written independently of armcosim's modules, for the tests to compare against.

Nothing here imports armcosim. The two-link arm's M, C and G come from a Lagrangian derivation
(sympy) of a physical arm: two rigid links in a vertical plane, joint angles q1 from the horizontal
and q2 relative to link 1, link i of mass m_i, length l_i, centre of mass at lc_i from its joint and
moment of inertia I_i about that centre. The textbook parameters p1..p5 of paper note 9 are
    p1 = m1 lc1^2 + m2 l1^2 + I1,  p2 = m2 lc2^2 + I2,  p3 = m2 l1 lc2,  p4 = m1 lc1 + m2 l1,  p5 = m2 lc2.
The paper's arm p = (2.9, 0.76, 0.87, 3.04, 0.87) is DEFAULT_ARM below (l1 = 1 since p3 = p5).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import sympy as sp


@dataclass(frozen=True)
class PhysicalArm:
    m1: float
    lc1: float
    inertia1: float
    l1: float
    m2: float
    lc2: float
    inertia2: float
    g: float = 9.8

    def textbook_parameters(self) -> dict[str, float]:
        """p1..p5 and g as the FMUs take them (the mapping in this module's docstring)."""
        return {"p1": self.m1 * self.lc1 ** 2 + self.m2 * self.l1 ** 2 + self.inertia1,
                "p2": self.m2 * self.lc2 ** 2 + self.inertia2, "p3": self.m2 * self.l1 * self.lc2,
                "p4": self.m1 * self.lc1 + self.m2 * self.l1, "p5": self.m2 * self.lc2, "g": self.g}


#: A physical arm whose p1..p5 are the paper's defaults (2.9, 0.76, 0.87, 3.04, 0.87).
DEFAULT_ARM = PhysicalArm(m1=2.6, lc1=0.5, inertia1=0.51, l1=1.0, m2=1.74, lc2=0.5, inertia2=0.325)


@lru_cache(maxsize=1)
def _lagrangian_model():
    """M(q), C(q, dq) (Christoffel form) and G(q) from L = T - V, lambdified to numpy."""
    q1, q2, dq1, dq2 = sp.symbols("q1 q2 dq1 dq2", real=True)
    m1, lc1, i1, l1, m2, lc2, i2, g = sp.symbols("m1 lc1 I1 l1 m2 lc2 I2 g", positive=True)
    q, dq = [q1, q2], [dq1, dq2]
    # Centres of mass in the plane (y up) and their velocities by the chain rule.
    c1 = sp.Matrix([lc1 * sp.cos(q1), lc1 * sp.sin(q1)])
    c2 = sp.Matrix([l1 * sp.cos(q1) + lc2 * sp.cos(q1 + q2), l1 * sp.sin(q1) + lc2 * sp.sin(q1 + q2)])
    v1 = c1.jacobian(q) * sp.Matrix(dq)
    v2 = c2.jacobian(q) * sp.Matrix(dq)
    kinetic = (m1 * v1.dot(v1) + i1 * dq1 ** 2 + m2 * v2.dot(v2) + i2 * (dq1 + dq2) ** 2) / 2
    potential = g * (m1 * c1[1] + m2 * c2[1])
    inertia = sp.simplify(sp.hessian(kinetic, dq))
    christoffel = sp.zeros(2, 2)
    for k in range(2):
        for j in range(2):
            christoffel[k, j] = sp.simplify(sum(
                (sp.diff(inertia[k, j], q[i]) + sp.diff(inertia[k, i], q[j]) - sp.diff(inertia[i, j], q[k]))
                * dq[i] / 2 for i in range(2)))
    gravity = sp.simplify(sp.Matrix([sp.diff(potential, qi) for qi in q]))
    # The Euler-Lagrange equations themselves, d/dt dL/ddq - dL/dq, as M ddq + h(q, dq): this
    # checks the Christoffel C against the derivation (C dq must equal h - G).
    lagrangian = kinetic - potential
    bias = sp.Matrix([sum(sp.diff(sp.diff(lagrangian, dq[k]), x) * dx for x, dx in zip(q, dq))
                      - sp.diff(lagrangian, q[k]) for k in range(2)])
    assert sp.simplify(bias - christoffel * sp.Matrix(dq) - gravity) == sp.zeros(2, 1)
    arguments = (q1, q2, dq1, dq2, m1, lc1, i1, l1, m2, lc2, i2, g)
    # Each matrix as a flat list of scalar expressions on math floats (far faster than numpy arrays
    # per call, which matters inside solve_ivp).
    return tuple(sp.lambdify(arguments, list(expression), "math") for expression in (inertia, christoffel, gravity))


def _call(function, arm: PhysicalArm, q, dq=(0.0, 0.0)) -> np.ndarray:
    return np.array(function(float(q[0]), float(q[1]), float(dq[0]), float(dq[1]), arm.m1, arm.lc1, arm.inertia1,
                             arm.l1, arm.m2, arm.lc2, arm.inertia2, arm.g), dtype=float)


def inertia(arm: PhysicalArm, q) -> np.ndarray:
    return _call(_lagrangian_model()[0], arm, q).reshape(2, 2)


def coriolis(arm: PhysicalArm, q, dq) -> np.ndarray:
    return _call(_lagrangian_model()[1], arm, q, dq).reshape(2, 2)


def gravity(arm: PhysicalArm, q) -> np.ndarray:
    return _call(_lagrangian_model()[2], arm, q).reshape(2)


def true_acceleration(arm: PhysicalArm, model_error: float, q, dq, torque, tau_d) -> np.ndarray:
    """ddq of the true arm M = M0 / (1 - model_error), likewise C and G (paper note 6), driven by tau + tau_d."""
    scale = 1.0 / (1.0 - model_error)
    rhs = np.asarray(torque, float) + np.asarray(tau_d, float) - scale * (coriolis(arm, q, dq) @ np.asarray(dq)
                                                                           + gravity(arm, q))
    return np.linalg.solve(scale * inertia(arm, q), rhs)


def section_v_disturbance(t: float, offset=(1.0, 1.0), amplitude=(0.5, 0.5), frequency=(1.0, 1.0)) -> np.ndarray:
    """tau_d = offset + amplitude sin(2 pi f t) per joint (Section V: 1 + 0.5 sin(2 pi t))."""
    return np.array([o + a * math.sin(2.0 * math.pi * f * t) for o, a, f in zip(offset, amplitude, frequency)])


def sig(x, power):
    """|x|^power sign(x), elementwise."""
    x = np.asarray(x, dtype=float)
    return np.abs(x) ** power * np.sign(x)
