"""result.csv's rows formatted in C (master/csv_rows.c, through ResultWriter) are byte for byte those of
Python's "%.17g", on the values that could differ: random bit patterns (every magnitude, subnormals,
NaNs of any sign), decimal ties at the 18th digit, powers of ten and their neighbours, and a run's rows."""
from __future__ import annotations

import numpy as np
import pytest
from armcosim.master.c_step_loop import csv_rows_function
from armcosim.master.result import ResultWriter


def _values() -> np.ndarray:
    rng = np.random.default_rng(7)
    bits = rng.integers(0, 2**64, size=300_000, dtype=np.uint64).view(np.float64)
    spread = 10.0 ** rng.uniform(-17, 23, 300_000) * rng.choice([-1.0, 1.0], 300_000)
    m = rng.integers(2**51, 2**53, size=50_000).astype(np.float64)
    ties = np.concatenate([m / 4, m / 2, m / 8, m * 2, m * 64])       # 18 significant digits ending in 5 among them
    decades = 10.0 ** np.arange(-20, 25)
    edges = np.concatenate([decades, np.nextafter(decades, 0), np.nextafter(decades, np.inf),
                            [0.0, -0.0, np.inf, -np.inf, np.nan, -np.nan, 5e-324, 2.0**53, 2.0**63, 2.0**70,
                             0.1, 1 / 3, 1234.5, 0.0001, 0.00001, 99999999999999999.0], np.arange(-500.0, 500.0)])
    values = np.concatenate([bits, spread, ties, edges])
    return values[:len(values) // 8 * 8].reshape(-1, 8)


def test_c_rows_equal_pythons_format_byte_for_byte(tmp_path):
    assert csv_rows_function() is not None, "the C library (a C compiler) is needed here"
    table = _values()
    names = [f"v{i}" for i in range(table.shape[1] - 1)]
    files = []
    for fast in (True, False):
        writer = ResultWriter(tmp_path / f"{fast}.csv", names, fast_rows=fast)
        assert (writer._c_rows is not None) == fast
        for start in range(0, len(table), 1024):              # blocks as the master hands them
            writer.write(table[start:start + 1024, 0], table[start:start + 1024, 1:])
        files.append(writer.close().read_bytes())
    assert files[0] == files[1]
    # and the Python side is the documented format itself
    assert files[1].splitlines()[1].decode() == ",".join("%.17g" % value for value in table[0])  # noqa: UP031 - the format under test


@pytest.mark.parametrize("value, text", [(0.1, "0.10000000000000001"), (-0.0, "-0"), (1e16, "10000000000000000"),
                                         (1e17, "1e+17"), (1.5e-5, "1.5e-05"), (7.7e-5, "7.7000000000000001e-05"), (float("nan"), "nan"),
                                         (1000000000000000.25, "1000000000000000.2")])   # a tie, to even
def test_c_rows_of_known_values(tmp_path, value, text):
    writer = ResultWriter(tmp_path / "r.csv", ["x"])
    writer.write(np.array([0.0]), np.array([[value]]))
    assert writer.close().read_text().splitlines()[1] == f"0,{text}"
