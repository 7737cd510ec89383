"""runs.csv, written as the runs finish: whatever stops the sweep, the runs finished are in it.

`RunsLedger(path, spec)` writes the header at once and appends one flushed line per finished run, in
the order they finish (so a sweep killed outright still leaves them on disk); `close()` puts the
file in run order, whole under a hidden name and then renamed. It keeps where each line starts (a
number per run, not its text: the sweep holds every run) and moves the lines written rather than
formatting the 10,000 rows of a large sweep again after its last one (a tenth to four tenths of a
second of its process then); a file already in run order stays as it is. The columns: run, sample, seed, every
varied value, outcome, attempts (how many workers the run was started on: 2 when its first worker
died running it), every metric, error.
"""
from __future__ import annotations

import csv
import os
from array import array
from itertools import accumulate
from pathlib import Path

from armcosim.master.result import partial_path
from armcosim.study.metrics import JOINTS
from armcosim.sweeps.outcome import RunOutcome
from armcosim.sweeps.spec import SweepSpec


def metric_names(joints: tuple[int, ...] = JOINTS) -> list[str]:
    """The metric columns of runs.csv: every field of armcosim.study.metrics.JointMetrics per joint
    (the base scenario's tracked joints, armcosim.sweeps.joints; the paper's two by default)."""
    import dataclasses

    from armcosim.study.metrics import JointMetrics

    return [f"{field.name}[{joint}]" for joint in joints
            for field in dataclasses.fields(JointMetrics) if field.name != "joint"]


class RunsLedger:
    def __init__(self, path: Path, spec: SweepSpec, joints: tuple[int, ...] = JOINTS) -> None:
        self.path = Path(path)
        self.spec = spec
        self.joints = joints
        self.metrics = metric_names(joints)
        self.outcomes: list[RunOutcome] = []
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = self.path.open("w", newline="")
        self._writer = csv.writer(self._file)
        self._header_length = self._writer.writerow(_header(spec, self.metrics))
        self._lengths = array("q")                  # each line's length in characters, once it is on disk
        self._file.flush()

    def add(self, outcome: RunOutcome) -> None:
        """A finished run: its line is on disk when this returns."""
        self.outcomes.append(outcome)
        length = self._writer.writerow(_row(self.spec, self.metrics, outcome))
        self._file.flush()
        self._lengths.append(length)

    def close(self) -> Path:
        """runs.csv in run order, whole: the lines written, put in run order (or, when a line could not
        be written, every run's line again: write_runs_csv)."""
        self._file.close()
        order = sorted(range(len(self.outcomes)), key=lambda position: self.outcomes[position].run.index)
        written = len(self._lengths) == len(self.outcomes)      # else a full disk broke a line
        self.outcomes = [self.outcomes[position] for position in order]
        if not written:
            return write_runs_csv(self.path, self.spec, self.outcomes, self.joints)
        if order == list(range(len(order))):
            return self.path
        with self.path.open(newline="") as handle:
            text = handle.read()
        starts = list(accumulate(self._lengths, initial=self._header_length))
        hidden = partial_path(self.path)
        with hidden.open("w", newline="") as handle:
            handle.write(text[:self._header_length])
            handle.writelines(text[starts[position]:starts[position + 1]] for position in order)
        os.replace(hidden, self.path)
        return self.path


def write_runs_csv(path: Path, spec: SweepSpec, outcomes: list[RunOutcome], joints: tuple[int, ...] = JOINTS) -> Path:
    """runs.csv of these outcomes in their order, whole (written under a hidden name, then renamed)."""
    metrics = metric_names(joints)
    path.parent.mkdir(parents=True, exist_ok=True)
    hidden = partial_path(path)
    with hidden.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(_header(spec, metrics))
        writer.writerows(_row(spec, metrics, outcome) for outcome in outcomes)
    os.replace(hidden, path)
    return path


def _header(spec: SweepSpec, metrics: list[str]) -> list[str]:
    return ["run", "sample", "seed", *spec.varied_keys, "outcome", "attempts", *metrics, "error"]


def _row(spec: SweepSpec, metrics: list[str], outcome: RunOutcome) -> list:
    run = outcome.run
    return [run.index, run.sample, "" if spec.seed is None else spec.seed,
            *(run.values[key] for key in spec.varied_keys), "ok" if outcome.ok else "failed", outcome.attempts,
            *(repr(outcome.metrics[name]) if outcome.ok else "" for name in metrics), outcome.error]
