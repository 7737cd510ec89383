"""`armcosim sweep`: run the co-simulations of a sweep file on Dask and collect their metrics.

Every run is one Dask task and one co-simulation in a worker process, one at a time per process
(FMUs are not thread-safe and share the process's one interpreter and sys.modules: docs/fmi-notes.md).
Without a scheduler address a LocalCluster of single-threaded worker processes, one per core,
starts and stops with the sweep. The FMU files travel to the workers as bytes (scattered once), so
workers on other machines need no shared filesystem, only the same Python environment (armcosim,
fmpy, numpy). A run that fails, before it starts (a value out of range) or during it (divergence),
is recorded with its message and the sweep goes on.

Runs are isolated: a worker runs one task at a time and holds no queued ones (worker-saturation
1.0), and Dask gives up on a task as soon as a worker dies running it (allowed-failures 0). What
happens then (the run retried once on a fresh worker, runs lost with the worker submitted again) is
armcosim.sweeps.worker_loss; runs.csv is written as runs finish (armcosim.sweeps.ledger). A
scheduler that cannot be reached, or is lost, ends the sweep with SchedulerLost; SIGINT/SIGTERM/
SIGHUP end it with SweepInterrupted; either way runs.csv keeps every finished run.
"""
from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import logging
import os
import sys
import tempfile
import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from collections.abc import Callable, Collection, Iterator

from armcosim.master.interrupt import requested, signal_name
from armcosim.master.scenario import Scenario, ScenarioError, split_reference
from armcosim.sweeps.ledger import RunsLedger, write_runs_csv  # noqa: F401 - write_runs_csv: API
from armcosim.sweeps.outcome import BatchReturn, MetricsTable, RunOutcome
from armcosim.sweeps.spec import LazyRuns, SweepError, SweepRun, SweepSpec
from armcosim.sweeps.worker_loss import SharedInputs, WorkerLoss

_ONE_RUN_AT_A_TIME = threading.Lock()     # a worker with several threads still runs one FMU set at a time
#: How long --scheduler waits for --workers N workers to join before giving up.
WORKER_WAIT_SECONDS = 120
#: How long --scheduler waits for the scheduler to answer.
CONNECT_SECONDS = 10
#: How often the sweep looks at finished runs, a stop signal and the scheduler (s).
POLL_SECONDS = 0.25
#: How often the sweep asks the scheduler how many workers it has (s): the batches' share.
WORKERS_SECONDS = 2.0
#: Dask settings of the local cluster: see the module's docstring.
ISOLATION = {"distributed.scheduler.allowed-failures": 0, "distributed.scheduler.worker-saturation": 1.0}
#: Dask's time-based work in the local cluster, less often than its defaults (system monitor 0.5 s, the
#: nannies' memory monitor 0.1 s, the event loops' tick 20 ms): idle, the cluster of two workers took
#: 11 % of a core with them and 3 % with these, which the runs share the cores with. A worker past its
#: memory limit is still stopped within a second.
QUIETER = {"distributed.admin.system-monitor.interval": "2s", "distributed.worker.memory.monitor-interval": "1s",
           "distributed.admin.tick.interval": "200ms"}
#: Dask's records for its developers, kept per process: the last 1,000 messages of each batched stream
#: (so the scheduler keeps the last 1,000 it sent each worker, every compute-task with its batch of
#: runs' values, and the client the last 1,000 graphs it submitted), the scheduler's last 1,000 task
#: transitions and events per topic, a worker's task stories and profiles. A message carries a batch
#: (sweeps.batches): 1,000 of them span a whole sweep, which made them 1.2 KiB of the submitting
#: process's 2 KiB per run. 8 each bound them after the first few batches (8 of up to 128 runs: as
#: many runs as 16 batches of 64 before); the workers' record events have a topic per worker
#: (sweeps.executing), of which the last one is read.
RECORDS = {"distributed.admin.low-level-log-length": 8}


class SchedulerUnreachable(SweepError):
    """--scheduler names no scheduler that answers: refused before any run."""


class SchedulerLost(RuntimeError):
    """The Dask scheduler went away during the sweep."""


class OutputFailed(RuntimeError):
    """Writing the sweep's files failed (a full disk, say); the runs recorded until then are kept."""


class SweepInterrupted(Exception):
    """SIGINT or SIGTERM stopped the sweep; the finished runs are kept."""

    def __init__(self, signum: int) -> None:
        super().__init__(f"interrupted by {signal_name(signum)}")
        self.signal = signum


