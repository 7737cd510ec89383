"""Typed parameter tables with ranges: one source for FMU attributes, defaults and validation.

Plain Python, no FMI: the math packages use it to describe and check their settings, the slaves use
it to declare FMU parameters with min/max, and the orchestrator reads the same ranges back from the
model description.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from collections.abc import Iterable, Mapping


@dataclass(frozen=True)
class ParameterSpec:
    """One scalar parameter: name as in the FMU, default, unit, allowed interval, meaning."""

    name: str
    default: float
    description: str
    unit: str = ""
    minimum: float = -math.inf
    maximum: float = math.inf
    minimum_open: bool = False
    maximum_open: bool = False
    integer: bool = False

    def range_text(self) -> str:
        """The allowed interval in interval notation, e.g. (1, 2) or [0, inf)."""
        left = "(" if self.minimum_open or self.minimum == -math.inf else "["
        right = ")" if self.maximum_open or self.maximum == math.inf else "]"
        return f"{left}{_number(self.minimum)}, {_number(self.maximum)}{right}"

    def problem(self, value: object) -> str | None:
        """Why `value` is not allowed for this parameter, or None when it is."""
        kind = "an integer" if self.integer else "a number"
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return f"{self.name} = {value!r} is not {kind}; allowed range {self.range_text()}"
        if self.integer and float(value) != int(value):
            return f"{self.name} = {value!r} is not {kind}; allowed range {self.range_text()}"
        if not math.isfinite(value):
            return f"{self.name} = {value!r} is not finite; allowed range {self.range_text()}"
        below = value <= self.minimum if self.minimum_open else value < self.minimum
        above = value >= self.maximum if self.maximum_open else value > self.maximum
        if below or above:
            return f"{self.name} = {value!r} is outside the allowed range {self.range_text()}"
        return None


def _number(x: float) -> str:
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return f"{x:g}"


def check_values(specs: Iterable[ParameterSpec], values: Mapping[str, object]) -> list[str]:
    """Problems with every value in `values` that its spec refuses, in spec order."""
    found = []
    for spec in specs:
        if spec.name in values:
            problem = spec.problem(values[spec.name])
            if problem is not None:
                found.append(problem)
    return found


def vector_specs(base: str, count: int, defaults: Iterable[float], description: str, **kwargs) -> list[ParameterSpec]:
    """Specs for base[1] .. base[count], FMI-style one scalar per element, numbered from 1."""
    return [
        ParameterSpec(f"{base}[{i}]", default, f"{description} (joint {i})", **kwargs)
        for i, default in zip(range(1, count + 1), defaults)
    ]


def vector_value(values: Mapping[str, object], base: str, count: int) -> tuple[float, ...]:
    """(values["base[1]"], ..., values["base[count]"]) as floats."""
    return tuple(float(values[f"{base}[{i}]"]) for i in range(1, count + 1))
