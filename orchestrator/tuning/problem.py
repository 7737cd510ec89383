"""What a tune solves, checked before anything runs: the robot's scenario, the gains searched and where
they go, the draws, the tracked joints and their effort limits, and a fingerprint of all that which
a storage must match to be resumed."""
from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

from armcosim.master.scenario import Scenario, ScenarioError
from armcosim.application.run_options import RunOptions
from armcosim.tuning.draws import Draws, load_draws
from armcosim.tuning.space import (CONTROLLER, TuneError, TuneSpace, check_against, controller_parameters, gain_targets,
                                   resolved_transient)

#: The most draws per trial and held-out draws.
MAX_SAMPLES = 10_000


@dataclass(frozen=True)
class TrackedSignals:
    reference: str
    measured: str
    torque: str


@dataclass
class TuneProblem:
    source: str                           # what --robot named (a scenario or a robot description)
    scenario: Scenario                    # the scenario as given, every check passed (records everything)
    space: TuneSpace
    draws: Draws
    samples: int                          # K
    joints: tuple[TrackedSignals, ...]
    efforts: tuple[float, ...]            # per tracked joint (N.m; >= objective.NO_LIMIT: none)
    targets: dict[str, list[str]]         # trial name -> controller parameters it sets
    defaults: dict[str, float]            # trial name -> the scenario's value (the first joint's for a shared gain)
    controller_fmu: Path
    simulation_overrides: dict = dataclasses.field(default_factory=dict)   # --stop, --step: into tuned.toml
    robot_options: RunOptions | None = None   # --robot FILE.urdf (a description, not a scenario): the run's options

    @functools.cached_property
    def run_scenario(self) -> Scenario:
        """The scenario the trials run: recording only what the objective reads (made, and checked, once)."""
        record = sorted({name for joint in self.joints for name in dataclasses.astuple(joint)})
        return dataclasses.replace(self.scenario, record=record)

    def overrides(self, params: dict[str, float]) -> dict[str, float]:
        """A trial's gains as the values of the controller's parameters (CONTROLLER.TARGET -> value)."""
        return {f"{CONTROLLER}.{target}": float(params[name]) for name, targets in self.targets.items()
                for target in targets}

    def fingerprint(self) -> dict[str, str]:
        """What a storage's study must have been made for: each part named, for the refusal's message."""
        from armcosim.master.descriptions import model_description

        description = self.controller_description()
        models = sorted((name, model_description(spec.fmu).modelName) for name, spec in self.scenario.instances.items())
        parts = {                      # models: the plant (Newton-Euler or MuJoCo) and the motion's trajectory too
            "robot": json.dumps([description.modelName, description.guid, [dataclasses.astuple(j) for j in self.joints],
                                 self.scenario.stop_time, self.scenario.step_size, models]),
            "space": json.dumps([dataclasses.astuple(g) for g in self.space.gains]),
            "objective": json.dumps(dataclasses.astuple(self.space.objective)),
            "draws": json.dumps([self.draws.seed, self.draws.description(), self.samples]),
        }
        return {key: hashlib.sha256(value.encode()).hexdigest()[:16] for key, value in parts.items()}

    def controller_description(self):
        from armcosim.master.descriptions import model_description

        return model_description(self.controller_fmu)


def build_problem(source: str, scenario: Scenario, space: TuneSpace, samples: int) -> TuneProblem:
    """Check the space against the scenario's FMUs and gather what the trials need (TuneError if not)."""
    from armcosim.master.cosimulation import Master
    from armcosim.master.descriptions import model_description
    from armcosim.study.metrics import tracked_joints

    if isinstance(samples, bool) or not isinstance(samples, int) or not 1 <= samples <= MAX_SAMPLES:
        raise TuneError(f"--samples {samples!r}: the draws per trial must be an integer from 1 to {MAX_SAMPLES}")
    if CONTROLLER not in scenario.instances:
        raise TuneError(f"{source}: the scenario has no instance {CONTROLLER!r}, whose gains a tune searches "
                        f"(instances: {', '.join(scenario.instances)})")
    if not scenario.tracking:
        raise TuneError(f"{source}: the scenario names no tracked signals ([tracking] joints): the objective "
                        "has nothing to measure")
    Master(scenario)                                   # every check of the scenario against its FMUs
    fmu = scenario.instances[CONTROLLER].fmu
    parameters = controller_parameters(model_description(fmu))
    joints = []
    for tracked in tracked_joints(scenario):
        if tracked.torque is None:
            raise TuneError(f"{source}: a tracked joint names no torque: the objective's penalties need it")
        joints.append(TrackedSignals(tracked.reference, tracked.measured, tracked.torque))
    check_against(space, parameters, fmu, len(joints))
    targets = gain_targets(space, parameters, len(joints))
    space = dataclasses.replace(space, objective=resolved_transient(space.objective, scenario.task is not None))
    if not scenario.start_time <= space.objective.transient < scenario.stop_time:
        raise TuneError(f"{space.source}: objective.transient = {space.objective.transient!r} s must lie inside the "
                        f"run, from {scenario.start_time!r} s to before {scenario.stop_time!r} s (the RMSE is taken "
                        "after it)")

    def value(instance: str, name: str, where: str = "") -> object:
        """The scenario's value of a parameter: its own, else the FMU's declared start."""
        if instance not in scenario.instances:
            raise TuneError(f"{where}: unknown instance {instance!r} (known: {', '.join(scenario.instances)})")
        spec = scenario.instances[instance]
        if name in spec.parameters:
            return spec.parameters[name]
        variables = controller_parameters(model_description(spec.fmu))
        if name not in variables:
            raise TuneError(f"{where}: {spec.fmu.name} has no parameter {name!r}")
        start = variables[name].start
        return float(start) if variables[name].type == "Real" else int(start)

    _check_exponents(space, len(joints), value)
    draws = load_draws(space.draws, f"{space.source}: draws", value)
    efforts = []
    for i in range(1, len(joints) + 1):
        try:
            efforts.append(float(value("plant", f"effort[{i}]")))
        except ScenarioError:
            efforts.append(float("inf"))
    defaults = {name: float(value(CONTROLLER, targets_of[0])) for name, targets_of in targets.items()}
    return TuneProblem(source, scenario, space, draws, samples, tuple(joints), tuple(efforts), targets, defaults, fmu)


def _check_exponents(space: TuneSpace, joints: int, value) -> None:
    """Refuse a space in which no trial can run: lambda1 > lambda2 (eq. 10) fails for every l1 and l2 it allows."""
    ranges = {gain.name: gain for gain in space.gains}
    if "l1" not in ranges and "l2" not in ranges:
        return
    try:
        value(CONTROLLER, "l1[1]")
        keys = [f"[{i}]" for i in range(1, joints + 1)]       # a value per joint
    except ScenarioError:
        keys = [""]                                            # one for all joints
    for key in keys:
        l1_high = ranges["l1"].high if "l1" in ranges else float(value(CONTROLLER, f"l1{key}"))
        l2_low = ranges["l2"].low if "l2" in ranges else float(value(CONTROLLER, f"l2{key}"))
        if not l1_high > l2_low:
            raise TuneError(f"{space.source}: no trial could run: l1 must exceed l2 (eq. 10), but l1 is at most "
                            f"{l1_high!r} and l2 at least {l2_low!r}")
