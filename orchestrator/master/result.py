"""Co-simulation results: rows of (time, recorded outputs), in memory or streamed to disk.

The master hands recorded rows to its sinks in blocks (`write(time, values)`, both views into its
own buffer: a sink copies what it keeps). Two sinks live here:

- `Result` keeps every row in memory (the Python API's default: `Master(scenario).run()`).
- `ResultWriter` streams the rows into a CSV file as the run goes, in bounded memory. The file is
  written under a hidden name and appears under its final name only by a rename: complete at
  `close()`, or with every whole row written so far at `abort()` (a failed or interrupted run).

A run into sinks returns a `RunSummary` (rows, last time, how it ended), which is all a run record
needs.

Every column is held as doubles: Real as is, Integer, Boolean (0/1) and Enumeration as exact whole
numbers, String as the code of its text in `texts` (master.strings). In result.csv a String column
holds the text itself in double quotes (RFC 4180: a quote inside is doubled); every other field is
a number, so a reader can tell the two apart (read_csv does).
"""
from __future__ import annotations

import csv
import ctypes
import dataclasses
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import numpy as np
from armcosim.master.c_step_loop import csv_rows_function

#: Bytes per value in result.csv: "%.17g" of a double is at most 24 characters ("-1.2345678901234567e-308"),
#: plus the separator. Used to tell how much disk a run needs before it starts (String columns aside).
CSV_BYTES_PER_VALUE = 25
_FIELD_BYTES = 33           # room per value for csv_rows.c: its longest field (32 bytes) and the separator


class RowSink(Protocol):
    """What the master hands rows to: write(time, values) with a block of rows (views: copy to keep)."""

    def write(self, time: np.ndarray, values: np.ndarray) -> None: ...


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
    step_loop: str | None = None  # which loop stepped the run: "C", "Python" or "Python (why not C)"

    @classmethod
    def empty(cls, names: list[str], capacity: int, text_names: frozenset[str] = frozenset()) -> Result:
        """Room for `capacity` rows, filled by write() (the sink interface); untouched memory stays unused."""
        return cls(names=list(names), time=np.empty(capacity), values=np.empty((capacity, len(names))), rows=0,
                   text_names=frozenset(text_names))

    def write(self, time: np.ndarray, values: np.ndarray) -> None:
        """Sink interface: append a block of rows."""
        end = self.rows + len(time)
        self.time[self.rows:end] = time
        self.values[self.rows:end] = values
        self.rows = end

    @property
    def complete(self) -> bool:
        return self.rows == len(self.time)

    @property
    def last_time(self) -> float | None:
        return float(self.time[self.rows - 1]) if self.rows else None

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

    def every(self, n: int) -> Result:
        """Every n-th row (the output interval): rows 0, n, 2n, ... of those recorded, and the last
        recorded row too when a run stopped between two of them, so that a partial result still ends
        at its last good communication point."""
        if n == 1:
            return self
        kept = np.arange(0, self.rows, n)
        extra = bool(self.rows) and not self.complete and kept[-1] != self.rows - 1
        if extra:
            kept = np.append(kept, self.rows - 1)
        capacity = len(range(0, len(self.time), n)) + int(extra)
        time = np.full(capacity, np.nan)
        values = np.full((capacity, len(self.names)), np.nan)
        time[: len(kept)] = self.time[kept]
        values[: len(kept)] = self.values[kept]
        return dataclasses.replace(self, names=list(self.names), time=time, values=values, rows=len(kept))

    def write_csv(self, path: Path | str) -> Path:
        """time first, then instance.variable columns, full double precision, recorded rows only;
        written whole under a hidden name, then renamed."""
        writer = ResultWriter(path, self.names, self.text_names, self.texts)
        try:
            writer.write(self.times, self.values[: self.rows])
        except BaseException:
            writer.discard()
            raise
        return writer.close()


