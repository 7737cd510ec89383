"""A sweep's figures drawn in processes of their own, laid out before the sweep's last run.

After a sweep's last run its tail is independent jobs: the figures (matplotlib: the Monte Carlo ones
over every run and metric) and the statistics and page (runs.parquet, percentiles.csv,
sensitivity.csv with its bootstrapped Sobol indices, the page's interactive figures); side by side
on the two cores the runs have left they take the longest one's time. So the sweep's two figures
(sweeps.figures) and a Monte Carlo sweep's two (sweeps.montecarlo_figures) are each drawn by a
process of their own, spawned (a fresh interpreter, no FMU state forked) as the sweep starts and named
armcosim-figs. Once the first run has finished (not to compete with the cluster's start for the
cores) each imports matplotlib and lays its figures out while the other runs go: axes, titles,
labels and ticks made, each figure drawn once empty (seconds of a core that the tail no longer waits
for). At the end each is sent the runs as columns (sweeps.columns: arrays, not 10,000 pickled
outcomes) and each metric's most influential input (the statistics stay in the sweep's process, so no
figures' process imports scipy), adds the data and saves, to the same PNG bytes as the sweep's own
process would draw, and ends at once (os._exit: its files are closed, nothing is left to tear down).
"""
from __future__ import annotations

import os
import signal
import sys
from collections.abc import Callable
from pathlib import Path

from armcosim.sweeps.columns import RunColumns
from armcosim.sweeps.spec import SweepSpec

#: The figures of a sweep, each drawn by a process of its own: the sweep's (sweeps.figures), then a
#: Monte Carlo sweep's (sweeps.montecarlo_figures).
SWEEP, MONTECARLO = "sweep", "montecarlo"


def figure_kinds(spec: SweepSpec) -> tuple[str, ...]:
    return (SWEEP, MONTECARLO) if spec.error_bound is not None else (SWEEP,)


def layout(kind: str, joints: tuple[int, ...]) -> dict[str, tuple]:
    """The figures of `kind` laid out (their files -> (figure, axes)), to be drawn into by draw_kind."""
    if kind == SWEEP:
        from armcosim.sweeps.figures import layout_sweep_figures

        return layout_sweep_figures(joints)
    from armcosim.sweeps.montecarlo_figures import layout_montecarlo_figures

    return layout_montecarlo_figures(joints)


def draw_kind(kind: str, spec: SweepSpec, columns: RunColumns, out_dir: Path, joints: tuple[int, ...],
              influence: dict[str, tuple[str | None, float]] | None,
              layouts: dict[str, tuple] | None = None) -> list[Path]:
    """The figures of `kind` written into out_dir (into `layouts`, layout(kind, joints), when given)."""
    if kind == SWEEP:
        from armcosim.sweeps.figures import write_sweep_figures

        return write_sweep_figures(columns, out_dir, joints, layouts)
    from armcosim.sweeps.montecarlo_figures import write_montecarlo_figures

    return write_montecarlo_figures(spec, columns, out_dir, joints, influence, layouts)


def draw_figures(spec: SweepSpec, columns: RunColumns, out_dir: Path, joints: tuple[int, ...],
                 influence: dict[str, tuple[str | None, float]] | None = None) -> list[Path]:
    """The sweep's figures (sweeps.figures) and, for a Monte Carlo sweep, its two figures
    (sweeps.montecarlo_figures, with each metric's most influential input), drawn here; the paths."""
    return [path for kind in figure_kinds(spec) for path in draw_kind(kind, spec, columns, out_dir, joints, influence)]


