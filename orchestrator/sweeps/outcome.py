"""The outcome of one run of a sweep: its metrics, or the error that stopped it."""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING

from armcosim.sweeps.spec import SweepRun

if TYPE_CHECKING:           # numpy loads only when a sweep runs
    from armcosim.master.result import Result


@dataclass
class RunOutcome:
    run: SweepRun
    error: str = ""                                   # empty: the run succeeded
    metrics: dict[str, float] = dataclasses.field(default_factory=dict)
    result: Result | None = None                    # only when asked; partial for a failed run
    attempts: int = 1                                 # workers it was started on (2: its first one died)

    @property
    def ok(self) -> bool:
        return not self.error