@dataclass(frozen=True)
class FmuFiles:
    """The FMU files of a scenario as bytes, written once per worker process into its own directory."""

    contents: dict[str, bytes]            # path on the submitting machine -> file bytes
    digests: dict[str, str] = dataclasses.field(default_factory=dict)   # path -> sha256 of its bytes

    @classmethod
    def of(cls, scenario: Scenario) -> FmuFiles:
        contents = {str(spec.fmu): spec.fmu.read_bytes() for spec in scenario.instances.values()}
        return cls(contents, {path: hashlib.sha256(content).hexdigest() for path, content in contents.items()})

    def localise(self, scenario: Scenario) -> Scenario:
        """Point the scenario (changed in place and returned) at this process's copies of the FMUs
        (hashed once, where the files are read: not in every run)."""
        for spec in scenario.instances.values():
            path = str(spec.fmu)
            digest = self.digests.get(path) or hashlib.sha256(self.contents[path]).hexdigest()
            spec.fmu = _local_copy(spec.fmu.name, self.contents[path], digest)
        return scenario


def _local_copy(name: str, content: bytes, digest: str) -> Path:
    path = _scratch_dir() / "armcosim-fmus" / digest[:16] / name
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


def run_batch(base: Scenario, fmus: FmuFiles, runs: list[SweepRun], band: float, keep_result: bool) -> BatchReturn:
    """Runs of the sweep one after the other in this worker (sweeps.batches): their outcomes, and the
    CPU time they took together (for the size of the next batches). Never raises."""
    from armcosim.sweeps.executing import worker_record

    started = time.thread_time()
    record = worker_record()                   # which run this worker executes, if it dies
    outcomes = [run_one(base, fmus, run, band, keep_result, record) for run in runs]
    return BatchReturn.of(outcomes, time.thread_time() - started)


def run_one(base: Scenario, fmus: FmuFiles, run: SweepRun, band: float, keep_result: bool,
            started: Callable[[int], None] | None = None) -> RunOutcome:
    """One co-simulation of the sweep (in a worker process); never raises: failures are recorded.
    `started` is told the run's index as it starts executing (sweeps.executing)."""
    from armcosim.application.checked_run import PreparedRun
    from armcosim.master.cosimulation import CoSimulationError
    from armcosim.study.metrics import joint_metrics
    from armcosim.sweeps.joints import measured_joints

    with _ONE_RUN_AT_A_TIME, _fmu_log_off():
        if started is not None:
            started(run.index)
        try:
            result = PreparedRun(base, fmus.localise).run(run.values)
            metrics = joint_metrics(result, band=band, joints=measured_joints(base, result.names))
        except (ScenarioError, CoSimulationError) as error:
            return RunOutcome(run, error=str(error),
                              result=getattr(error, "result", None) if keep_result else None)
        except Exception as error:  # noqa: BLE001 - a failed run is recorded and the sweep goes on
            return RunOutcome(run, error=f"{type(error).__name__}: {error}")
    values = {name: value for m in metrics for name, value in _joint_values(m).items()}
    return RunOutcome(run, metrics=values, result=result if keep_result else None)


@contextlib.contextmanager
def _fmu_log_off():
    """The FMUs' log off for one run (its message is recorded in the outcome), then as it was: a run
    made in the caller's process leaves its logging as it found it."""
    fmu_log = logging.getLogger("armcosim.fmu")
    was_disabled, fmu_log.disabled = fmu_log.disabled, True
    try:
        yield
    finally:
        fmu_log.disabled = was_disabled


def _joint_values(metrics) -> dict[str, float]:
    """JointMetrics of joint i as {"rmse[i]": ..., "settling_time[i]": ...}."""
    return {f"{field.name}[{metrics.joint}]": getattr(metrics, field.name)
            for field in dataclasses.fields(metrics) if field.name != "joint"}


def check_keys(spec: SweepSpec, base: Scenario):
    """Refuse varied keys that name no settable parameter of the base scenario's FMUs; return the
    base scenario's (checked) Master."""
    from armcosim.application.overrides import override
    from armcosim.master.cosimulation import Master

    master = Master(base)                              # reads the model descriptions, checks the base
    for key in spec.varied_keys:
        where = f"{spec.source}: {key!r}"
        instance, name = split_reference(key, where)
        if instance == "simulation":
            probe = spec.grid[key][0] if key in spec.grid else 0.0
            try:
                base.with_values([override(key, probe)])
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
    return master


def default_worker_count() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def refuse_no_workers(workers: int | None) -> None:
    """--workers below 1 refused (a sweep checks it before it makes its output folder)."""
    if workers is not None and workers < 1:
        raise SweepError(f"--workers {workers}: needs at least 1 worker")


