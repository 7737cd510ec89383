"""The hot paths written out for speed compute exactly what the readable definitions do.

Bit-identity, not a tolerance: the fast paths keep every floating-point operation and its order, so
any difference means a changed formula. A closed loop with sign() switching can amplify a 1-ulp
change far beyond 1e-12 (docs/paper-notes.md), so "close" would not protect the end-to-end results.
"""
from __future__ import annotations

import random
from dataclasses import fields

from helpers import SingleFmu

from armcosim.controller_fmu.control_law import ControlOutput, FoNftsmLaw
from armcosim.controller_fmu.gains import CONTROLLER_PARAMETERS, JointGains, LawSettings
from armcosim.robot_model.closed_form import ArmParameters, bias_torque, inertia_matrix, solve_symmetric
from armcosim.robot_model.disturbance import ExternalDisturbance
from armcosim.plant_fmu.integrator import integrate_fixed_step, integrate_two_joints
from armcosim.robot_model.closed_form_manipulator import Manipulator
from armcosim.plant_fmu.parameters import ARM_PARAMETERS, PLANT_PARAMETERS, arm_from_values, manipulator_from_values
from armcosim.trajectory_fmu.sine import SECTION_V_REFERENCE

# A non-default arm and disturbance, so that no parameter can be silently ignored.
PLANT = Manipulator(arm=ArmParameters(p1=3.1, p2=0.7, p3=0.9, p4=2.8, p5=0.95, g=9.81), model_error=0.17,
                    disturbance=ExternalDisturbance(offset=(0.8, -1.2), amplitude=(0.4, 0.9), frequency=(1.3, 0.6)))


def _composed_derivative(t, x, tau):
    """d/dt (q, dq) from the arm_dynamics definitions of eq. 6, as the plant computed it before."""
    q, dq = x[:2], x[2:]
    keep = 1.0 - PLANT.model_error
    tau_d = PLANT.disturbance.torque(t)
    bias = bias_torque(PLANT.arm, q, dq)
    ddq = solve_symmetric(inertia_matrix(PLANT.arm, q[1]),
                          (keep * (tau[0] + tau_d[0]) - bias[0], keep * (tau[1] + tau_d[1]) - bias[1]))
    return (dq[0], dq[1], ddq[0], ddq[1])


def _random_cases(count):
    generator = random.Random(20240605)
    for _ in range(count):
        state = tuple(generator.uniform(-3.0, 3.0) for _ in range(4))
        if generator.random() < 0.2:                      # a joint at rest: the zero terms of C dq
            state = (state[0], state[1], 0.0, state[3])
        yield (generator.uniform(0.0, 100.0), state, (generator.uniform(-250, 250), generator.uniform(-90, 90)),
               generator.choice((1, 2, 4, 7)))


def test_plant_acceleration_is_bit_identical_to_eq_6_composed():
    for t, state, tau, _ in _random_cases(2000):
        assert PLANT.acceleration(t, state[:2], state[2:], tau) == _composed_derivative(t, state, tau)[2:]


def test_two_joint_rk4_is_bit_identical_to_the_generic_rk4():
    for t, state, tau, substeps in _random_cases(500):
        generic = integrate_fixed_step(lambda tt, x, tau=tau: _composed_derivative(tt, x, tau), t, state, 1e-3,
                                       substeps)
        assert integrate_two_joints(PLANT.held_torque_acceleration(tau), t, state, 1e-3, substeps) == generic



def _defaults(specs):
    return {spec.name: spec.default for spec in specs}


def test_all_outputs_read_at_once_are_the_models_values_in_declared_order(fmu_dir):
    # A master reading every output in declared order gets the slave's output_values() in one go;
    # any other request goes through one getter per variable. Both must be the plain models' values
    # (bit for bit: the slaves call the same functions), including the plant's feedthrough ddq and d
    # after its torque changed (once read with the old torque), so a misplaced or stale output fails here.
    h, tau, state = 1e-3, (12.5, -3.25), (0.3, -0.2, 0.1, 0.4)
    plant_values = _defaults(PLANT_PARAMETERS)
    plant = manipulator_from_values(plant_values)
    moved = integrate_two_joints(plant.held_torque_acceleration(tau), 0.0, state, h, int(plant_values["substeps"]))
    new_tau = (2.0 * tau[0], -tau[1])
    ddq = plant.acceleration(h, moved[:2], moved[2:], new_tau)
    expected_plant = [*moved, *ddq, *plant.lumped_disturbance(h, moved[:2], moved[2:], ddq)]

    measured = {"q": state[:2], "dq": state[2:], "q_ref": (0.5, 0.1), "dq_ref": (-0.3, 0.2), "ddq_ref": (1.5, -0.7)}
    values = _defaults(CONTROLLER_PARAMETERS + ARM_PARAMETERS)
    law = FoNftsmLaw(LawSettings.from_values(values), arm_from_values(values), (JointGains.from_values(values),) * 2)
    law_output = law.step(h, *measured.values())
    expected_controller = [value for field in fields(ControlOutput) for value in getattr(law_output, field.name)]

    cases = (("TwoLinkArm", {"q0[1]": state[0], "q0[2]": state[1], "dq0[1]": state[2], "dq0[2]": state[3]},
              [{"tau[1]": tau[0], "tau[2]": tau[1]}, {"tau[1]": new_tau[0], "tau[2]": new_tau[1]}], expected_plant),
             ("FoNftsmController", {}, [{f"{name}[{i + 1}]": v[i] for name, v in measured.items() for i in (0, 1)}],
              expected_controller),
             ("SineTrajectory", {}, [], [value for vector in SECTION_V_REFERENCE.evaluate(h) for value in vector]))
    for name, parameters, input_sets, expected in cases:
        with SingleFmu(fmu_dir / f"{name}.fmu", parameters) as fmu:
            outputs = [v.name for v in fmu.description.modelVariables if v.causality == "output"]
            if input_sets:
                fmu.set_values(input_sets[0])
            fmu.step(0.0, h)
            for inputs in input_sets[1:]:
                fmu.get(*outputs)        # read first: the slave keeps what it read until its inputs change
                fmu.set_values(inputs)
            assert fmu.get(*outputs) == expected, name
            assert fmu.get(*reversed(outputs))[::-1] == expected, name
