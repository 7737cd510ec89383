"""SineTrajectory: the desired joint trajectory as an FMI 2.0 co-simulation slave (thin adapter).

After doStep(t, h) the outputs are the reference at t + h; after initialisation, at the start time.
The reference is evaluated when first read at a new time, once.
"""
from __future__ import annotations

from ..fmu_support.parameter_spec import check_values, vector_specs, vector_value
from ..fmu_support.slave_base import ArmcosimSlave
from .sine import SineReference

_DEFAULT = SineReference()
TRAJECTORY_PARAMETERS = (
    *vector_specs("amplitude", 2, _DEFAULT.amplitude, "Reference amplitude", unit="rad"),
    *vector_specs("angular_frequency", 2, _DEFAULT.angular_frequency, "Reference angular frequency",
                  unit="rad/s"),
    *vector_specs("phase", 2, _DEFAULT.phase, "Reference phase", unit="rad"),
    *vector_specs("offset", 2, _DEFAULT.offset, "Reference offset", unit="rad"),
)


class SineTrajectory(ArmcosimSlave):
    description = "Sinusoidal joint reference q_ref = offset + amplitude sin(w t + phase) and its derivatives"

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.reference = _DEFAULT
        self.time = 0.0
        self.register_parameters(TRAJECTORY_PARAMETERS)
        for name, unit, description in (
                ("q_ref", "rad", "Desired joint angle"), ("dq_ref", "rad/s", "Desired joint velocity"),
                ("ddq_ref", "rad/s2", "Desired joint acceleration")):
            self.register_outputs(name, 2, unit, description)

    def initialize(self) -> list[str]:
        values = self.parameter_values
        problems = check_values(TRAJECTORY_PARAMETERS, values)
        if problems:
            return problems
        self.reference = SineReference(amplitude=vector_value(values, "amplitude"),
                                       angular_frequency=vector_value(values, "angular_frequency"),
                                       phase=vector_value(values, "phase"), offset=vector_value(values, "offset"))
        self.time = self.start_time
        return []

    def model_state(self) -> dict:
        return {"time": self.time}

    def restore_model_state(self, state: dict) -> None:
        self.time = state["time"]

    def compute_outputs(self) -> list[float]:
        position, velocity, acceleration = self.reference.evaluate(self.time)
        return [*position, *velocity, *acceleration]

    def step(self, current_time: float, step_size: float) -> str | None:
        self.time = current_time + step_size
        self._outputs = None
        return None
