"""The progress bar of a sweep: runs done of all, how many failed and how many were retried, the rate
and the time left (tqdm's estimate from the rate so far), on stderr.

    sweep:  41%|████▏     | 4100/10000 [03:52<05:35, 17.6 runs/s, failed=2, retried=1]

The runner tells it each finished run or batch of runs (`finished`) and each run submitted again after its worker
died (`retried`); whatever retry policy the runner has calls the same hook.
"""
from __future__ import annotations

import sys

from armcosim.sweeps.outcome import RunOutcome

BAR_FORMAT = "{desc}: {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} [{elapsed}<{remaining}, {rate_fmt}{postfix}]"


class SweepProgress:
    """A tqdm bar over the sweep's runs (show: True, False, or None for "only on a terminal")."""

    def __init__(self, total: int, show: bool | None) -> None:
        from tqdm import tqdm

        self.failed = self.retried_runs = 0
        self.bar = tqdm(total=total, unit=" runs", desc="sweep", bar_format=BAR_FORMAT, file=sys.stderr,
                        disable=not show if show is not None else None)
        self._postfix()

    def _postfix(self) -> None:
        self.bar.set_postfix_str(f"failed={self.failed}, retried={self.retried_runs}", refresh=False)

    def finished(self, outcome: RunOutcome | list[RunOutcome]) -> None:
        """A run, or a batch of runs, finished."""
        outcomes = outcome if isinstance(outcome, list) else [outcome]
        self.failed += sum(not each.ok for each in outcomes)
        self._postfix()
        self.bar.update(len(outcomes))

    def retried(self, runs: int = 1) -> None:
        if not runs:
            return
        self.retried_runs += runs
        self._postfix()
        self.bar.refresh()

    def __enter__(self) -> SweepProgress:
        return self

    def __exit__(self, *exc) -> None:
        self.bar.close()
