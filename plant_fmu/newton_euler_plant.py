"""A robot description's Newton-Euler plant (robot_plant.RobotPlant) behind the plant interface."""
from __future__ import annotations

from typing import Callable, Mapping, Sequence

from ..robot_model.description import RobotDescription, RobotDescriptionError
from .integrator import Derivative, integrate_fixed_step
from .plant_model import PlantModel, State
from .robot_parameters import robot_plant_from_values, robot_plant_parameters
from .robot_plant import RobotPlant

#: (force, derivative) of the plant for the torque held.
Held = tuple[Callable[[float, Sequence[float]], list[float]], Derivative]


class NewtonEulerPlant:
    """RobotPlant stepped by fixed-step RK4 with the torque held."""

    def __init__(self, plant: RobotPlant) -> None:
        self.plant = plant

    def hold(self, tau: Sequence[float]) -> Held:
        return self.plant.held_torque_force(tau), self.plant.held_torque_derivative(tau)

    def feedthrough(self, held: Held, t: float, state: State, tau: Sequence[float]
                    ) -> tuple[Sequence[float], Sequence[float], State]:
        n = len(state) // 2
        ddq, d = self.plant.feedthrough(t, state[:n], state[n:], tau, held[0])
        # RK4's first stage of the coming step is this derivative: the step takes it (the same numbers)
        return ddq, d, (*state[n:], *ddq)

    def integrate(self, held: Held, t: float, state: State, duration: float, substeps: int,
                  first: State | None) -> State:
        return integrate_fixed_step(held[1], t, state, duration, substeps, first)


class NewtonEulerKind:
    """The robot plant's parameters (robot_plant_parameters) and the RobotPlant they describe."""

    def __init__(self, robot: RobotDescription) -> None:
        self.robot = robot
        self.n = robot.n
        self.specs = robot_plant_parameters(robot)

    def build(self, values: Mapping[str, float]) -> tuple[PlantModel | None, list[str]]:
        try:
            return NewtonEulerPlant(robot_plant_from_values(self.robot, values)), []
        except RobotDescriptionError as error:
            return None, [f"the nominal robot is not physical: {error}"]
