"""armcosim's scenario files, read by the engine's reader (armcosim.master.scenario) with what the
engine is told rather than knows: armcosim's shipped scenarios, its FMU directory and the log category
of its FMUs' refused step.

- The shipped scenarios: `base = "paper"` names a scenario shipped with armcosim (armcosim.scenarios,
  armcosim.locations) when no file of that name is beside the scenario.
- The FMU directory: a scenario's `fmu = "File.fmu"` is in it, and so is `native/File.fmu`,
  `fmi3/File.fmu` and `fmi3/native/File.fmu`, the folders the builder writes
  (armcosim.builder.fmu_folders); any other relative path is beside the scenario file.
- The refused step: armcosim's FMUs, Python and native, refuse a doStep as a discard with the
  terminate request (so that every host stops) and log it in fmu_support.log_categories'
  category; the engine reads a discard logged there as a failure of the run, not as a request to
  end it (docs/master.md).

Every armcosim run reads its scenario here (RunOptions.check); so may a script of the engine's
`Master` that runs armcosim's scenario files.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path
from collections.abc import Mapping

from armcosim.builder.fmu_folders import FMU_DIR_FOLDERS
from armcosim.fmu_support.log_categories import STEP_REFUSED_CATEGORY
from armcosim.master import scenario as engine
from armcosim.master.scenario import FmuDirectory, GeneratedBase, Scenario, ShippedScenarios

#: The log categories in which armcosim's FMUs say a doStep was refused.
REFUSED_STEP_CATEGORIES = frozenset({STEP_REFUSED_CATEGORY})


def fmu_directory(path: Path | str) -> FmuDirectory:
    """armcosim's FMU directory at `path`: bare names and the builder's folders in it."""
    return FmuDirectory(Path(path), FMU_DIR_FOLDERS)


def shipped_scenarios() -> ShippedScenarios:
    """The scenarios shipped with armcosim, as bases by name."""
    from armcosim.locations import shipped_scenario_folder

    return ShippedScenarios(shipped_scenario_folder(), "armcosim")


def with_armcosim_settings(scenario: Scenario) -> Scenario:
    """The scenario with what the engine must be told of armcosim's FMUs: their refused-step category."""
    return dataclasses.replace(scenario, refused_step_categories=REFUSED_STEP_CATEGORIES)


def load_scenario(path: Path | str, fmu_dir: Path | str = "fmus",
                  generated: Mapping[str, GeneratedBase] | None = None, check: bool = True) -> Scenario:
    """master.scenario.load_scenario in armcosim's FMU directory `fmu_dir`, with armcosim's settings."""
    return with_armcosim_settings(engine.load_scenario(path, fmu_directory(fmu_dir), generated, check,
                                                       shipped_scenarios()))


def scenario_from_data(data: dict, path: Path, fmu_dir: Path | str = "fmus",
                       generated: Mapping[str, GeneratedBase] | None = None, check: bool = True) -> Scenario:
    """master.scenario.scenario_from_data in armcosim's FMU directory `fmu_dir`, with armcosim's settings."""
    return with_armcosim_settings(engine.scenario_from_data(data, path, fmu_directory(fmu_dir), generated, check,
                                                            shipped_scenarios()))
