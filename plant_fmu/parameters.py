"""Plant parameters with defaults and ranges, and the Manipulator they describe."""
from __future__ import annotations

from collections.abc import Mapping

from ..parameter_table.parameter_spec import ParameterSpec, vector_specs, vector_value
from ..robot_model.closed_form_manipulator import Manipulator
from ..robot_model.closed_form_parameters import ARM_JOINTS, ARM_PARAMETERS, arm_from_values
from ..robot_model.disturbance import SECTION_V_DISTURBANCE, ExternalDisturbance

_DISTURBANCE = SECTION_V_DISTURBANCE

PLANT_PARAMETERS: tuple[ParameterSpec, ...] = ARM_PARAMETERS + (
    # (-1, 1): the true model M0 / (1 - model_error) stays positive definite and finite; a negative
    # value is an arm lighter than its nominal model (model_error -> -1 halves it).
    ParameterSpec("model_error", 0.1, "Relative model error: Delta M = model_error M (likewise C, G), "
                  "so the true model is the nominal one / (1 - model_error); negative: a lighter arm",
                  minimum=-1.0, maximum=1.0, minimum_open=True, maximum_open=True),
    *vector_specs("disturbance_offset", ARM_JOINTS, _DISTURBANCE.offset, "External disturbance offset", unit="N.m"),
    *vector_specs("disturbance_amplitude", ARM_JOINTS, _DISTURBANCE.amplitude, "External disturbance amplitude",
                  unit="N.m"),
    *vector_specs("disturbance_frequency", ARM_JOINTS, _DISTURBANCE.frequency, "External disturbance frequency",
                  unit="Hz", minimum=0.0),
    *vector_specs("q0", ARM_JOINTS, (0.0, 0.0), "Initial joint angle", unit="rad"),
    *vector_specs("dq0", ARM_JOINTS, (0.0, 0.0), "Initial joint velocity", unit="rad/s"),
    # Default 1: within 3e-14 rad of DOP853 per 1 ms step of the paper scenario, and closed-loop
    # results as close to 16 sub-steps as 4 are (benchmarks/substeps_study.py, docs/performance.md).
    ParameterSpec("substeps", 1, "RK4 sub-steps per communication step (torque held)",
                  minimum=1, maximum=100_000, integer=True),
)


def manipulator_from_values(values: Mapping[str, float]) -> Manipulator:
    """The Manipulator that PLANT_PARAMETERS values describe."""
    return Manipulator(
        arm=arm_from_values(values),
        model_error=float(values["model_error"]),
        disturbance=ExternalDisturbance(
            offset=vector_value(values, "disturbance_offset", ARM_JOINTS),
            amplitude=vector_value(values, "disturbance_amplitude", ARM_JOINTS),
            frequency=vector_value(values, "disturbance_frequency", ARM_JOINTS),
        ),
    )
