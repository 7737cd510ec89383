"""Sweep throughput on Dask: runs per minute with 1 and 2 worker processes, and the speed-up.

Plain script (`python benchmarks/bench_sweep.py [--runs N] [--repeats R]`, about 4 minutes on
the 2-core reference machine). It builds the FMUs into a temporary directory and takes N runs spread over
scenarios/robustness.toml (every k-th run, so all controllers, model errors and disturbances are
in), then times:
- the same runs one after another in this process (one Master per run, no Dask): the reference;
- the runs on a LocalCluster of 1 and of 2 single-threaded worker processes, from the submission of
  the first run to the last outcome (the cluster's start-up is printed apart: a sweep pays it once);
- a whole `armcosim sweep` command (a fresh process: cluster start, runs, runs.csv, figures) of a
  24-run sweep file (4 controllers x 3 model errors x 2 samples of 5 s) with --workers 1 and 2,
  interleaved: the speed-up that a user waiting for the command sees.
Each is timed R times (default 3) and the fastest kept: the one least disturbed by other load.
It checks that every run gives the same metrics in all three ways, bit for bit.
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from armcosim.builder.pythonfmu_build import ensure_built  # noqa: E402
from armcosim.application.scenario_files import load_scenario  # noqa: E402
from armcosim.sweeps.runner import FmuFiles, check_keys, dask_client, execute, run_one  # noqa: E402
from armcosim.sweeps.spec import load_sweep  # noqa: E402


def _fingerprint(outcome) -> str:
    """The metrics to the last bit (repr of a float reads back exactly) and the error, if any."""
    return repr(outcome.metrics) + outcome.error


WHOLE_SWEEP = """
[sweep]
scenario = {scenario!r}
samples = 2
seed = 2024

[set]
"simulation.stop_time" = 5.0

[grid]
"controller.variant" = [1, 2, 3, 4]
"plant.model_error" = [0.0, 0.1, 0.2]

[random]
"plant.q0[1]" = "uniform(-0.5, 0.5)"
"plant.q0[2]" = "uniform(-0.5, 0.5)"
"""


def whole_sweep(sweep: Path, fmu_dir: Path, workers: int) -> float:
    """Wall time of `armcosim sweep SWEEP --workers N` in a fresh process."""
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "armcosim.cli.main", "sweep", str(sweep), "--fmu-dir", str(fmu_dir),
                    "--no-build", "--no-progress", "--workers", str(workers), "--out", str(sweep.parent / "out")],
                   check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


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

    sweep_file = fmu_dir / "whole" / "sweep24.toml"
    sweep_file.parent.mkdir()
    sweep_file.write_text(WHOLE_SWEEP.format(scenario=str(ROOT / "scenarios" / "paper.toml")))
    whole = {1: [], 2: []}
    for _ in range(args.repeats):
        for workers in (1, 2):
            whole[workers].append(whole_sweep(sweep_file, fmu_dir, workers))

    print(f"{'how':<24} {'cluster start (s)':>17} {'sweep (s)':>10} {'runs/min':>9}")
    for how, (start, wall) in timings.items():
        print(f"{how:<24} {'-' if start is None else f'{start:.1f}':>17} {wall:>10.1f} {len(runs) / wall * 60:>9.1f}")
    one, two = timings["Dask, 1 worker"][1], timings["Dask, 2 workers"][1]
    print(f"speed-up 2 workers / 1 worker: {one / two:.2f}x; 1 worker / in-process: "
          f"{timings['in-process, sequential'][1] / one:.2f}x")
    print(f"metrics bit-identical in all three: {identical}; failed runs: {failed}")
    print(f"whole `armcosim sweep` of 24 runs of 5 s (fastest of {args.repeats}): 1 worker {min(whole[1]):.1f} s, "
          f"2 workers {min(whole[2]):.1f} s; speed-up {min(whole[1]) / min(whole[2]):.2f}x (target >= 1.8); "
          f"median of the pairs {sorted(a / b for a, b in zip(whole[1], whole[2]))[len(whole[1]) // 2]:.2f}x")
    return 0 if identical else 1


if __name__ == "__main__":
    sys.exit(main())
