"""`armcosim sweep`: run the co-simulations of a sweep file on Dask and collect their metrics.

Every run is one Dask task and one co-simulation in a worker process, one at a time per process
(FMUs are not thread-safe and share the process's one interpreter and sys.modules: docs/fmi-notes.md).
Without a scheduler address a LocalCluster of single-threaded worker processes, one per core,
starts and stops with the sweep. The FMU files travel to the workers as bytes (scattered once), so
workers on other machines need no shared filesystem, only the same Python environment (armcosim,
fmpy, numpy). A run that fails, before it starts (a value out of range) or during it (divergence),
is recorded with its message and the sweep goes on.
"""
from __future__ import annotations

import csv
import dataclasses
import hashlib
import logging
import os
import sys
import tempfile
import threading
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Callable, Iterator

from armcosim.master.scenario import Scenario, ScenarioError, split_reference
from armcosim.sweeps.outcome import RunOutcome
from armcosim.sweeps.spec import SweepError, SweepRun, SweepSpec, toml_literal

if TYPE_CHECKING:           # fmpy, numpy and Dask load only when a sweep runs: `armcosim --help` stays fast
    from armcosim.master.result import Result

_ONE_RUN_AT_A_TIME = threading.Lock()     # a worker with several threads still runs one FMU set at a time
#: How long --scheduler waits for --workers N workers to join before giving up.
WORKER_WAIT_SECONDS = 120


@dataclass(frozen=True)
class FmuFiles:
    """The FMU files of a scenario as bytes, written once per worker process into its own directory."""

    contents: dict[str, bytes]            # path on the submitting machine -> file bytes

    @classmethod
    def of(cls, scenario: Scenario) -> "FmuFiles":
        return cls({str(spec.fmu): spec.fmu.read_bytes() for spec in scenario.instances.values()})

    def localise(self, scenario: Scenario) -> Scenario:
        """Point the scenario (changed in place and returned) at this process's copies of the FMUs."""
        for spec in scenario.instances.values():
            spec.fmu = _local_copy(spec.fmu.name, self.contents[str(spec.fmu)])
        return scenario


def _local_copy(name: str, content: bytes) -> Path:
    path = _scratch_dir() / "armcosim-fmus" / hashlib.sha256(content).hexdigest()[:16] / name
    if not path.is_file():
        path.parent.mkdir(parents=True, exist_ok=True)
        partial = path.with_name(f"{name}.{os.getpid()}.part")
        partial.write_bytes(content)
        os.replace(partial, path)          # atomic: never a half-written FMU under the final name
    return path


def _scratch_dir() -> Path:
    """The Dask worker's own directory (removed with the worker), or the temp dir outside a worker."""
    try:
        from distributed import get_worker

        return Path(get_worker().local_directory)
    except (ImportError, ValueError):      # ValueError: not running in a Dask worker
        return Path(tempfile.gettempdir())


def run_one(base: Scenario, fmus: FmuFiles, run: SweepRun, band: float, keep_result: bool) -> RunOutcome:
    """One co-simulation of the sweep (in a worker process); never raises: failures are recorded."""
    from armcosim.master.cosimulation import CoSimulationError
    from armcosim.study.metrics import joint_metrics

    logging.getLogger("armcosim.fmu").disabled = True      # the FMU's message is recorded in the outcome
    with _ONE_RUN_AT_A_TIME:
        try:
            result = _loaded_master(fmus.localise(base.with_overrides(run.overrides()))).run()
            metrics = joint_metrics(result, band=band)
        except (ScenarioError, CoSimulationError) as error:
            return RunOutcome(run, error=str(error),
                              result=getattr(error, "result", None) if keep_result else None)
        except Exception as error:  # noqa: BLE001 - a failed run is recorded and the sweep goes on
            return RunOutcome(run, error=f"{type(error).__name__}: {error}")
    values = {name: value for m in metrics for name, value in _joint_values(m).items()}
    return RunOutcome(run, metrics=values, result=result if keep_result else None)


#: The worker process's Master, kept loaded between its runs (see _loaded_master).
_WORKER_MASTER: list = []


def _loaded_master(scenario: Scenario):
    """A Master for `scenario` whose FMUs stay loaded in this process from one run to the next.

    Loading a run's FMUs (reading the model descriptions, extracting, dlopen, instantiating: about a
    third of a 5 s run) is paid once per worker process: the next run over the same FMU files
    resets the instances (fmi2Reset) and sets its own parameters, which gives results bit-identical
    to a fresh Master (tests/test_sweep.py). A failed run frees the instances, and the next loads them.
    """
    from armcosim.master.cosimulation import Master

    files = {name: spec.fmu for name, spec in scenario.instances.items()}
    if _WORKER_MASTER:
        master = _WORKER_MASTER[0]
        if {name: instance.path for name, instance in master.instances.items()} == files:
            master.reuse_for(scenario)
            return master
        master.close()
        _WORKER_MASTER.clear()
    master = Master(scenario, keep_loaded=True)
    _WORKER_MASTER.append(master)
    return master


def _joint_values(metrics) -> dict[str, float]:
    """JointMetrics of joint i as {"rmse[i]": ..., "settling_time[i]": ...}."""
    return {f"{field.name}[{metrics.joint}]": getattr(metrics, field.name)
            for field in dataclasses.fields(metrics) if field.name != "joint"}


def metric_names() -> list[str]:
    """The metric columns of runs.csv: every field of armcosim.study.metrics.JointMetrics per joint."""
    from armcosim.study.metrics import JOINTS, JointMetrics

    return [f"{field.name}[{joint}]" for joint in JOINTS
            for field in dataclasses.fields(JointMetrics) if field.name != "joint"]


