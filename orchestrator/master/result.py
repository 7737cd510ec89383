"""A co-simulation result: time and one column per recorded variable, preallocated.

Every column is held as doubles: Real as is, Integer, Boolean (0/1) and Enumeration as exact whole
numbers, String as the code of its text in `texts` (master.strings). In result.csv a String column
holds the text itself in double quotes (RFC 4180: a quote inside is doubled); every other field is
a number, so a reader can tell the two apart (read_csv does).
"""
from __future__ import annotations

import csv
import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np


@dataclass
class Result:
    """Rows are communication points t_0 .. t_N; `rows` of them were filled (all, unless it failed)."""

    names: list[str]
    time: np.ndarray           # (N + 1,)
    values: np.ndarray         # (N + 1, len(names))
    rows: int
    text_names: frozenset[str] = frozenset()      # the String columns: their values are codes into texts
    texts: list[str] = field(default_factory=list)
    ended_by: str | None = None   # set when an FMU ended the run early: "terminated by FMU 'x' at t = ..."

    @classmethod
    def preallocate(cls, names: list[str], time: np.ndarray, text_names: frozenset[str] = frozenset(),
                    texts: list[str] | None = None) -> "Result":
        return cls(names=list(names), time=time, values=np.full((len(time), len(names)), np.nan), rows=0,
                   text_names=frozenset(text_names), texts=texts if texts is not None else [])

    @property
    def complete(self) -> bool:
        return self.rows == len(self.time)

    @property
    def terminated(self) -> bool:
        """An FMU asked to end the run (fmi2Terminated); the rows up to then are valid results."""
        return self.ended_by is not None

    def column(self, name: str) -> np.ndarray:
        """The recorded rows of one variable, e.g. result.column("plant.q[1]")."""
        try:
            index = self.names.index(name)
        except ValueError:
            raise KeyError(f"{name!r} was not recorded (recorded: {', '.join(self.names)})") from None
        if name in self.text_names:
            return np.array([self.texts[int(code)] if code == code else None           # NaN: no value
                             for code in self.values[: self.rows, index]], dtype=object)
        return self.values[: self.rows, index]

    @property
    def times(self) -> np.ndarray:
        return self.time[: self.rows]

    def every(self, n: int) -> "Result":
        """Every n-th row (the output interval): rows 0, n, 2n, ... of those recorded, and the last
        recorded row too when a run stopped between two of them, so that a partial result still ends
        at its last good communication point."""
        if n == 1:
            return self
        kept = np.arange(0, self.rows, n)
        if self.rows and not self.complete and kept[-1] != self.rows - 1:
            kept = np.append(kept, self.rows - 1)
        grid = self.time[::n]
        time = np.concatenate([self.time[kept], grid[grid > self.time[kept[-1]]]]) if self.rows else grid
        values = np.full((len(time), len(self.names)), np.nan)
        values[: len(kept)] = self.values[kept]
        return dataclasses.replace(self, names=list(self.names), time=time, values=values, rows=len(kept))

    def write_csv(self, path: Path | str) -> Path:
        """time first, then instance.variable columns, full double precision, recorded rows only."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        if self.text_names:
            return self._write_csv_with_text(path)
        table = np.column_stack([self.times, self.values[: self.rows]])
        np.savetxt(path, table, delimiter=",", fmt="%.17g", header=",".join(["time", *self.names]), comments="")
        return path

    def _write_csv_with_text(self, path: Path) -> Path:
        """As write_csv, with each String column's text quoted (the numbers formatted as there)."""
        text_columns = [self.names.index(name) for name in self.text_names]
        with path.open("w", newline="") as handle:
            handle.write(",".join(["time", *self.names]) + "\n")
            for time, row in zip(self.times, self.values[: self.rows]):
                fields = ["%.17g" % value for value in row]
                for column in text_columns:
                    if row[column] == row[column]:          # NaN (no value) stays an unquoted nan
                        fields[column] = '"' + self.texts[int(row[column])].replace('"', '""') + '"'
                handle.write("%.17g," % time + ",".join(fields) + "\n")
        return path


def read_csv(path: Path | str) -> Result:
    """Read a result.csv written by Result.write_csv."""
    path = Path(path)
    with path.open(newline="") as handle:
        names = handle.readline().strip().split(",")
        if '"' not in handle.read():
            table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
            return Result(names=names[1:], time=table[:, 0].copy(), values=table[:, 1:].copy(), rows=len(table))
        handle.seek(0)
        handle.readline()
        rows = list(csv.reader(handle, quoting=csv.QUOTE_NONNUMERIC))   # quoted fields stay text
    texts: list[str] = []
    codes: dict[str, int] = {}
    text_names = set()
    table = np.empty((len(rows), len(names)))
    for r, row in enumerate(rows):
        for c, value in enumerate(row):
            if isinstance(value, str):
                text_names.add(names[c])
                value = codes.setdefault(value, len(codes))
                if value == len(texts):
                    texts.append(row[c])
            table[r, c] = value
    return Result(names=names[1:], time=table[:, 0].copy(), values=table[:, 1:].copy(), rows=len(table),
                  text_names=frozenset(text_names), texts=texts)
