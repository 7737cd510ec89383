"""A robot description's Newton-Euler plant (robot_plant.RobotPlant) behind the plant interface."""
from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

from ..robot_model.description import RobotDescription, RobotDescriptionError
from ..robot_model.dynamics import NotPositiveDefinite
from .integrator import Derivative, RungeKuttaStep, integrate_fixed_step
from .plant_model import PlantDiverged, PlantModel, State
from .robot_parameters import robot_plant_from_values, robot_plant_parameters
from .robot_plant import DAMPING_STEP_LIMIT, RobotPlant, stiff_substeps

#: (force, derivative, RK4 step or None) of the plant for the torque held.
Held = tuple[Callable[[float, Sequence[float]], list[float]], Derivative, RungeKuttaStep | None]


class NewtonEulerPlant:
    """RobotPlant stepped by fixed-step RK4 with the torque held."""

    def __init__(self, plant: RobotPlant) -> None:
        self.plant = plant
        # (state, RobotPlant.formed there) of the last feedthrough: they hold whatever torque comes next
        self._formed: tuple[State, tuple] | None = None

    def hold(self, tau: Sequence[float]) -> Held:
        return (self.plant.held_torque_force(tau), self.plant.held_torque_derivative(tau),
                self.plant.held_torque_step(tau))

    def feedthrough(self, held: Held, t: float, state: State, tau: Sequence[float]
                    ) -> tuple[Sequence[float], Sequence[float], State]:
        n = len(state) // 2
        formed = self.plant.formed(state[:n], state[n:])
        self._formed = (state, formed)
        ddq, d = self.plant.feedthrough(t, state[:n], state[n:], tau, held[0], formed)
        # RK4's first stage of the coming step is this derivative: the step takes it (the same numbers)
        return ddq, d, (*state[n:], *ddq)

    def integrate(self, held: Held, t: float, state: State, duration: float, substeps: int,
                  first: State | None) -> State:
        # stiff joint damping: as many RK4 sub-steps as its fastest mode at the step's start needs
        n = len(state) // 2
        stiffness = self.plant.stiffness(state[:n])
        steps = stiff_substeps(stiffness, duration, substeps)
        if first is None and self._formed is not None and self._formed[0] is state:
            # the torque changed since the feedthrough at this state: its M0 factor and C0 dq + G0 stand,
            # the first stage is the derivative's (the same operations, at the time it would be given)
            dq = state[n:]
            lower, bias = self._formed[1]
            first = (*dq, *self.plant.factored_acceleration(lower, bias, held[0](t + 0 * (duration / steps), dq), dq))
        try:
            return integrate_fixed_step(held[1], t, state, duration, steps, first, held[2])
        except NotPositiveDefinite as error:          # an RK4 stage reached a state that is no longer finite
            raise PlantDiverged(f"the state diverged within the step from (q, dq) = {state!r} ({error})"
                                + divergence_cause(stiffness, duration, steps)) from None

    def divergence_cause(self, state: State, duration: float, substeps: int) -> str:
        stiffness = self.plant.stiffness(state[:len(state) // 2])
        return divergence_cause(stiffness, duration, stiff_substeps(stiffness, duration, substeps))


def divergence_cause(stiffness: float, step: float, substeps: int) -> str:
    """What a diverged step most likely means, and the parameter to change."""
    if stiffness > 0.0 and step / substeps * stiffness > DAMPING_STEP_LIMIT:
        return (f"; the joint damping is too stiff for the step: its fastest mode decays at up to "
                f"{stiffness:.3g} 1/s, RK4 with {substeps} sub-steps of {step / substeps:.3g} s needs h lambda < 2.785: "
                "lower damping[i] on the light links or the communication step")
    return (f" after {substeps} RK4 sub-step(s) of {step / substeps:.3g} s; the likely cause is a torque input "
            "that grows without bound (a controller that lost the arm): check the controller's gains and "
            "tau, or raise substeps if the arm is stiff")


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
