"""`--native`: a scenario whose armcosim pythonfmu FMUs are swapped for their native (C) twins.

The native FMUs declare the same variables, value references, defaults and ranges as the pythonfmu
ones and compute the same bits (docs/native-fmus.md), so a study on the twin scenario writes the
same numbers as on the original: only the FMU files change, every parameter and connection stays.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path
from collections.abc import Iterable

from armcosim.builder.fmu_folders import NATIVE_FOLDER
from armcosim.master.scenario import Scenario, ScenarioError


def generated_twins(robots) -> set[str]:
    """The file names of the FMUs that a scenario's robot bases (robot_scenario.RobotBases) generate
    and builder.robot_native builds C twins of: each robot's plant, controller and trajectory, its
    motion's trajectory (the table) and its joint sensor."""
    from armcosim.builder.robot_fmus import motion_file_name, robot_file_names, sensor_file_name

    return {*(name for _, prefix in robots.robots
              for name in robot_file_names(prefix, robots.plants.get(prefix, ("newton-euler",))[0])),
            *(motion_file_name(prefix, motion.name) for _, prefix, motion in robots.motions),
            *(sensor_file_name(prefix) for _, prefix in robots.sensors)}


def native_twin(scenario: Scenario, fmu_dir: Path, robot_fmus: Iterable[str] = ()) -> Scenario:
    """The scenario with every instance of an armcosim FMU of fmu_dir on its twin in fmu_dir/native/
    (instances already there stay); robot_fmus: the file names of the FMUs the scenario's robot
    bases generate (generated_twins), whose C twins builder.robot_native builds. An instance of any other FMU has no
    twin: ScenarioError."""
    from armcosim.builder.native import RECIPES as PAPER_RECIPES

    twins = {*PAPER_RECIPES, *robot_fmus}
    native_dir = Path(fmu_dir) / NATIVE_FOLDER
    instances = {}
    for name, spec in scenario.instances.items():
        if spec.fmu.parent == native_dir and spec.fmu.name in twins:
            instances[name] = spec
        elif spec.fmu.parent == Path(fmu_dir) and spec.fmu.name in twins:
            instances[name] = dataclasses.replace(spec, fmu=native_dir / spec.fmu.name)
        else:
            raise ScenarioError(f"--native: instance {name!r} runs {spec.fmu}, which has no native twin (native "
                                f"FMUs: {', '.join(sorted(twins))} of the FMU directory {fmu_dir})")
    return dataclasses.replace(scenario, instances=instances)

