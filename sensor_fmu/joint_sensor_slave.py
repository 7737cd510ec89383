"""JointSensor: a robot's joint encoders as an FMI 2.0 co-simulation slave (thin adapter around encoder.py).

The builder defines one subclass per robot (its model identifier, e.g. PandaSensor) whose
`robot_json` holds the description (for n). Inputs angle[i] (the plant's q), outputs q[i] and dq[i]
(measured). A sampled device: doStep(t, h) measures the inputs of t, and the outputs from then until
the next step are that measurement (delay samples before); before the first step they are 0. Put it
first in the step order, so that the controller samples the measurement of t_k.
"""
from __future__ import annotations

import json

from ..parameter_table.parameter_spec import check_values
from ..fmu_support.slave_base import ArmcosimSlave
from ..robot_model.description import RobotDescription
from .encoder import SENSOR_PARAMETERS, EncoderBank, SensorSettings


class JointSensor(ArmcosimSlave):
    robot_json = ""                              # set by the builder's subclass: the robot it measures
    description = "Joint encoders: quantised angle with seeded noise, velocity from the quantised angle " \
                  "(difference, optional low-pass), a delay of whole samples"

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.n = RobotDescription.from_dict(json.loads(self.robot_json)).n
        self.bank = EncoderBank(self.n, SensorSettings())
        self.register_parameters(SENSOR_PARAMETERS)
        self.angle = self.register_inputs("angle", self.n, "rad", "True joint angle (the plant's q)")
        self.register_outputs("q", self.n, "rad", "Measured joint angle", sampled=True)
        self.register_outputs("dq", self.n, "rad/s", "Measured joint velocity", sampled=True)

    def initialize(self) -> list[str]:
        values = self.parameter_values
        problems = check_values(SENSOR_PARAMETERS, values)
        if problems:
            return problems
        self.bank = EncoderBank(self.n, SensorSettings(
            counts=int(values["counts"]), noise=float(values["noise"]), delay=int(values["delay"]),
            seed=int(values["seed"]), velocity_filter=float(values["velocity_filter"])))
        self.outputs_changed()
        return []

    def compute_outputs(self) -> list[float]:
        return self.bank.outputs()

    def step(self, current_time: float, step_size: float) -> str | None:
        self.bank.sample(self.input_values[self.angle], step_size)
        self.outputs_changed()
        return None

    def model_state(self) -> dict:
        bank = self.bank
        return {"state": str(bank.state), "started": bank.started, "previous": bank.previous,
                "velocity": bank.velocity, "line": bank.line if bank.started else [[0.0] * (2 * self.n)] *
                (bank.settings.delay + 1)}

    def restore_model_state(self, state: dict) -> None:
        bank = self.bank
        bank.state, bank.started = int(state["state"]), bool(state["started"])
        bank.previous, bank.velocity = list(state["previous"]), list(state["velocity"])
        bank.line = [list(entry) for entry in state["line"]]
        self.outputs_changed()
