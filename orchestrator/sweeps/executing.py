"""Which run a sweep's worker process is executing, kept where it outlives the worker.

When a worker dies, the sweep blames the run it was executing and only that one (sweeps.worker_loss).
A Dask event per run told the scheduler, but each event woke the worker's event loop from the run's
thread (taking the GIL from the run), went out as a message and was handled by the scheduler, which
the local cluster hosts in the sweep's own process: about 1.8 ms of CPU per native 10 s run of
about 13 ms. Now each worker process keeps a record file of RECORD_BYTES in its temporary folder:
as a run starts, its task's key and its index are written over the file's start (one pwrite, which
neither wakes the event loop nor sends anything; the kernel keeps it when the process dies). The
worker logs the file's path with the scheduler once, at its first batch, under a topic of its own
address. After a worker died, the sweep reads the record: from its own filesystem (the local
cluster's workers share its temporary folder), else through a live worker on the dead one's host.

The record names the task as well as the run, so a batch that was only waiting on the dead worker
(its run indices are a later sweep's or another batch's) is told from the one executing.
"""
from __future__ import annotations

import functools
import os
import secrets
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

#: The Dask event topic a worker's record path is logged under, followed by the worker's address.
RECORD_TOPIC = "armcosim-executing-record"
#: The record's size: the task's key and the run's index, each on a line, padded with spaces.
RECORD_BYTES = 512
#: The start of a record file's name; nothing else is read or removed as a record.
RECORD_PREFIX = "armcosim-executing-"


def record_topic(address: str) -> str:
    """The event topic of the record of the worker at `address`."""
    return f"{RECORD_TOPIC} {address}"


@dataclass(frozen=True)
class Executing:
    """What a record says: the run with index `run` of the task `task` had started last."""

    task: str
    run: int


class ExecutingRecord:
    """The record of a worker (one per worker process, made at its first batch)."""

    def __init__(self, worker) -> None:
        self.path = Path(tempfile.gettempdir()) / f"{RECORD_PREFIX}{os.getpid()}-{secrets.token_hex(8)}"
        # O_EXCL: a new file of ours, never one that a link of that name points to
        self._fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        worker.log_event(record_topic(worker.address), {"worker": worker.address, "record": str(self.path)})

    def started(self, task: str, run: int) -> None:
        """The run `run` of the task `task` starts executing (never raises: the run goes on)."""
        try:
            os.pwrite(self._fd, f"{task}\n{run}\n".encode().ljust(RECORD_BYTES), 0)
        except OSError:
            pass

    def close(self) -> None:
        os.close(self._fd)
        self.path.unlink(missing_ok=True)


_records: dict[str, ExecutingRecord] = {}     # worker address -> its record (one worker per process in a sweep)


def worker_record() -> Callable[[int], None] | None:
    """What a run of the task this worker runs now calls with its index as it starts: written into
    this worker process's record. None outside a Dask worker, or where the record cannot be made (a
    run whose worker then dies is not known: sweeps.worker_loss retries every run of its batch)."""
    try:
        from distributed import get_worker

        worker = get_worker()
    except (ImportError, ValueError):      # ValueError: not running in a Dask worker
        return None
    try:
        if worker.address not in _records:
            _records[worker.address] = ExecutingRecord(worker)
    except OSError:
        return None
    return functools.partial(_records[worker.address].started, str(worker.get_current_task()))


def close_worker_record(worker) -> None:
    """Remove the worker's record (it closes: sweeps.worker_setup's teardown)."""
    record = _records.pop(getattr(worker, "address", None), None)
    if record is not None:
        record.close()


def parse(text: str | None) -> Executing | None:
    """A record's text as Executing; None for none or a partial one."""
    lines = (text or "").split("\n")
    try:
        return Executing(lines[0], int(lines[1]))
    except (IndexError, ValueError):
        return None


def read_and_remove(path: str) -> str | None:
    """The record at `path` (on this machine), removed: its worker is dead. None when it is not here,
    or `path` names no record file: only a file of a record's name directly in this process's
    temporary folder, not a link, is read and removed (the path comes from an event, which any
    client of the scheduler could log)."""
    record = Path(path)
    if (not record.name.startswith(RECORD_PREFIX) or record.parent != Path(tempfile.gettempdir())
            or record.is_symlink() or not record.is_file()):
        return None
    try:
        descriptor = os.open(record, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0))
        with os.fdopen(descriptor, "rb") as file:
            text = file.read(RECORD_BYTES).decode()
        record.unlink()
    except (OSError, UnicodeDecodeError):
        return None
    return text


def dead_workers_record(client, worker) -> Executing | None:
    """What the record of the dead `worker` (the scheduler's WorkerState of it) says it executed last;
    None when it logged no record, or the record is neither here nor on a live worker of its host."""
    address = getattr(worker, "address", None)
    if address is None:
        return None
    try:
        events = client.get_events(record_topic(address))
    except (OSError, TimeoutError):
        return None
    path = next((message["record"] for _, message in reversed(events) if message.get("worker") == address), None)
    if path is None:
        return None
    text = read_and_remove(path)
    if text is None:                       # not on this machine: a worker on the dead one's host reads it
        host = getattr(worker, "host", None)
        try:
            there = [other for other, info in client.scheduler_info().get("workers", {}).items()
                     if other != address and info.get("host") == host]
            if there:
                text = next(iter(client.run(read_and_remove, path, workers=there[:1]).values()), None)
        except Exception:  # noqa: BLE001 - that worker gone too, or the scheduler: the run is not known
            text = None
    return parse(text)