def worker_count(workers: int | None) -> int:
    """The local cluster's worker processes: one per core by default, never more than the cores
    (FMU runs are CPU-bound: more processes only share the same cores and add memory)."""
    refuse_no_workers(workers)
    cores = default_worker_count()
    if workers is None:
        return cores
    if workers > cores:
        print(f"warning: --workers {workers} is more than the {cores} cores here; using {cores}", file=sys.stderr)
        return cores
    return workers


@contextmanager
def dask_client(workers: int | None = None, scheduler: str | None = None) -> Iterator[object]:
    """A client of the cluster at `scheduler` (waiting for `workers` of its workers to join), or of a
    LocalCluster of `workers` single-threaded processes (default: one per core) that stops afterwards."""
    try:
        import dask
        from dask.distributed import Client
    except ImportError:
        raise SweepError("armcosim sweep needs Dask: pip install 'armcosim[sweep]'") from None
    refuse_no_workers(workers)
    # Dask's chatter (its own levels per logger) would bury the sweep's messages: a lost worker or
    # scheduler is reported by the sweep itself.
    loggers = [logging.getLogger(name) for name in ("distributed", *logging.root.manager.loggerDict)
               if name.split(".")[0] == "distributed"]
    levels = [logger.level for logger in loggers]
    for logger in loggers:
        logger.setLevel(logging.CRITICAL)
    try:
        if scheduler:
            try:
                with dask.config.set(RECORDS):       # this client's own records (the scheduler keeps its own)
                    client = Client(scheduler, timeout=CONNECT_SECONDS)
            except ValueError as error:
                raise SchedulerUnreachable(f"--scheduler {scheduler}: not a Dask scheduler address ({error}); "
                                           "e.g. tcp://HOST:8786") from None
            except (OSError, TimeoutError) as error:
                raise SchedulerUnreachable(f"--scheduler {scheduler}: no Dask scheduler answered within {CONNECT_SECONDS} s "
                                    f"({error})") from None
            with client:
                try:
                    client.wait_for_workers(workers or 1, timeout=WORKER_WAIT_SECONDS)
                except TimeoutError:
                    raise SweepError(f"--scheduler {scheduler}: fewer than {workers or 1} worker(s) joined "
                                     f"within {WORKER_WAIT_SECONDS} s") from None
                _say_dashboard(client)
                yield client
            return
        from armcosim.sweeps.local_cluster import local_cluster

        # the client's own records too (its stream to the scheduler): set while it starts
        with local_cluster(worker_count(workers), {**ISOLATION, **QUIETER, **RECORDS}) as cluster, \
                dask.config.set(RECORDS), Client(cluster) as client:
            _say_dashboard(client)
            yield client
    finally:
        for logger, level in zip(loggers, levels):
            logger.setLevel(level)


def _say_dashboard(client) -> None:
    """The address of the scheduler's dashboard (served when bokeh is installed: the sweep extra), to
    watch the runs' tasks, workers and memory while the sweep runs."""
    from armcosim.notes import note

    try:
        served = "dashboard" in client.scheduler_info().get("services", {})
    except (OSError, TimeoutError):
        return
    if served:
        note(f"Dask dashboard: {client.dashboard_link}")