class ResultWriter:
    """Stream rows to a CSV file (the format of Result.write_csv) in bounded memory.

    writer = ResultWriter(path, names); writer.append_row(t, values) or writer.write(times, block);
    then writer.close() (a complete file), writer.abort() (the whole rows so far, e.g. after a
    failure) or writer.discard() (nothing). Until then the rows live in a hidden file beside `path`.
    A write that fails (a full disk) truncates the hidden file back to its last whole row and
    raises OSError; abort() then still yields a file of whole rows. String columns (text_names)
    hold codes into `texts`, which the master points at its string table.
    """

    def __init__(self, path: Path | str, names: list[str], text_names: frozenset[str] = frozenset(),
                 texts: list[str] | None = None, fast_rows: bool = True) -> None:
        self.path = Path(path)
        self.names = list(names)
        self.text_columns = [self.names.index(name) for name in text_names]
        self.texts = texts if texts is not None else []
        self.partial = partial_path(self.path)
        self.rows = 0
        self.last_time: float | None = None
        self._row_format = ",".join(["%.17g"] * (len(self.names) + 1)) + "\n"
        # the rows formatted in C, byte for byte as "%.17g" (master/csv_rows.c; 7 times faster), else in Python
        self._c_rows = None if self.text_columns or not fast_rows else csv_rows_function()
        self._buffer = ctypes.create_string_buffer(0)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(self.partial, "w", encoding="utf-8", newline="")
        self._good_size = 0
        self._emit(",".join(["time", *self.names]) + "\n")

    def append_row(self, time: float, values) -> None:
        self.write(np.array([time]), np.asarray(values, dtype=float).reshape(1, -1))

    def write(self, time: np.ndarray, values: np.ndarray) -> None:
        """Sink interface: append a block of rows (each row whole, or none of the block on a failure)."""
        if not len(time):
            return
        if self.text_columns:
            text = "".join(self._text_row(t, row) for t, row in zip(time, values))
        elif self._c_rows is not None:
            text = self._formatted_in_c(np.ascontiguousarray(time, dtype=float),
                                        np.ascontiguousarray(values, dtype=float))
        else:
            table = np.column_stack([time, values])
            text = (self._row_format * len(table)) % tuple(table.ravel().tolist())
        self._emit(text)
        self.rows += len(time)
        self.last_time = float(time[-1])

    def _formatted_in_c(self, time: np.ndarray, values: np.ndarray) -> str:
        capacity = len(time) * (len(self.names) + 1) * _FIELD_BYTES
        if len(self._buffer) < capacity:
            self._buffer = ctypes.create_string_buffer(capacity)
        written = self._c_rows(time.ctypes.data, values.ctypes.data, len(time), len(self.names), self._buffer, capacity)
        return ctypes.string_at(self._buffer, written).decode("ascii")

    def _text_row(self, time: float, row: np.ndarray) -> str:
        """A row with each String column's text quoted (RFC 4180), the numbers formatted as elsewhere."""
        fields = ["%.17g" % value for value in row]  # noqa: UP031 - the %-format of the bulk rows above
        for column in self.text_columns:
            if row[column] == row[column]:          # NaN (no value) stays an unquoted nan
                fields[column] = '"' + self.texts[int(row[column])].replace('"', '""') + '"'
        return "%.17g," % time + ",".join(fields) + "\n"  # noqa: UP031 - the same digits as the bulk rows

    def _emit(self, text: str) -> None:
        try:
            self._file.write(text)
            self._file.flush()
            self._good_size = self._file.tell()
        except OSError:
            self._truncate_to_whole_rows()
            raise

    def _truncate_to_whole_rows(self) -> None:
        try:
            self._file.close()          # may fail again flushing the rest: the truncation below fixes it
        except OSError:
            pass
        with open(self.partial, "r+b") as handle:   # shrinking a file needs no free space
            handle.truncate(self._good_size)
        self._file = open(self.partial, "a", encoding="utf-8", newline="")

    def close(self) -> Path:
        """Finish: the file appears under its final name."""
        self._file.close()
        os.replace(self.partial, self.path)
        return self.path

    def abort(self) -> Path | None:
        """Stop early: the whole rows written so far appear under the final name (None if no row)."""
        try:
            self._file.close()
        except OSError:
            self._truncate_to_whole_rows()
            self._file.close()
        if not self.rows:
            self.partial.unlink(missing_ok=True)
            return None
        os.replace(self.partial, self.path)
        return self.path

    def discard(self) -> None:
        """Drop everything: no file under the final name, no hidden file left."""
        try:
            self._file.close()
        except OSError:
            pass
        self.partial.unlink(missing_ok=True)


class EveryNth:
    """A sink in front of other sinks that hands on every n-th row of the run (rows 0, n, 2n, ...: the
    output interval), the streaming counterpart of Result.every. finish(), for a run that stopped
    between two kept rows, hands on the last row seen too, so a partial file ends at its last good
    communication point."""

    def __init__(self, sinks, n: int) -> None:
        self.sinks = list(sinks)
        self.n = n
        self.seen = 0                    # rows received
        self.rows = 0                    # rows handed on
        self.last_time: float | None = None
        self._last: tuple[np.ndarray, np.ndarray] | None = None   # the last row received, not handed on

    @property
    def texts(self) -> list[str] | None:
        return next((sink.texts for sink in self.sinks if hasattr(sink, "texts")), None)

    @texts.setter
    def texts(self, texts: list[str]) -> None:      # the master points String sinks at its string table
        for sink in self.sinks:
            if hasattr(sink, "texts"):
                sink.texts = texts

    def write(self, time: np.ndarray, values: np.ndarray) -> None:
        if not len(time):
            return
        first = (-self.seen) % self.n          # the first row of this block on the grid 0, n, 2n, ...
        self.seen += len(time)
        self._last = None if (self.seen - 1) % self.n == 0 else (time[-1:].copy(), values[-1:].copy())
        if first < len(time):
            self._hand_on(time[first::self.n], values[first::self.n])

    def finish(self) -> None:
        """The run stopped early: hand on the last row received if it was not kept."""
        if self._last is not None:
            last, self._last = self._last, None
            self._hand_on(*last)

    def _hand_on(self, time: np.ndarray, values: np.ndarray) -> None:
        for sink in self.sinks:
            sink.write(time, values)
        self.rows += len(time)
        self.last_time = float(time[-1])


@dataclass
class RunSummary:
    """How far a run recorded rows when they went to sinks rather than into a Result in memory."""

    names: list[str]
    expected_rows: int                 # communication points of the whole run
    rows: int = 0
    last_time: float | None = None
    ended_by: str | None = None        # as Result.ended_by
    step_loop: str | None = None       # as Result.step_loop

    @property
    def complete(self) -> bool:
        return self.rows == self.expected_rows

    @property
    def terminated(self) -> bool:
        return self.ended_by is not None


def partial_path(path: Path) -> Path:
    """The hidden name a file is written under before it is renamed to `path`."""
    return path.with_name(f".{path.name}.partial")


def csv_size(rows: int, columns: int) -> int:
    """An upper bound on the bytes of a result.csv of `rows` rows and `columns` recorded numeric columns."""
    return rows * (columns + 1) * CSV_BYTES_PER_VALUE


def read_csv(path: Path | str) -> Result:
    """Read a result.csv written by Result.write_csv or ResultWriter."""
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
