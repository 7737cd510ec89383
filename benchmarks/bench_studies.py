"""Studies at native speed: a plain script, `python benchmarks/bench_studies.py [--only PART ...]`.

Parts (all by default; each prints its rows as it ends):
  robustness  the whole `armcosim sweep robustness` command on the Python and on the native FMUs
              (fresh processes, --workers 2): wall times, their ratio (target: native <= 1/10 of
              Python) and whether runs.csv is byte-identical;
  montecarlo  whole `armcosim sweep montecarlo --native` commands of --runs runs (default 1,000 and
              10,000; 4 controllers x runs/4 samples of 10 s): runs per second over the whole command
              (target >= 17) and the peak RSS of the command's process tree (the sweep, the scheduler
              and the workers together, sampled every 0.2 s) and of its largest process;
  worker      the same runs (Python FMUs, 3 s) in this process and in a 1-worker Dask cluster, CPU time
              per run measured inside the task, and their ratio (0.82 when first measured);
  api         armcosim.run(stop=0.1) in a loop: time per call from the second call on, minus the
              run itself (the step loop of the same scenario in a kept Master here), target <= 50 ms;
  cluster     `dask scheduler` and 1, 2, 3 `dask worker` processes on this machine, the native
              montecarlo sweep of --cluster-runs runs through --scheduler: runs per second each.
The machine it runs on is shared: each part prints the load average at its start and end.
"""
from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
PARTS = ("robustness", "montecarlo", "worker", "api", "cluster")


def load() -> str:
    return " ".join(f"{value:.1f}" for value in os.getloadavg())


def sweep_command(*arguments: str) -> list[str]:
    return [sys.executable, "-m", "armcosim.cli.main", "sweep", *arguments, "--no-progress"]


class TreeMemory:
    """Peak RSS of a process and its descendants (summed) and of the largest one, sampled in a thread."""

    def __init__(self, pid: int, every: float = 0.2) -> None:
        import psutil

        self.root, self.every = psutil.Process(pid), every
        self.peak_total = self.peak_single = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._sample, daemon=True)
        self._thread.start()

    def _sample(self) -> None:
        import psutil

        while not self._stop.is_set():
            try:
                processes = [self.root, *self.root.children(recursive=True)]
                sizes = []
                for process in processes:
                    try:
                        sizes.append(process.memory_info().rss)
                    except psutil.Error:
                        pass
                self.peak_total = max(self.peak_total, sum(sizes))
                self.peak_single = max(self.peak_single, max(sizes, default=0))
            except psutil.Error:
                pass
            self._stop.wait(self.every)

    def stop(self) -> None:
        self._stop.set()
        self._thread.join()


