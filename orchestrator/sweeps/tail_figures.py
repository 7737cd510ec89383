"""A sweep's figures drawn in a process of their own, ready before the sweep's last run.

After a sweep's last run its tail is two independent jobs: the figures (matplotlib: the Monte Carlo
ones over every run and metric) and the statistics and page (runs.parquet, percentiles.csv,
sensitivity.csv with its bootstrapped Sobol indices, the page's interactive figures); side by side
on two cores they take the longer one's time. The figures' process is spawned (a fresh interpreter,
no FMU state forked) as the sweep starts, named armcosim-figs, and once the first run has finished
(not to compete with the cluster's start for the cores) imports matplotlib and the figure modules
while the other runs go (about a
second of a core that the tail no longer waits for); at the end it is sent the runs as columns
(sweeps.columns: arrays, not 10,000 pickled outcomes) and each metric's most influential input (the
statistics stay in the sweep's process, so the figures' process never imports scipy), and draws
with the same functions as the sweep's own process would, to the same PNG bytes.
"""
from __future__ import annotations

import signal
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from collections.abc import Callable

from armcosim.sweeps.columns import RunColumns
from armcosim.sweeps.spec import SweepSpec


def draw_figures(spec: SweepSpec, columns: RunColumns, out_dir: Path, joints: tuple[int, ...],
                 influence: dict[str, tuple[str | None, float]] | None = None) -> list[Path]:
    """The sweep's figures (sweeps.figures) and, for a Monte Carlo sweep, its two figures
    (sweeps.montecarlo_figures, with each metric's most influential input); the paths written."""
    from armcosim.sweeps.figures import write_sweep_figures

    figures = write_sweep_figures(columns, out_dir, joints)
    if spec.error_bound is not None:
        from armcosim.sweeps.montecarlo_figures import write_montecarlo_figures

        figures += write_montecarlo_figures(spec, columns, out_dir, joints, influence)
    return figures


class FigureProcess:
    """The figures' process: launch() spawns it (once; named, it waits), start() has it import what
    drawing needs while the runs go, draw() has it draw a finished sweep's figures. Used as a context
    manager, which stops it."""

    def __init__(self) -> None:
        self._pool: ProcessPoolExecutor | None = None
        self._launched = self._started = False

    def launch(self) -> None:
        if self._launched:
            return
        import multiprocessing

        self._launched = True
        try:
            self._pool = ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"), initializer=_prepare)
            self._pool.submit(int)               # the pool spawns its process at its first task
        except (OSError, BrokenProcessPool):     # no process to be had (a process limit): drawn here at the end
            self.__exit__()
            self._pool = None

    def start(self) -> None:
        self.launch()
        if self._started or self._pool is None:
            return
        self._started = True
        try:
            self._pool.submit(_import_drawing)
        except BrokenProcessPool:
            pass

    def draw(self, spec: SweepSpec, columns: RunColumns, out_dir: Path, joints: tuple[int, ...],
             influence: dict[str, tuple[str | None, float]] | None) -> Callable[[], list[Path]]:
        """draw_figures started in the figures' process; the function returned waits for its paths (drawn
        in this process instead if the figures' process died: killed, out of memory)."""
        arguments = (spec, columns, out_dir, joints, influence)
        self.start()
        try:
            future = self._pool.submit(draw_figures, *arguments) if self._pool is not None else None
        except BrokenProcessPool:
            future = None

        def result() -> list[Path]:
            try:
                if future is not None:
                    return future.result()
            except BrokenProcessPool:
                pass
            return draw_figures(*arguments)
        return result

    def __enter__(self) -> FigureProcess:
        return self

    def __exit__(self, *exc) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)


#: The figures' process's name (Linux: what ps -o comm, top and psutil's name() show), told from Dask's workers.
PROCESS_NAME = "armcosim-figs"


def _prepare() -> None:
    """The figures' process, as it starts: named PROCESS_NAME, it leaves Ctrl-C and a hang-up to the
    sweep's process (as a worker does: sweeps.worker_setup), which stops it by shutting the pool down."""
    _name_process(PROCESS_NAME)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGHUP, signal.SIG_IGN)


def _import_drawing() -> None:
    """What drawing needs, imported while the runs go, so that the sweep's tail does not wait for it."""
    import armcosim.sweeps.figures  # noqa: F401 - matplotlib with it
    import armcosim.sweeps.montecarlo_figures  # noqa: F401


def _name_process(name: str) -> None:
    """prctl(PR_SET_NAME) where there is one (Linux); elsewhere the process keeps the interpreter's name."""
    import ctypes
    import ctypes.util

    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or None, use_errno=True)
        libc.prctl(15, name.encode("ascii"), 0, 0, 0)          # 15: PR_SET_NAME
    except (OSError, AttributeError):
        pass
