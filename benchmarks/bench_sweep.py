"""Sweep throughput on Dask: runs per minute with 1 and 2 worker processes, and the speed-up (issue 7).

Plain script (`python benchmarks/bench_sweep.py [--runs N] [--repeats R]`, about 3 minutes on
the 2-core reference machine). It builds the FMUs into a temporary directory and takes N runs spread over
scenarios/robustness.toml (every k-th run, so all controllers, model errors and disturbances are
in), then times:
- the same runs one after another in this process (Master, no Dask): the reference;
- the runs on a LocalCluster of 1 and of 2 single-threaded worker processes, from the submission of
  the first run to the last outcome (the cluster's start-up is printed apart: a sweep pays it once).
Each is timed R times (default 3) and the fastest kept: the one least disturbed by other load.
It checks that every run gives the same metrics in all three ways, bit for bit.
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from armcosim.build.pythonfmu_build import ensure_built  # noqa: E402
from armcosim.master.scenario import load_scenario  # noqa: E402
from armcosim.sweeps.runner import FmuFiles, check_keys, dask_client, execute, run_one  # noqa: E402
from armcosim.sweeps.spec import load_sweep  # noqa: E402


def _fingerprint(outcome) -> str:
    """The metrics to the last bit (repr of a float reads back exactly) and the error, if any."""
    return repr(outcome.metrics) + outcome.error


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=24, help="runs per measurement (default: 24)")
    parser.add_argument("--repeats", type=int, default=3, help="take the fastest of this many (default: 3)")
    parser.add_argument("--sweep", type=Path, default=ROOT / "scenarios" / "robustness.toml")
    args = parser.parse_args()

    fmu_dir = Path(tempfile.mkdtemp(prefix="bench_sweep_"))
    ensure_built(fmu_dir)
    spec = load_sweep(args.sweep)
    base = load_scenario(spec.scenario, fmu_dir=fmu_dir).with_overrides(spec.fixed_overrides())
    check_keys(spec, base)
    every = spec.runs()
    runs = every[:: max(1, len(every) // args.runs)][: args.runs]
    print(f"{len(runs)} runs of {args.sweep.name} ({base.stop_time - base.start_time:g} s simulated at "
          f"h = {base.step_size:g} s each), every {max(1, len(every) // args.runs)}th of its {len(every)}")

    fmus = FmuFiles.of(base)
    identical = True
    timings: dict[str, tuple[float | None, float]] = {}
    outcomes = {}

    def keep_fastest(how: str, start: float | None, wall: float) -> None:
        if how not in timings or wall < timings[how][1]:
            timings[how] = (start, wall)

    for _ in range(args.repeats):
        started = time.perf_counter()
        outcomes[0] = [run_one(base, fmus, run, spec.band, keep_result=False) for run in runs]
        keep_fastest("in-process, sequential", None, time.perf_counter() - started)
        for workers in (1, 2):
            started = time.perf_counter()
            with dask_client(workers) as client:
                ready = time.perf_counter()
                outcomes[workers] = execute(client, base, runs, spec.band, show_progress=False)
                keep_fastest(f"Dask, {workers} worker{'s' * (workers > 1)}", ready - started,
                             time.perf_counter() - ready)
            identical &= [_fingerprint(o) for o in outcomes[workers]] == [_fingerprint(o) for o in outcomes[0]]

    failed = sum(not outcome.ok for outcome in outcomes[0])

    print(f"{'how':<24} {'cluster start (s)':>17} {'sweep (s)':>10} {'runs/min':>9}")
    for how, (start, wall) in timings.items():
        print(f"{how:<24} {'-' if start is None else f'{start:.1f}':>17} {wall:>10.1f} {len(runs) / wall * 60:>9.1f}")
    one, two = timings["Dask, 1 worker"][1], timings["Dask, 2 workers"][1]
    print(f"speed-up 2 workers / 1 worker: {one / two:.2f}x; 1 worker / in-process: "
          f"{timings['in-process, sequential'][1] / one:.2f}x")
    print(f"metrics bit-identical in all three: {identical}; failed runs: {failed}")
    return 0 if identical else 1


if __name__ == "__main__":
    sys.exit(main())
