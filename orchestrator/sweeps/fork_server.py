"""The fork server the local cluster's worker processes start from.

Dask's nannies spawn each worker by default: a fresh interpreter that imports distributed, numpy,
fmpy and armcosim before its first task, about 0.6 s of CPU per worker, all of it before the first
row. Forking a worker from the submitting process would cost milliseconds but copy that process's
threads (Dask's event loop, which does the forking, beside the main thread mid-check) and locks, and
the FMUs of the API user's process (docs/fmi-notes.md: no FMU may be loaded in a process that forks).
Python's fork server sits between the two: a fresh interpreter (exec, not fork) with one thread that
imports what a worker needs once (armcosim.sweeps.worker_imports) and forks each worker from that
state on request. The sweep command starts it as soon as the sweep file is read, so its imports go
on beside the checks of the base scenario, and a worker that replaces a dead one forks from it too. It is stopped when the block that
started it ends (`forked_workers`): its socket lives in the command's temporary folder, which goes
with the command. Where it cannot start (no fork server on this platform, a socket path too long for
AF_UNIX under a deep $TMPDIR), the workers are spawned as Dask does by default.

Dask's nanny sets `distributed.nanny.pre-spawn-environ` (OMP_NUM_THREADS=1, MALLOC_TRIM_THRESHOLD_
and the like) in its own environment before it starts a worker; a forked worker takes the fork
server's environment instead, so the server sets them in its own (armcosim.sweeps.worker_environment)
before it imports numpy, from Dask's configuration files and environment variables. Importing Dask takes the
sweep's process about 0.4 s of CPU, which would hold the server's start back by as much: the server
is started without it, and only where this process has imported Dask's distributed already (its
configuration may have been set here, by an API user) is the server started with this process's values.
"""
from __future__ import annotations

import importlib.util
import multiprocessing
import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager

#: The modules the fork server imports, in turn, before it forks a worker.
WORKER_IMPORTS = ["armcosim.sweeps.worker_environment", "armcosim.sweeps.worker_imports"]
#: Dask's setting of the environment its nannies set before they start a worker.
PRE_SPAWN_ENVIRON = "distributed.nanny.pre-spawn-environ"
#: Dask's setting that has the nannies fork their workers from the fork server.
FORKED_WORKERS = {"distributed.worker.multiprocessing-method": "forkserver"}

_started: list[bool] = []        # one entry per open forked_workers block: whether the server runs


@contextmanager
def forked_workers() -> Iterator[bool]:
    """The fork server running for the block (re-entrant: an inner block uses the outer one's); yields
    whether the workers can fork from it."""
    if _started:
        yield _started[0]
        return
    had_temp_dir = _multiprocessing_temp_dir() is not None
    _started.append(start_fork_server())
    try:
        yield _started[0]
    finally:
        if _started.pop():
            _stop_fork_server()
            if not had_temp_dir:
                _forget_multiprocessing_temp_dir()


def start_fork_server() -> bool:
    """Start the fork server if none runs (this returns at once, its imports go on in it); False when
    it cannot start (no fork server on this platform, no Dask, its socket's path too long), and the
    workers are then spawned."""
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return False
    if importlib.util.find_spec("distributed") is None:
        return False
    from multiprocessing import forkserver

    forkserver.set_forkserver_preload(WORKER_IMPORTS)
    environment = pre_spawn_environment() if "distributed" in sys.modules else {}
    before = {name: os.environ.get(name) for name in environment}
    os.environ.update(environment)
    try:
        forkserver.ensure_running()
    except OSError:                  # e.g. "AF_UNIX path too long": the workers are spawned
        return False
    finally:
        for name, value in before.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value
    return True


def pre_spawn_environment() -> dict[str, str]:
    """Dask's `distributed.nanny.pre-spawn-environ` as its nanny applies it: a variable already in this
    process's environment keeps its value there, one set to None is left out. Where distributed is not
    imported (the fork server, before numpy, which distributed imports), its default is read from its
    defaults file as distributed.config reads it, under what Dask's configuration sets."""
    import dask

    configured = dask.config.get(PRE_SPAWN_ENVIRON, default={})
    if "distributed" not in sys.modules:
        configured = {**_distributed_default(PRE_SPAWN_ENVIRON), **configured}
    return {name: os.environ.get(name, str(value)) for name, value in configured.items() if value is not None}


def _distributed_default(key: str) -> dict:
    """The value of a dotted key in distributed's defaults file (distributed.yaml), {} where not found."""
    import yaml

    spec = importlib.util.find_spec("distributed")
    try:
        with open(os.path.join(os.path.dirname(spec.origin), "distributed.yaml")) as defaults:
            value = yaml.load(defaults, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))   # libyaml's: 8x faster
    except (AttributeError, TypeError, OSError, yaml.YAMLError):
        return {}
    for part in key.split("."):
        value = value.get(part, {}) if isinstance(value, dict) else {}
    return value if isinstance(value, dict) else {}


def dask_uses_the_server() -> None:
    """Tell Dask that the fork server runs with its imports: its nanny otherwise imports every optional
    package it knows (pandas among them) into this process, to give the server its own list of
    imports, which a running server no longer reads."""
    import distributed.utils

    distributed.utils._forkserver_preload_set = True


def _stop_fork_server() -> None:
    """Stop the fork server at once, also mid-import (a sweep refused by its checks does not wait for
    it); its workers have ended with the cluster. Python has no public call for it; without these
    attributes the server ends with this process, its socket gone with the command's temporary folder."""
    import signal
    from multiprocessing import forkserver

    server = getattr(forkserver, "_forkserver", None)
    pid, stop = getattr(server, "_forkserver_pid", None), getattr(server, "_stop", None)
    if pid is None or stop is None:
        return
    try:
        os.kill(pid, signal.SIGTERM)
    except ProcessLookupError:
        pass
    stop()


def _multiprocessing_temp_dir() -> str | None:
    from multiprocessing import process

    return process.current_process()._config.get("tempdir")


def _forget_multiprocessing_temp_dir() -> None:
    """multiprocessing makes a folder for the server's socket under the temporary folder of the moment
    (a command's, which goes with the command) and keeps it for the process's life, to remove at exit.
    Made for the server, it goes with it: removed now and forgotten, so that another sweep in the same
    process (an API user's, a test's) starts its own server rather than failing to bind in a removed
    folder and spawning its workers, and the exit does not print a traceback for a folder gone."""
    import shutil
    from multiprocessing import process, util

    folder = _multiprocessing_temp_dir()
    if folder is None:
        return
    for finalizer in list(getattr(util, "_finalizer_registry", {}).values()):
        if getattr(finalizer, "_callback", None) is getattr(util, "_remove_temp_dir", None) \
                and folder in (getattr(finalizer, "_args", None) or ()):
            finalizer.cancel()
    shutil.rmtree(folder, ignore_errors=True)
    process.current_process()._config["tempdir"] = None
