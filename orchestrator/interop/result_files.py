"""Result files: armcosim's CSV and MAT files, and any CSV with a time column (fmpy's, for one).

- CSV (the default): `time` first, then one column per INSTANCE.VARIABLE, every digit
  (armcosim.master.result.Result.write_csv).
- MAT (`--format mat`, needs scipy): the Modelica tools' result layout ("dsres", version 1.1,
  binTrans) as a MATLAB 4 file, the one OMEdit, Dymola, DyMat and BuildingsPy open: `Aclass`
  (Atrajectory, 1.1, binTrans), `name` and `description` (char matrices, one column per variable),
  `dataInfo` (4 x variables: data block, signed column, interpolation, extrapolation), `data_1`
  (the time interval and each parameter the FMUs reported, at its start and end) and `data_2`
  (time and every recorded signal, one column per output point). MATLAB, Octave and
  scipy.io.loadmat read it too. Unlike result.csv, which streams to disk as the run goes, a MAT
  file is written from memory at the end of the run (MatWriter).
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


def _char_matrix(texts: list[str]) -> np.ndarray:
    """Texts as a MATLAB char matrix in the binTrans layout: one column per text, padded with blanks."""
    width = max(1, *(len(text) for text in texts))
    return np.array([list(text.ljust(width)) for text in texts], dtype="U1").T


def modelica_result(result: Result, parameters: dict[str, float] | None = None) -> dict[str, np.ndarray]:
    """The variables of a Modelica result file (dsres 1.1, binTrans) of the recorded rows; parameters
    (INSTANCE.NAME -> number) go into data_1, constant over the run."""
    parameters = {name: float(value) for name, value in (parameters or {}).items() if name not in result.names}
    times = result.times
    start, stop = (float(times[0]), float(times[-1])) if len(times) else (0.0, 0.0)
    names = ["time", *parameters, *result.names]
    descriptions = ["Time in [s]", *("parameter" for _ in parameters), *("" for _ in result.names)]
    # dataInfo: block (0: the abscissa, 1: data_1, 2: data_2), column in it (1-based, time is column
    # 1), interpolation 0 (linear), extrapolation -1 (undefined outside the interval)
    info = [[0, 1, 0, -1]] + [[1, 2 + i, 0, -1] for i in range(len(parameters))] + \
           [[2, 2 + i, 0, -1] for i in range(len(result.names))]
    data_1 = np.array([[start, stop], *([value, value] for value in parameters.values())], dtype=float)
    data_2 = np.vstack([times.reshape(1, -1), result.values[: result.rows].T.astype(float)])
    return {"Aclass": _char_matrix(["Atrajectory", "1.1", "", "binTrans"]).T,
            "name": _char_matrix(names), "description": _char_matrix(descriptions),
            "dataInfo": np.array(info, dtype=np.int32).T, "data_1": data_1, "data_2": data_2}


def write_mat(result: Result, path: Path | str, parameters: dict[str, float] | None = None) -> Path:
    """The MAT file of the recorded rows (modelica_result, MATLAB 4 as the Modelica tools write it),
    written under a hidden name, then renamed."""
    check_format_available("mat")
    path = Path(path)
    check_mat_signals(path, result.text_names)
    from scipy.io import savemat

    path.parent.mkdir(parents=True, exist_ok=True)
    hidden = partial_path(path)
    try:
        with hidden.open("wb") as handle:
            # C order: scipy's MATLAB 4 writer garbles the elements of a transposed view
            savemat(handle, {name: np.ascontiguousarray(value) for name, value in
                             modelica_result(result, parameters).items()}, format="4")
        os.replace(hidden, path)
    except BaseException:
        hidden.unlink(missing_ok=True)
        raise
    return path


def numeric_parameters(parameters_used: dict[str, dict[str, object]]) -> dict[str, float]:
    """Master.parameters_used() as INSTANCE.NAME -> number (String parameters left out)."""
    return {f"{instance}.{name}": float(value) for instance, values in parameters_used.items()
            for name, value in values.items() if isinstance(value, (int, float))}


class MatWriter:
    """ResultWriter's interface for --format mat: a MAT file cannot be appended to, so the rows are
    kept in memory (a Result, refused up front if it cannot fit) and written at the end (write_mat).
    The run's memory thus grows with its rows, unlike result.csv's."""

    def __init__(self, path: Path | str, result: Result, parameters=None) -> None:
        """parameters: a callable giving INSTANCE.NAME -> number at the end (the values reported after
        initialisation), written into data_1."""
        self.path = Path(path)
        self.parameters = parameters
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
        return write_mat(self.result, self.path, self.parameters() if self.parameters else None)

    def abort(self) -> Path | None:
        """The rows so far, if any, in the MAT file (None if no row)."""
        return self.close() if self.result.rows else None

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
    """A Modelica result file (binTrans or binNormal): the data_2 signals, not the parameters."""
    check_format_available("mat")
    from scipy.io import loadmat

    try:
        data = loadmat(path, chars_as_strings=False)
        kind = ["".join(row).rstrip() for row in np.asarray(data["Aclass"])]
        transposed = kind[3] == "binTrans" if len(kind) > 3 else False
        text = (lambda m: np.asarray(m).T) if transposed else (lambda m: np.asarray(m))
        names = ["".join(row).rstrip() for row in text(data["name"])]
        info = np.asarray(data["dataInfo"]) if transposed else np.asarray(data["dataInfo"]).T
        trajectories = np.asarray(data["data_2"], dtype=float)
        trajectories = trajectories.T if transposed else trajectories
        time = trajectories[:, 0].copy()
        columns = [(name, int(info[0, i]), int(info[1, i])) for i, name in enumerate(names)]
        signals = [(name, column) for name, block, column in columns if block == 2]
        values = np.column_stack([np.sign(column) * trajectories[:, abs(column) - 1] for _, column in signals]) \
            if signals else np.empty((len(time), 0))
    except (KeyError, ValueError, IndexError) as error:
        raise ResultFileError(f"{path}: not a Modelica MAT result (Aclass, name, dataInfo, data_2): {error}") from None
    return Result(names=[name for name, _ in signals], time=time, values=values, rows=len(time))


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
