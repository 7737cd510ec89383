"""A finished sweep's outcomes as columns, made once for its tail: one array per varied value and per
metric over the runs (in the outcomes' order), the runs that finished, and each run's controller.

The tables, statistics and figures of a sweep read these arrays (sweeps.montecarlo, sweeps.figures,
sweeps.montecarlo_figures) instead of looking every number up in every RunOutcome: at 10,000 runs the
per-outcome lookups were millions of calls. RunColumns is small and plain (numpy arrays, a list), so
it is also what the figures' process is sent (sweeps.tail_figures), not 10,000 pickled outcomes.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from collections.abc import Sequence

import numpy as np

from armcosim.sweeps.outcome import RunOutcome

#: A run's label when it has no value of the key it is grouped by.
NO_VALUE = None


@dataclass(frozen=True)
class RunColumns:
    index: np.ndarray                      # each run's index in runs.csv
    ok: np.ndarray                         # bool: the run finished (it has metrics)
    values: dict[str, np.ndarray]          # varied key -> its value in each run (float where numbers)
    metrics: dict[str, np.ndarray]         # metric -> its value in each run (NaN where failed or not taken)
    labels: dict[str, list] = field(default_factory=dict)   # key -> its value in each run as given (grouping)
    errors: tuple[tuple[int, str], ...] = ()                 # (index, error) of each failed run

    @classmethod
    def of(cls, outcomes: Sequence[RunOutcome], metrics: Sequence[str] | None = None,
           label_keys: Sequence[str] = ()) -> RunColumns:
        """The columns of `outcomes` (in their order): every varied value, `metrics` (default: every
        metric a finished run has), and the values of `label_keys` as they are (NO_VALUE where a run
        has none) for grouping runs by them."""
        keys: dict[str, None] = {}
        for outcome in outcomes:
            keys.update(dict.fromkeys(outcome.run.values))
        if metrics is None:
            names: dict[str, None] = {}
            for outcome in outcomes:
                if outcome.ok:
                    names.update(dict.fromkeys(outcome.metrics))
            metrics = list(names)
        ok = np.fromiter((outcome.ok for outcome in outcomes), dtype=bool, count=len(outcomes))
        table = np.full((len(outcomes), len(metrics)), math.nan)
        for row, outcome in enumerate(outcomes):
            if outcome.ok:
                found = outcome.metrics
                table[row] = [found.get(name, math.nan) for name in metrics]
        values = {key: _column([outcome.run.values.get(key, math.nan) for outcome in outcomes]) for key in keys}
        labels = {key: [outcome.run.values.get(key, NO_VALUE) for outcome in outcomes] for key in label_keys}
        return cls(np.fromiter((outcome.run.index for outcome in outcomes), dtype=np.int64, count=len(outcomes)),
                   ok, values, {name: np.ascontiguousarray(table[:, i]) for i, name in enumerate(metrics)},
                   labels, tuple((outcome.run.index, outcome.error) for outcome in outcomes if not outcome.ok))

    def __len__(self) -> int:
        return len(self.ok)

    @property
    def finished(self) -> int:
        return int(self.ok.sum())

    def groups(self, key: str | None, default: object, finished_only: bool = False) -> dict[object, np.ndarray]:
        """{label: positions of its runs}, labels in the order they first appear: the runs' values of
        `key` (one of label_keys), `default` for a run without one or for all runs when key is None."""
        found: dict[object, list[int]] = {}
        labels = self.labels[key] if key is not None else [NO_VALUE] * len(self)
        for position, label in enumerate(labels):
            if finished_only and not self.ok[position]:
                continue
            found.setdefault(default if label is NO_VALUE else label, []).append(position)
        return {label: np.array(positions, dtype=np.int64) for label, positions in found.items()}


def _column(values: list) -> np.ndarray:
    """The values as doubles when they are numbers (as the tables read them), else as they are."""
    try:
        return np.array(values, dtype=float)
    except (TypeError, ValueError):
        return np.array(values, dtype=object)
