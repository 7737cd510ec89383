"""A large sweep's figures drawn in a second process while the sweep's own process writes its tables.

After a sweep's last run the cores are free, and its tail is two independent jobs: the figures
(matplotlib: the Monte Carlo ones over every run and metric) and the statistics (runs.parquet,
percentiles.csv, sensitivity.csv with its bootstrapped Sobol indices, the page's interactive
figures). For 10,000 runs each took seconds one after the other on one core; side by side they take
the longer one's time. The figures' process is spawned (a fresh interpreter, no FMU state forked)
and draws with the same functions; below PARALLEL_RUNS finished runs starting it costs more than it
saves, and the figures are drawn in the sweep's process as before.
"""
from __future__ import annotations

import signal
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

from armcosim.sweeps.outcome import RunOutcome
from armcosim.sweeps.spec import SweepSpec

#: Finished runs from which the figures are drawn in a process of their own.
PARALLEL_RUNS = 1000


def draw_figures(spec: SweepSpec, outcomes: list[RunOutcome], out_dir: Path, joints: tuple[int, ...]) -> list[Path]:
    """The sweep's figures (sweeps.figures) and, for a Monte Carlo sweep, its two figures
    (sweeps.montecarlo_figures); the paths written."""
    from armcosim.sweeps.figures import write_sweep_figures

    figures = write_sweep_figures(outcomes, out_dir, joints)
    if spec.error_bound is not None:
        from armcosim.sweeps.montecarlo_figures import write_montecarlo_figures

        figures += write_montecarlo_figures(spec, outcomes, out_dir, joints)
    return figures


class FiguresBeside:
    """draw_figures started now, in a second process for PARALLEL_RUNS finished runs or more (else
    here, at once); result() gives its paths (the drawing's exception, if it failed)."""

    def __init__(self, spec: SweepSpec, outcomes: list[RunOutcome], out_dir: Path, joints: tuple[int, ...]) -> None:
        self._pool: ProcessPoolExecutor | None = None
        self._arguments = (spec, outcomes, out_dir, joints)
        if sum(outcome.ok for outcome in outcomes) < PARALLEL_RUNS:
            self._future: Future = Future()
            self._future.set_result(draw_figures(spec, outcomes, out_dir, joints))
            return
        import multiprocessing

        self._pool = ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"), initializer=_ignore_stops)
        self._future = self._pool.submit(draw_figures, spec, outcomes, out_dir, joints)

    def result(self) -> list[Path]:
        try:
            return self._future.result()
        except BrokenProcessPool:            # the process died (killed, out of memory): drawn here instead
            return draw_figures(*self._arguments)

    def __enter__(self) -> FiguresBeside:
        return self

    def __exit__(self, *exc) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)


def _ignore_stops() -> None:
    """The figures' process leaves Ctrl-C and a hang-up to the sweep's process (as a worker does:
    sweeps.worker_setup), which stops it by shutting the pool down."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGHUP, signal.SIG_IGN)
