"""Each FMU alone through fmpy's own master (simulate_fmu) with input signals, against the plain math.

This is how a user of another tool meets the FMUs: no armcosim master, the FMU's start values set by
name, inputs from a table. simulate_fmu validates the FMU first and steps it at the output interval:
before doStep(t_k, h) it sets the inputs of t_k, after it records the outputs at t_k + h. Input
tables are sampled at exactly the communication points fmpy computes (k h), so fmpy's linear
interpolation returns the samples themselves.

Exact comparison: the FMUs are thin adapters around the same plain-Python functions, so fed the
same inputs and the same step sizes (fmpy's communicationStepSize is t_(k+1) - t_k, which differs
from h in the last bit for some k) they must give the same doubles. Any difference means the
adapter changes the math: a torque held over the wrong interval, a sample taken at the wrong time.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from fmpy import simulate_fmu

from armcosim.controller_fmu.control_law import FoNftsmLaw, initial_output
from armcosim.controller_fmu.gains import JointGains, LawSettings
from armcosim.robot_model.closed_form import ArmParameters
from armcosim.robot_model.disturbance import SECTION_V_DISTURBANCE
from armcosim.plant_fmu.integrator import integrate_fixed_step
from armcosim.robot_model.closed_form_manipulator import Manipulator
from armcosim.trajectory_fmu.sine import SECTION_V_REFERENCE, SineReference

H = 1e-3
STEPS = 500
TIMES = np.arange(STEPS + 1) * H          # the same k h that fmpy uses for its communication points
STEP_SIZES = np.diff(TIMES).tolist()      # fmpy's communicationStepSize: t_(k+1) - t_k, h to the last bit


def _inputs(columns: dict[str, np.ndarray]) -> np.ndarray:
    """A structured array time + one column per input, as simulate_fmu takes it."""
    table = np.zeros(len(TIMES), dtype=[("time", float)] + [(name, float) for name in columns])
    table["time"] = TIMES
    for name, values in columns.items():
        table[name] = values
    return table


def _simulate(fmu_dir, file_name: str, start_values: dict, inputs: np.ndarray | None, outputs: list[str]):
    return simulate_fmu(str(fmu_dir / file_name), start_time=0.0, stop_time=STEPS * H, output_interval=H,
                        start_values=start_values, input=inputs, output=outputs)


@pytest.mark.parametrize("model_error", [0.2, -0.4])     # -0.4: an arm lighter than its nominal model
def test_plant_fmu_alone_follows_manipulator_math(fmu_dir, model_error):
    tau = np.column_stack([25.0 * np.sin(2.0 * TIMES) + 15.0, 6.0 * np.cos(5.0 * TIMES)])
    start = {"q0[1]": 0.2, "q0[2]": -0.4, "dq0[1]": 0.5, "model_error": model_error,
             "disturbance_amplitude[2]": 2.0, "substeps": 3}
    names = ["q[1]", "q[2]", "dq[1]", "dq[2]", "ddq[1]", "ddq[2]", "d[1]", "d[2]"]
    result = _simulate(fmu_dir, "TwoLinkArm.fmu", start, _inputs({"tau[1]": tau[:, 0], "tau[2]": tau[:, 1]}),
                       names)
    assert len(result) == STEPS + 1 and np.array_equal(result["time"], TIMES)

    model = Manipulator(arm=ArmParameters(), model_error=model_error,
                        disturbance=replace(SECTION_V_DISTURBANCE, amplitude=(0.5, 2.0)))
    state = (0.2, -0.4, 0.5, 0.0)
    expected = []
    for k in range(STEPS + 1):
        # Row k: the state at t_k; ddq and d for that state and the torque currently applied, which
        # is tau(t_(k-1)) after a step (held over the step) and tau(t_0) before the first one.
        applied = tuple(tau[max(k - 1, 0)].tolist())
        q, dq = state[:2], state[2:]
        t = float(TIMES[k])
        ddq = model.acceleration(t, q, dq, applied)
        expected.append([*state, *ddq, *model.lumped_disturbance(t, q, dq, ddq)])
        if k < STEPS:
            held = tuple(tau[k].tolist())
            state = integrate_fixed_step(lambda tt, x, held=held: model.state_derivative(tt, x, held), t, state,
                                         STEP_SIZES[k], 3)
    got = np.column_stack([result[name] for name in names])
    np.testing.assert_array_equal(got, np.array(expected))
    # Not trivially satisfied: the arm moved (q2 by tens of mrad) and the disturbance is not zero.
    assert abs(got[-1, 1] - got[0, 1]) > 0.01 and np.max(np.abs(got[:, 6])) > 0.1


def test_controller_fmu_alone_follows_control_law(fmu_dir):
    reference = SECTION_V_REFERENCE
    q_ref, dq_ref, ddq_ref = (np.array(v) for v in zip(*(reference.evaluate(t) for t in TIMES)))
    # A made-up measured motion that lags the reference, with a wobble on joint 1.
    q = np.column_stack([0.9 * q_ref[:, 0] + 0.01 * np.sin(40 * TIMES), 0.8 * q_ref[:, 1]])
    dq = np.column_stack([0.9 * dq_ref[:, 0] + 0.4 * np.cos(40 * TIMES), 0.8 * dq_ref[:, 1]])
    signals = {}
    for name, values in (("q", q), ("dq", dq), ("q_ref", q_ref), ("dq_ref", dq_ref), ("ddq_ref", ddq_ref)):
        signals[f"{name}[1]"], signals[f"{name}[2]"] = values[:, 0], values[:, 1]
    start = {"k1_hat0": 6.0, "eta1": 40.0}
    names = [f"{base}[{i}]" for base in ("tau", "e", "s", "d_hat", "k1_hat", "k3_hat", "b3_hat", "s_a") for i in (1, 2)]
    result = _simulate(fmu_dir, "FoNftsmController.fmu", start, _inputs(signals), names)

    joints = (JointGains(k1_hat0=6.0, eta1=40.0),) * 2
    law = FoNftsmLaw(LawSettings(), ArmParameters(), joints)
    first = initial_output(joints)
    expected = [first]
    for k in range(STEPS):      # row k + 1 holds the outputs of the sample taken at t_k
        expected.append(law.step(STEP_SIZES[k], *(tuple(signal[k].tolist()) for signal in (q, dq, q_ref, dq_ref, ddq_ref))))
    fields = ("torque", "tracking_error", "sliding_variable", "disturbance_estimate", "k1_hat", "k3_hat", "b3_hat",
              "observer_sliding_variable")
    want = np.array([[getattr(out, f)[i] for f in fields for i in (0, 1)] for out in expected])
    got = np.column_stack([result[name] for name in names])
    np.testing.assert_array_equal(got, want)
    assert got[0, 8] == 6.0 and np.max(np.abs(got[:, 0])) > 10.0     # start value applied; real torque


def test_trajectory_fmu_alone_follows_sine(fmu_dir):
    start = {"amplitude[1]": 0.5, "angular_frequency[2]": 2.0, "phase[1]": 0.3, "offset[2]": -0.2}
    names = ["q_ref[1]", "q_ref[2]", "dq_ref[1]", "dq_ref[2]", "ddq_ref[1]", "ddq_ref[2]"]
    result = _simulate(fmu_dir, "SineTrajectory.fmu", start, None, names)
    reference = SineReference(amplitude=(0.5, 1.0), angular_frequency=(3.0, 2.0), phase=(0.3, math.pi / 2),
                              offset=(0.0, -0.2))
    want = np.array([[v for pair in reference.evaluate(t) for v in pair] for t in TIMES.tolist()])
    got = np.column_stack([result[name] for name in names])
    np.testing.assert_array_equal(got, want)

