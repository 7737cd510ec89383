"""The outcome of one run of a sweep: its metrics, or the error that stopped it.

A sweep's submitting process keeps every outcome until it writes the figures and tables: at 10,000
runs a dict of 14 metrics per run was 0.9 KiB, most of the memory that grew with the runs. So the
runner keeps the metrics of all runs in one MetricsTable (an array of doubles, a row per run, the
names shared by all runs of the sweep): each outcome's metrics are a CompactMetrics, its row read
as the same mapping with the same floats (about 0.16 KiB a run, where an array per run took 0.25).
A worker sends a batch's outcomes back as a BatchReturn: the values without the runs.
"""
from __future__ import annotations

import dataclasses
from array import array
from collections.abc import Mapping, Sequence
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

    def add(self, names: Sequence[str], values: Sequence[float]) -> CompactMetrics | Mapping[str, float]:
        """A run's metrics, `names` with their `values`: a new row of the table when the names are the
        table's in its order (else, or when there are none, a dict of them)."""
        if values and not self.names:
            self.names = {name: position for position, name in enumerate(names)}
        if not values or len(values) != len(self.names) or list(names) != list(self.names):
            return dict(zip(names, values))
        row = len(self.values) // len(self.names)
        self.values.extend(values)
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


@dataclass(frozen=True, slots=True)
class BatchReturn:
    """What a worker sends back of a batch of runs (sweeps.runner.run_batch): the metrics' names once,
    and per run its index, its error, its metrics' values in that order and its result (None unless
    kept); and the CPU time the batch took. The submitting process has the runs themselves and the
    names already: sending them back with every outcome made a copy of each to read and drop."""

    names: tuple[str, ...]
    runs: list[tuple[int, str, tuple[float, ...] | dict[str, float], Result | None]]
    seconds: float

    @classmethod
    def of(cls, outcomes: list[RunOutcome], seconds: float) -> BatchReturn:
        names = next((tuple(outcome.metrics) for outcome in outcomes if outcome.metrics), ())
        return cls(names, [(outcome.run.index, outcome.error,
                            tuple(outcome.metrics.values()) if tuple(outcome.metrics) == names else dict(outcome.metrics),
                            outcome.result) for outcome in outcomes], seconds)

    def outcomes(self, sent: Mapping[int, SweepRun], table: MetricsTable) -> list[RunOutcome]:
        """The batch's outcomes, for the runs `sent` (index -> run), their metrics rows of `table`."""
        found = []
        for index, error, metrics, result in self.runs:
            metrics = (table.add(self.names, metrics) if isinstance(metrics, tuple)
                       else table.add(list(metrics), list(metrics.values())))
            found.append(RunOutcome(sent[index], error=error, metrics=metrics, result=result))
        return found
