"""The straight-line dynamics (robot_model.straight_line, compiled_dynamics) against dynamics.py, bit for bit.

The plant and controller FMUs call compiled versions of dynamics.py's functions, recorded from
dynamics.py's own operations: every result must be the same double as dynamics.py's (and so as the
C twin's, tests/test_robot_native_dynamics.py), signed zeros and NaN included, at random states of
every shipped robot and of made-up chains with prismatic joints, tilted origins and rotor inertia.
Where dynamics.py raises (a matrix that is not positive definite, a NaN state) the compiled function
raises the same error, with the same pivot.
"""
from __future__ import annotations

import dataclasses
import math
import random
import re

import pytest
from test_robot_native_dynamics import bits, made_up_chain, shipped_robots

from armcosim.plant_fmu.integrator import integrate_fixed_step, rk4_step
from armcosim.plant_fmu.newton_euler_plant import NewtonEulerPlant
from armcosim.plant_fmu.robot_parameters import robot_plant_from_values, robot_plant_parameters
from armcosim.plant_fmu.robot_plant import stiff_substeps
from armcosim.robot_model import dynamics
from armcosim.robot_model.compiled_dynamics import CompiledDynamics, compiled_dynamics
from armcosim.robot_model.straight_line import exact_key, straight_line

STATES = 40


def robots_under_test():
    return [*shipped_robots(), made_up_chain(random.Random(23)),
            dataclasses.replace(made_up_chain(random.Random(29)), name="made_up_armature",
                                armature=(0.1, 0.0, 0.3, 0.05, 0.2))]


def _state(rng: random.Random, n: int, spread: float = 3.0) -> tuple[list[float], list[float], list[float]]:
    return ([rng.uniform(-spread, spread) for _ in range(n)], [rng.uniform(-spread, spread) for _ in range(n)],
            [rng.uniform(-40.0, 40.0) for _ in range(n)])


@pytest.mark.parametrize("robot", robots_under_test(), ids=lambda r: r.name)
def test_every_compiled_function_gives_dynamics_py_bits(robot):
    compiled = CompiledDynamics(robot)
    rng = random.Random(robot.name)
    states = [_state(rng, robot.n) for _ in range(STATES)]
    # at rest and at zero: exact zeros, whose signs the compiled code must keep as dynamics.py makes them
    states += [([0.0] * robot.n, [0.0] * robot.n, [0.0] * robot.n), ([-0.0] * robot.n, [-0.0] * robot.n, [0.0] * robot.n)]
    for q, dq, tau in states:
        inertia = dynamics.inertia_matrix(robot, q)
        lower = dynamics.cholesky_factor(inertia)
        assert bits(compiled.forward_dynamics(q, dq, tau)) == bits(dynamics.forward_dynamics(robot, q, dq, tau))
        assert bits(compiled.inertia_and_bias(q, dq)) == bits(dynamics.inertia_and_bias(robot, q, dq))
        assert bits(compiled.factored_inertia_and_bias(q, dq)) == bits((lower, dynamics.inertia_and_bias(robot, q, dq)[1]))
        assert bits(compiled.inertia_matrix(q)) == bits(inertia)
        assert bits(compiled.cholesky_factor(inertia)) == bits(lower)
        assert bits(compiled.cholesky_substitute(lower, tau)) == bits(dynamics.cholesky_substitute(lower, tau))
        assert bits(compiled.cholesky_solve(inertia, tau)) == bits(dynamics.cholesky_solve(inertia, tau))


def test_a_matrix_that_is_not_positive_definite_raises_as_in_dynamics_py():
    robot = max(shipped_robots(), key=lambda r: r.n)
    compiled = CompiledDynamics(robot)
    matrix = dynamics.inertia_matrix(robot, [0.3] * robot.n)
    matrix[2][2] = -1.0                                   # the third pivot fails
    with pytest.raises(dynamics.NotPositiveDefinite) as reference:
        dynamics.cholesky_factor(matrix)
    with pytest.raises(dynamics.NotPositiveDefinite) as written:
        compiled.cholesky_factor(matrix)
    assert (written.value.index, str(written.value)) == (reference.value.index, str(reference.value)) == (2, str(reference.value))
    nan_state = [math.nan] * robot.n
    with pytest.raises(dynamics.NotPositiveDefinite) as reference:
        dynamics.forward_dynamics(robot, nan_state, [0.0] * robot.n, [0.0] * robot.n)
    with pytest.raises(dynamics.NotPositiveDefinite) as written:
        compiled.forward_dynamics(nan_state, [0.0] * robot.n, [0.0] * robot.n)
    assert written.value.index == reference.value.index == 0


def test_only_operations_known_to_give_their_operand_are_left_out():
    # x * 1.0, x / 1.0, x - 0.0, x + -0.0 are x for every double; 0.0 + x is not (-0.0 gives +0.0), nor x * 0.0
    def function(x, functions):
        return [x * 1.0, 1.0 * x, x / 1.0, x - 0.0, x + -0.0, -0.0 + x, 0.0 + x, x * 0.0, x - (-0.0)]

    written = straight_line(function, (None,), "identities")
    assert written.source.splitlines()[-1] == "    return [i0, i0, i0, i0, i0, i0, (0.0 + i0), (i0 * 0.0), (i0 - (-0.0))]"
    for x in (-0.0, 0.0, 1.5, -2.25, math.inf, -math.inf, 5e-324):
        assert bits(written(x)) == bits(function(x, math))
    assert all(math.isnan(v) for v in written(math.nan))


