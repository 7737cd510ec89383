"""The sweep's local cluster as it starts: its workers are forked from the fork server, which imported
what a run needs and holds no thread but its own, and the scheduler's dashboard is served once the
first task's outcome is collected. (A forked worker killed mid-run: tests/test_safety_sweeps.py.)"""
from __future__ import annotations

import os
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import psutil

from armcosim.sweeps.fork_server import WORKER_IMPORTS
from armcosim.sweeps.runner import dask_client


def _worker_facts() -> dict:
    return {"pid": os.getpid(), "imported": sorted(name for name in sys.modules if name.startswith("armcosim.")),
            "tmpdir": os.environ.get("TMPDIR"), "omp": os.environ.get("OMP_NUM_THREADS")}


def _status(url: str) -> int:
    try:
        with urllib.request.urlopen(url, timeout=5) as response:
            return response.status
    except urllib.error.HTTPError as error:
        return error.code


def test_workers_fork_from_the_fork_server_with_a_run_imported():
    from distributed.nanny import WorkerProcess

    # here, not at the top: _SERVER_BEFORE_DASK imports this module in a Python that has not imported Dask
    from armcosim.sweeps.local_cluster import NANNY_POLL_SECONDS

    dasks_poll = WorkerProcess._init_msg_interval
    with dask_client(2) as client:
        assert WorkerProcess._init_msg_interval == NANNY_POLL_SECONDS < dasks_poll   # the first row waited on it
        facts = list(client.run(_worker_facts).values())
        servers = {psutil.Process(fact["pid"]).parent() for fact in facts}
        assert len(facts) == 2 and len(servers) == 1            # both from one parent ...
        server = servers.pop()
        assert "multiprocessing.forkserver" in " ".join(server.cmdline())     # ... the fork server
        assert server.parent().pid == os.getpid()
        assert server.num_threads() == 1               # nothing but its own thread is forked
        for fact in facts:
            # what a run needs, before any task: imported once, in the fork server
            assert {"armcosim.master.cosimulation", "armcosim.sweeps.runner", *WORKER_IMPORTS} <= set(fact["imported"])
            assert fact["tmpdir"] == os.environ.get("TMPDIR")
            assert fact["omp"] == "1"                  # Dask's pre-spawn-environ, given to the fork server
    assert not server.is_running()                     # stopped with the cluster
    assert WorkerProcess._init_msg_interval == dasks_poll      # and Dask's poll as it was


def _blas_threads_started() -> int:
    """Threads this process gains when numpy multiplies two matrices: OpenBLAS starts its pool then, as
    many threads as OMP_NUM_THREADS said when numpy was imported (here: in the fork server), less one."""
    import numpy as np

    before = psutil.Process().num_threads()
    np.ones((300, 300)) @ np.ones((300, 300))
    return psutil.Process().num_threads() - before


#: The sweep command's order, in a fresh interpreter: the fork server started before Dask is imported.
_SERVER_BEFORE_DASK = """
import sys
from armcosim.sweeps.fork_server import forked_workers
from test_local_cluster import _blas_threads_started
with forked_workers():
    print("dask imported before the server:", "dask" in sys.modules)
    from armcosim.sweeps.runner import dask_client
    with dask_client(1) as client:
        print("threads a worker's numpy started:", *client.run(_blas_threads_started).values())
"""


def test_a_server_started_before_dask_imports_numpy_under_dasks_environment():
    # The sweep command starts the server before it imports Dask (0.4 s of CPU that would hold the
    # server back), so the server reads Dask's pre-spawn-environ itself before it imports numpy; without
    # it (checked) numpy's OpenBLAS in each worker started one thread per core (1 more on 2 cores here).
    environment = {name: value for name, value in os.environ.items() if not name.endswith("_NUM_THREADS")}
    environment["PYTHONPATH"] = os.pathsep.join([str(Path(__file__).parent), environment.get("PYTHONPATH", "")])
    printed = subprocess.run([sys.executable, "-c", _SERVER_BEFORE_DASK], env=environment, capture_output=True,
                             text=True, timeout=120)
    assert printed.returncode == 0, printed.stderr
    assert printed.stdout.splitlines()[-2:] == ["dask imported before the server: False",
                                                "threads a worker's numpy started: 0"]


def test_a_later_cluster_of_the_process_forks_from_a_server_of_its_own(monkeypatch):
    # A command's fork server, started under the command's temporary folder (removed with it), made
    # multiprocessing's socket folder there and kept it: a later sweep in the same process (a refused
    # one before, in a test run or an API user's session) could not bind there and spawned its
    # workers, and the exit printed a traceback for the folder gone
    import shutil
    import tempfile
    from multiprocessing import process

    from armcosim.sweeps.fork_server import forked_workers

    # a folder as short as a command's own (pytest's tmp_path would leave the server's socket path
    # longer than AF_UNIX takes, and the workers spawned for that reason instead)
    command_folder = tempfile.mkdtemp(prefix="armcosim-session-")
    monkeypatch.setattr(tempfile, "tempdir", str(command_folder))
    with forked_workers() as forking:
        assert forking
    monkeypatch.undo()
    shutil.rmtree(command_folder)
    assert process.current_process()._config.get("tempdir") is None      # made for that server, gone with it
    with dask_client(2) as client:
        parents = {psutil.Process(fact["pid"]).parent() for fact in client.run(_worker_facts).values()}
        assert ["multiprocessing.forkserver" in " ".join(parent.cmdline()) for parent in parents] == [True]


def test_the_dashboard_is_served_once_the_first_outcome_is_collected():
    with dask_client(1) as client:
        url = client.dashboard_link
        assert _status(url) == 404                     # bokeh not imported yet: the first rows come first
        client.submit(sum, [1, 2], pure=False).result()          # collected and released: forgotten
        deadline = time.monotonic() + 60
        while _status(url) != 200:
            assert time.monotonic() < deadline, url
            time.sleep(0.2)


def _page_faults_of_freed_blocks(blocks: int) -> int:
    """Minor page faults of this thread while it fills and frees `blocks` blocks of 2.6 MB, the size of
    a native Monte Carlo run's result columns, after a first one."""
    import resource

    import numpy as np

    np.ones(325_000).sum()
    before = resource.getrusage(resource.RUSAGE_THREAD).ru_minflt
    for _ in range(blocks):
        np.ones(325_000).sum()
    return resource.getrusage(resource.RUSAGE_THREAD).ru_minflt - before


def test_a_worker_reuses_the_memory_a_run_freed():
    # Dask's MALLOC_TRIM_THRESHOLD_ alone maps each block fresh: 635 faults per 2.6 MB block (one per
    # 4 KiB page), 31,753 for the 50; with the worker's thresholds the freed block serves the next
    # (measured 0 to 4 for the 50: the worker's other threads' allocations in between)
    with dask_client(1) as client:
        faults = client.submit(_page_faults_of_freed_blocks, 50, pure=False).result()
    assert faults < 50 * 10, faults
