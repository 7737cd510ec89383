"""Peak memory of `armcosim run` against run length: results stream to disk, so it must not grow.

Plain script (`python benchmarks/bench_memory.py [--stops 10 300 3600]`; the 3600 s run takes about
5 minutes on the 2-core reference machine). It builds the FMUs into a temporary directory, then runs
the paper scenario with each stop time in a fresh process (`armcosim run --stop T`, figures and table
included, as a user runs it) and reads that process's peak resident set size from the kernel
(os.wait4's ru_maxrss). Printed per stop time: steps, peak RSS, the ratio to the first stop time,
wall time per step and its ratio (the streaming must keep the cost per step flat too), and the size
of result.csv. Targets: peak RSS of 300 s within 1.3 times that of 10 s; 3600 s runs.
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from armcosim.builder.pythonfmu_build import ensure_built  # noqa: E402


def measure(stop: float, fmu_dir: Path, out: Path) -> tuple[float, float, int]:
    """(peak RSS in MiB, wall seconds, bytes of result.csv) of one `armcosim run --stop stop`."""
    command = [sys.executable, "-m", "armcosim.cli.main", "run", str(ROOT / "scenarios" / "paper.toml"),
               "--stop", repr(stop), "--fmu-dir", str(fmu_dir), "--no-build", "--no-progress", "--out", str(out)]
    start = time.perf_counter()
    process = subprocess.Popen(command, cwd=ROOT, stdout=subprocess.DEVNULL)
    _, status, usage = os.wait4(process.pid, 0)
    wall = time.perf_counter() - start
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"armcosim run --stop {stop} failed with {os.waitstatus_to_exitcode(status)}")
    return usage.ru_maxrss / 1024, wall, (out / "result.csv").stat().st_size


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stops", type=float, nargs="+", default=[10.0, 300.0, 3600.0])
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="armcosim-bench-memory-") as scratch:
        fmu_dir = Path(scratch) / "fmus"
        ensure_built(fmu_dir)
        rows = []
        for stop in args.stops:
            rss, wall, size = measure(stop, fmu_dir, Path(scratch) / f"run{stop:g}")
            rows.append((stop, round(stop / 1e-3), rss, wall, size))
            print(f"  --stop {stop:g}: {rss:.1f} MiB, {wall:.1f} s", file=sys.stderr)
    base_rss, base_per_step = rows[0][2], rows[0][3] / rows[0][1]
    print(f"{'stop (s)':>9} {'steps':>9} {'peak RSS (MiB)':>15} {'RSS ratio':>10} {'us/step':>8} "
          f"{'ratio':>6} {'result.csv (MB)':>16}")
    for stop, steps, rss, wall, size in rows:
        per_step = wall / steps
        print(f"{stop:>9g} {steps:>9d} {rss:>15.1f} {rss / base_rss:>10.3f} {per_step * 1e6:>8.1f} "
              f"{per_step / base_per_step:>6.3f} {size / 1e6:>16.1f}")
    print("us/step is the whole command's wall time over its steps: start-up, figures and table weigh more "
          "in short runs.")


if __name__ == "__main__":
    main()