def children_cpu() -> float:
    """CPU seconds of every finished descendant (the sweep, and the workers it reaped)."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def timed_command(command: list[str], cwd: Path) -> tuple[float, TreeMemory, float]:
    """Wall time, peak memory and CPU seconds of a command and its process tree."""
    start, cpu = time.perf_counter(), children_cpu()
    process = subprocess.Popen(command, cwd=cwd, stdout=subprocess.DEVNULL)
    memory = TreeMemory(process.pid)
    code = process.wait()
    memory.stop()
    if code not in (0, 1):
        raise SystemExit(f"{' '.join(command)} exited with {code}")
    return time.perf_counter() - start, memory, children_cpu() - cpu


def robustness(fmu_dir: Path, work: Path) -> None:
    print(f"robustness sweep, whole commands, --workers 2 (load {load()})")
    walls = {}
    for kind in ("python", "native"):
        out = work / f"robustness-{kind}"
        extra = ["--native"] if kind == "native" else []
        walls[kind], _, _ = timed_command(sweep_command("robustness", "--fmu-dir", str(fmu_dir), "--no-build",
                                                     "--workers", "2", "--out", str(out), *extra), work)
        print(f"  {kind:<7} {walls[kind]:8.1f} s")
    same = (work / "robustness-python" / "runs.csv").read_bytes() == (work / "robustness-native" / "runs.csv").read_bytes()
    print(f"  native / python {walls['native'] / walls['python']:.3f} (target <= 0.1); runs.csv byte-identical: {same}"
          f" (load {load()})")


def montecarlo(fmu_dir: Path, work: Path, counts: list[int]) -> None:
    for runs in counts:
        print(f"montecarlo --native, {runs} runs of 10 s, --workers 2 (load {load()})")
        wall, memory, cpu = timed_command(sweep_command("montecarlo", "--native", "--samples", str(runs // 4),
                                                        "--fmu-dir", str(fmu_dir), "--no-build", "--workers", "2",
                                                        "--out", str(work / f"mc{runs}")), work)
        print(f"  whole command {wall:8.1f} s  {runs / wall:6.1f} runs/s (target >= 17)  peak RSS of the tree "
              f"{memory.peak_total / 2**20:6.0f} MiB, largest process {memory.peak_single / 2**20:5.0f} MiB "
              f"(load {load()})")
        print(f"  CPU of the whole tree {cpu:8.1f} s = {cpu / runs * 1e3:.1f} ms per run: {2 * runs / cpu:.1f} runs/s "
              "if two cores were the sweep's alone")


def _timed_run(base, fmus, run, band):
    from armcosim.sweeps.runner import run_one

    cpu, wall = time.process_time(), time.perf_counter()
    outcome = run_one(base, fmus, run, band, False)
    return time.process_time() - cpu, time.perf_counter() - wall, outcome.metrics


def worker(fmu_dir: Path, runs_count: int) -> None:
    from armcosim.master.scenario import load_scenario
    from armcosim.sweeps.runner import FmuFiles, dask_client
    from armcosim.sweeps.spec import load_sweep

    print(f"one run in-process and in a Dask worker, Python FMUs, 3 s runs (load {load()})")
    spec = load_sweep(ROOT / "scenarios" / "montecarlo.toml").with_samples(max(1, runs_count // 4))
    base = load_scenario(ROOT / "scenarios" / "paper.toml", fmu_dir=fmu_dir).with_overrides(["simulation.stop_time=3.0"])
    fmus, runs = FmuFiles.of(base), spec.runs()
    with dask_client(1) as client:
        client.submit(_timed_run, base, fmus, runs[0], spec.band, pure=False).result()     # loads the FMUs
        _timed_run(base, fmus, runs[0], spec.band)
        local, remote = [], []
        for run in runs:                          # interleaved: both see the same load
            local.append(_timed_run(base, fmus, run, spec.band))
            remote.append(client.submit(_timed_run, base, fmus, run, spec.band, pure=False).result())
    cpu_local, cpu_remote = (statistics.median(x[0] for x in side) for side in (local, remote))
    wall_local, wall_remote = (statistics.median(x[1] for x in side) for side in (local, remote))
    same = all(a[2] == b[2] for a, b in zip(local, remote))
    print(f"  CPU per run: in-process {cpu_local * 1e3:.1f} ms, worker {cpu_remote * 1e3:.1f} ms (the worker "
          f"process's CPU, its threads included): speed ratio {cpu_local / cpu_remote:.2f}; wall inside the task "
          f"{wall_local * 1e3:.1f} / {wall_remote * 1e3:.1f} ms: {wall_local / wall_remote:.2f}; metrics identical: "
          f"{same} ({len(runs)} runs, load {load()})")


def api(fmu_dir: Path, calls: int) -> None:
    import armcosim
    from armcosim.cli.options import prepare_scenario
    from armcosim.master.cosimulation import Master

    print(f"armcosim.run(stop=0.1) in a loop (load {load()})")
    times = []
    for index in range(calls):
        start = time.perf_counter()
        armcosim.run(stop=0.1, set={"controller.variant": 1 + index % 2}, fmu_dir=fmu_dir, build=False)
        times.append(time.perf_counter() - start)
    checked = prepare_scenario(argparse.Namespace(scenario=None, overrides=[], stop=0.1, step=None, algorithm=None,
                                                  record=None, output_interval=None, fmu_dir=fmu_dir, no_build=True))
    master = Master(checked, keep_loaded=True)       # the run itself: FMUs loaded, reset, 100 steps
    master.run()
    runs = []
    for _ in range(calls):
        start = time.perf_counter()
        master.run()
        runs.append(time.perf_counter() - start)
    master.close()
    call, run = statistics.median(times[1:]), statistics.median(runs)
    print(f"  first call {times[0] * 1e3:.0f} ms; from the second: median {call * 1e3:.1f} ms per call, the run "
          f"itself {run * 1e3:.1f} ms: {(call - run) * 1e3:.1f} ms beyond the run (target <= 50; "
          f"{calls} calls, load {load()})")


def cluster(fmu_dir: Path, work: Path, runs: int) -> None:
    print(f"`dask scheduler` + N `dask worker --nthreads 1`, montecarlo --native of {runs} runs (load {load()})")
    port = 8786 + os.getpid() % 1000
    address = f"tcp://127.0.0.1:{port}"
    dask = str(Path(sys.executable).with_name("dask"))          # Dask's own command, as users deploy it
    scheduler = subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                                  "--dashboard-address", ":0"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    workers = []
    try:
        for count in (1, 2, 3):
            while len(workers) < count:
                workers.append(subprocess.Popen(
                    [dask, "worker", address, "--nthreads", "1",
                     "--preload", "armcosim.sweeps.worker_setup", "--no-dashboard"],
                    stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
            wall, _, _ = timed_command(sweep_command("montecarlo", "--native", "--samples", str(runs // 4),
                                                  "--fmu-dir", str(fmu_dir), "--no-build", "--scheduler", address,
                                                  "--workers", str(count), "--out", str(work / f"cluster{count}")),
                                    work)
            print(f"  {count} worker{'s' if count > 1 else ' '} {wall:7.1f} s  {runs / wall:6.1f} runs/s (whole "
                  f"command, load {load()})")
    finally:
        for process in [*workers, scheduler]:
            process.terminate()
        for process in [*workers, scheduler]:
            process.wait()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="+", choices=PARTS, default=list(PARTS))
    parser.add_argument("--runs", nargs="+", type=int, default=[1000, 10000], help="montecarlo sweep sizes")
    parser.add_argument("--worker-runs", type=int, default=16)
    parser.add_argument("--calls", type=int, default=20)
    parser.add_argument("--cluster-runs", type=int, default=1000)
    parser.add_argument("--fmu-dir", type=Path, help="built FMUs (default: built into a temporary directory)")
    args = parser.parse_args()
    from armcosim.builder.native import ensure_native_built

    work = Path(tempfile.mkdtemp(prefix="bench_studies_"))
    fmu_dir = (args.fmu_dir or work / "fmus").resolve()
    ensure_native_built(fmu_dir)
    print(f"machine: {os.cpu_count()} CPUs, Python {sys.version.split()[0]}; load average {load()}")
    started = time.perf_counter()
    if "robustness" in args.only:
        robustness(fmu_dir, work)
    if "montecarlo" in args.only:
        montecarlo(fmu_dir, work, args.runs)
    if "worker" in args.only:
        worker(fmu_dir, args.worker_runs)
    if "api" in args.only:
        api(fmu_dir, args.calls)
    if "cluster" in args.only:
        cluster(fmu_dir, work, args.cluster_runs)
    print(f"(benchmark took {time.perf_counter() - started:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
