"""What a sweep does when a Dask worker dies: which runs go again, where, and what is said.

A worker that dies takes with it the run it was executing (Dask: KilledWorker, as the cluster gives
up on a task at its first lost worker) and everything it held: the sweep's scattered inputs (the base
scenario and the FMU bytes; with one worker, their only copy) and the results of runs that finished
there but were not collected yet (Dask cancels those futures), and Dask also gives up on a run that
was only waiting on that worker. Each worker process keeps a record of the run it executes, which
outlives it (sweeps.executing: a small file rewritten as each run starts, the task's key with the
run's index), so the run the worker was executing is told from the ones waiting there. So:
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

from armcosim.sweeps.executing import dead_workers_record
from armcosim.sweeps.outcome import RunOutcome
from armcosim.sweeps.spec import SweepRun

#: How long a run whose worker died waits for a fresh worker before it is retried on any worker.
FRESH_WORKER_SECONDS = 60
KILLED_TWICE = ("its worker process died while running it, also when retried on a fresh worker (a crash in an "
                "FMU's native code, or the worker's memory limit)")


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
    _records: dict = field(default_factory=dict)               # (address, pid) of a dead worker -> its record

    def batch_died(self, client, error, task: str, runs: list[SweepRun], attempt: int, workers: set[str],
                   say=print) -> list[RunOutcome]:
        """Dask gave up on the task `task`, a batch of runs (sweeps.batches), because its worker died
        (error: KilledWorker). The run that worker was executing (its record's, sweeps.executing) is at
        fault: killed(); the others of the batch, finished there or not begun, are not: submitted again
        as they were; all of them when the record names another task (the batch was only waiting
        there). When the worker left no record (it died before its first batch began, or the record
        cannot be read), every run of the batch is retried alone on a fresh worker: the one at fault
        fails there again, the others pass. Returns the outcomes of the runs that failed."""
        dead = getattr(error, "last_worker", None)
        key = (getattr(dead, "address", None), getattr(dead, "pid", None))
        if key not in self._records:                              # its other batches read the same record
            self._records[key] = dead_workers_record(client, dead)
        record = self._records[key]
        executing = None if record is None else record.run if record.task == task else -1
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
