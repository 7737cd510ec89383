"""What a run's figures draw and where they go, without matplotlib: the files of the four figures and
the bounded sample of rows they are drawn from.

`armcosim run` needs both in its own process while matplotlib loads in the figure process
(study.figure_process), so this module imports numpy and the master's Result only.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from armcosim.master.result import Result
from armcosim.study.metrics import TrackedJoint

#: The four figures of a run, by file name without its suffix.
FIGURE_NAMES = ("tracking", "tracking_error", "control_torque", "disturbance_estimate")
#: The formats they can be written in: PNG for a look at the run, PDF (vector) for print.
FIGURE_KINDS = ("png", "pdf")
#: Every file a run's figures can write (an output folder clears them all before a new run).
FIGURE_FILES = tuple(f"{name}.{kind}" for name in FIGURE_NAMES for kind in FIGURE_KINDS)
#: Rows a figure draws at most; a longer run is drawn from every k-th row (PlotSample).
PLOT_ROWS = 20_000


def figure_files(kinds: tuple[str, ...]) -> tuple[str, ...]:
    """The files of the four figures in each of `kinds` (a subset of FIGURE_KINDS)."""
    return tuple(f"{name}.{kind}" for name in FIGURE_NAMES for kind in FIGURE_KINDS if kind in kinds)


class PlotSample:
    """A sink of the master keeping the rows the figures of a run of `total_rows` rows draw, in bounded
    memory: every row up to PLOT_ROWS, beyond that every k-th row (k the smallest that keeps at most
    PLOT_ROWS), the first one included. Rows are kept whole, so quantities derived from several
    columns (the tracking error) stay exact at the rows drawn. `result` is the sample as a Result;
    `joints(joints)` the tracked joints to draw it with: when rows are skipped a controller's outputs
    can no longer be paired with the row before (controller_sample_lag), so each is drawn at the row
    that records it, one step (at most 1/20000 of the run) from its instant."""

    def __init__(self, names: list[str], total_rows: int, max_rows: int = PLOT_ROWS) -> None:
        self.every = max(1, -(-total_rows // max_rows))
        self.result = Result.empty(names, -(-total_rows // self.every))
        self._seen = 0                      # rows received so far

    def write(self, time: np.ndarray, values: np.ndarray) -> None:
        first = -self._seen % self.every    # index in this block of the next row to keep
        self.result.write(time[first::self.every], values[first::self.every])
        self._seen += len(time)

    def joints(self, joints: tuple[TrackedJoint, ...]) -> tuple[TrackedJoint, ...]:
        if self.every == 1:
            return joints
        return tuple(dataclasses.replace(joint, sampled_error=None) for joint in joints)