def execute(client, base: Scenario, runs: Collection[SweepRun], band: float, keep_results: bool = False,
            show_progress: bool | None = None,
            on_outcome: Callable[[RunOutcome], None] | None = None) -> list[RunOutcome]:
    """Run every run on the client's workers, in batches submitted a few at a time (sweeps.batches);
    return the outcomes in run order. A run whose worker dies is retried once on a fresh worker, and
    the others of its batch go again (armcosim.sweeps.worker_loss). Raises SweepInterrupted or
    SchedulerLost; on_outcome has then seen every run finished before."""
    from distributed.scheduler import KilledWorker

    from armcosim.sweeps.batches import IN_FLIGHT_PER_WORKER, BatchQueue
    from armcosim.sweeps.completions import Completions
    from armcosim.sweeps.progress import SweepProgress

    inputs = SharedInputs(client, base, FmuFiles.of(base))
    completions = Completions()
    queue = BatchQueue(runs)
    pending: dict = {}
    workers, workers_seen = max(1, len(_worker_addresses(client))), time.monotonic()

    def submit(batch: list[SweepRun], attempt: int = 1, placed: list[str] | None = None) -> None:
        placement = {"workers": placed, "allow_other_workers": False} if placed else {}
        try:
            shared_base, shared_fmus = inputs.current()
            future = client.submit(run_batch, shared_base, shared_fmus, batch, band, keep_results, pure=False,
                                   **placement)
        except Exception as error:  # noqa: BLE001 - Dask's client raises anything once its scheduler is gone
            if client.status == "running":
                raise
            raise SchedulerLost(f"the Dask scheduler was lost (client {client.status}: "
                                f"{_first_line(error)})") from None
        pending[completions.watch(future)] = (batch, attempt)

    def again(run: SweepRun, attempt: int, placed: list[str] | None) -> None:
        """WorkerLoss's submission: a retry alone where it is placed, a run not at fault back in line."""
        if placed is None and attempt == 1:
            queue.again(run)
        else:
            submit([run], attempt, placed)

    loss = WorkerLoss()
    outcomes: dict[int, RunOutcome] = {}
    table = MetricsTable()                               # every outcome's metrics, a row each
    with SweepProgress(len(runs), show_progress) as progress:
        while pending or loss.waiting or queue:
            if requested() is not None:
                for future in pending:
                    future.cancel()
                raise SweepInterrupted(requested())
            if client.status != "running":
                raise SchedulerLost(f"the Dask scheduler was lost (client {client.status})")
            if loss.waiting:
                loss.submit_ready(_worker_addresses(client), again)
            while queue and len(pending) < IN_FLIGHT_PER_WORKER * workers:
                submit(queue.take(workers))
            done = [future for future in completions.take(POLL_SECONDS) if future in pending]
            if client.status != "running":
                raise SchedulerLost(f"the Dask scheduler was lost (client {client.status})")
            results = _gathered(client, [future for future in done if future.status == "finished"])
            for future in done:
                if future.status not in ("finished", "error", "cancelled"):   # "lost": Dask computes it again
                    completions.watch(future)
                    continue
                batch, attempt = pending.pop(future)
                found = results[future] if future in results else _outcomes(future, batch, KilledWorker)
                if found == "lost":                      # its inputs or result went with a dead worker
                    for run in batch:
                        loss.lost(run, attempt, _worker_addresses(client))
                    continue
                if found is None:                        # its worker died with it executing or waiting there
                    retried = len(loss.retried)
                    found = loss.batch_died(client, future.exception(), str(future.key), batch, attempt,
                                            _worker_addresses(client), say=progress.bar.write)
                    progress.retried(len(loss.retried) - retried)
                elif isinstance(found, BatchReturn):     # kept compact: the sweep holds every outcome
                    if found.seconds:
                        queue.measured(len(found.runs), found.seconds)
                    found = found.outcomes({run.index: run for run in batch}, table)
                for outcome in found:
                    outcome.attempts = attempt
                    outcomes[outcome.run.index] = outcome
                    if on_outcome is not None:
                        on_outcome(outcome)
                progress.finished(found)
            if done and time.monotonic() > workers_seen + WORKERS_SECONDS:
                workers, workers_seen = max(1, len(_worker_addresses(client))), time.monotonic()
    if loss.summary():
        print(f"workers lost: {loss.summary()}", file=sys.stderr)
    return [outcomes[index] for index in sorted(outcomes)]


def _gathered(client, futures: list) -> dict:
    """The results of finished futures, fetched together (one round trip to the scheduler, where
    future.result() makes one each); {} when that fails (each is then looked at alone)."""
    if not futures:
        return {}
    try:
        return dict(zip(futures, client.gather(futures)))
    except Exception:  # noqa: BLE001 - a future cancelled or lost meanwhile: _outcomes tells which
        return {}


def _outcomes(future, batch: list[SweepRun], killed_worker: type) -> BatchReturn | list[RunOutcome] | str | None:
    """The batch's outcomes as its worker sent them back, or each run failed with the reason when the
    worker failed it; "lost" when Dask cancelled it (a lost worker held its inputs or result); None
    when Dask gave up on it because its worker died (KilledWorker)."""
    from distributed.client import CancelledError

    try:
        if future.status == "finished":
            return future.result()
        if future.status == "cancelled":
            return "lost"
        error = future.exception()
    except CancelledError:
        return "lost"
    except (OSError, TimeoutError) as lost:    # the result's fetch met a closed connection (CommClosedError)
        raise SchedulerLost(f"the Dask scheduler was lost ({_first_line(lost)})") from None
    if isinstance(error, killed_worker):
        return None
    return [RunOutcome(run, error=f"the worker running it failed: {type(error).__name__}: {error}")
            for run in batch]


