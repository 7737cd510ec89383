"""A robot description's Newton-Euler plant (robot_plant.RobotPlant) behind the plant interface."""
from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

from ..robot_model.description import RobotDescription, RobotDescriptionError
from ..robot_model.dynamics import NotPositiveDefinite
from .integrator import Derivative, integrate_fixed_step
from .plant_model import PlantDiverged, PlantModel, State
from .robot_parameters import robot_plant_from_values, robot_plant_parameters
from .robot_plant import DAMPING_STEP_LIMIT, RobotPlant, stiff_substeps

#: (the applied torque, and with friction the force and the derivative) of the plant for the torque held.
Held = tuple[list[float], Callable[[float, Sequence[float]], list[float]] | None, Derivative | None]


class NewtonEulerPlant:
    """RobotPlant stepped by fixed-step RK4 with the torque held.

    Without friction, a step is RobotPlant.written_rk4_step per RK4 sub-step and a feedthrough one
    RobotPlant.written_feedthrough: one Python call each, in which M0's Cholesky factor and C0 dq + G0
    (formed) at a state are formed once and kept, since they hold whatever torque comes next: the
    feedthrough at the state a step starts from forms them, the step takes them for its first stage.
    With friction (its sticking joints are solved for in each stage) the RK4 stages are RobotPlant's
    derivative in plain Python. Either way the operations are those of rk4_step over
    held_torque_derivative, in the same order (the same bits)."""

    def __init__(self, plant: RobotPlant) -> None:
        self.plant = plant
        self.n = plant.robot.n
        self.frictionless = not any(plant.friction)
        self.stiff = any(plant.damping) or not self.frictionless      # stiffness() can be above 0
        # (state, RobotPlant.formed there) of the last feedthrough: they hold whatever torque comes next
        self._formed: tuple[State, tuple] | None = None

    def hold(self, tau: Sequence[float]) -> Held:
        if self.frictionless:
            return self.plant.applied_torque(tau), None, None
        return self.plant.applied_torque(tau), self.plant.held_torque_force(tau), self.plant.held_torque_derivative(tau)

    def feedthrough(self, held: Held, t: float, state: State, tau: Sequence[float]
                    ) -> tuple[Sequence[float], Sequence[float], State | None]:
        n = self.n
        if self.frictionless:
            lower, bias, ddq, d = self.plant.written_feedthrough(t, state, held[0], tau)
            self._formed = (state, (lower, bias))
            return ddq, d, None                   # integrate takes the first stage from formed
        formed = self.plant.formed(state[:n], state[n:])
        self._formed = (state, formed)
        ddq, d = self.plant.feedthrough(t, state[:n], state[n:], tau, held[1], formed)
        # RK4's first stage of the coming step is this derivative: the step takes it (the same numbers)
        return ddq, d, (*state[n:], *ddq)

    def integrate(self, held: Held, t: float, state: State, duration: float, substeps: int,
                  first: State | None) -> State:
        n = self.n
        formed = self._formed[1] if self._formed is not None and self._formed[0] is state else None
        # stiff joint damping: as many RK4 sub-steps as its fastest mode at the step's start needs
        stiffness = self.plant.stiffness(state[:n], formed[0] if formed is not None else None) if self.stiff else 0.0
        steps = stiff_substeps(stiffness, duration, substeps)
        try:
            if self.frictionless:
                return self._written_steps(held[0], t, state, duration, steps, formed)
            if first is None and formed is not None:
                # the torque changed since the feedthrough at this state: its M0 factor and C0 dq + G0 stand,
                # the first stage is the derivative's (the same operations, at the time it would be given)
                dq = state[n:]
                lower, bias = formed
                first = (*dq, *self.plant.factored_acceleration(lower, bias, held[1](t + 0 * (duration / steps), dq),
                                                                dq))
            return integrate_fixed_step(held[2], t, state, duration, steps, first)
        except NotPositiveDefinite as error:          # an RK4 stage reached a state that is no longer finite
            raise PlantDiverged(f"the state diverged within the step from (q, dq) = {state!r} ({error})"
                                + divergence_cause(stiffness, duration, steps)) from None

    def _written_steps(self, torque: Sequence[float], t: float, state: State, duration: float, steps: int,
                       formed: tuple | None) -> State:
        """integrate_fixed_step's sub-steps (the same times t + i h), each written_rk4_step from formed
        at its start: the feedthrough's for the first when it was read at this state."""
        h = duration / steps
        step, form, n = self.plant.written_rk4_step, self.plant.formed, self.n
        for i in range(steps):
            lower, bias = formed if i == 0 and formed is not None else form(state[:n], state[n:])
            state = step(t + i * h, h, state, lower, bias, torque)
        return state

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
