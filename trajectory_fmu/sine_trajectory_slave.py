"""SineTrajectory: the desired joint trajectory as an FMI 2.0 co-simulation slave (thin adapter).

After doStep(t, h) the outputs are the reference at t + h; after initialisation, at the start time.
The reference is evaluated when first read at a new time, once.
"""
from __future__ import annotations

from ..parameter_table.parameter_spec import ParameterSpec, check_values, vector_specs, vector_value
from ..fmu_support.slave_base import ArmcosimSlave
from .sine import SECTION_V_REFERENCE, SineReference



def trajectory_parameters(default: SineReference) -> tuple[ParameterSpec, ...]:
    """amplitude[i], angular_frequency[i], phase[i], offset[i] for the joints of `default`, its values the defaults."""
    n = len(default.amplitude)
    return (
        *vector_specs("amplitude", n, default.amplitude, "Reference amplitude", unit="rad"),
        *vector_specs("angular_frequency", n, default.angular_frequency, "Reference angular frequency",
                      unit="rad/s"),
        *vector_specs("phase", n, default.phase, "Reference phase", unit="rad"),
        *vector_specs("offset", n, default.offset, "Reference offset", unit="rad"),
    )


TRAJECTORY_PARAMETERS = trajectory_parameters(SECTION_V_REFERENCE)


class SineTrajectory(ArmcosimSlave):
    description = "Sinusoidal joint reference q_ref = offset + amplitude sin(w t + phase) and its derivatives"

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.declare()
        self.time = 0.0
        self.register_parameters(self.specs)
        for name, unit, description in (
                ("q_ref", "rad", "Desired joint angle"), ("dq_ref", "rad/s", "Desired joint velocity"),
                ("ddq_ref", "rad/s2", "Desired joint acceleration")):
            self.register_outputs(name, self.n, unit, description)

    def declare(self) -> None:
        """The number of joints, the parameters and the reference before initialisation (Section V's;
        RobotTrajectory: a robot's)."""
        self.n, self.specs, self.reference = len(SECTION_V_REFERENCE.amplitude), TRAJECTORY_PARAMETERS, SECTION_V_REFERENCE

    def initialize(self) -> list[str]:
        values = self.parameter_values
        problems = check_values(self.specs, values)
        if problems:
            return problems
        n = self.n
        self.reference = SineReference(amplitude=vector_value(values, "amplitude", n),
                                       angular_frequency=vector_value(values, "angular_frequency", n),
                                       phase=vector_value(values, "phase", n), offset=vector_value(values, "offset", n))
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
        self.outputs_changed()
        return None
