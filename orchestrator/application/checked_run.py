"""The application's two forms of a run between the options and the engine.

CheckedRun: what RunOptions.check() makes of a user's options, once per command: the scenario
resolved, the overrides set as typed values, checked, its FMUs built; with the names of its results
folder. Every face runs it: `armcosim run`, `armcosim.run`, reproduce, sweep, tune, export-ssp.

PreparedRun: a checked scenario that one process runs many times with other values (a sweep's worker,
a tune's draws): the values are typed overrides (a mapping KEY -> value), never text, and the FMUs
stay loaded between the runs (armcosim.application.kept_master).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from collections.abc import Callable, Mapping

from armcosim.master.result import Result
from armcosim.master.scenario import Override, Scenario


@dataclass(frozen=True)
class CheckedRun:
    scenario: Scenario                  # loaded, overridden, checked; its FMUs built
    folder_name: str                    # the results folder's name before the overrides (RunOptions.folder_name)
    overrides: tuple[Override, ...]     # every value the options set over the scenario file (--stop too)
    # the files it was made of (scenario files read, FMU files) when they are all of it; None: not known
    inputs: tuple[Path, ...] | None = None

    @property
    def run_name(self) -> str:
        """The results folder's name: the scenario's, then the overridden keys (locations.run_name)."""
        from armcosim.locations import run_name

        return run_name(self.folder_name, self.overrides)


@dataclass(frozen=True)
class PreparedRun:
    """A checked base scenario, run with a mapping of typed overrides per run. localise: where the
    process finds the FMU files (sweeps.runner.FmuFiles.localise on a Dask worker; None: where the
    scenario says)."""

    base: Scenario
    localise: Callable[[Scenario], Scenario] | None = None

    def scenario(self, values: Mapping[str, object]) -> Scenario:
        """The base with `values` set over it (a copy; ScenarioError naming a value the base refuses)."""
        from armcosim.application.overrides import override

        scenario = self.base.with_values([override(key, value) for key, value in values.items()])
        return self.localise(scenario) if self.localise is not None else scenario

    def run(self, values: Mapping[str, object]) -> Result:
        """One run with `values`, on the process's kept Master (its FMUs loaded once); the Result in
        memory. The base is checked and localised once per process and each run's values alone
        (application.prepared_base)."""
        from armcosim.application.prepared_base import prepared_base

        return prepared_base(self.base, self.localise).master_for(values).run()
