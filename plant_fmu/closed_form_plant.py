"""The paper's two-link arm in closed form (robot_model.closed_form_manipulator.Manipulator) behind the
plant interface: the paper's fast path, with the integrator written out for its four state components."""
from __future__ import annotations

from collections.abc import Mapping, Sequence

from ..robot_model.closed_form_manipulator import Acceleration, Manipulator
from ..robot_model.closed_form_parameters import ARM_JOINTS
from .integrator import integrate_two_joints
from .parameters import PLANT_PARAMETERS, manipulator_from_values
from .plant_model import PlantModel, State


class ClosedFormPlant:
    """The true arm of the paper: held = the model's acceleration for the torque held."""

    def __init__(self, model: Manipulator) -> None:
        self.model = model

    def hold(self, tau: Sequence[float]) -> Acceleration:
        return self.model.held_torque_acceleration((tau[0], tau[1]))

    def feedthrough(self, held: Acceleration, t: float, state: State, tau: Sequence[float]
                    ) -> tuple[Sequence[float], Sequence[float], None]:
        q1, q2, dq1, dq2 = state
        ddq = held(t, q1, q2, dq1, dq2)                         # = model.acceleration(t, q, dq, tau)
        return ddq, self.model.lumped_disturbance(t, (q1, q2), (dq1, dq2), ddq), None

    def integrate(self, held: Acceleration, t: float, state: State, duration: float, substeps: int,
                  first: State | None) -> State:
        return integrate_two_joints(held, t, state, duration, substeps)

    def divergence_cause(self, state: State, duration: float, substeps: int) -> str:
        return ""                                   # the paper's arm has no stiff part to name


class ClosedFormKind:
    """The paper's plant parameters (PLANT_PARAMETERS) and the closed-form arm they describe."""

    n = ARM_JOINTS
    specs = PLANT_PARAMETERS

    def build(self, values: Mapping[str, float]) -> tuple[PlantModel, list[str]]:
        model = manipulator_from_values(values)
        return ClosedFormPlant(model), model.arm.problems()
