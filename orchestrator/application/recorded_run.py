"""A run streamed into its output folder: the run, then the result file, then run.json, written once
for every face that writes a run's folder (`armcosim run`, reproduce's controller runs; the API's
RunResult.write writes its rows from memory, then run.json through record_run too).

stream_run runs the engine with the rows streaming into the result file (and the face's other sinks:
metrics, figure samples, rows in memory); a run that fails keeps its whole rows so far (the writer's
abort), a run stopped by anything else leaves no half file. record_run writes run.json of any outcome.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from collections.abc import Callable

from armcosim.application.progress import run_with_progress
from armcosim.application.run_record import record_and_say, run_record
from armcosim.master.cosimulation import CoSimulationError, Master
from armcosim.master.result import Result, ResultWriter, RunSummary
from armcosim.master.scenario import Scenario


@dataclass(frozen=True)
class RunEnd:
    """How a streamed run ended: its rows, and for a failure the error and the file that keeps them."""

    rows: RunSummary | Result            # every row, or those recorded up to the failure
    error: CoSimulationError | None = None
    kept: Path | None = None             # after a failure: the result file with the whole rows so far
    keep_failed: OSError | None = None   # after a failure: the rows could not be kept (a full disk, say)


def stream_run(master: Master, writer: ResultWriter, sinks: list, show_progress: bool | None, label: str) -> RunEnd:
    """Run `master` with its rows streaming into `writer` and then `sinks`; a progress bar named
    `label` (shown if show_progress, on a terminal if None). Raises nothing of the run itself."""
    try:
        rows = run_with_progress(master, show_progress, label, [writer, *sinks])
    except CoSimulationError as error:
        try:
            return RunEnd(error.result, error, writer.abort())
        except OSError as failure:
            return RunEnd(error.result, error, None, failure)
    except BaseException:
        writer.discard()
        raise
    return RunEnd(rows)


def record_run(path: Path, scenario: Scenario, parameters_used: dict, rows: RunSummary | Result | None,
               error: Exception | None, result_file: str | None, extra: dict | None = None,
               before: Callable[[dict], None] | None = None) -> tuple[bool, str]:
    """run.json of the run at `path`: its inputs, the parameters its FMUs used (as they reported them
    after initialisation: Master.parameters_used), how it ended and
    `extra` (the face's own keys); `before` sees (and may change) the record before it is written (the
    command line's index.html); (written, the words that say where it is or why there is none)."""
    record = {**run_record(scenario, parameters_used, rows, error, result_file), **(extra or {})}
    if before is not None:
        before(record)
    return record_and_say(path, record)
