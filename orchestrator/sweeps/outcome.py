"""The outcome of one run of a sweep: its metrics, or the error that stopped it.

A sweep's submitting process keeps every outcome until it writes the figures and tables: at 10,000
runs a dict of 14 metrics per run was 0.9 KiB, most of the memory that grew with the runs. So the
runner keeps the metrics of all runs in one MetricsTable (an array of doubles, a row per run, the
names shared by all runs of the sweep): each outcome's metrics are a CompactMetrics, its row read
as the same mapping with the same floats (about 0.16 KiB a run, where an array per run took 0.25).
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


class MetricsTable:
    """The metrics of a sweep's runs: one array of doubles, a row per run, in the order of `names`
    (name -> position), which the first run with metrics gives."""

    def __init__(self) -> None:
        self.names: dict[str, int] = {}
        self.values = array("d")

    def compact(self, metrics: Mapping[str, float]) -> CompactMetrics | Mapping[str, float]:
        """The metrics as a new row of the table, when their names are the table's in its order (else,
        or when there are none, as they are)."""
        if metrics and not self.names:
            self.names = {name: position for position, name in enumerate(metrics)}
        if not metrics or list(metrics) != list(self.names):
            return metrics
        row = len(self.values) // len(self.names)
        self.values.extend(metrics.values())
        return CompactMetrics(self, row)


class CompactMetrics(Mapping):
    """{metric name: value} of one row of a MetricsTable."""

    __slots__ = ("_table", "_row")

    def __init__(self, table: MetricsTable, row: int) -> None:
        self._table, self._row = table, row

    def __getitem__(self, name: str) -> float:
        names = self._table.names
        return self._table.values[self._row * len(names) + names[name]]

    def __iter__(self) -> Iterator[str]:
        return iter(self._table.names)

    def __len__(self) -> int:
        return len(self._table.names)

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
