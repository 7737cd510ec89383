"""What a tune's and a MuJoCo Monte Carlo sweep's run costs beyond its step loop, in CPU time.

Plain script: `python benchmarks/bench_run_overhead.py [--only tune mujoco] [--trials N] [--samples K]
[--runs N] [--workers W]`. It builds the native FMUs into a temporary directory (or uses --fmu-dir),
then per part prints the CPU time per run of the workers (their whole processes, Dask's threads
included), of the submitting process (which hosts the local cluster's scheduler) and of the whole
process tree, against the same run's step loop alone in a kept Master in one of those workers (the
floor), as ratios; and the part's fixed costs (wall and CPU). CPU time, not wall time: the machine
may be shared (the load average is printed at each part's start and end).

  tune    the native Panda's tune of --trials trials of K = --samples draws of 10 s, as `armcosim tune
          panda --native` runs them (tuning.runner.run_trials on a local cluster of --workers), then
          the held-out comparison of --held-out draws for the default and the best gains and the
          files (trials.csv, tuned.toml, figures, report.md, index.html); the fixed parts timed apart.
  mujoco  `armcosim sweep montecarlo --robot panda --plant mujoco --native` of --runs runs (4
          controllers x runs/4 samples of 10 s; sweeps.runner.execute as the command runs them).
"""
from __future__ import annotations

import argparse
import os
import resource
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
PARTS = ("tune", "mujoco")


def load() -> str:
    return " ".join(f"{value:.1f}" for value in os.getloadavg())


def tree_cpu() -> float:
    """User + system CPU time of this process, its ended children and every live descendant (the
    cluster's processes)."""
    import psutil

    me = psutil.Process()
    ended = resource.getrusage(resource.RUSAGE_CHILDREN)
    total = own_cpu() + ended.ru_utime + ended.ru_stime
    for process in me.children(recursive=True):
        try:
            times = process.cpu_times()
        except psutil.NoSuchProcess:
            continue
        total += times.user + times.system
    return total


def own_cpu() -> float:
    times = os.times()
    return times.user + times.system


def _process_cpu() -> float:            # run in each worker
    times = os.times()
    return times.user + times.system


def workers_cpu(client) -> float:
    return sum(client.run(_process_cpu).values())


def _loop_alone(base, fmus, values: dict, runs: int) -> float:
    """In a worker: the CPU time per run of `base` with `values`, a kept Master run again (its step
    loop, the recording into memory, the FMUs reset between runs): the floor of a run."""
    from armcosim.application.kept_master import loaded_master

    scenario = base.with_values([_override(key, value) for key, value in values.items()])
    master = loaded_master(fmus.localise(scenario) if fmus is not None else scenario)
    master.run()
    times = []
    for _ in range(runs):
        cpu = time.thread_time()
        master.run()
        times.append(time.thread_time() - cpu)
    return statistics.median(times)


def _override(key, value):
    from armcosim.application.overrides import override

    return override(key, value)


def loop_alone(client, base, values: dict, runs: int = 5) -> float:
    from armcosim.sweeps.runner import FmuFiles

    return client.submit(_loop_alone, base, FmuFiles.of(base), values, runs, pure=False).result()


def floor_around(client, base, values: dict, measured):
    """measured() with the step loop alone timed just before and just after it (on a shared machine the
    CPU time of the same run moves with the load): (measured()'s value, the mean of the two floors)."""
    before = loop_alone(client, base, values)
    value = measured()
    return value, (before + loop_alone(client, base, values)) / 2


class Phase:
    """Wall and CPU time (this process, the workers, the whole tree) of a stretch of the benchmark."""

    def __init__(self, client=None) -> None:
        self.client = client
        self.wall, self.own, self.tree = time.perf_counter(), own_cpu(), tree_cpu()
        self.workers = workers_cpu(client) if client is not None else 0.0

    def end(self) -> Phase:
        self.wall, self.own, self.tree = (time.perf_counter() - self.wall, own_cpu() - self.own,
                                          tree_cpu() - self.tree)
        if self.client is not None:
            self.workers = workers_cpu(self.client) - self.workers
        return self

    def row(self, label: str) -> str:
        return f"  {label:<44} {self.wall:7.2f} s wall, CPU {self.tree:6.2f} s (this process {self.own:5.2f} s)"


