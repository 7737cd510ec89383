"""Adversarial: a sweep survives its workers. A worker killed from outside (SIGKILL) with
one and with two workers: its run is retried on a new worker and said so, the others go on, runs.csv
is on disk line by line as runs finish; a run that kills every worker it gets fails alone. Slow:
each case starts a Dask cluster and runs seconds of co-simulation per run."""
from __future__ import annotations

import csv
import os
import subprocess
import tempfile
import time
from pathlib import Path

import psutil
import pytest

from armcosim.sweeps.worker_loss import KILLED_TWICE
from helpers import CLI, PAPER, fmu_arguments
from test_crashes import _crasher_scenario, crasher_fmu  # noqa: F401 - crasher_fmu: a fixture

pytestmark = pytest.mark.slow


def sweep_command(sweep: Path, fmu_dir: Path, out: Path, workers: int) -> list[str]:
    return [*CLI, "sweep", str(sweep), "--workers", str(workers),
            *fmu_arguments(fmu_dir), "--out", str(out)]


def rows(path: Path) -> list[dict]:
    with path.open(newline="") as handle:
        return list(csv.DictReader(handle))


def worker_processes(sweep: psutil.Process, started: str) -> list[psutil.Process]:
    """The Dask worker processes of a local cluster, started as `started` says: "forked" from its fork
    server (armcosim.sweeps.fork_server), or "spawned" by multiprocessing (where the fork server's socket
    path would be too long for AF_UNIX)."""
    servers = [child for child in sweep.children() if "multiprocessing.forkserver" in " ".join(child.cmdline())]
    if started == "forked":
        assert len(servers) == 1, [child.cmdline() for child in sweep.children()]
        return servers[0].children()
    assert servers == []
    from armcosim.sweeps.tail_figures import PROCESS_NAME

    return [child for child in sweep.children(recursive=True)
            if "spawn_main" in " ".join(child.cmdline()) and "resource_tracker" not in " ".join(child.cmdline())
            and child.name() != PROCESS_NAME]                 # the figures' process (sweeps.tail_figures)


@pytest.mark.parametrize("workers, started", [(1, "forked"), (2, "forked"), (1, "spawned")])
def test_a_killed_worker_is_replaced_and_its_run_retried(tmp_path, fmu_dir, workers, started):
    # The trial: with one worker, killing it ended the sweep with a false "the Dask scheduler was lost"
    # and 10 of 96 runs; with two, the retry happened but nothing said so. Six identical runs of 2 s.
    # Forked: $TMPDIR short enough for the fork server's socket (as /tmp is); spawned: 120 characters deep.
    sweep = tmp_path / "same.toml"
    sweep.write_text(f'[sweep]\nscenario = {str(PAPER)!r}\n[set]\n"simulation.stop_time" = 2.0\n'
                     '[grid]\n"plant.model_error" = [0.1, 0.1, 0.1, 0.1, 0.1, 0.1]\n')
    out = tmp_path / "out"
    if started == "forked":
        temporary = Path(tempfile.mkdtemp(prefix="acs-", dir="/tmp"))
    else:
        temporary = tmp_path / ("d" * max(1, 120 - len(str(tmp_path))))
        temporary.mkdir()
    process = subprocess.Popen(sweep_command(sweep, fmu_dir, out, workers), stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, env={**os.environ, "TMPDIR": str(temporary)})
    sweeping = psutil.Process(process.pid)
    deadline = time.monotonic() + 300
    # runs.csv is on disk as runs finish: the first finished run is in it long before the sweep ends.
    while not ((out / "runs.csv").is_file() and len(rows(out / "runs.csv")) >= 1):
        assert process.poll() is None and time.monotonic() < deadline, process.communicate()
        time.sleep(0.05)
    victims = worker_processes(sweeping, started)
    assert len(victims) == workers
    victims[0].kill()
    _, err = process.communicate(timeout=600)
    assert process.returncode == 0, err
    assert "scheduler was lost" not in err and "Traceback" not in err
    table = rows(out / "runs.csv")
    assert [row["run"] for row in table] == [str(index) for index in range(6)]
    assert all(row["outcome"] == "ok" for row in table)
    retried = [row for row in table if row["attempts"] == "2"]
    assert len(retried) == 1, err                  # the run the killed worker was executing
    assert f"run {retried[0]['run']}: its worker process died while running it; retrying it on a fresh worker" in err
    assert "workers lost: 1 run(s) retried after killing their worker" in err
    # The retried run is the same co-simulation: bit for bit the metrics of the others.
    metrics = [{key: value for key, value in row.items() if "[" in key} for row in table]
    assert all(entry == metrics[0] for entry in metrics)
    assert list(temporary.iterdir()) == []          # the session folder, Dask's worker folders in it, went too
    temporary.rmdir()


