"""Result files: armcosim's CSV and MAT files, and any CSV with a time column (fmpy's, for one).

- CSV (the default): `time` first, then one column per INSTANCE.VARIABLE, every digit
  (armcosim.master.result.Result.write_csv).
- MAT (`--format mat`, needs scipy): a MATLAB 5 file, compressed, holding `time` (N x 1), `values`
  (N x M, one column per signal) and `names` (a cell array of the M names). MATLAB, Octave and
  scipy.io.loadmat read it; a third of the CSV's size (2.0 MB against 6.2 MB for the paper's 10 s).
  Unlike result.csv, which streams to disk as the run goes, a MAT file is written from memory at
  the end of the run (MatWriter).
Reading accepts a file or a run folder (results/paper/ -> its result.csv or result.mat). A CSV's
time column is the one named time (any case), else the first; names may be quoted ("plant.q[1]");
True/False cells read as 1/0.
"""
from __future__ import annotations

import csv
import os
from pathlib import Path

import numpy as np

from armcosim.master.result import Result, partial_path, read_csv
from armcosim.master.scenario import ScenarioError

FORMATS = ("csv", "mat")
RESULT_FILES = tuple(f"result.{suffix}" for suffix in FORMATS)


class ResultFileError(ScenarioError):
    """A result file that cannot be read: the message names the file and what is wrong."""


def result_file_name(format: str) -> str:
    if format not in FORMATS:
        raise ScenarioError(f"result format {format!r} is not one of {', '.join(FORMATS)}")
    return f"result.{format}"


def check_format_available(format: str) -> None:
    """Refuse a format whose library is missing, before a run spends time on results it cannot write."""
    result_file_name(format)
    if format == "mat":
        try:
            import scipy.io  # noqa: F401
        except ImportError:
            raise ScenarioError("--format mat writes MAT files with scipy, which is not installed: "
                                "pip install scipy (or the extra: pip install 'armcosim[mat]')") from None


def write_result(result: Result, path: Path | str) -> Path:
    """Write the recorded rows as CSV or MAT, chosen by the file's suffix; either is written whole
    under a hidden name, then renamed."""
    path = Path(path)
    if path.suffix == ".mat":
        return write_mat(result, path)
    return result.write_csv(path)


def check_mat_signals(path: Path | str, text_names) -> None:
    if text_names:          # MAT's values matrix holds numbers: a String column would be its codes
        raise ScenarioError(f"{path}: String signals ({', '.join(sorted(text_names))}) cannot go into "
                            "the MAT file's number matrix; record them in CSV (--format csv)")


def write_mat(result: Result, path: Path | str) -> Path:
    """The MAT file of the recorded rows, written under a hidden name, then renamed."""
    check_format_available("mat")
    path = Path(path)
    check_mat_signals(path, result.text_names)
    from scipy.io import savemat

    path.parent.mkdir(parents=True, exist_ok=True)
    names = np.empty((1, len(result.names)), dtype=object)
    names[0, :] = result.names
    hidden = partial_path(path)
    try:
        with hidden.open("wb") as handle:
            savemat(handle, {"time": result.times.reshape(-1, 1), "values": result.values[: result.rows],
                             "names": names}, do_compression=True, oned_as="column")
        os.replace(hidden, path)
    except BaseException:
        hidden.unlink(missing_ok=True)
        raise
    return path


class MatWriter:
    """ResultWriter's interface for --format mat: a MAT file cannot be appended to, so the rows are
    kept in memory (a Result, refused up front if it cannot fit) and written at the end (write_mat).
    The run's memory thus grows with its rows, unlike result.csv's."""

    def __init__(self, path: Path | str, result: Result) -> None:
        self.path = Path(path)
        check_format_available("mat")
        check_mat_signals(self.path, result.text_names)         # before the first step
        self.result = result

    @property
    def texts(self) -> list[str]:
        return self.result.texts

    @texts.setter
    def texts(self, texts: list[str]) -> None:
        self.result.texts = texts

    @property
    def rows(self) -> int:
        return self.result.rows

    def write(self, time: np.ndarray, values: np.ndarray) -> None:
        self.result.write(time, values)

    def close(self) -> Path:
        return write_mat(self.result, self.path)

    def abort(self) -> Path | None:
        """The rows so far, if any, in the MAT file (None if no row)."""
        return write_mat(self.result, self.path) if self.result.rows else None

    def discard(self) -> None:
        partial_path(self.path).unlink(missing_ok=True)


def find_result_file(path: Path | str) -> Path:
    """The result file itself, or the result file of a run folder."""
    path = Path(path)
    if path.is_dir():
        for name in RESULT_FILES:
            if (path / name).is_file():
                return path / name
        raise ResultFileError(f"{path}: a folder without {' or '.join(RESULT_FILES)}")
    if not path.is_file():
        raise ResultFileError(f"result file {str(path)!r} not found")
    return path


def read_result(path: Path | str) -> Result:
    """Read a result file (or a run folder's) into a Result: time and one column per signal."""
    path = find_result_file(path)
    return _read_mat(path) if path.suffix == ".mat" else _read_csv(path)


def _read_mat(path: Path) -> Result:
    check_format_available("mat")
    from scipy.io import loadmat

    try:
        data = loadmat(path)
        names = [str(np.asarray(name).ravel()[0]) for name in np.asarray(data["names"]).ravel()]
        time = np.asarray(data["time"], dtype=float).ravel()
        values = np.asarray(data["values"], dtype=float).reshape(len(time), len(names))
    except (KeyError, ValueError, IndexError) as error:
        raise ResultFileError(f"{path}: not an armcosim MAT result (time, values, names): {error}") from None
    return Result(names=names, time=time, values=values, rows=len(time))


def _read_csv(path: Path) -> Result:
    with path.open(newline="") as handle:
        first = handle.readline()
    if first.startswith("time,") and '"' not in first:        # armcosim's own, String columns included
        return read_csv(path)
    with path.open(newline="") as handle:
        reader = csv.reader(handle)
        header = next(reader, None)
        if not header:
            raise ResultFileError(f"{path}: empty file, no header row")
        header = [name.strip() for name in header]
        rows = [row for row in reader if row]
    lowered = [name.lower() for name in header]
    time_index = lowered.index("time") if "time" in lowered else 0
    try:
        table = np.array([[_number(cell) for cell in row] for row in rows], dtype=float).reshape(len(rows), -1)
    except ValueError as error:
        raise ResultFileError(f"{path}: not a numeric CSV with a header row: {error}") from None
    if table.shape[1] != len(header):
        raise ResultFileError(f"{path}: {table.shape[1]} values per row but {len(header)} names in the header")
    time = table[:, time_index].copy()
    if len(time) > 1 and np.any(np.diff(time) < 0):
        raise ResultFileError(f"{path}: its time column {header[time_index]!r} is not increasing")
    keep = [i for i in range(len(header)) if i != time_index]
    return Result(names=[header[i] for i in keep], time=time, values=table[:, keep].copy(), rows=len(time))


_BOOLEANS = {"true": 1.0, "false": 0.0}


def _number(cell: str) -> float:
    text = cell.strip()
    return _BOOLEANS[text.lower()] if text.lower() in _BOOLEANS else float(text)