def per_run(label: str, phase: Phase, runs: int, floor: float) -> None:
    print(f"  {label}: {runs} runs; CPU per run: workers {phase.workers / runs * 1e3:.1f} ms "
          f"({phase.workers / runs / floor:.2f} x the loop), submitting process {phase.own / runs * 1e3:.1f} ms, "
          f"whole tree {phase.tree / runs * 1e3:.1f} ms ({phase.tree / runs / floor:.2f} x the loop); "
          f"the step loop alone {floor * 1e3:.1f} ms")


def tune(fmu_dir: Path, work: Path, trials: int, samples: int, held_out: int, workers: int) -> None:
    from armcosim.application.output_folder import OutputFolder
    from armcosim.locations import resolve_scenario
    from armcosim.sweeps.runner import dask_client
    from armcosim.tuning import report
    from armcosim.tuning.draws import HELD_OUT_FIRST
    from armcosim.tuning.problem import build_problem
    from armcosim.tuning.runner import evaluate_on, run_trials
    from armcosim.tuning.session import _write_trials, robot_options
    from armcosim.tuning.space import load_space
    from armcosim.tuning.study import default_storage, open_study

    print(f"tune: the native Panda, {trials} trials x K = {samples} draws of 10 s, {workers} workers, held-out "
          f"{held_out} x 2 (load {load()})")
    prepare = Phase()
    checked = robot_options("panda", True, None, None, fmu_dir, False).check()
    problem = build_problem("panda", checked.scenario, load_space(resolve_scenario("tune-space", "tune space file")),
                            samples)
    out = work / "tune"
    out.mkdir()
    opened = open_study(problem, default_storage(out), "cmaes", 0)
    study = getattr(opened, "study", opened)      # the study in memory, written through to the storage
    print(prepare.end().row("check the problem, open the study"))
    start = Phase()
    with OutputFolder(out, 1 << 22, report.FILES) as folder, dask_client(workers) as client:
        print(start.end().row(f"cluster start ({workers} workers)"))
        try:                                        # the scenario and FMUs scattered once for the whole tune
            from armcosim.tuning.runner import shared_inputs

            shared = (shared_inputs(client, problem),)
        except ImportError:                         # before: each of run_trials and evaluate_on scattered them
            shared = ()

        def the_trials() -> Phase:
            phase = Phase(client)
            run_trials(client, problem, opened, trials, False, *shared)
            return phase.end()

        trials_phase, floor = floor_around(client, problem.run_scenario, {**problem.overrides(problem.defaults),
                                                                           **problem.draws.sample(0)}, the_trials)
        print(trials_phase.row(f"{trials} trials"))
        per_run("the trials", trials_phase, trials * samples, floor)
        print(f"  the submitting process per trial (optuna's ask and tell, the storage, Dask's client and "
              f"scheduler): {trials_phase.own / trials * 1e3:.0f} ms of CPU")
        held = Phase(client)
        draws = problem.draws.held_out(held_out)
        best = dict(study.best_trial.params)
        default = report.held_out(evaluate_on(client, problem, problem.defaults, draws, HELD_OUT_FIRST, *shared),
                                  held_out, problem)
        tuned = report.held_out(evaluate_on(client, problem, best, draws, HELD_OUT_FIRST, *shared), held_out, problem)
        print(held.end().row(f"held-out comparison (2 x {held_out} draws)"))
        per_run("the held-out comparison", held, 2 * held_out, floor)
        stop = Phase()
    print(stop.end().row("cluster stop"))
    files = Phase()
    with OutputFolder(out, 1 << 22, report.FILES) as folder:
        _write_trials(folder, study, problem, True)
        for figure in report.FIGURES:
            folder.claim(figure)
        report.write_figures(out, study, problem)
        folder.claim("report.md").write_text(report.report_text(problem, study, default, tuned, best, 0.0, True))
        report.write_page(folder, problem, study, default, tuned, best, 0.0, True, "armcosim tune panda --native")
    print(files.end().row("files (trials.csv, tuned.toml, figures, report)"))
    values = [t.value for t in study.trials]
    print(f"  trials' values: {', '.join(f'{v:.6g}' for v in values)} (load {load()})")


