"""The outcome of one run of a sweep: its metrics, or the error that stopped it.

A sweep's submitting process keeps every outcome until it writes the figures and tables: at 10,000
runs a dict of 14 metrics per run was 0.9 KiB, most of the memory that grew with the runs. So the
runner keeps them as CompactMetrics (the values in one array of doubles, the names shared by all
runs of the sweep), which read as the same mapping with the same floats.
"""
from __future__ import annotations

import dataclasses
from array import array
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING
from collections.abc import Iterator

from armcosim.sweeps.spec import SweepRun

if TYPE_CHECKING:           # numpy loads only when a sweep runs
    from armcosim.master.result import Result


class CompactMetrics(Mapping):
    """{metric name: value} as a mapping over an array of doubles; `names` (name -> position) is shared."""

    __slots__ = ("_names", "_values")

    def __init__(self, names: dict[str, int], values: array) -> None:
        self._names, self._values = names, values

    @classmethod
    def of(cls, metrics: Mapping[str, float], names: dict[str, int]) -> CompactMetrics | Mapping[str, float]:
        """The metrics compact when their names are `names` in its order (else as they are)."""
        if list(metrics) != list(names):
            return metrics
        return cls(names, array("d", metrics.values()))

    def __getitem__(self, name: str) -> float:
        return self._values[self._names[name]]

    def __iter__(self) -> Iterator[str]:
        return iter(self._names)

    def __len__(self) -> int:
        return len(self._names)

    def __repr__(self) -> str:
        return repr(dict(self))

    def __reduce__(self):
        return dict, (dict(self),)


@dataclass(slots=True)
class RunOutcome:
    run: SweepRun
    error: str = ""                                   # empty: the run succeeded
    metrics: Mapping[str, float] = dataclasses.field(default_factory=dict)
    result: Result | None = None                    # only when asked; partial for a failed run
    attempts: int = 1                                 # workers it was started on (2: its first one died)

    @property
    def ok(self) -> bool:
        return not self.error
