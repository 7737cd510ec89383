"""Studies at native speed: a plain script, `python benchmarks/bench_studies.py [--only PART ...]`.

Parts (all by default; each prints its rows as it ends):
  robustness  the whole `armcosim sweep robustness` command on the Python and on the native FMUs
              (fresh processes, --workers 2): wall times, their ratio (target: native <= 1/10 of
              Python) and whether runs.csv is byte-identical;
  montecarlo  whole `armcosim sweep montecarlo --native` commands of --runs runs (default 1,000 and
              10,000; 4 controllers x runs/4 samples of 10 s): the whole command's time, when its first
              row and how long after its last row it ended, the steady rate between them, the sweep
              process's RSS growth per run between its first and last tenth of rows, the peak RSS of
              the tree, and the tree's CPU per run against the step loop's alone (measured here just
              before: the floor), which says what two quiet cores would give on a loaded machine;
  worker      the same runs (Python FMUs, 3 s) in this process and in a 1-worker Dask cluster, CPU time
              per run measured inside the task, and their ratio (0.82 when first measured);
  api         armcosim.run("paper-native") in a loop, against its step loop alone in a kept Master
              here: medians of the whole call, the loop and their difference from the second call
              on, target <= 5 ms (benchmarks/bench_api.py);
  cluster     `dask scheduler` and 1, 2, 3 `dask worker` processes on this machine, the native
              montecarlo sweep of --cluster-runs runs through --scheduler, and the same on the built-in
              cluster of 1 and 2 workers, alternately: whole command and steady rate each, and the ratio.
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


class RowWatch:
    """The rows of a growing runs.csv as they appear, and the sweep process's RSS at each tenth of them,
    sampled in a thread: when the first and the last row came (s after `start`)."""

    def __init__(self, path: Path, pid: int, runs: int, start: float, every: float = 0.02) -> None:
        import psutil

        self.path, self.process, self.runs, self.start, self.every = path, psutil.Process(pid), runs, start, every
        self.first = self.last = None
        self.rss: dict[int, int] = {}             # rows -> RSS of the sweep's own process then
        self._offset, self._rows = 0, -1           # -1: the header line
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._watch, daemon=True)
        self._thread.start()

    def _watch(self) -> None:
        while not self._stop.is_set():
            try:
                with self.path.open("rb") as handle:
                    handle.seek(self._offset)
                    chunk = handle.read()
            except OSError:
                chunk = b""
            if chunk:
                now = time.perf_counter() - self.start
                self._offset += len(chunk)
                self._rows += chunk.count(b"\n")
                if self._rows >= 1 and self.first is None:
                    self.first = now
                if self._rows >= self.runs and self.last is None:
                    self.last = now
                tenth = self._rows * 10 // self.runs
                if self._rows >= 1 and tenth not in {rows * 10 // self.runs for rows in self.rss}:
                    try:
                        self.rss[self._rows] = self.process.memory_info().rss
                    except Exception:  # noqa: BLE001 - the process ended
                        pass
            self._stop.wait(self.every)

    def stop(self) -> None:
        self._stop.set()
        self._thread.join()

    def growth_per_run(self) -> float:
        """Bytes of RSS per run between the end of the first tenth of the rows and the last tenth (the
        steady state: from the first row the sweep imports its tail's libraries, a one-off step)."""
        steady = {rows: rss for rows, rss in self.rss.items() if rows >= self.runs // 10}
        if len(steady) < 2:
            return float("nan")
        (rows_a, rss_a), (rows_b, rss_b) = min(steady.items()), max(steady.items())
        return (rss_b - rss_a) / max(1, rows_b - rows_a)

    def first_tenth_step(self) -> float:
        """Bytes of RSS the sweep's process gained between its first row and the end of the first tenth
        (one-off: the tail's libraries, imported from the first row), shown beside the growth per run."""
        steady = [rows for rows in self.rss if rows >= self.runs // 10]
        if not self.rss or not steady:
            return float("nan")
        return self.rss[min(steady)] - self.rss[min(self.rss)]


def loop_cpu_per_run(fmu_dir: Path, samples: int = 5) -> float:
    """CPU time of the native montecarlo run's step loop alone (a kept Master run again, no sweep): the
    floor a sweep's run costs on a core, measured under the same load as the sweep."""
    from armcosim.master.cosimulation import Master
    from armcosim.application.scenario_files import load_scenario
    from armcosim.sweeps.spec import load_sweep

    spec = load_sweep(ROOT / "scenarios" / "montecarlo.toml")
    base = load_scenario(spec.scenario, fmu_dir=fmu_dir / "native").with_overrides(spec.fixed_overrides())
    master = Master(base, keep_loaded=True)
    master.run()
    times = []
    for _ in range(samples):
        cpu = time.process_time()
        for _ in range(10):
            master.run()
        times.append((time.process_time() - cpu) / 10)
    master.close()
    return statistics.median(times)


def montecarlo(fmu_dir: Path, work: Path, counts: list[int], workers: int = 2) -> None:
    for runs in counts:
        floor = loop_cpu_per_run(fmu_dir)
        print(f"montecarlo --native, {runs} runs of 10 s, --workers {workers} (load {load()}); the step loop "
              f"alone {floor * 1e3:.1f} ms of CPU per run here: {workers / floor:.0f} runs/s on {workers} cores")
        out = work / f"mc{runs}"
        command = sweep_command("montecarlo", "--native", "--samples", str(runs // 4), "--fmu-dir", str(fmu_dir),
                                "--no-build", "--workers", str(workers), "--out", str(out))
        start, cpu = time.perf_counter(), children_cpu()
        process = subprocess.Popen(command, cwd=work, stdout=subprocess.DEVNULL)
        memory = TreeMemory(process.pid)
        rows = RowWatch(out / "runs.csv", process.pid, runs, start)
        code = process.wait()
        wall = time.perf_counter() - start
        memory.stop()
        rows.stop()
        cpu = children_cpu() - cpu
        if code not in (0, 1):
            raise SystemExit(f"{' '.join(command)} exited with {code}")
        first, last = rows.first or float("nan"), rows.last or float("nan")
        steady = (runs - 1) / (last - first) if last > first else float("nan")
        print(f"  whole command {wall:8.1f} s (target <= 100 for 10,000)  first row {first:5.2f} s (target <= 1.5)  "
              f"after the last row {wall - last:5.2f} s (target <= 1.5)")
        print(f"  steady state {steady:6.1f} runs/s (target >= 120 on 2 quiet cores); peak RSS of the tree "
              f"{memory.peak_total / 2**20:6.0f} MiB, largest process {memory.peak_single / 2**20:5.0f} MiB; the "
              f"sweep's RSS grew {rows.growth_per_run() / 1024:.2f} KiB per run from the end of the first tenth (target "
              f"<= 0.5), after a one-off {rows.first_tenth_step() / 2**20:.0f} MiB from the first row (load {load()})")
        print(f"  CPU of the whole tree {cpu:8.1f} s = {cpu / runs * 1e3:.1f} ms per run, {cpu / runs / floor:.2f} x "
              f"the step loop's: {workers * runs / cpu:.1f} runs/s if {workers} cores were the sweep's alone")


def _timed_run(base, fmus, run, band):
    from armcosim.sweeps.runner import run_one

    cpu, wall = time.process_time(), time.perf_counter()
    outcome = run_one(base, fmus, run, band, False)
    return time.process_time() - cpu, time.perf_counter() - wall, outcome.metrics


def worker(fmu_dir: Path, runs_count: int) -> None:
    from armcosim.application.scenario_files import load_scenario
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
    """armcosim.run("paper-native") on these FMUs against its step loop alone: benchmarks/bench_api.py."""
    sys.path.insert(0, str(Path(__file__).parent))
    from bench_api import report

    report("paper-native", calls, fmu_dir)


def _watched(command: list[str], out: Path, runs: int, work: Path) -> tuple[float, float]:
    """(whole command's wall time, its steady rate from the first row to the last in runs/s)."""
    start = time.perf_counter()
    process = subprocess.Popen(command, cwd=work, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    rows = RowWatch(out / "runs.csv", process.pid, runs, start)
    code = process.wait()
    wall = time.perf_counter() - start
    rows.stop()
    if code not in (0, 1):
        raise SystemExit(f"{' '.join(command)} exited with {code}")
    steady = (runs - 1) / (rows.last - rows.first) if rows.first and rows.last and rows.last > rows.first else float("nan")
    return wall, steady


def cluster(fmu_dir: Path, work: Path, runs: int) -> None:
    """The native montecarlo sweep through `dask scheduler` + 1, 2, 3 `dask worker` processes, and on
    the built-in LocalCluster of 1 and 2 workers, alternately: whole command and steady rate each."""
    print(f"montecarlo --native of {runs} runs: `dask scheduler` + N `dask worker --nthreads 1` against the built-in "
          f"cluster of N workers (load {load()})")
    port = 8786 + os.getpid() % 1000
    address = f"tcp://127.0.0.1:{port}"
    dask = str(Path(sys.executable).with_name("dask"))          # Dask's own command, as users deploy it
    scheduler = subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                                  "--dashboard-address", ":0"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    workers = []
    options = ["montecarlo", "--native", "--samples", str(runs // 4), "--fmu-dir", str(fmu_dir), "--no-build"]
    try:
        for count in (1, 2, 3):
            while len(workers) < count:
                workers.append(subprocess.Popen(
                    [dask, "worker", address, "--nthreads", "1",
                     "--preload", "armcosim.sweeps.worker_setup", "--no-dashboard"],
                    stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
            out = work / f"cluster{count}"
            before = _cpu(scheduler.pid)
            external = _watched(sweep_command(*options, "--scheduler", address, "--workers", str(count), "--out",
                                              str(out)), out, runs, work)
            line = (f"  {count} worker{'s' if count > 1 else ' '}  external: whole {external[0]:6.1f} s, steady "
                    f"{external[1]:6.1f} runs/s, the scheduler process {(_cpu(scheduler.pid) - before) / runs * 1e3:.2f} "
                    "ms of CPU per run")
            if count <= default_cores():
                out = work / f"local{count}"
                local = _watched(sweep_command(*options, "--workers", str(count), "--out", str(out)), out, runs, work)
                line += (f"; built-in: whole {local[0]:6.1f} s, steady {local[1]:6.1f} runs/s; external / built-in "
                         f"time: whole {external[0] / local[0]:.2f}, steady {local[1] / external[1]:.2f}")
            else:
                line += f" (the built-in cluster takes at most the {default_cores()} cores here)"
            print(f"{line} (load {load()})")
    finally:
        for process in [*workers, scheduler]:
            process.terminate()
        for process in [*workers, scheduler]:
            process.wait()


def _cpu(pid: int) -> float:
    import psutil

    times = psutil.Process(pid).cpu_times()
    return times.user + times.system


def default_cores() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="+", choices=PARTS, default=list(PARTS))
    parser.add_argument("--runs", nargs="+", type=int, default=[1000, 10000], help="montecarlo sweep sizes")
    parser.add_argument("--worker-runs", type=int, default=16)
    parser.add_argument("--calls", type=int, default=20)
    parser.add_argument("--cluster-runs", type=int, default=1000)
    parser.add_argument("--workers", type=int, default=2, help="the montecarlo part's --workers")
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
        montecarlo(fmu_dir, work, args.runs, args.workers)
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
