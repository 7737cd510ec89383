"""A sweep's tables as Parquet (pyarrow, in the sweep extra), for pandas, Polars, DuckDB or MATLAB's
parquetread:

- results.parquet (`sweep --save-results`): every run's recorded rows in one table, the columns
  `run` (its index in runs.csv), `time` and one per recorded signal (a String signal as text), one
  row group per run, in the order the runs finish; a failed run's rows up to its failure.
  `pandas.read_parquet(path, filters=[("run", "==", 3)])` reads one run. Written under a hidden name
  and renamed when the sweep ends, so a results.parquet is always whole.
- runs.parquet: runs.csv's table with its types (numbers as doubles, outcome and error as text).
"""
from __future__ import annotations

import importlib.util
import os
from pathlib import Path

import numpy as np

from armcosim.master.result import Result, partial_path
from armcosim.sweeps.spec import SweepError

RESULTS_FILE = "results.parquet"
RUNS_FILE = "runs.parquet"


def check_parquet_available() -> None:
    """Refuse a sweep that must write Parquet without pyarrow, before any run. Found, not imported: the
    import (about 0.06 s of CPU) would come before the sweep's first row, and the sweep imports pyarrow
    beside its runs (sweeps.tail)."""
    if importlib.util.find_spec("pyarrow") is None:
        raise SweepError("armcosim sweep writes Parquet with pyarrow, which is not installed: "
                         "pip install 'armcosim[sweep]'")


def _table(run: int, result: Result):
    import pyarrow as pa

    columns = {"run": pa.array(np.full(result.rows, run, dtype=np.int64)), "time": pa.array(result.times)}
    for index, name in enumerate(result.names):
        values = result.values[: result.rows, index]
        columns[name] = pa.array([result.texts[int(code)] for code in values] if name in result.text_names
                                 else values)
    return pa.table(columns)


class ResultStore:
    """results.parquet, one row group per run added; close() renames it into place."""

    def __init__(self, path: Path | str) -> None:
        self.path = Path(path)
        self._hidden = partial_path(self.path)
        self._writer = None

    def add(self, run: int, result: Result) -> None:
        import pyarrow.parquet as pq

        table = _table(run, result)
        if self._writer is None:
            self._writer = pq.ParquetWriter(self._hidden, table.schema, compression="zstd")
        self._writer.write_table(table)

    def close(self) -> Path | None:
        """The store in place (None when no run was added)."""
        if self._writer is None:
            return None
        self._writer.close()
        self._writer = None
        os.replace(self._hidden, self.path)
        return self.path


def write_runs_parquet(runs_csv: Path, path: Path) -> Path:
    """runs.csv as Parquet, its columns typed (a metric never taken: null), written whole."""
    import pyarrow.csv as pcsv
    import pyarrow.parquet as pq

    table = pcsv.read_csv(runs_csv, convert_options=pcsv.ConvertOptions(
        strings_can_be_null=False, column_types={"outcome": "string", "error": "string"}))
    hidden = partial_path(path)
    try:
        pq.write_table(table, hidden)
        os.replace(hidden, path)
    except BaseException:
        hidden.unlink(missing_ok=True)
        raise
    return path
