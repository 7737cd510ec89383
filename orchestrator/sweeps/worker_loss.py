"""What a sweep does when a Dask worker dies: which runs go again, where, and what is said.

A worker that dies takes with it the run it was executing (Dask: KilledWorker, as the cluster gives
up on a task at its first lost worker) and everything it held: the sweep's scattered inputs (the base
scenario and the FMU bytes; with one worker, their only copy) and the results of runs that finished
there but were not collected yet (Dask cancels those futures), and Dask also gives up on a run that
was only waiting on that worker. Each run logs its start with the scheduler (announce_start), under a
topic of its worker's own, so the run the worker was executing is told from the ones waiting there
however many runs the other workers started since (the scheduler keeps only the last few events
of a topic: runner.RECORDS). So:
- the run that was executing is started once more, on a worker that joined after the crash (the
  local cluster's nanny starts a new one at once), said on stderr and counted in runs.csv's
  `attempts`; if it kills that worker too, it is recorded as failed with the reason;
- the runs whose inputs or result went with the worker (cancelled), or that were only waiting on
  it, are not at fault: they are submitted again as they were, once a worker is there, with the
  inputs scattered anew (SharedInputs).
"""
from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field

from armcosim.sweeps.outcome import RunOutcome
from armcosim.sweeps.spec import SweepRun

#: How long a run whose worker died waits for a fresh worker before it is retried on any worker.
FRESH_WORKER_SECONDS = 60
KILLED_TWICE = ("its worker process died while running it, also when retried on a fresh worker (a crash in an "
                "FMU's native code, or the worker's memory limit)")


#: The Dask event topic a run's start is logged under, followed by its worker's address: which run
#: each worker executes.
START_TOPIC = "armcosim-run-start"


def start_topic(address: str) -> str:
    """The event topic of the runs started by the worker at `address`."""
    return f"{START_TOPIC} {address}"


def announce_start(run_index: int) -> None:
    """Called by a run as it starts executing in a worker: the scheduler logs which run that worker
    executes (outside a Dask worker, nothing)."""
    try:
        from distributed import get_worker

        worker = get_worker()
    except (ImportError, ValueError):      # ValueError: not running in a Dask worker
        return
    worker.log_event(start_topic(worker.address), {"run": run_index, "worker": worker.address})


def executing_run(client, address: str | None) -> int | None:
    """The run the worker at `address` announced last (None when it announced none or is unknown)."""
    if address is None:
        return None
    try:
        events = client.get_events(start_topic(address))
    except (OSError, TimeoutError):
        return None
    return next((message["run"] for _, message in reversed(events) if message.get("worker") == address), None)


class SharedInputs:
    """The sweep's inputs scattered to the workers, scattered again when a lost worker took them."""

    def __init__(self, client, *values) -> None:
        self.client = client
        self.values = values
        self.futures = client.scatter(list(values), broadcast=True, hash=False)

    def current(self) -> list:
        if any(future.status != "finished" for future in self.futures):
            self.futures = self.client.scatter(list(self.values), broadcast=True, hash=False)
        return self.futures


@dataclass
class Waiting:
    run: SweepRun
    attempt: int                  # the attempt it will be
    workers_then: set[str]        # the workers when it was set aside: a fresh one is any other
    since: float = field(default_factory=time.monotonic)
    fresh: bool = True            # False: not at fault, any worker will do


@dataclass
class WorkerLoss:
    """The runs set aside after a lost worker, until a worker can take them; counts for the summary."""

    waiting: list[Waiting] = field(default_factory=list)
    retried: list[int] = field(default_factory=list)          # runs started again after killing a worker
    resubmitted: int = 0                                       # runs lost with a worker, not at fault

    def batch_died(self, client, error, runs: list[SweepRun], attempt: int, workers: set[str],
                   say=print) -> list[RunOutcome]:
        """Dask gave up on a batch of runs (sweeps.batches) because its worker died (error: KilledWorker).
        The run that worker was executing (the last it announced) is at fault: killed(); the others of
        the batch, finished there or not begun, are not: submitted again as they were. When the worker
        announced none of them (it died before the batch began, or the event is lost), every run of
        the batch is retried alone on a fresh worker: the one at fault fails there again, the others
        pass. Returns the outcomes of the runs that failed."""
        address = getattr(getattr(error, "last_worker", None), "address", None)
        executing = executing_run(client, address)
        if executing is not None and all(run.index != executing for run in runs):
            executing = -1                                        # the batch was only waiting there
        failed = []
        for run in runs:
            if executing == -1 or (executing is not None and run.index != executing):
                self.lost(run, attempt, workers)
                continue
            outcome = self.killed(run, attempt, workers, say)
            if outcome is not None:
                failed.append(outcome)
        return failed

    def killed(self, run: SweepRun, attempt: int, workers: set[str], say=print) -> RunOutcome | None:
        """The run's worker died running it: None (set aside for a fresh worker) on its first attempt,
        else its failed outcome."""
        if attempt > 1:
            say(f"run {run.index}: its worker died again, on the retry: recorded as failed", file=sys.stderr)
            return RunOutcome(run, error=KILLED_TWICE, attempts=attempt)
        say(f"run {run.index}: its worker process died while running it; retrying it on a fresh worker",
            file=sys.stderr)
        self.retried.append(run.index)
        self.waiting.append(Waiting(run, attempt + 1, workers))
        return None

    def lost(self, run: SweepRun, attempt: int, workers: set[str]) -> None:
        """The run's inputs or result went with a lost worker: submitted again as it was."""
        self.resubmitted += 1
        self.waiting.append(Waiting(run, attempt, workers, fresh=False))

    def submit_ready(self, workers: set[str], submit) -> None:
        """Submit what can go now: submit(run, attempt, workers or None for any)."""
        still = []
        for entry in self.waiting:
            fresh = sorted(workers - entry.workers_then)
            if not workers:
                still.append(entry)
            elif not entry.fresh:
                submit(entry.run, entry.attempt, None)
            elif fresh:
                submit(entry.run, entry.attempt, fresh)
            elif time.monotonic() - entry.since > FRESH_WORKER_SECONDS:
                submit(entry.run, entry.attempt, None)
            else:
                still.append(entry)
        self.waiting = still

    def summary(self) -> str:
        """What the output says at the end ('' when no worker was lost)."""
        parts = []
        if self.retried:
            parts.append(f"{len(self.retried)} run(s) retried after killing their worker "
                         f"(run {', '.join(map(str, self.retried))}; runs.csv: attempts = 2)")
        if self.resubmitted:
            parts.append(f"{self.resubmitted} run(s) submitted again because a lost worker held their inputs or "
                         "result")
        return "; ".join(parts)
