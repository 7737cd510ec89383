"""A Python value as an override of a scenario (master.scenario.Override): what the API's set=, a sweep's
values, a tune's gains and the options --stop, --step, ... set, carried as typed values; their text only
for messages and run names, written by the one TOML serialiser."""
from __future__ import annotations

import numbers

from armcosim.master.scenario import Override, ScenarioError, shown


def override(key: str, value: object) -> Override:
    """A Python value set over a scenario's (the API's set=, a sweep's values, --stop and the like):
    numpy's numbers as Python's, a tuple as a list; its text (for messages and run names) through the
    one TOML serialiser, armcosim.builder.generated_text.toml_value."""
    from armcosim.builder.generated_text import toml_value

    plain = _plain(value, key)
    return Override(key, plain, f"{key}={toml_value(plain)}")


def _plain(value: object, key: str) -> object:
    if isinstance(value, (bool, str)):
        return value
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        return float(value)
    if isinstance(value, (list, tuple)):
        return [_plain(item, key) for item in value]
    raise ScenarioError(f"set {key!r} = {shown(value)}: a value is a number, true/false, a string or a list "
                        "of these")