def test_recording_refuses_control_flow_and_binds_non_finite_constants():
    def branching(x, functions):
        return [x if x else 1.0]

    with pytest.raises(TypeError, match="cannot steer"):
        straight_line(branching, (None,), "branching")

    def with_infinity(x, functions):
        return [x * math.inf, functions.sqrt(x) + 2.0]

    written = straight_line(with_infinity, (None,), "unbounded")
    assert re.fullmatch(r"    return \[\(i0 \* _k\d+\), \(v0 \+ 2\.0\)\]", written.source.splitlines()[-1])
    assert "inf" not in written.source                   # bound by name, never written as text
    assert bits(written(4.0)) == bits(with_infinity(4.0, math))
    with pytest.raises(ValueError):                      # sqrt's domain error, as math.sqrt raises it
        written(-1.0)


@pytest.mark.parametrize("limit_torque", [0, 1])
@pytest.mark.parametrize("robot", shipped_robots(), ids=lambda r: r.name)
def test_the_plants_written_feedthrough_and_rk4_step_are_its_feedthrough_and_rk4_step(robot, limit_torque):
    """The frictionless plant's two written functions: the feedthrough (formed at the state, ddq and d)
    and the RK4 step from formed, each against the plain plant's, bit for bit; the torques drawn up
    to 40 N.m, so with limit_torque some are clamped (tau and the applied torque differ)."""
    values = {spec.name: spec.default for spec in robot_plant_parameters(robot)}
    plant = robot_plant_from_values(robot, {**values, "limit_torque": limit_torque})
    rng = random.Random(robot.name + "rk4")
    for _ in range(10):
        q, dq, tau = _state(rng, robot.n, 2.0)
        x, t, torque = (*q, *dq), rng.uniform(0.0, 10.0), plant.applied_torque(tau)
        lower, bias, ddq, d = plant.written_feedthrough(t, x, torque, tau)
        assert bits((lower, bias)) == bits(plant.formed(q, dq))
        assert bits((ddq, d)) == bits(plant.feedthrough(t, q, dq, tau))
        derivative = plant.held_torque_derivative(tau)
        assert bits(plant.written_rk4_step(t, 1e-3, x, lower, bias, torque)) == bits(rk4_step(derivative, t, x, 1e-3))


def test_written_dynamics_are_shared_only_between_descriptions_equal_bit_for_bit():
    robot = max(shipped_robots(), key=lambda r: r.n)
    again = max(shipped_robots(), key=lambda r: r.n)                  # read anew: another object, same numbers
    heavier = dataclasses.replace(robot, mass=(robot.mass[0] * 1.5, *robot.mass[1:]))
    assert again is not robot and compiled_dynamics(again) is compiled_dynamics(robot)
    assert compiled_dynamics(heavier) is not compiled_dynamics(robot)
    assert exact_key((0.0, (1.0,))) != exact_key((-0.0, (1.0,)))           # == and hash take them as one
    q, dq, tau = _state(random.Random(5), robot.n)
    assert bits(compiled_dynamics(heavier).forward_dynamics(q, dq, tau)) == bits(
        dynamics.forward_dynamics(heavier, q, dq, tau))


def test_the_frictionless_plant_steps_as_rk4_of_its_derivative_with_kept_factors_and_stiff_damping():
    """NewtonEulerPlant without friction over 20 steps of 1 ms, the torque changing every step: each
    step's RK4 sub-steps written out, the first from M0's factor and C0 dq + G0 kept from the
    feedthrough when it was read at that state (every other step here), the others formed anew; damped
    wrist joints make the plant take more sub-steps than its 2 (stiff_substeps). Every state is
    integrate_fixed_step's over held_torque_derivative with those sub-steps, bit for bit."""
    robot = next(r for r in shipped_robots() if r.name == "ur5e")
    values = {spec.name: spec.default for spec in robot_plant_parameters(robot)}
    plant = robot_plant_from_values(robot, {**values, "damping[4]": 5.0, "damping[5]": 5.0, "damping[6]": 5.0})
    model, h = NewtonEulerPlant(plant), 1e-3
    state = tuple(values[f"q0[{i}]"] for i in range(1, 7)) + (0.0,) * 6
    substeps = set()
    for k in range(20):
        t = k * h
        if k % 2:
            before = [5.0 * math.cos(k + i) for i in range(6)]
            model.feedthrough(model.hold(before), t, state, before)
        tau = [20.0 * math.sin(k + i) for i in range(6)]
        steps = stiff_substeps(plant.stiffness(state[:6]), h, 2)
        substeps.add(steps)
        expected = integrate_fixed_step(plant.held_torque_derivative(tau), t, state, h, steps)
        state = model.integrate(model.hold(tau), t, state, h, 2, None)
        assert bits(state) == bits(expected)
    assert min(substeps) > 2
