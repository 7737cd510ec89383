"""The parameter ranges the FMUs enforce, against the paper's conditions written here.

Section III states the design conditions of the surface (eq. 10: 0 < a < 1, m1, m2 > 0,
lambda1 > lambda2, 1 < lambda2 < 2), the reaching law and adaptive laws (eq. 12-14: positive gains
k1..k4, eta1, eta2) and the observer (eq. 18-19: b1, b2 > 0, h1 > 1, h2 < 1, v > 0; b3 >= |d'| >= 0,
so b3_hat(0) >= 0; h2 > 0 too, or sig^h2 is singular at 0). The arm needs a positive definite
inertia (p1 > 0, p2 > 0, p1 p2 > p3^2, since det M = p1 p2 - p3^2 cos^2 q2) and the true model
M0 / (1 - model_error) needs model_error < 1 (paper note 6). Each condition is checked on the FMU
through FMI (a violating value is refused at initialisation, a value just inside is accepted) and
on the plain-Python gains; none is read from the FMUs' parameter tables.
"""
from __future__ import annotations

import math

import pytest
from fmpy.fmi1 import FMICallException

from armcosim.controller_fmu.gains import JointGains
from helpers import ROOT, SingleFmu, settings_and_gains

#: parameter -> (values that violate the paper's condition, values that satisfy it)
CONTROLLER_CONDITIONS = {
    "a": ([0.0, 1.0, -0.2, 1.5], [1e-6, 0.5, 0.999999]),                    # 0 < a < 1
    "l2": ([1.0, 2.0, 0.5, 2.5], [1.000001, 1.5, 1.999999]),                # 1 < lambda2 < 2
    "h1": ([1.0, 0.5], [1.000001, 3.0]),                                     # h1 > 1
    "h2": ([0.0, 1.0, 1.5, -0.5], [1e-6, 0.5, 0.999999]),                   # 0 < h2 < 1
    "b3_hat0": ([-1e-9, -1.0], [0.0, 2.0]),                                  # b3 >= 0
    **{gain: ([0.0, -1e-9, -5.0], [1e-9, 3.0])                               # positive gains
       for gain in ("m1", "m2", "k1_hat0", "k2", "k3_hat0", "k4", "eta1", "eta2", "b1", "b2", "v")},
}
#: lambda1 > lambda2 (eq. 10), with lambda2 = 4/3 and 1.9.
LAMBDA_PAIRS_REFUSED = [(4.0 / 3.0, 4.0 / 3.0), (1.2, 4.0 / 3.0), (1.9, 1.9), (1.5, 1.9)]
LAMBDA_PAIRS_ACCEPTED = [(1.34, 4.0 / 3.0), (2.0, 1.9), (5.0, 1.01)]
#: p1, p2, p3 -> positive definite inertia iff p1 > 0, p2 > 0, p1 p2 > p3^2.
ARMS_REFUSED = [dict(p1=0.0, p2=0.76, p3=0.0), dict(p1=2.9, p2=-0.1, p3=0.0), dict(p1=1.0, p2=1.0, p3=1.0),
                dict(p1=1.0, p2=1.0, p3=-1.0), dict(p1=2.0, p2=0.5, p3=1.2)]
ARMS_ACCEPTED = [dict(p1=1.0, p2=1.0, p3=0.999), dict(p1=2.0, p2=0.5, p3=-0.99), dict(p1=2.9, p2=0.76, p3=0.87)]


def _accepts(path, parameters: dict) -> bool:
    """Whether the FMU runs with these parameters. The native FMUs refuse with an error status from
    exitInitializationMode, as FMI 2.0 asks; pythonfmu ignores what exit_initialization_mode returns,
    so the Python FMUs log the error there and refuse the first doStep (fmi2Discard)."""
    try:
        fmu = SingleFmu(path, parameters)
    except FMICallException:
        return False
    try:
        fmu.step(0.0, 1e-3)
    except FMICallException:
        return False
    finally:
        fmu.close()
    return True


def _cases(conditions):
    return [(name, value, ok) for name, (bad, good) in conditions.items()
            for value, ok in [*((v, False) for v in bad), *((v, True) for v in good)]]


@pytest.mark.parametrize("name, value, allowed", _cases(CONTROLLER_CONDITIONS))
def test_controller_gains_follow_the_papers_conditions(name, value, allowed):
    settings, gains = settings_and_gains(**{name: value})
    assert (settings.problems() + gains.problems() == []) == allowed, (name, value)


@pytest.mark.parametrize("l1, l2", LAMBDA_PAIRS_REFUSED + LAMBDA_PAIRS_ACCEPTED)
def test_lambda1_must_exceed_lambda2(l1, l2):
    assert (JointGains(l1=l1, l2=l2).problems() == []) == (l1 > l2)


def test_controller_fmu_refuses_every_value_outside_the_papers_conditions(controller_fmu):
    wrong = [(name, value) for name, value, allowed in _cases(CONTROLLER_CONDITIONS)
             if _accepts(controller_fmu, {name: value}) != allowed]
    wrong += [(("l1", "l2"), pair) for pair in LAMBDA_PAIRS_REFUSED + LAMBDA_PAIRS_ACCEPTED
              if _accepts(controller_fmu, {"l1": pair[0], "l2": pair[1]}) != (pair[0] > pair[1])]
    assert wrong == []