class FigureProcess:
    """The figures' processes, one per kind of figure (figure_kinds): launch() spawns the first (once;
    named, it waits), start() the others and has each import matplotlib and lay out its figures while the runs go,
    draw() has them draw a finished sweep's figures. Used as a context manager, which stops them."""

    def __init__(self, spec: SweepSpec, joints: tuple[int, ...]) -> None:
        self.spec, self.joints = spec, joints
        self._drawers: dict[str, _Drawer | None] = {}
        self._started = False

    def launch(self) -> None:
        """The first kind's process spawned (as the sweep starts: its interpreter's start, a tenth of a
        second of a core, is all the cluster's start shares the cores with); the others' come with start()."""
        if not self._drawers:
            kind = figure_kinds(self.spec)[0]
            self._drawers[kind] = _Drawer.spawned(kind)

    def start(self) -> None:
        self.launch()
        if self._started:
            return
        self._started = True
        for kind in figure_kinds(self.spec):
            if kind not in self._drawers:
                self._drawers[kind] = _Drawer.spawned(kind)
        for drawer in self._drawers.values():
            if drawer is not None:
                drawer.send(("layout", (self.joints,)))

    def draw(self, spec: SweepSpec, columns: RunColumns, out_dir: Path, joints: tuple[int, ...],
             influence: dict[str, tuple[str | None, float]] | None) -> Callable[[], list[Path]]:
        """draw_figures begun in the figures' processes; the function returned waits for their paths
        (a kind drawn in this process instead if its process died: killed, out of memory)."""
        self.start()
        arguments = (spec, columns, out_dir, joints, influence)
        sent = {kind: drawer is not None and drawer.send(("draw", arguments)) for kind, drawer in self._drawers.items()}

        def result() -> list[Path]:
            paths = []
            for kind, drawer in self._drawers.items():
                drawn = drawer.answer() if sent[kind] else None
                paths += drawn if drawn is not None else draw_kind(kind, *arguments)
            return paths
        return result

    def __enter__(self) -> FigureProcess:
        return self

    def __exit__(self, *exc) -> None:
        for drawer in self._drawers.values():
            if drawer is not None:
                drawer.stop()


class _Drawer:
    """One figures' process and its end of the pipe."""

    def __init__(self, process, pipe) -> None:
        self.process, self.pipe = process, pipe

    @classmethod
    def spawned(cls, kind: str) -> _Drawer | None:
        """The process of `kind`'s figures, started; None when no process can be had (a process limit):
        its figures are then drawn by the sweep's own process at the end."""
        import multiprocessing

        context = multiprocessing.get_context("spawn")
        pipe, child_end = context.Pipe()
        process = context.Process(target=_serve, args=(child_end, kind), name=f"{PROCESS_NAME}-{kind}", daemon=True)
        try:
            process.start()
        except OSError:
            pipe.close()
            return None
        finally:
            child_end.close()
        return cls(process, pipe)

    def send(self, request) -> bool:
        try:
            self.pipe.send(request)
            return True
        except (OSError, ValueError):            # the process has gone
            return False

    def answer(self) -> list[Path] | None:
        """The paths it drew; None if it died first. What drawing raised there is raised here."""
        try:
            outcome, answer = self.pipe.recv()
        except (EOFError, OSError):
            return None
        if outcome == "error":
            raise answer
        return [Path(path) for path in answer]

    def stop(self) -> None:
        """The process told to end (it ends at once) and reaped; killed if it does not within 10 s."""
        self.send(None)
        self.pipe.close()
        self.process.join(timeout=10)
        if self.process.is_alive():
            self.process.kill()
            self.process.join()


#: The figures' processes' name (Linux: what ps -o comm, top and psutil's name() show), told from Dask's workers.
PROCESS_NAME = "armcosim-figs"


def _serve(pipe, kind: str) -> None:
    """A figures' process: named PROCESS_NAME, it leaves Ctrl-C and a hang-up to the sweep's process
    (as a worker does: sweeps.worker_setup), which stops it; it lays out its figures when asked, draws
    each sweep it is sent and ends at None or when the sweep's process has gone."""
    _name_process(PROCESS_NAME)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGHUP, signal.SIG_IGN)
    layouts = None
    while True:
        try:
            request = pipe.recv()
        except (EOFError, OSError):
            request = None
        if request is None:
            _exit_at_once()
        what, arguments = request
        if what == "layout":
            try:
                layouts = layout(kind, *arguments)
            except Exception:  # noqa: BLE001 - laid out again as it draws, which reports what fails
                layouts = None
            continue
        drawing, layouts = layouts, None         # each layout is drawn into once
        try:
            answer = ("ok", [str(path) for path in draw_kind(kind, *arguments, layouts=drawing)])
        except Exception as error:  # noqa: BLE001 - raised in the sweep's process
            answer = ("error", error)
        try:
            pipe.send(answer)
        except OSError:                          # the sweep's process has gone: nobody to tell
            _exit_at_once()
        except Exception:  # noqa: BLE001 - an error that does not pickle: its text
            pipe.send(("error", RuntimeError(f"drawing the sweep's figures failed: {answer[1]!r}")))


def _exit_at_once() -> None:
    """End without tearing matplotlib's modules down one by one (tenths of a second the sweep would
    wait for): every figure file is closed already."""
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)


def _name_process(name: str) -> None:
    """prctl(PR_SET_NAME) where there is one (Linux); elsewhere the process keeps the interpreter's name."""
    import ctypes
    import ctypes.util

    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or None, use_errno=True)
        libc.prctl(15, name.encode("ascii"), 0, 0, 0)          # 15: PR_SET_NAME
    except (OSError, AttributeError):
        pass