def test_a_run_that_kills_its_worker_twice_fails_alone_with_one_worker(tmp_path, fmu_dir, crasher_fmu):
    # Mode 1: SIGSEGV in doStep at t = 0.1 s, on every worker that runs it (tests/crasher).
    _crasher_scenario(tmp_path)
    sweep = tmp_path / "crashing.toml"
    sweep.write_text('[sweep]\nscenario = "paper_crasher.toml"\n[set]\n"simulation.stop_time" = 0.3\n'
                     '[grid]\n"crasher.mode" = [0, 1, 0, 0]\n')
    completed = subprocess.run(sweep_command(sweep, fmu_dir, tmp_path / "out", 1), capture_output=True,
                               text=True, timeout=600)
    assert completed.returncode == 1, completed.stderr         # a run failed: the exit code says so
    assert "scheduler was lost" not in completed.stderr and "Traceback" not in completed.stderr
    table = rows(tmp_path / "out" / "runs.csv")
    assert [(row["outcome"], row["attempts"]) for row in table] == [("ok", "1"), ("failed", "2"), ("ok", "1"),
                                                                    ("ok", "1")]
    assert table[1]["error"] == KILLED_TWICE
    assert "run 1: its worker process died while running it; retrying it on a fresh worker" in completed.stderr
    assert "run 1: its worker died again, on the retry: recorded as failed" in completed.stderr


def test_a_run_that_kills_its_worker_after_another_run_of_its_batch_is_blamed_alone(tmp_path, fmu_dir, crasher_fmu):
    # One worker: batches of 1, then 2 runs (sweeps.batches): runs 1 and 2 share a task, run 1 finishes and
    # run 2 (mode 1: SIGSEGV in doStep at t = 0.1 s) kills the worker. The worker's record was rewritten as
    # run 2 started (sweeps.executing), so run 2 alone is retried (and fails again); run 1, whose outcome
    # went with the worker, is submitted again as it was (attempts 1).
    _crasher_scenario(tmp_path)
    sweep = tmp_path / "crashing.toml"
    sweep.write_text('[sweep]\nscenario = "paper_crasher.toml"\n[set]\n"simulation.stop_time" = 0.3\n'
                     '[grid]\n"crasher.mode" = [0, 0, 1, 0, 0, 0]\n')
    completed = subprocess.run(sweep_command(sweep, fmu_dir, tmp_path / "out", 1), capture_output=True,
                               text=True, timeout=600)
    assert completed.returncode == 1, completed.stderr
    assert "Traceback" not in completed.stderr
    table = rows(tmp_path / "out" / "runs.csv")
    assert [(row["outcome"], row["attempts"]) for row in table] == [
        ("ok", "1"), ("ok", "1"), ("failed", "2"), ("ok", "1"), ("ok", "1"), ("ok", "1")]
    assert "run 2: its worker process died while running it; retrying it on a fresh worker" in completed.stderr
    assert "workers lost: 1 run(s) retried after killing their worker (run 2; runs.csv: attempts = 2)" in completed.stderr