@pytest.mark.parametrize("which", ["controller", "plant"])
def test_fmus_refuse_a_nominal_arm_without_positive_definite_inertia(which, controller_fmu, plant_fmu):
    path = controller_fmu if which == "controller" else plant_fmu
    for arm in ARMS_REFUSED + ARMS_ACCEPTED:
        positive_definite = arm["p1"] > 0 and arm["p2"] > 0 and arm["p1"] * arm["p2"] > arm["p3"] ** 2
        assert _accepts(path, arm) == positive_definite, arm


def test_plant_fmu_refuses_model_errors_without_a_true_inertia(plant_fmu):
    # M = M0 / (1 - model_error) is positive definite (and finite) only for model_error < 1.
    for model_error in (1.0, 1.5, math.inf):
        assert not _accepts(plant_fmu, {"model_error": model_error}), model_error
    for model_error in (0.0, 0.1, 0.9):
        assert _accepts(plant_fmu, {"model_error": model_error}), model_error


@pytest.mark.parametrize("arm", ARMS_REFUSED + ARMS_ACCEPTED)
def test_nominal_arm_problems_follow_positive_definiteness(arm):
    from armcosim.robot_model.closed_form import ArmParameters

    positive_definite = arm["p1"] > 0 and arm["p2"] > 0 and arm["p1"] * arm["p2"] > arm["p3"] ** 2
    assert (ArmParameters(**arm).problems() == []) == positive_definite


def test_arm_problems_say_which_parameter_and_why():
    from armcosim.robot_model.closed_form import ArmParameters

    assert ArmParameters(p1=0.0, p3=0.0).problems() == ["p1 = 0.0 must be > 0"]
    assert ArmParameters(p2=0.0, p3=0.0).problems() == ["p2 = 0.0 must be > 0"]
    assert ArmParameters(p4=math.nan).problems() == ["p4 = nan is not finite"]
    assert ArmParameters(p1=2.0, p2=0.5, p3=1.2).problems() == [
        "p1 p2 = 1.0 must exceed p3^2 = 1.44 for a positive definite inertia matrix"]


def test_lambda_condition_is_named_in_the_message():
    assert JointGains(l1=1.2).problems() == [
        "l1 = 1.2 must exceed l2 = 1.3333333333333333 (eq. 10: lambda1 > lambda2)"]


def test_plant_parameters_describe_the_manipulator():
    # Every plant parameter reaches the Manipulator: values all different from the defaults.
    from armcosim.robot_model.closed_form import ArmParameters
    from armcosim.robot_model.disturbance import ExternalDisturbance
    from armcosim.robot_model.closed_form_manipulator import Manipulator
    from armcosim.plant_fmu.parameters import manipulator_from_values

    values = {"p1": 3.1, "p2": 0.7, "p3": 0.9, "p4": 2.8, "p5": 0.95, "g": 9.81, "model_error": 0.17,
              "disturbance_offset[1]": 0.8, "disturbance_offset[2]": -1.2, "disturbance_amplitude[1]": 0.4,
              "disturbance_amplitude[2]": 0.9, "disturbance_frequency[1]": 1.3, "disturbance_frequency[2]": 0.6}
    assert manipulator_from_values(values) == Manipulator(
        arm=ArmParameters(p1=3.1, p2=0.7, p3=0.9, p4=2.8, p5=0.95, g=9.81), model_error=0.17,
        disturbance=ExternalDisturbance(offset=(0.8, -1.2), amplitude=(0.4, 0.9), frequency=(1.3, 0.6)))


def test_the_laws_settings_and_one_joints_gains_are_the_controller_parameters_each_once():
    # The paper FMU's parameters split in two: what the whole law takes and what each joint takes
    # (a robot's controller FMU declares the latter per joint), with the same defaults.
    from dataclasses import asdict, fields

    from armcosim.controller_fmu.gains import CONTROLLER_PARAMETERS, PER_JOINT_GAINS, LawSettings

    settings, gains = [f.name for f in fields(LawSettings)], [f.name for f in fields(JointGains)]
    assert tuple(gains) == PER_JOINT_GAINS
    assert sorted(settings + gains) == sorted(spec.name for spec in CONTROLLER_PARAMETERS)
    assert asdict(LawSettings()) | asdict(JointGains()) == {spec.name: spec.default for spec in CONTROLLER_PARAMETERS}


def test_the_c_twin_declares_the_same_settings_and_gains_name_for_name():
    # native/models/fo_nftsm_controller/gains.h mirrors controller_fmu/gains.py: the two structs'
    # members are the dataclasses' fields, in their order.
    import re
    from dataclasses import fields

    from armcosim.controller_fmu.gains import LawSettings

    header = (ROOT / "native" / "models" / "fo_nftsm_controller" / "gains.h").read_text()
    for cls in (LawSettings, JointGains):
        body = re.search(r"typedef struct \{([^}]*)\} " + cls.__name__ + ";", header).group(1)
        members = [name for line in body.split(";") if line.strip()
                   for name in re.sub(r"^\s*(int|double)\s+", "", line.strip()).replace(" ", "").split(",")]
        assert members == [f.name for f in fields(cls)], cls.__name__
