"""A co-simulation result: time and one column per recorded variable, preallocated."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np


@dataclass
class Result:
    """Rows are communication points t_0 .. t_N; `rows` of them were filled (all, unless it failed)."""

    names: list[str]
    time: np.ndarray           # (N + 1,)
    values: np.ndarray         # (N + 1, len(names))
    rows: int

    @classmethod
    def preallocate(cls, names: list[str], time: np.ndarray) -> "Result":
        return cls(names=list(names), time=time, values=np.full((len(time), len(names)), np.nan), rows=0)

    @property
    def complete(self) -> bool:
        return self.rows == len(self.time)

    def column(self, name: str) -> np.ndarray:
        """The recorded rows of one variable, e.g. result.column("plant.q[1]")."""
        try:
            index = self.names.index(name)
        except ValueError:
            raise KeyError(f"{name!r} was not recorded (recorded: {', '.join(self.names)})") from None
        return self.values[: self.rows, index]

    @property
    def times(self) -> np.ndarray:
        return self.time[: self.rows]

    def write_csv(self, path: Path | str) -> Path:
        """time first, then instance.variable columns, full double precision, recorded rows only."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        table = np.column_stack([self.times, self.values[: self.rows]])
        np.savetxt(path, table, delimiter=",", fmt="%.17g", header=",".join(["time", *self.names]), comments="")
        return path


def read_csv(path: Path | str) -> Result:
    """Read a result.csv written by Result.write_csv."""
    path = Path(path)
    with path.open() as handle:
        names = handle.readline().strip().split(",")
    table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return Result(names=names[1:], time=table[:, 0].copy(), values=table[:, 1:].copy(), rows=len(table))
