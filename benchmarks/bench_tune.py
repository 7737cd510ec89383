"""`armcosim tune` throughput: trials per minute of the native Panda, K draws of 10 s runs per trial.

Plain script (`python benchmarks/bench_tune.py [--trials N] [--samples K] [--workers W] [--robot R]`,
defaults 20 trials of the Panda at K = 20 on 2 workers: 1.5 minutes of CPU time, 5.5 minutes at a load
of 9-14 on the 2-core machine). It builds the native FMUs into a temporary directory, then runs a whole tune through the
API (`armcosim.tune`: cluster start, trials, held-out comparison of 20 draws, files) and prints:
- the trials' own rate: counted trials / the time from the first trial's submission to the last
  result (read from the storage's trial timestamps);
- the whole tune's time, of which the fixed part (preparing, cluster, held-out, files);
- what a 100-trial tune of the same K would take at that rate, with the fixed part added;
- the held-out comparison: the largest joint's RMSE after 2 s, p50 and p90, default and tuned gains.

`--plant mujoco` tunes the Panda on the MuJoCo plant instead (the Python FMUs: the MuJoCo plant has no
native twin) over the draws of scenarios/tune-space-mujoco.toml: rotor inertia and dry friction on
every joint, a payload, the model error (`--space` for another; `--stop` shortens the runs).
"""
from __future__ import annotations

import argparse
import os
import resource
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def _cpu_seconds() -> float:
    """User + system CPU time of this process and its ended children (the cluster's, once it has stopped)."""
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="panda")
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--samples", type=int, default=20)
    parser.add_argument("--held-out", type=int, default=20)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--target-trials", type=int, default=100)
    parser.add_argument("--plant", choices=("newton-euler", "mujoco"), default="newton-euler")
    parser.add_argument("--space", default=None, help="default: tune-space (tune-space-mujoco with --plant mujoco)")
    parser.add_argument("--stop", type=float, default=None, help="stop time of every run (default: the scenario's)")
    args = parser.parse_args()
    mujoco = args.plant == "mujoco"
    native = not mujoco                  # the MuJoCo plant runs as its Python FMU
    space = args.space or ("tune-space-mujoco" if mujoco else None)
    common = dict(native=native, plant=args.plant if mujoco else None, space=space, stop=args.stop,
                  show_progress=False)
    length = f"{args.stop:g} s" if args.stop else "the scenario's length"

    import optuna

    import armcosim
    from armcosim.tuning.study import STUDY_NAME

    with tempfile.TemporaryDirectory() as scratch:
        fmu_dir, out = Path(scratch) / "fmus", Path(scratch) / "tune"
        started = time.perf_counter()
        armcosim.tune(args.robot, trials=1, samples=1, held_out=1, workers=1, fmu_dir=fmu_dir,
                      out=Path(scratch) / "warm", **common)     # builds the FMUs
        print(f"build and a 1-trial warm-up: {time.perf_counter() - started:.1f} s")
        started = time.perf_counter()
        cpu_before = _cpu_seconds()
        result = armcosim.tune(args.robot, trials=args.trials, samples=args.samples, held_out=args.held_out,
                               workers=args.workers, fmu_dir=fmu_dir, out=out, **common)
        whole = time.perf_counter() - started
        cpu = _cpu_seconds() - cpu_before
        study = optuna.load_study(study_name=STUDY_NAME, storage=result.storage)
        trials = [t for t in study.trials if t.datetime_complete is not None]
        first = min(t.datetime_start for t in trials)
        last = max(t.datetime_complete for t in trials)
        span = (last - first).total_seconds()
    rate = len(trials) / span * 60
    fixed = whole - span
    kind = "MuJoCo plant, Python FMUs" if mujoco else "native"
    print(f"{args.robot}, {kind}, space {space or 'tune-space'}, K = {args.samples} draws of {length} per trial, "
          f"{args.workers} workers:")
    print(f"  trials: {len(trials)} in {span:.1f} s = {rate:.1f} trials per minute "
          f"({len(trials) * args.samples / span:.2f} runs per second)")
    print(f"  whole tune: {whole:.1f} s, of which {fixed:.1f} s outside the trials (cluster, held-out {args.held_out} "
          "draws x 2 gain sets, files)")
    estimate = args.target_trials / rate * 60 + fixed
    print(f"  a {args.target_trials} x {args.samples} tune at this rate: {estimate / 60:.1f} min")
    runs = len(trials) * args.samples + 2 * args.held_out
    print(f"  CPU time of the whole tune (this process and the workers): {cpu:.1f} s, {cpu / runs * 1000:.0f} ms per "
          f"run; on {args.workers} cores of its own a {args.target_trials} x {args.samples} tune would take "
          f"about {(args.target_trials * args.samples + 2 * args.held_out) * cpu / runs / args.workers / 60:.1f} min "
          f"(load average now {os.getloadavg()[0]:.1f})")
    print(f"  best objective {result.best_value:.4g} (default gains' trial 0: {study.trials[0].value:.4g})")
    for label, held in (("default", result.default), ("tuned", result.tuned)):
        p50, p90 = held.percentiles(held.worst_rmse)[:2]
        print(f"  held-out {label}: largest joint's RMSE after 2 s p50 {p50:.3g}, p90 {p90:.3g} rad over "
              f"{held.draws} draws; P(> bound) {held.probability:.3f} [{held.low:.3f}, {held.high:.3f}]")
    default_p90, tuned_p90 = (held.percentiles(held.worst_rmse)[1] for held in (result.default, result.tuned))
    print(f"  held-out p90 default / tuned: {default_p90 / tuned_p90:.2f}")


if __name__ == "__main__":
    main()
