"""The sweep's own Dask cluster (no --scheduler): a LocalCluster of single-threaded worker processes
in this process, started for an early first row.

- Its workers fork from the fork server (armcosim.sweeps.fork_server), which has imported what a run
  needs; so does a worker that the nanny starts after one died.
- A nanny looks whether its worker has started every 50 ms (Dask's WorkerProcess._init_msg_interval),
  which the first row waits for: every 5 ms here while the cluster lasts (a replacement worker's
  start too), then as it was (measured: the cluster's start from a warm fork server 0.30 -> 0.24 s,
  medians of five at load 9; a Dask without that attribute starts as it would).
- The scheduler's dashboard (bokeh, served when the sweep extra is installed) takes about 0.5 s of
  this process's CPU to import, on the same two cores as the first runs; the scheduler starts without
  it on a free port and adds it on that port once the first task's outcome has been collected (the
  first row written), importing bokeh in a thread.
"""
from __future__ import annotations

import logging
import threading
import warnings
from collections.abc import Iterator
from contextlib import contextmanager

import dask
from distributed import LocalCluster
from distributed.diagnostics.plugin import SchedulerPlugin
from distributed.nanny import WorkerProcess
from tornado.ioloop import IOLoop

from armcosim.sweeps.fork_server import FORKED_WORKERS, dask_uses_the_server, forked_workers

#: The worker preload of every sweep's worker (the local cluster's and `dask worker --preload`'s).
WORKER_PRELOAD = "armcosim.sweeps.worker_setup"
#: How often a starting worker's nanny looks whether it has started (s; Dask's is 0.05).
NANNY_POLL_SECONDS = 0.005
#: The scheduler's HTTP prefix (Dask's default; the dashboard is added under it).
HTTP_PREFIX = "/"


@contextmanager
def local_cluster(workers: int, settings: dict) -> Iterator[LocalCluster]:
    """A LocalCluster of `workers` single-threaded processes, `settings` (Dask's configuration) read
    by its scheduler and workers as they start; closed afterwards."""
    # the start method is read whenever a nanny starts a worker: also a replacement, mid-sweep
    with forked_workers() as forking, dask.config.set(FORKED_WORKERS if forking else {}), _nannies_looking_often():
        if forking:
            dask_uses_the_server()
        with dask.config.set(settings):
            with warnings.catch_warnings():    # "Port 8787 is already in use" and the like: not the user's concern
                warnings.simplefilter("ignore", UserWarning)
                # dashboard_address ":0": any free port (None would still bind the HTTP server to 8787)
                cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                       dashboard_address=":0", scheduler_kwargs={"dashboard": False},
                                       silence_logs=logging.CRITICAL, preload=[WORKER_PRELOAD])
        with cluster:
            scheduler = cluster.scheduler
            cluster.loop.add_callback(scheduler.add_plugin, DashboardAfterFirstOutcome(scheduler))
            yield cluster


@contextmanager
def _nannies_looking_often() -> Iterator[None]:
    """The nannies' look for their worker's start every NANNY_POLL_SECONDS for the block."""
    was = getattr(WorkerProcess, "_init_msg_interval", None)
    if was is None:
        yield
        return
    WorkerProcess._init_msg_interval = min(was, NANNY_POLL_SECONDS)
    try:
        yield
    finally:
        WorkerProcess._init_msg_interval = was


class DashboardAfterFirstOutcome(SchedulerPlugin):
    """Adds the bokeh dashboard to the scheduler's HTTP server once the first task is forgotten (its
    outcome collected by the sweep): bokeh is imported in a thread, then connected on the event loop."""

    name = "armcosim-dashboard-after-first-outcome"

    def __init__(self, scheduler) -> None:
        self.scheduler = scheduler
        self.started = False

    def transition(self, key, start: str, finish: str, *args, **kwargs) -> None:
        if finish == "forgotten" and not self.started:
            self.started = True
            threading.Thread(target=self._import, args=(IOLoop.current(),), name="armcosim-dashboard",
                             daemon=True).start()

    def _import(self, loop: IOLoop) -> None:
        try:
            from distributed.dashboard import scheduler as dashboard
        except ImportError:              # no bokeh (or one Dask cannot use): the HTTP server's other pages
            return
        try:
            loop.add_callback(self._connect, dashboard)
        except RuntimeError:             # the cluster closed meanwhile
            pass

    def _connect(self, dashboard) -> None:
        scheduler = self.scheduler
        if scheduler.status.name in ("running", "init", "starting"):
            dashboard.connect(scheduler.http_application, scheduler.http_server, scheduler, prefix=HTTP_PREFIX)
