"""The one plant slave: any plant model (plant_model.PlantKind) as an FMI 2.0 co-simulation slave.

Variables for n joints (docs/fmus.md, docs/robots.md): the plant kind's parameters; inputs tau[i];
outputs q[i], dq[i] (the state at the current communication point) and ddq[i], d[i] (acceleration
and true lumped disturbance for the state and the torque currently applied: direct feedthrough of
every tau[j]). The outputs are computed when first read after the state or the torque changed, once:
a master that sets tau, steps and reads pays for one evaluation of each. The FMU state is the torque
held, the state (q then dq) and the time.
"""
from __future__ import annotations

from math import isfinite

from ..parameter_table.parameter_spec import check_values, vector_value
from ..fmu_support.slave_base import ArmcosimSlave, all_within
from .plant_model import PlantDiverged, PlantKind

#: |q| or |dq| beyond this is taken as divergence, not motion (rad, rad/s).
DIVERGENCE_LIMIT = 1e6


class PlantSlave(ArmcosimSlave):
    """A plant whose state is the torque held (input_values), `state` (q then dq) and `time`."""

    def plant_kind(self) -> PlantKind:
        """The plant this FMU simulates (its subclass says which)."""
        raise NotImplementedError

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.kind = self.plant_kind()
        n = self.n = self.kind.n
        self.state = (0.0,) * (2 * n)            # q_1..q_n, dq_1..dq_n
        self.time = 0.0
        self.model = None
        self.substeps = 1
        self._held = None                        # the model's products for the torque now held
        self._first = None                       # (time, state, derivative there) of the last feedthrough
        self.register_parameters(self.kind.specs)
        self.register_inputs("tau", n, "N.m", "Joint torque")
        self.register_outputs("q", n, "rad", self.position_description)
        self.register_outputs("dq", n, "rad/s", "Joint velocity")
        torque = tuple(f"tau[{i}]" for i in range(1, n + 1))    # ddq and d feed the torque through
        self.register_outputs("ddq", n, "rad/s2", "Joint acceleration", depends_on=torque)
        self.register_outputs("d", n, "rad/s2", self.disturbance_description, depends_on=torque)

    position_description = "Joint position"
    disturbance_description = "True lumped disturbance ddq - M0^-1 (tau - C0 dq - G0) (diagnostic for the observer)"

    def initialize(self) -> list[str]:
        values = self.parameter_values
        problems = check_values(self.kind.specs, values)
        if problems:
            return problems
        self.model, problems = self.kind.build(values)
        self.substeps = int(values["substeps"])
        self._held = None
        self.state = vector_value(values, "q0", self.n) + vector_value(values, "dq0", self.n)
        self.time = self.start_time
        return problems

    def inputs_changed(self) -> None:
        self._held = self._first = None
        self.outputs_changed()

    def compute_outputs(self) -> list[float]:
        rest = [0.0] * (2 * self.n)
        if self.model is None:        # before initialisation: the initial state from parameters, at rest
            values = self.parameter_values
            return [*vector_value(values, "q0", self.n), *vector_value(values, "dq0", self.n), *rest]
        if self.failed:
            return [*self.state, *rest]
        ddq, d, first = self.model.feedthrough(self._held_products(), self.time, self.state, self.input_values)
        if first is not None:
            self._first = (self.time, self.state, first)
        return [*self.state, *ddq, *d]                                  # q, dq, ddq, d

    def _held_products(self):
        """The model's products for the torque now held; built once per torque (step and feedthrough share them)."""
        if self._held is None:
            self._held = self.model.hold(self.input_values)
        return self._held

    def step(self, current_time: float, step_size: float) -> str | None:
        # current_time is where the last step ended (self.time): the base's do_step checks it.
        if not all(map(isfinite, self.input_values)):          # all_finite, without a call: every step
            return f"torque input tau = {self.input_values!r} is not finite"
        known = self._first
        first = known[2] if known is not None and known[0] == current_time and known[1] is self.state else None
        try:
            state = self.model.integrate(self._held_products(), current_time, self.state, step_size,
                                         self.substeps, first)
        except PlantDiverged as error:
            return str(error)
        if not all_within(state, DIVERGENCE_LIMIT):
            return (f"the state diverged to (q, dq) = {state!r}"
                    + self.model.divergence_cause(self.state, step_size, self.substeps))
        self.state = state
        self.time = current_time + step_size
        self._first = None
        self.outputs_changed()
        return None

    def model_state(self) -> dict:
        return {"tau": list(self.input_values), "state": list(self.state), "time": self.time}

    def restore_model_state(self, state: dict) -> None:
        self.input_values[:] = state["tau"]       # in place: the registered getters hold this list
        self.state = tuple(state["state"])
        self.time = state["time"]
        self.inputs_changed()
