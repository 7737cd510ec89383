"""A PreparedRun's base checked once per process, and each run as its values set into it.

A sweep's (or a tune's) runs differ from their base scenario only in the values of the keys they
set. A worker checks the base against the FMUs once, with the first run's values (a Master that
keeps its FMUs loaded: application.kept_master); every later run is the checked base with its values
set (CheckedScenario.with_parameters: the parameter tables of the instances it sets copied, the values
checked as typed values, no deep copy of the whole scenario), and the master checks only those
values against the FMUs (Master.reuse_for with `changed`). The
results are those of the whole way, bit for bit: the values are the same, and so are the master's
checks of them. A run that sets a simulation key (its times or step) goes the whole way
(PreparedRun.scenario).
"""
from __future__ import annotations

import copy

from armcosim.master.scenario import CheckedScenario, ParameterValue, Scenario

_PREPARED: list = []            # [(base, localise, PreparedBase)]: this process's one


def prepared_base(base: Scenario, localise) -> PreparedBase:
    """The process's PreparedBase of `base` and its FMU files' `localise` (sweeps.runner.FmuFiles),
    made once: a Dask worker gets the same scattered objects for every task of a sweep."""
    if _PREPARED and _PREPARED[0][0] is base and _PREPARED[0][1] == localise:
        return _PREPARED[0][2]
    _PREPARED.clear()
    prepared = PreparedBase(base, localise)
    _PREPARED.append((base, localise, prepared))  # holding them: their ids are never reused meanwhile
    return prepared


class PreparedBase:
    def __init__(self, base: Scenario, localise) -> None:
        self.base = copy.deepcopy(base) if isinstance(base, CheckedScenario) else base.check()   # this process's own
        self.localise = localise
        if localise is not None:
            localise(self.base)                  # the FMU files written and hashed once per process
        self._master = None                      # the kept Master and the scenario last given to it
        self._scenario: Scenario | None = None

    def scenario(self, values: dict[str, ParameterValue]) -> tuple[Scenario, dict[str, list[str]] | None]:
        """(the run's scenario, instance -> the parameters it sets); None for a run that sets a
        simulation key or an instance the base does not have (checked the whole way by the Master,
        or Scenario.with_values says why)."""
        from armcosim.application.overrides import override

        typed = [override(key, value) for key, value in values.items()]
        if any(item.key.partition(".")[0] not in self.base.instances for item in typed):
            return self.base.with_values(typed), None
        scenario = self.base.with_parameters(typed)     # checked: the values alone
        changed: dict[str, list[str]] = {}
        for item in typed:
            instance, name = item.key.split(".", 1)
            changed.setdefault(instance, []).append(name)
        return scenario, changed

    def master_for(self, values: dict[str, ParameterValue]):
        """The process's kept Master, set for the run of these values (ScenarioError for a value the
        FMUs refuse). Only the values are checked when the master's scenario is the one this object
        gave it last, which then differs from this run's in the same keys."""
        from armcosim.application.kept_master import kept, loaded_master

        scenario, changed = self.scenario(values)
        master = self._master
        if changed is not None and master is not None and kept(master) and master.scenario is self._scenario:
            master.reuse_for(scenario, changed)
        else:
            self._master = None
            master = loaded_master(scenario)      # every check, the first time and after anything else
            if changed is not None:
                self._master = master
        self._scenario = master.scenario
        return master
