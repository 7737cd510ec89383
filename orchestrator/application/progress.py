"""Running a Master with a progress bar on the terminal (tqdm: a maintained bar beats a hand-made one)."""
from __future__ import annotations

import sys

from armcosim.master.cosimulation import Master


def run_with_progress(master: Master, show_progress: bool | None, label: str, sinks: list | None = None):
    """master.run(sinks=sinks) with a bar on stderr: shown if show_progress, hidden if False, on a terminal
    if None. Returns what master.run returns: the Result, or with sinks a RunSummary."""
    from tqdm import tqdm

    with tqdm(total=master.scenario.step_count, unit="step", desc=label, disable=not show_progress
              if show_progress is not None else None, leave=False, file=sys.stderr) as bar:
        return master.run(progress=bar.update, sinks=sinks)
