"""A sweep file's keys on its base scenario: NAME[*] for every joint, and draws relative to the base.

A sweep file may say what it varies without knowing the robot it runs on (sweeps.spec): a key
INSTANCE.NAME[*] stands for NAME[1] ... NAME[n], the elements that the instance's FMU has as
parameters, less those the file gives by themselves; a [random] draw { scaled = ... } or
{ shifted = ... } is taken times, or plus, the base scenario's value of the parameter (its own
value, else the FMU's start). resolved() turns such a spec into one of plain keys and known bases,
in the file's order, so that the draws of a file without either are unchanged.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Callable

from armcosim.master.scenario import Scenario, ScenarioError, split_reference
from armcosim.sweeps.spec import EVERY_JOINT, SweepError, SweepSpec

#: value(instance, name, where) -> the base scenario's value of a parameter; ScenarioError if it has none.
ParameterValue = Callable[[str, str, str], object]


def joint_elements(key: str, value: ParameterValue, where: str) -> list[str]:
    """INSTANCE.NAME[*] as INSTANCE.NAME[1] ... INSTANCE.NAME[n]: every element the instance has
    (SweepError naming `where` when it has not even NAME[1]); any other key as itself."""
    if not key.endswith(EVERY_JOINT):
        return [key]
    instance, name = split_reference(key.removesuffix(EVERY_JOINT), where)
    found = []
    while True:
        element = f"{name}[{len(found) + 1}]"
        try:
            value(instance, element, where)
        except ScenarioError:
            break
        found.append(f"{instance}.{element}")
    if not found:
        try:
            value(instance, f"{name}[1]", where)
        except ScenarioError as error:
            raise SweepError(f"{error} ({EVERY_JOINT} stands for {name}[1] ... {name}[n])") from None
    return found


def resolved(spec: SweepSpec, value: ParameterValue) -> SweepSpec:
    """The spec with every [*] key expanded (keys the file gives by themselves win) and every
    relative draw's base set from the base scenario's values."""
    given = {key for key in [*spec.fixed, *spec.grid, *spec.random, *spec.linked] if not key.endswith(EVERY_JOINT)}

    def expanded(section: str, table: dict) -> dict:
        out = {}
        for key, item in table.items():
            where = f"{spec.source}: {section}.{key!r}"
            for element in joint_elements(key, value, where):
                if element in given and element != key:
                    continue
                if section == "random" and item.mode != "value":
                    instance, name = split_reference(element, where)
                    base = value(instance, name, where)
                    if isinstance(base, bool) or not isinstance(base, (int, float)):
                        raise SweepError(f"{where}: {item.mode} needs a number; {element} is {base!r}")
                    out[element] = dataclasses.replace(item, base=float(base))
                elif section == "linked" and key.endswith(EVERY_JOINT) and item.endswith(EVERY_JOINT):
                    out[element] = item.removesuffix(EVERY_JOINT) + element[len(key) - len(EVERY_JOINT):]
                else:
                    out[element] = item
        return out

    random = expanded("random", spec.random)
    linked = expanded("linked", spec.linked)
    for key, source in linked.items():
        if source not in spec.grid and source not in random:
            raise SweepError(f"{spec.source}: linked.{key!r} = {source!r}: the base scenario has no such "
                             "[grid] or [random] key (it has fewer joints)")
    return dataclasses.replace(spec, fixed=expanded("set", spec.fixed), random=random, linked=linked)


def base_value(base: Scenario, master) -> ParameterValue:
    """value() of a checked base scenario and its Master: the scenario's own value of a parameter,
    else its FMU's declared start; ScenarioError naming the FMU when the parameter is not there."""

    def value(instance: str, name: str, where: str) -> object:
        if instance not in master.instances:
            raise ScenarioError(f"{where}: unknown instance {instance!r} (known: {', '.join(master.instances)})")
        port = master.instances[instance].variable(name, where)
        if port.causality != "parameter":
            raise ScenarioError(f"{where}: {name} is an {port.causality!r} variable of "
                                f"{master.instances[instance].path.name}, not a parameter")
        own = base.instances[instance].parameters
        if name in own:
            return own[name]
        start = port.start_value
        return float(start) if port.type in ("Real", "Float64", "Float32") else int(start)

    return value
