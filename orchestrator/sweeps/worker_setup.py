"""Dask worker preload of the sweeps: the worker process ignores SIGINT and SIGHUP, runs without
Dask's statistical profiler, and reuses the memory a run frees for the next one; as it closes, it
removes its record of the run it executes (sweeps.executing).

Ctrl-C, and the hang-up of a closed terminal, reach every process of the terminal's process group.
The sweep's own process turns them into a stop at the next finished run (armcosim.master.interrupt) and shuts the cluster down; a worker
that took it as a KeyboardInterrupt would raise it inside an FMU (which pythonfmu cannot survive,
docs/fmi-notes.md) and print Dask's tracebacks.

The profiler samples every thread's stack every 10 ms and takes the GIL from the run to do so; the
run, one thread that gives the GIL up at every FMU call, loses that time and more (measured: a run
in a worker took 0.84 of the in-process speed in CPU time with it, 0.93 without, docs/sweeps.md).
A sweep's tasks are all the same function, so the profile would tell nothing.

Dask's nanny starts every worker with MALLOC_TRIM_THRESHOLD_=65536 (so that a worker's RSS shows
what it holds). Setting it turns off glibc's sliding threshold: every block over 128 KiB is then
mapped fresh from the kernel and returned when freed. A native Monte Carlo run allocates about 2.6 MB
of such blocks (its result's columns), so each run took 653 page faults and 2.4 ms of system time in a
worker, against none in a plain process: 12 % of the run. The worker sets the thresholds glibc's own
sliding threshold reaches (blocks up to 32 MiB from the heap, freed memory kept up to 64 MiB), so a
sweep's runs reuse each other's pages; a worker that is not on glibc keeps its allocator as it is.

Dask runs dask_setup in the worker process's main thread, before the worker takes any task; the
local cluster loads it, and `dask worker --preload armcosim.sweeps.worker_setup` does for any other.
"""
from __future__ import annotations

import ctypes
import signal

PROFILER_CALLBACKS = ("profile", "profile-cycle")     # distributed.Worker.periodic_callbacks
#: glibc's mallopt parameters, and the values its sliding threshold reaches on a 64-bit system.
M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3
TRIM_THRESHOLD_BYTES, MMAP_THRESHOLD_BYTES = 64 * 2**20, 32 * 2**20


def dask_setup(worker: object) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGHUP, signal.SIG_IGN)
    callbacks = getattr(worker, "periodic_callbacks", {})
    for name in PROFILER_CALLBACKS:
        callback = callbacks.pop(name, None)
        if callback is not None:
            callback.stop()
    reuse_freed_memory()


def dask_teardown(worker: object) -> None:
    from armcosim.sweeps.executing import close_worker_record

    close_worker_record(worker)


def reuse_freed_memory() -> bool:
    """Blocks up to MMAP_THRESHOLD_BYTES come from the heap, and freed memory up to TRIM_THRESHOLD_BYTES
    stays with the process; whether the allocator took both (False where it is not glibc's)."""
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes, mallopt.restype = (ctypes.c_int, ctypes.c_int), ctypes.c_int
    return bool(mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES)) & bool(mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD_BYTES))
