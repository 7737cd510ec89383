"""runs.csv as the ledger closes it: the lines written as the runs finished, put in run order, are the
bytes write_runs_csv formats from the outcomes (quoted errors with commas, quotes, line breaks and
non-ASCII text included); a file already in run order is left as written; a line a full disk broke
makes the ledger write every run's line again."""
from __future__ import annotations

import math

import pytest

from armcosim.sweeps.ledger import RunsLedger, metric_names, write_runs_csv
from armcosim.sweeps.outcome import RunOutcome
from armcosim.sweeps.spec import load_sweep


def _outcomes(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text('[sweep]\nscenario = "x.toml"\nseed = 3\nsamples = 6\n'
                    '[grid]\n"controller.variant" = [1, 2]\n[random]\n"plant.a" = "uniform(0, 1)"\n')
    spec = load_sweep(path)
    names = metric_names((1, 2))
    outcomes = []
    for run in spec.runs():
        if run.index % 5 == 3:             # failed runs: errors csv must quote, one not ASCII
            error = 'plant.fmu at t = 0.5 s: "diverged", q = [1, 2]\nsecond line' if run.index % 2 else "é ∞ refused"
            outcomes.append(RunOutcome(run, error=error, attempts=2))
        else:
            outcomes.append(RunOutcome(run, metrics={name: (math.inf if i == 3 else 0.1 * run.index + i / 7)
                                                     for i, name in enumerate(names)}))
    return spec, outcomes


@pytest.mark.parametrize("order", ["finished out of order", "in run order"])
def test_closed_ledger_is_write_runs_csv_of_the_runs_in_order(tmp_path, order):
    spec, outcomes = _outcomes(tmp_path)
    finished = outcomes[::-1][3:] + outcomes[::-1][:3] if order == "finished out of order" else outcomes
    ledger = RunsLedger(tmp_path / "runs.csv", spec, (1, 2))
    for outcome in finished:
        ledger.add(outcome)
    written, inode = (tmp_path / "runs.csv").read_bytes(), (tmp_path / "runs.csv").stat().st_ino
    assert ledger.close() == tmp_path / "runs.csv"
    expected = write_runs_csv(tmp_path / "expected" / "runs.csv", spec, outcomes, (1, 2)).read_bytes()
    assert (tmp_path / "runs.csv").read_bytes() == expected
    assert [outcome.run.index for outcome in ledger.outcomes] == list(range(len(outcomes)))
    assert (written == expected) == (order == "in run order")       # the lines did move
    assert ((tmp_path / "runs.csv").stat().st_ino == inode) == (order == "in run order")   # else not rewritten
    assert b'"plant.fmu at t = 0.5 s: ""diverged"", q = [1, 2]\nsecond line"' in expected
    assert "é ∞ refused".encode() in expected
    assert not list(tmp_path.glob(".*"))                              # no hidden file left behind


def test_a_line_a_full_disk_broke_is_written_again(tmp_path, monkeypatch):
    spec, outcomes = _outcomes(tmp_path)
    ledger = RunsLedger(tmp_path / "runs.csv", spec, (1, 2))
    for outcome in outcomes[6:]:
        ledger.add(outcome)
    real_flush = ledger._file.flush

    def full_disk() -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(ledger._file, "flush", full_disk)
    with pytest.raises(OSError):
        ledger.add(outcomes[0])                  # its line stays in the file's buffer, maybe half written
    monkeypatch.setattr(ledger._file, "flush", real_flush)
    ledger.close()
    expected = write_runs_csv(tmp_path / "expected" / "runs.csv", spec, [outcomes[0], *outcomes[6:]], (1, 2))
    assert (tmp_path / "runs.csv").read_bytes() == expected.read_bytes()
