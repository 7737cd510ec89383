"""How a sweep's runs go to the workers: in batches, a few at a time, sized as the runs go.

One Dask task costs a worker about 5 ms and the submitting process (which hosts the local cluster's
scheduler) about as much again (far more on a loaded machine), a third of a native 10 s run; so a
task runs a batch of runs, one after the other in its worker, and returns their outcomes together.
The first batch per worker is one run, so the first rows come as soon as a worker is up; the sizes
then double per round of batches, up to what takes about BATCH_SECONDS of a worker's CPU time (from
the run times measured so far) and at most MAX_BATCH runs, so a worker that dies loses at most that
much and the rows arrive in steady steps; and the sweep's last batches are small enough to end
together (never more than a share of what is left per worker). Two seconds rather than one halve
what the tasks cost per run (their 8 to 11 ms of CPU over the worker, the scheduler and the client,
measured per task with the machine otherwise busy: 0.15 ms per native 10 s run at 64 runs a batch,
0.08 at 128), at the price of two seconds of runs lost with a dead worker and rows in two-second steps.

Submission is lazy: only IN_FLIGHT_PER_WORKER batches per worker are submitted at a time (one
running, one waiting at the scheduler so that the worker never idles), and the next one is cut when
one comes back, so the scheduler and the client hold a few tasks, not ten thousand.
"""
from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterable

from armcosim.sweeps.spec import SweepRun

#: The worker CPU time a batch is cut to take (s).
BATCH_SECONDS = 2.0
#: The most runs in one batch.
MAX_BATCH = 128
#: Batches submitted per worker at a time.
IN_FLIGHT_PER_WORKER = 2


class BatchQueue:
    """The runs not submitted yet, cut into batches: `take(workers)` the next one."""

    def __init__(self, runs: Iterable[SweepRun]) -> None:
        self._runs = deque(runs)
        self._seconds = 0.0                  # measured run time (worker side) so far
        self._measured = 0                   # runs it covers
        self._taken = 0                      # batches cut so far

    def __len__(self) -> int:
        return len(self._runs)

    def again(self, run: SweepRun) -> None:
        """A run to go again as it was (its worker was lost with it not at fault): first in line."""
        self._runs.appendleft(run)

    def measured(self, runs: int, seconds: float) -> None:
        """Runs came back having taken `seconds` of their worker's time together."""
        self._seconds += seconds
        self._measured += runs

    def size(self, workers: int) -> int:
        """Runs in the next batch."""
        workers = max(1, workers)
        ramp = 2 ** min(self._taken // workers, 16)
        if self._measured:
            per_run = max(self._seconds / self._measured, 1e-6)
            ramp = min(ramp, max(1, int(BATCH_SECONDS / per_run)))
        share = max(1, math.ceil(len(self._runs) / (IN_FLIGHT_PER_WORKER * workers)))
        return min(MAX_BATCH, ramp, share)

    def take(self, workers: int) -> list[SweepRun]:
        batch = [self._runs.popleft() for _ in range(min(self.size(workers), len(self._runs)))]
        self._taken += 1
        return batch