def check_keys(spec: SweepSpec, base: Scenario) -> None:
    """Refuse varied keys that name no settable parameter of the base scenario's FMUs."""
    from armcosim.master.cosimulation import Master

    master = Master(base)                              # reads the model descriptions, checks the base
    for key in spec.varied_keys:
        where = f"{spec.source}: {key!r}"
        instance, name = split_reference(key, where)
        if instance == "simulation":
            probe = spec.grid[key][0] if key in spec.grid else 0.0
            try:
                base.with_overrides([f"{key}={toml_literal(probe)}"])
            except ScenarioError as error:
                raise SweepError(f"{where}: {error}") from None
            continue
        if instance not in master.instances:
            raise SweepError(f"{where}: unknown instance {instance!r} (known: simulation, "
                             f"{', '.join(master.instances)})")
        variable = master.instances[instance].variable(name, where)
        if variable.causality != "parameter":
            raise SweepError(f"{where}: {name} is an {variable.causality!r} variable of "
                             f"{master.instances[instance].path.name}, not a parameter")


def default_worker_count() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


@contextmanager
def dask_client(workers: int | None = None, scheduler: str | None = None) -> Iterator[object]:
    """A client of the cluster at `scheduler` (waiting for `workers` of its workers to join), or of a
    LocalCluster of `workers` single-threaded processes (default: one per core) that stops afterwards."""
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise SweepError("armcosim sweep needs Dask: pip install 'armcosim[sweep]'") from None
    if workers is not None and workers < 1:
        raise SweepError(f"--workers {workers}: needs at least 1 worker")
    dask_log = logging.getLogger("distributed")
    level = dask_log.level
    dask_log.setLevel(logging.ERROR)                   # its INFO chatter would bury the progress bar
    try:
        if scheduler:
            with Client(scheduler) as client:
                try:
                    client.wait_for_workers(workers or 1, timeout=WORKER_WAIT_SECONDS)
                except TimeoutError:
                    raise SweepError(f"--scheduler {scheduler}: fewer than {workers or 1} worker(s) joined "
                                     f"within {WORKER_WAIT_SECONDS} s") from None
                yield client
            return
        # dashboard_address=None still binds the scheduler's HTTP server to :8787 and warns "Port 8787 is
        # already in use" on stderr when another cluster holds it; port 0 takes any free port, silently.
        with LocalCluster(n_workers=workers or default_worker_count(), threads_per_worker=1, processes=True,
                          dashboard_address=":0", silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
            yield client
    finally:
        dask_log.setLevel(level)


def execute(client, base: Scenario, runs: list[SweepRun], band: float, keep_results: bool = False,
            show_progress: bool | None = None,
            on_outcome: Callable[[RunOutcome], None] | None = None) -> list[RunOutcome]:
    """Run every run on the client's workers; return the outcomes in run order, as far as they got."""
    from dask.distributed import as_completed
    from tqdm import tqdm

    shared_base, shared_fmus = client.scatter([base, FmuFiles.of(base)], broadcast=True, hash=False)
    futures = {client.submit(run_one, shared_base, shared_fmus, run, band, keep_results, pure=False): run
               for run in runs}
    outcomes: dict[int, RunOutcome] = {}
    failed = 0
    with tqdm(total=len(runs), unit="run", desc="sweep", disable=not show_progress if show_progress is not None
              else None, file=sys.stderr) as bar:
        for future in as_completed(futures):
            run = futures[future]
            try:
                outcome = future.result()
            except Exception as error:  # noqa: BLE001 - e.g. a worker process that died (KilledWorker)
                outcome = RunOutcome(run, error=f"the worker running it failed: {type(error).__name__}: {error}")
            outcomes[run.index] = outcome
            failed += not outcome.ok
            if on_outcome is not None:
                on_outcome(outcome)
            bar.update(1)
            bar.set_postfix(ok=len(outcomes) - failed, failed=failed, remaining=len(runs) - len(outcomes))
    return [outcomes[index] for index in sorted(outcomes)]


def write_runs_csv(path: Path, spec: SweepSpec, outcomes: list[RunOutcome]) -> Path:
    """One row per run: run, sample, seed, every varied value, outcome, every metric, error."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        metrics = metric_names()
        writer.writerow(["run", "sample", "seed", *spec.varied_keys, "outcome", *metrics, "error"])
        for outcome in outcomes:
            run = outcome.run
            writer.writerow([run.index, run.sample, "" if spec.seed is None else spec.seed,
                             *(run.values[key] for key in spec.varied_keys), "ok" if outcome.ok else "failed",
                             *(repr(outcome.metrics[name]) if outcome.ok else "" for name in metrics),
                             outcome.error])
    return path


def run_sweep(spec: SweepSpec, base: Scenario, out_dir: Path, workers: int | None = None,
              scheduler: str | None = None, save_results: bool = False,
              show_progress: bool | None = None) -> list[RunOutcome]:
    """Check, run and write a sweep: runs.csv, figures, and runs/run_N/result.csv if save_results."""
    from armcosim.sweeps.figures import write_sweep_figures

    check_keys(spec, base)
    runs = spec.runs()
    width = len(str(len(runs) - 1))

    done: list[RunOutcome] = []

    def keep(outcome: RunOutcome) -> None:
        if outcome.result is not None:
            outcome.result.write_csv(out_dir / "runs" / f"run_{outcome.run.index:0{width}d}" / "result.csv")
            outcome.result = None                      # written: free the memory
        done.append(outcome)

    with dask_client(workers, scheduler) as client:
        try:
            execute(client, base, runs, spec.band, save_results, show_progress, keep)
        finally:                                       # also after Ctrl-C: keep the runs done so far
            done.sort(key=lambda outcome: outcome.run.index)
            write_runs_csv(out_dir / "runs.csv", spec, done)
    write_sweep_figures(done, out_dir)
    return done