def _first_line(error: BaseException) -> str:
    lines = [line for line in str(error).splitlines() if line.strip()]
    return lines[-1] if lines else type(error).__name__


def _worker_addresses(client) -> set[str]:
    try:
        return set(client.scheduler_info().get("workers", {}))
    except (OSError, TimeoutError) as error:
        raise SchedulerLost(f"the Dask scheduler was lost ({_first_line(error)})") from None


#: Bytes of runs.csv per run (values, metrics and an error message), for the free-space check.
RUNS_CSV_BYTES_PER_RUN = 4096
SWEEP_FIGURES = ("rmse_distribution.png", "rmse_vs_model_error.png")


def run_sweep(spec: SweepSpec, base: Scenario, out_dir: Path, workers: int | None = None,
              scheduler: str | None = None, save_results: bool = False,
              show_progress: bool | None = None, command: list[str] | None = None) -> list[RunOutcome]:
    """Check, run and write a sweep: runs.csv (line by line as runs finish) and runs.parquet, figures,
    results.parquet if save_results (armcosim.sweeps.columnar), and index.html (its page, with
    `command`, the words that run it again). Raises SweepInterrupted or SchedulerLost after writing
    runs.csv with every finished run (and results.parquet with their rows)."""
    from armcosim.application.output_folder import OutputFolder
    from armcosim.master.result import csv_size
    from armcosim.notes import note
    from armcosim.sweeps.columnar import RESULTS_FILE, RUNS_FILE, ResultStore, check_parquet_available
    from armcosim.sweeps.joints import joint_numbers, recording_metric_signals
    from armcosim.sweeps.montecarlo import FIGURE_FILES as MONTECARLO_FIGURES, FILES as MONTECARLO_FILES
    from armcosim.sweeps.tail import SweepTail

    refuse_no_workers(workers)
    check_parquet_available()
    master = check_keys(spec, base)
    joints = joint_numbers(base)
    runs_base = base if save_results else recording_metric_signals(base, master.record_names)
    runs = LazyRuns(spec)                              # drawn as they are submitted
    per_run = RUNS_CSV_BYTES_PER_RUN + (csv_size(base.step_count + 1, len(master.record_names)) if save_results else 0)

    writes = ("runs.csv", RUNS_FILE, *SWEEP_FIGURES, *MONTECARLO_FILES, "index.html",
              *([RESULTS_FILE] if save_results else []))
    with OutputFolder(out_dir, len(runs) * per_run, writes) as folder, SweepTail(spec, joints) as tail:
        if folder.left_alone:
            print(folder.left_alone_notice(), file=sys.stderr)
        if folder.removed:
            note(f"replacing the previous sweep in {out_dir} ({len(folder.removed)} files)")
        ledger = RunsLedger(folder.claim("runs.csv"), spec, joints)
        store = ResultStore(folder.claim(RESULTS_FILE)) if save_results else None

        def keep(outcome: RunOutcome) -> None:
            tail.prepare()                                 # the figures' process and imports, while the runs go
            what = RESULTS_FILE if outcome.result is not None else "runs.csv"
            try:
                if outcome.result is not None:
                    store.add(outcome.run.index, outcome.result)
                    outcome.result = None                  # written: free the memory
                what = "runs.csv"
                ledger.add(outcome)
            except OSError as error:                       # a full disk: stop, keeping what is written
                raise OutputFailed(f"writing {out_dir / what} failed: {error.strerror or error}") from None

        with dask_client(workers, scheduler) as client:
            try:
                execute(client, runs_base, runs, spec.band, save_results, show_progress, keep)
            finally:                                       # also after a signal or a lost scheduler
                try:
                    ledger.close()
                except OSError as error:
                    raise OutputFailed(f"writing {out_dir / 'runs.csv'} failed: {error.strerror or error}; it "
                                       "holds the runs written before") from None
                finally:
                    if store is not None:
                        _close_store(store, out_dir)
            for name in (*SWEEP_FIGURES, *(MONTECARLO_FIGURES if spec.error_bound is not None else ())):
                folder.claim(name)
            tail.start(folder, base, ledger.outcomes, ledger.path, joints, command)   # while the cluster stops
        tail.wait()
    return ledger.outcomes


def _close_store(store, out_dir: Path) -> None:
    """results.parquet closed and in place; a full disk is OutputFailed naming it (its rows then stay
    in a hidden partial file, which the next command there removes)."""
    try:
        store.close()
    except OSError as error:
        raise OutputFailed(f"writing {out_dir / store.path.name} failed: {error.strerror or error}") from None
