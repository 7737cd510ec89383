"""Each FMU through FMI calls: validation, the plant against solve_ivp, the controller against its math."""
from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from fmpy.validation import validate_fmu
from scipy.integrate import solve_ivp

from armcosim.builder.recipes import RECIPES
from armcosim.robot_model.closed_form import ArmParameters
from armcosim.robot_model.closed_form_manipulator import Manipulator
import reference_math as ref
from helpers import SingleFmu, paper_law
from armcosim.trajectory_fmu.sine import SECTION_V_REFERENCE


@pytest.mark.parametrize("name", sorted(RECIPES))
def test_fmu_passes_fmpy_validate(fmu_dir, name):
    assert validate_fmu(str(fmu_dir / name)) == []


@pytest.mark.parametrize("name", sorted(RECIPES))
def test_model_description_declares_units_and_origin(fmu_dir, name):
    from fmpy import read_model_description

    description = read_model_description(str(fmu_dir / name))
    assert description.generationTool.startswith("armcosim")
    assert description.author and description.description and description.version
    outputs = [v for v in description.modelVariables if v.causality == "output"]
    assert outputs and all(v.unit for v in outputs if not v.name.startswith(("s[", "k1_hat", "k3_hat")))



def _parameter_specs():
    from armcosim.controller_fmu.gains import CONTROLLER_PARAMETERS
    from armcosim.plant_fmu.parameters import ARM_PARAMETERS, PLANT_PARAMETERS
    from armcosim.trajectory_fmu.sine_trajectory_slave import TRAJECTORY_PARAMETERS

    return {"TwoLinkArm.fmu": PLANT_PARAMETERS, "FoNftsmController.fmu": CONTROLLER_PARAMETERS + ARM_PARAMETERS,
            "SineTrajectory.fmu": TRAJECTORY_PARAMETERS}


@pytest.mark.parametrize("name", sorted(RECIPES))
def test_model_description_declares_input_units_and_every_parameter_range(fmu_dir, name):
    # A tool wiring the FMU sees units on every input and, on every parameter, exactly the bounds
    # the FMU enforces: declared min (max) where the parameter table has a finite lower (upper) bound.
    from fmpy import read_model_description

    variables = {v.name: v for v in read_model_description(str(fmu_dir / name)).modelVariables}
    inputs = [v for v in variables.values() if v.causality == "input"]
    assert all(v.unit for v in inputs)
    specs = _parameter_specs()[name]
    assert {spec.name for spec in specs} == {n for n, v in variables.items() if v.causality == "parameter"}
    for spec in specs:
        declared = variables[spec.name]
        assert (declared.min is not None, declared.max is not None) == \
            (math.isfinite(spec.minimum), math.isfinite(spec.maximum)), spec.name
        assert (declared.unit or "") == spec.unit, spec.name

def _torque(t: float) -> tuple[float, float]:
    """A torque profile that excites both joints and the coupling."""
    return (30.0 * math.sin(2.0 * t) + 20.0, 8.0 * math.cos(3.0 * t))


def _independent_derivative(tau):
    """d/dt (q, dq) of the true arm (model error 0.1, Section V's tau_d) from the Lagrangian of
    tests/reference_math.py, not from plant_fmu."""
    def derivative(t, x):
        q, dq = x[:2], x[2:]
        ddq = ref.true_acceleration(ref.DEFAULT_ARM, 0.1, q, dq, tau, ref.section_v_disturbance(t))
        return np.concatenate([dq, ddq])
    return derivative


H_HELD, STEPS_HELD = 1e-3, 2000                 # 2 s of held-torque intervals
Q0_HELD, DQ0_HELD = (0.2, -0.4), (0.5, 0.0)


@functools.cache
def _solve_ivp_states() -> np.ndarray:
    """solve_ivp's (q, dq) at t_1 .. t_2000, the torque held over each interval: the reference does not
    depend on the FMU, so it is integrated once for every FMU and sub-step count compared with it."""
    state = np.array([*Q0_HELD, *DQ0_HELD])
    states = []
    for k in range(STEPS_HELD):
        t = k * H_HELD
        reference = solve_ivp(_independent_derivative(_torque(t)), (t, t + H_HELD), state, method="DOP853",
                              rtol=1e-13, atol=1e-13)
        state = reference.y[:, -1]
        states.append(state)
    return np.array(states)


def _plant_error_against_solve_ivp(plant_fmu, substeps: int) -> float:
    """Worst state difference over 2 s between the plant FMU and solve_ivp on held-torque intervals."""
    parameters = {"q0[1]": Q0_HELD[0], "q0[2]": Q0_HELD[1], "dq0[1]": DQ0_HELD[0], "substeps": substeps}
    worst = 0.0
    with SingleFmu(plant_fmu, parameters) as fmu:
        for k, state in enumerate(_solve_ivp_states()):
            t = k * H_HELD
            tau = _torque(t)
            fmu.set(**{"tau[1]": tau[0], "tau[2]": tau[1]})
            fmu.step(t, H_HELD)
            got = np.array(fmu.get("q[1]", "q[2]", "dq[1]", "dq[2]"))
            worst = max(worst, float(np.max(np.abs(got - state))))
    return worst