def sweep_of_command(arguments: list[str]):
    """(spec, base) of an `armcosim sweep` command as the CLI makes them (its run_sweep caught)."""
    import armcosim.sweeps.runner as runner
    from armcosim.cli.main import main as cli

    caught = []

    def catch(spec, base, *_, **__):
        caught.append((spec, base))
        return []

    real, runner.run_sweep = runner.run_sweep, catch
    try:
        cli(["sweep", *arguments, "--no-progress"])
    finally:
        runner.run_sweep = real
    return caught[0]


def mujoco(fmu_dir: Path, work: Path, runs: int, workers: int) -> None:
    from armcosim.sweeps.joints import recording_metric_signals
    from armcosim.sweeps.runner import check_keys, dask_client, execute

    print(f"mujoco: montecarlo --robot panda --plant mujoco --native, {runs} runs of 10 s, {workers} workers "
          f"(load {load()})")
    spec, base = sweep_of_command(["montecarlo", "--robot", "panda", "--plant", "mujoco", "--native", "--samples",
                                   str(max(1, runs // 4)), "--fmu-dir", str(fmu_dir), "--no-build",
                                   "--out", str(work / "sweep")])
    master = check_keys(spec, base)
    runs_base = recording_metric_signals(base, master.record_names)     # as run_sweep records without results
    sweep_runs = spec.runs()
    with dask_client(workers) as client:
        first = Phase(client)                        # each worker's first run: its FMUs loaded, the base checked
        outcomes = execute(client, runs_base, sweep_runs[:workers], spec.band, False, False)
        first.end()

        def the_others() -> Phase:
            phase = Phase(client)
            outcomes.extend(execute(client, runs_base, sweep_runs[workers:], spec.band, False, False))
            return phase.end()

        phase, floor = floor_around(client, runs_base, sweep_runs[0].values, the_others)
    print(first.row(f"the first {workers} runs (one per worker)"))
    per_run("the first runs", first, workers, floor)
    print(phase.row(f"the other {len(sweep_runs) - workers} runs"))
    per_run("the other runs", phase, len(sweep_runs) - workers, floor)
    failed = sum(not outcome.ok for outcome in outcomes)
    print(f"  {failed} failed (load {load()})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="+", choices=PARTS, default=list(PARTS))
    parser.add_argument("--trials", type=int, default=8)
    parser.add_argument("--samples", type=int, default=20)
    parser.add_argument("--held-out", type=int, default=20)
    parser.add_argument("--runs", type=int, default=40, help="runs of the MuJoCo sweep")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--fmu-dir", type=Path, default=None, help="built FMUs (default: built into a temp dir)")
    args = parser.parse_args()
    print(f"machine: {os.cpu_count()} CPUs, Python {sys.version.split()[0]}; load average {load()}")
    with tempfile.TemporaryDirectory() as scratch:
        fmu_dir = args.fmu_dir or Path(scratch) / "fmus"
        from armcosim.application.run_options import RunOptions

        RunOptions(robot=Path("panda"), native=True, fmu_dir=fmu_dir).check()          # builds what is missing
        if "mujoco" in args.only:
            RunOptions(robot=Path("panda"), plant="mujoco", native=True, fmu_dir=fmu_dir).check()
        for part in args.only:
            work = Path(scratch) / part
            work.mkdir()
            if part == "tune":
                tune(fmu_dir, work, args.trials, args.samples, args.held_out, args.workers)
            else:
                mujoco(fmu_dir, work, args.runs, args.workers)


if __name__ == "__main__":
    main()
