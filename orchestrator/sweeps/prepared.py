"""A sweep's base scenario checked once per worker process, and each run as its values set into it.

A sweep's runs differ from its base scenario only in the values of the keys it varies. A worker
checks the base against the FMUs once, with the first run's values (a Master that keeps its FMUs
loaded: master.kept_master); every later run copies the base's parameter tables of the instances it
varies, sets its values into them as the typed values they are (not TOML text read back through
Scenario.with_overrides, and no deep copy of the whole scenario), and the master checks only those
values (Master.reuse_for with `changed`). The results are those of the whole way, bit for bit: the
values are the same objects, and the master's checks are the same. A run that varies a simulation
key (its times or step) goes the whole way.

`prepared_base(base, fmus).master_for(values)` is the one call the sweep's runs make: the seam where
a layer that prepares runs from options takes over.
"""
from __future__ import annotations

import copy
import dataclasses

from armcosim.master.scenario import ParameterValue, Scenario

_PREPARED: list = []            # [(base, fmus, PreparedBase)]: this process's one


def prepared_base(base: Scenario, fmus) -> "PreparedBase":
    """The process's PreparedBase of `base` and its FMU files (sweeps.runner.FmuFiles), made once: a
    Dask worker gets the same scattered objects for every task of a sweep."""
    if _PREPARED and _PREPARED[0][0] is base and _PREPARED[0][1] is fmus:
        return _PREPARED[0][2]
    _PREPARED.clear()
    prepared = PreparedBase(base, fmus)
    _PREPARED.append((base, fmus, prepared))      # holding them: their ids are never reused meanwhile
    return prepared


class PreparedBase:
    def __init__(self, base: Scenario, fmus) -> None:
        self.base = copy.deepcopy(base)
        if fmus is not None:
            fmus.localise(self.base)             # the FMU files written and hashed once per process
        self._master = None                      # the kept Master and the scenario last given to it
        self._scenario: Scenario | None = None

    def scenario(self, values: dict[str, ParameterValue]) -> tuple[Scenario, dict[str, list[str]] | None]:
        """(the run's scenario, instance -> the parameters it sets); None for a run that sets a
        simulation key or an instance the base does not have (Scenario.with_overrides then says why)."""
        if any(key.partition(".")[0] not in self.base.instances for key in values):
            from armcosim.sweeps.spec import toml_literal

            return self.base.with_overrides([f"{key}={toml_literal(value)}" for key, value in values.items()]), None
        scenario = copy.copy(self.base)
        scenario.instances = dict(self.base.instances)
        changed: dict[str, list[str]] = {}
        for key, value in values.items():
            instance, name = key.split(".", 1)
            if instance not in changed:
                spec = scenario.instances[instance]
                scenario.instances[instance] = dataclasses.replace(spec, parameters=dict(spec.parameters))
                changed[instance] = []
            scenario.instances[instance].parameters[name] = value
            changed[instance].append(name)
        return scenario, changed

    def master_for(self, values: dict[str, ParameterValue]):
        """The process's kept Master, set for the run of these values (ScenarioError for a value the
        FMUs refuse). Only the values are checked when the master's scenario is the one this object
        gave it last, which then differs from this run's in the same keys."""
        from armcosim.master.kept_master import kept, loaded_master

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
