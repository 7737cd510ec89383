"""RK4 and the sine reference against math worked here (not the modules' own definitions).

- RK4 (plant_fmu/integrator.py): one classical Runge-Kutta step on dx/dt = lambda x multiplies x by
  the degree-4 Taylor polynomial of exp(lambda h), exactly; on dx/dt = f(t) it is Simpson's rule,
  exact for cubics in t; the two-joint version must equal a textbook RK4 written below.
- The reference (trajectory_fmu/sine.py): q_d = offset + A sin(w t + phase) with its first two
  derivatives differentiated by sympy; through the trajectory FMU as well.
Tolerances are rounding-level (1e-13 relative, a few ulp of sums of order-1 terms); any wrong stage
weight or time shifts results by order h^2 or more (1e-6 at these steps).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from armcosim.plant_fmu.integrator import integrate_fixed_step, integrate_two_joints, rk4_step
from armcosim.trajectory_fmu.sine import SECTION_V_REFERENCE, SineReference

from helpers import SingleFmu


@pytest.mark.parametrize("rate, h", [(-3.0, 0.1), (2.0, 0.05), (-40.0, 0.01)])
def test_rk4_step_is_the_degree_four_taylor_polynomial(rate, h):
    z = rate * h
    amplification = 1 + z + z ** 2 / 2 + z ** 3 / 6 + z ** 4 / 24
    (x,) = rk4_step(lambda t, x: (rate * x[0],), 0.3, (1.7,), h)
    assert x == pytest.approx(1.7 * amplification, rel=1e-14)


def test_rk4_is_exact_for_cubic_forcing_in_time():
    # x' = 4 t^3 - 3 t^2 + t: the exact x(t1) - x(t0) = [t^4 - t^3 + t^2/2]; Simpson's rule is exact.
    def exact(t):
        return t ** 4 - t ** 3 + t ** 2 / 2

    t0, duration, substeps = 0.7, 0.9, 3
    (x,) = integrate_fixed_step(lambda t, x: (4 * t ** 3 - 3 * t ** 2 + t,), t0, (2.0,), duration, substeps)
    assert x == pytest.approx(2.0 + exact(t0 + duration) - exact(t0), rel=1e-14)


def _textbook_rk4(f, t, x, h, n):
    x = np.array(x, dtype=float)
    dt = h / n
    for i in range(n):
        s = t + i * dt
        k1 = f(s, x)
        k2 = f(s + dt / 2, x + dt / 2 * k1)
        k3 = f(s + dt / 2, x + dt / 2 * k2)
        k4 = f(s + dt, x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


@pytest.mark.parametrize("substeps", [1, 3])
def test_two_joint_rk4_is_the_textbook_method(substeps):
    # A time-varying, coupled, nonlinear acceleration so that every stage and argument matters.
    def acceleration(t, q1, q2, v1, v2):
        return (math.sin(q2) * v1 - 2.0 * q1 + math.cos(3 * t), v1 * v2 - q2 + 0.5 * t)

    def f(t, x):
        return np.array([x[2], x[3], *acceleration(t, *x)])

    start = (0.4, -0.3, 1.1, 0.6)
    got = integrate_two_joints(acceleration, 0.2, start, 0.05, substeps)
    np.testing.assert_allclose(got, _textbook_rk4(f, 0.2, start, 0.05, substeps), rtol=1e-13, atol=1e-14)
    generic = integrate_fixed_step(lambda t, x: tuple(f(t, x)), 0.2, start, 0.05, substeps)
    np.testing.assert_allclose(generic, _textbook_rk4(f, 0.2, start, 0.05, substeps), rtol=1e-13, atol=1e-14)


REFERENCE = dict(amplitude=(1.3, 0.7), angular_frequency=(3.0, 5.0), phase=(0.2, math.pi / 2), offset=(0.1, -0.4))


def _sympy_reference(t_value: float) -> list[float]:
    t = sp.Symbol("t")
    values = []
    for order in range(3):
        for a, w, p, o in zip(*(REFERENCE[k] for k in ("amplitude", "angular_frequency", "phase", "offset"))):
            values.append(float(sp.diff(o + a * sp.sin(w * t + p), t, order).subs(t, t_value)))
    return values          # q1, q2, dq1, dq2, ddq1, ddq2


@pytest.mark.parametrize("t", [0.0, 0.37, 2.5])
def test_sine_reference_and_its_derivatives(t):
    q, dq, ddq = SineReference(**REFERENCE).evaluate(t)
    np.testing.assert_allclose([*q, *dq, *ddq], _sympy_reference(t), rtol=1e-13, atol=1e-14)


def test_section_v_reference_is_sin_3t_and_cos_3t():
    q, dq, ddq = SECTION_V_REFERENCE.evaluate(0.4)
    np.testing.assert_allclose([*q, *dq, *ddq], [math.sin(1.2), math.cos(1.2), 3 * math.cos(1.2), -3 * math.sin(1.2),
                                                 -9 * math.sin(1.2), -9 * math.cos(1.2)], rtol=1e-14, atol=1e-15)


def test_trajectory_fmu_outputs_the_reference_at_the_end_of_each_step(trajectory_fmu):
    parameters = {f"{name}[{i + 1}]": value[i] for name, value in REFERENCE.items() for i in (0, 1)}
    names = [f"{n}[{i}]" for n in ("q_ref", "dq_ref", "ddq_ref") for i in (1, 2)]
    with SingleFmu(trajectory_fmu, parameters) as fmu:
        np.testing.assert_allclose(fmu.get(*names), _sympy_reference(0.0), rtol=1e-13, atol=1e-14)
        for k in range(25):
            fmu.step(k * 0.01, 0.01)
        np.testing.assert_allclose(fmu.get(*names), _sympy_reference(0.25), rtol=1e-13, atol=1e-14)
