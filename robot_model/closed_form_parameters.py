"""The arm's parameters p1..p5 and g as FMU parameters with defaults and ranges."""
from __future__ import annotations

from collections.abc import Mapping

from ..parameter_table.parameter_spec import ParameterSpec
from .closed_form import ArmParameters

_ARM = ArmParameters()
#: The paper's arm has two links, each with its revolute joint.
ARM_JOINTS = 2

ARM_PARAMETERS: tuple[ParameterSpec, ...] = (
    ParameterSpec("p1", _ARM.p1, "Nominal arm parameter p1 of M11 = p1 + p2 + 2 p3 cos q2",
                  unit="kg.m2", minimum=0.0, minimum_open=True),
    ParameterSpec("p2", _ARM.p2, "Nominal arm parameter p2 (M22)", unit="kg.m2", minimum=0.0, minimum_open=True),
    ParameterSpec("p3", _ARM.p3, "Nominal arm parameter p3 (coupling inertia)", unit="kg.m2"),
    ParameterSpec("p4", _ARM.p4, "Nominal arm parameter p4 (gravity of link 1)", unit="kg.m"),
    ParameterSpec("p5", _ARM.p5, "Nominal arm parameter p5 (gravity of link 2)", unit="kg.m"),
    ParameterSpec("g", _ARM.g, "Gravitational acceleration", unit="m/s2", minimum=0.0),
)


def arm_from_values(values: Mapping[str, float]) -> ArmParameters:
    """The ArmParameters that ARM_PARAMETERS values describe."""
    return ArmParameters(**{spec.name: float(values[spec.name]) for spec in ARM_PARAMETERS})
