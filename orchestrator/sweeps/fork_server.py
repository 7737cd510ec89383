"""The fork server the local cluster's worker processes start from.

Dask's nannies spawn each worker by default: a fresh interpreter that imports distributed, numpy,
fmpy and armcosim before its first task, about 0.6 s of CPU per worker, all of it before the first
row. Forking a worker from the submitting process would cost milliseconds but copy that process's
threads (Dask's event loop, which does the forking, beside the main thread mid-check) and locks, and
the FMUs of the API user's process (docs/fmi-notes.md: no FMU may be loaded in a process that forks).
Python's fork server sits between the two: a fresh interpreter (exec, not fork) with one thread that
imports what a worker needs once (armcosim.sweeps.worker_imports) and forks each worker from that
state on request. It is started as the sweep command begins, so its imports go on beside the sweep's
checks, and a worker that replaces a dead one forks from it too. It ends with this process.

Dask's nanny sets `distributed.nanny.pre-spawn-environ` (OMP_NUM_THREADS=1, MALLOC_TRIM_THRESHOLD_
and the like) in its own environment before it starts a worker; a forked worker takes the fork
server's environment instead, so the server is started with them.
"""
from __future__ import annotations

import multiprocessing
import os

#: The modules the fork server imports before it forks a worker.
WORKER_IMPORTS = ["armcosim.sweeps.worker_imports"]
#: Dask's setting that has the nannies fork their workers from the fork server.
FORKED_WORKERS = {"distributed.worker.multiprocessing-method": "forkserver"}


def start_fork_server() -> bool:
    """Start the fork server (once per process; returns at once, its imports go on in it); False when
    this platform has none or Dask is missing, and the workers are then spawned."""
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return False
    try:
        import dask
        import distributed.utils
    except ImportError:
        return False
    from multiprocessing import forkserver

    forkserver.set_forkserver_preload(WORKER_IMPORTS)
    environment = {name: str(value) for name, value in
                   dask.config.get("distributed.nanny.pre-spawn-environ", default={}).items()}
    before = {name: os.environ.get(name) for name in environment}
    os.environ.update(environment)
    try:
        forkserver.ensure_running()
    finally:
        for name, value in before.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value
    # Dask's nanny otherwise imports every optional package it knows (pandas among them) into this
    # process, to give the fork server its own list of imports, which a running server no longer reads.
    distributed.utils._forkserver_preload_set = True
    return True
