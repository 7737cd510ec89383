"""Adversarial: SIGHUP is a stop like SIGTERM, a signal during start-up ends the command
at once without a traceback, a signal after a complete run leaves exit 0, and no temporary file
outlives its command (a SIGKILLed one's are removed by the next command)."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest

from armcosim.cli.main import main
from armcosim.master.result import read_csv
from armcosim.application.scratch import PREFIX
from safety_helpers import common
from helpers import CLI, fmu_arguments


def start(words: list[str], temporary: Path) -> subprocess.Popen:
    return subprocess.Popen([*CLI, *words], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "TMPDIR": str(temporary), "MPLBACKEND": "Agg"})


def wait_for(condition, process: subprocess.Popen, timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.01)


def sessions(temporary: Path) -> list[Path]:
    return sorted(temporary.glob(f"{PREFIX}*"))


def long_run(fmu_dir: Path, out: Path) -> list[str]:
    # 600 s of simulated time: minutes of wall time, so the signal always arrives mid-run.
    return ["run", "--stop", "600", *fmu_arguments(fmu_dir), "--figures", "none",
            "--out", str(out)]


def mid_run(tmp_path: Path, fmu_dir: Path, rows_bytes: int) -> tuple[subprocess.Popen, Path, Path, Path]:
    """(process, output folder, its TMPDIR, the hidden result file) of a long run once it has
    written `rows_bytes` of rows."""
    out, temporary = tmp_path / "out", tmp_path / "tmp"
    temporary.mkdir()
    process = start(long_run(fmu_dir, out), temporary)
    partial = out / ".result.csv.partial"
    wait_for(lambda: partial.is_file() and partial.stat().st_size > rows_bytes, process)
    return process, out, temporary, partial


def test_sighup_stops_a_run_like_sigterm_and_keeps_its_results(tmp_path, fmu_dir):
    # The trial: a closed terminal killed `run` with no result.csv and no run.json.
    process, out, temporary, partial = mid_run(tmp_path, fmu_dir, 100_000)
    process.send_signal(signal.SIGHUP)
    _, err = process.communicate(timeout=120)
    assert process.returncode == 129, err
    assert "interrupted by SIGHUP at t = " in err and "Traceback" not in err
    record = json.loads((out / "run.json").read_text())
    assert record["outcome"]["status"] == "interrupted" and record["outcome"]["signal"] == "SIGHUP"
    assert record["files"] == ["index.html", "result.csv", "run.json"]
    assert all((out / name).is_file() for name in record["files"])
    assert read_csv(out / "result.csv").rows == record["outcome"]["rows"] > 0
    assert not partial.exists() and sessions(temporary) == []


def test_a_signal_during_start_up_ends_the_command_at_once_without_a_traceback(tmp_path, fmu_dir):
    # The trial: SIGINT during start-up printed a traceback; SIGINT and SIGTERM were ignored while a
    # big file was read. The signal is sent as soon as the command has made its temporary folder,
    # while it reads the scenario and checks the FMUs.
    temporary = tmp_path / "tmp"
    temporary.mkdir()
    for number in (signal.SIGINT, signal.SIGTERM):
        process = start(long_run(fmu_dir, tmp_path / "out"), temporary)
        wait_for(lambda: sessions(temporary), process)
        process.send_signal(number)
        _, err = process.communicate(timeout=60)
        assert process.returncode == 128 + number, err
        assert "Traceback" not in err and f"interrupted by {signal.Signals(number).name}" in err
        assert sessions(temporary) == []


def test_a_signal_after_the_run_completed_leaves_exit_0(tmp_path, fmu_dir, monkeypatch, capsys):
    # SIGTERM arrives while the table is computed, after the last step: the results are complete, the
    # figures are not drawn (said), and the exit code stays 0.
    import armcosim.study.metrics as metrics

    table = metrics.metrics_table

    def table_then_signal(*arguments, **options):
        os.kill(os.getpid(), signal.SIGTERM)
        return table(*arguments, **options)

    monkeypatch.setattr(metrics, "metrics_table", table_then_signal)
    assert main(["run", *common(fmu_dir), "--out", str(tmp_path / "out")]) == 0
    assert "SIGTERM after the run completed: figures not drawn" in capsys.readouterr().err
    record = json.loads((tmp_path / "out" / "run.json").read_text())
    assert record["outcome"]["status"] == "complete" and record["files"] == ["index.html", "result.csv", "run.json"]
    assert sorted(path.name for path in (tmp_path / "out").iterdir()) == [".armcosim.lock", "index.html", "result.csv",
                                                                          "run.json"]


@pytest.mark.slow
def test_what_a_sigkilled_run_left_is_removed_by_the_next_command(tmp_path, fmu_dir):
    process, out, temporary, partial = mid_run(tmp_path, fmu_dir, 10_000)
    (left,) = sessions(temporary)
    assert any(left.rglob("*.so"))                      # the FMUs unpacked there
    process.kill()
    process.communicate(timeout=60)
    assert left.is_dir() and partial.is_file()          # SIGKILL: nothing could be cleaned up
    again = subprocess.run([*CLI, "run", *common(fmu_dir), "--figures", "none",
                            "--out", str(out)], capture_output=True, text=True, timeout=300,
                           env={**os.environ, "TMPDIR": str(temporary)})
    assert again.returncode == 0, again.stderr
    assert sessions(temporary) == [] and list(temporary.iterdir()) == []
    assert sorted(path.name for path in out.iterdir()) == [".armcosim.lock", "index.html", "result.csv", "run.json"]
