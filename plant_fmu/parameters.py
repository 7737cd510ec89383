"""Plant parameters with defaults and ranges, and the Manipulator they describe."""
from __future__ import annotations

from typing import Mapping

from fmu_support.parameter_spec import ParameterSpec, vector_specs, vector_value
from plant_fmu.arm_dynamics import ArmParameters
from plant_fmu.disturbance import ExternalDisturbance
from plant_fmu.manipulator import Manipulator

_ARM = ArmParameters()
_DISTURBANCE = ExternalDisturbance()

ARM_PARAMETERS: tuple[ParameterSpec, ...] = (
    ParameterSpec("p1", _ARM.p1, "Nominal arm parameter p1 of M11 = p1 + p2 + 2 p3 cos q2",
                  unit="kg.m2", minimum=0.0, minimum_open=True),
    ParameterSpec("p2", _ARM.p2, "Nominal arm parameter p2 (M22)", unit="kg.m2", minimum=0.0, minimum_open=True),
    ParameterSpec("p3", _ARM.p3, "Nominal arm parameter p3 (coupling inertia)", unit="kg.m2"),
    ParameterSpec("p4", _ARM.p4, "Nominal arm parameter p4 (gravity of link 1)", unit="kg.m"),
    ParameterSpec("p5", _ARM.p5, "Nominal arm parameter p5 (gravity of link 2)", unit="kg.m"),
    ParameterSpec("g", _ARM.g, "Gravitational acceleration", unit="m/s2", minimum=0.0),
)

PLANT_PARAMETERS: tuple[ParameterSpec, ...] = ARM_PARAMETERS + (
    ParameterSpec("model_error", 0.1, "Relative model error: Delta M = model_error M (likewise C, G), "
                  "so the true model is the nominal one / (1 - model_error)", minimum=0.0, maximum=1.0,
                  maximum_open=True),
    *vector_specs("disturbance_offset", 2, _DISTURBANCE.offset, "External disturbance offset", unit="N.m"),
    *vector_specs("disturbance_amplitude", 2, _DISTURBANCE.amplitude, "External disturbance amplitude",
                  unit="N.m"),
    *vector_specs("disturbance_frequency", 2, _DISTURBANCE.frequency, "External disturbance frequency",
                  unit="Hz", minimum=0.0),
    *vector_specs("q0", 2, (0.0, 0.0), "Initial joint angle", unit="rad"),
    *vector_specs("dq0", 2, (0.0, 0.0), "Initial joint velocity", unit="rad/s"),
    ParameterSpec("substeps", 4, "RK4 sub-steps per communication step (torque held)",
                  minimum=1, maximum=100_000, integer=True),
)


def arm_from_values(values: Mapping[str, float]) -> ArmParameters:
    return ArmParameters(**{spec.name: float(values[spec.name]) for spec in ARM_PARAMETERS})


def manipulator_from_values(values: Mapping[str, float]) -> Manipulator:
    """The Manipulator that PLANT_PARAMETERS values describe."""
    return Manipulator(
        arm=arm_from_values(values),
        model_error=float(values["model_error"]),
        disturbance=ExternalDisturbance(
            offset=vector_value(values, "disturbance_offset"),
            amplitude=vector_value(values, "disturbance_amplitude"),
            frequency=vector_value(values, "disturbance_frequency"),
        ),
    )