def test_plant_fmu_matches_solve_ivp_with_torque_held(plant_fmu):
    # The plant holds tau over each communication step and integrates with RK4. With the default 4
    # sub-steps (0.25 ms) and this aggressive torque profile (accelerations ~100 rad/s2), RK4's
    # global error over 2 s is measured at 1.5e-9; solve_ivp (DOP853, tol 1e-13) is ~1e-11 from
    # exact. 1e-8 bounds the RK4 error with margin, 1e5 times below a visible tracking error.
    four_substeps = _plant_error_against_solve_ivp(plant_fmu, 4)
    assert four_substeps < 1e-8
    # And it is RK4: halving the sub-step divides the error by ~16 (2^4); demand at least 10.
    assert _plant_error_against_solve_ivp(plant_fmu, 2) > 10 * four_substeps


def test_plant_fmu_feedthrough_outputs_follow_the_torque(fmu_dir):
    plant = Manipulator()
    with SingleFmu(fmu_dir / "TwoLinkArm.fmu") as fmu:
        fmu.set(**{"tau[1]": 40.0, "tau[2]": 5.0})
        ddq = plant.acceleration(0.0, (0.0, 0.0), (0.0, 0.0), (40.0, 5.0))
        d = plant.lumped_disturbance(0.0, (0.0, 0.0), (0.0, 0.0), ddq)
        np.testing.assert_allclose(fmu.get("ddq[1]", "ddq[2]", "d[1]", "d[2]"), ddq + d, rtol=1e-14)


@pytest.mark.parametrize("variant", [1, 2, 3, 4])
def test_controller_fmu_torque_equals_plain_python_law(fmu_dir, variant):
    # An adapter check, not a check of the law: the FMU is a thin adapter around FoNftsmLaw, so fed
    # the same inputs over many samples (the GL history wraps, the gains adapt) it must give the same
    # torque, bit for bit. The law itself is checked against the paper in test_control_law_math.py.
    h = 1e-3
    law = paper_law(ArmParameters(), variant=variant)
    reference = SECTION_V_REFERENCE
    with SingleFmu(fmu_dir / "FoNftsmController.fmu", {"variant": variant}) as fmu:
        for k in range(1500):
            t = k * h
            q_ref, dq_ref, ddq_ref = reference.evaluate(t)
            # A made-up measured motion that lags the reference, with a wobble.
            q = (0.9 * q_ref[0] + 0.01 * math.sin(40 * t), 0.8 * q_ref[1])
            dq = (0.9 * dq_ref[0] + 0.4 * math.cos(40 * t), 0.8 * dq_ref[1])
            fmu.set_values({"q[1]": q[0], "q[2]": q[1], "dq[1]": dq[0], "dq[2]": dq[1],
                            "q_ref[1]": q_ref[0], "q_ref[2]": q_ref[1], "dq_ref[1]": dq_ref[0],
                            "dq_ref[2]": dq_ref[1], "ddq_ref[1]": ddq_ref[0], "ddq_ref[2]": ddq_ref[1]})
            fmu.step(t, h)
            expected = law.step(h, q, dq, q_ref, dq_ref, ddq_ref)
            got = fmu.get("tau[1]", "tau[2]", "d_hat[1]", "d_hat[2]", "s[1]", "s[2]")
            assert got == [*expected.torque, *expected.disturbance_estimate, *expected.sliding_variable]


def test_controller_outputs_before_the_first_sample(fmu_dir):
    with SingleFmu(fmu_dir / "FoNftsmController.fmu", {"k1_hat0": 6.0, "d_hat0": -3.5, "b3_hat0": 0.25}) as fmu:
        assert fmu.get("tau[1]", "tau[2]", "k1_hat[1]", "k3_hat[2]") == [0.0, 0.0, 6.0, 8.0]
        # The observer's initial estimate and gain are outputs from the start; s_a has no sample yet.
        assert fmu.get("d_hat[1]", "d_hat[2]", "b3_hat[1]", "b3_hat[2]", "s_a[1]", "s_a[2]") == \
            [-3.5, -3.5, 0.25, 0.25, 0.0, 0.0]


def test_trajectory_fmu_outputs_the_reference_at_the_end_of_each_step(fmu_dir):
    reference = SECTION_V_REFERENCE
    with SingleFmu(fmu_dir / "SineTrajectory.fmu") as fmu:
        assert fmu.get("q_ref[1]", "q_ref[2]") == pytest.approx([0.0, 1.0], abs=1e-15)
        for k in range(10):
            fmu.step(k * 0.01, 0.01)
        q, dq, ddq = reference.evaluate(0.1)
        assert fmu.get("q_ref[1]", "q_ref[2]", "dq_ref[1]", "dq_ref[2]", "ddq_ref[1]", "ddq_ref[2]") == \
            pytest.approx([*q, *dq, *ddq], rel=1e-12)
