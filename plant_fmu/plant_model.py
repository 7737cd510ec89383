"""The plant's one interface: what the plant slave (plant_slave.PlantSlave) asks of a plant model.

It is the contract native/models/two_link_arm/plant_model.h states in C for the native plants:
parameters (their specs, and a model built from their values), the products formed once per torque
held, the feedthrough (ddq and the true lumped disturbance d at the communication point) and the
integration of the state x = (q_1..q_n, dq_1..dq_n) over one communication step with the torque
held. Three implementations: the paper's closed form (closed_form_plant.ClosedFormPlant, its fast
path), the Newton-Euler robot of a description (newton_euler_plant.NewtonEulerPlant) and MuJoCo
on the same description (mujoco_plant.MujocoPlantKind).
"""
from __future__ import annotations

from typing import Any, Protocol
from collections.abc import Mapping, Sequence

from ..parameter_table.parameter_spec import ParameterSpec

State = tuple[float, ...]


class PlantModel(Protocol):
    """A plant built from its parameter values: the per-step calls (plant_hold, plant_feedthrough,
    plant_integrate of plant_model.h)."""

    def hold(self, tau: Sequence[float]) -> Any:
        """What step and feedthrough share for the torque input tau held (formed once per torque)."""

    def feedthrough(self, held: Any, t: float, state: State, tau: Sequence[float]
                    ) -> tuple[Sequence[float], Sequence[float], State | None]:
        """(ddq, d, first) at (t, state): the acceleration for the torque held, the true lumped
        disturbance d = ddq - M0^-1 (tau - C0 dq - G0) (eq. 7) for the torque input tau, and the state
        derivative at (t, state) that integrate may take as its first stage (None: it does not)."""

    def integrate(self, held: Any, t: float, state: State, duration: float, substeps: int,
                  first: State | None) -> State:
        """The state advanced over [t, t + duration] in at least `substeps` steps with the torque held;
        first: feedthrough's derivative at (t, state) when it was read there, else None. Raises
        PlantDiverged when a state on the way is no longer one the model can take."""

    def divergence_cause(self, state: State, duration: float, substeps: int) -> str:
        """What a step from `state` that diverged most likely means, and the parameter to change
        (appended to the slave's message; "" when the model has nothing to add)."""


class PlantDiverged(Exception):
    """A step that left the states the model can take; the message says from where and why."""


class PlantKind(Protocol):
    """A kind of plant for n joints: its FMU parameters and the model their values describe
    (plant_reset, plant_prepare and plant_problems of plant_model.h). `specs` holds what the plant
    slave reads itself, substeps, q0[i] and dq0[i] (robot_parameters.robot_plant_parameters gives them
    with a robot's others), then the kind's own. A robot's new plant kind is a module with its kind and
    its PlantSlave subclass (whose plant_kind() builds the kind from the class's robot_json), and one
    entry in the tool's builder/robot_fmus.PLANTS."""

    n: int
    specs: tuple[ParameterSpec, ...]

    def build(self, values: Mapping[str, float]) -> tuple[PlantModel | None, list[str]]:
        """The model of these parameter values (already checked against specs) and its problems
        beyond the parameter ranges (non-empty: the FMU refuses to initialise)."""
