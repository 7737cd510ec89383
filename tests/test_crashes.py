"""Nothing lost, nothing crashes: signals, exceptions in every FMU callback, crashing sweeps, full disks.

Every case runs in fresh subprocesses, as a user or a batch system would run armcosim, and each
process must end with the exit code of its case, never by a signal (a negative return code).
Cases marked `repeated` run ARMCOSIM_REPEATS times (default 3; the full count is 50): the first process
in the default run, the others in the slow set (helpers.FRESH_PROCESSES).
"""
from __future__ import annotations

import csv
import json
import math
import os
import resource
import signal
import socket
import subprocess
import sys
import time
import zipfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pandas as pd
import pytest

from armcosim.master.result import read_csv

from helpers import CLI, FRESH_PROCESSES, PAPER, ROOT, fmu_arguments

PROBE = Path(__file__).with_name("callback_probe.py")
CRASHER = Path(__file__).parent / "crasher" / "armcosim_test_crasher.py"


def _command(*words: str) -> list[str]:
    return [*CLI, *words]


def _run_options(fmu_dir: Path, out: Path) -> list[str]:
    return [*fmu_arguments(fmu_dir), "--out", str(out)]


def _wait_for(condition, timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.05)


def _whole_rows(path: Path) -> int:
    """The data rows of a CSV file, asserting that every one is whole (the header's columns, all numbers)."""
    with path.open() as handle:
        lines = handle.read().split("\n")
    assert lines[-1] == "", "the file ends inside a row"
    columns = len(lines[0].split(","))
    for line in lines[1:-1]:
        fields = line.split(",")
        assert len(fields) == columns and all(math.isfinite(float(field)) for field in fields), line
    return len(lines) - 2


# ----- SIGINT and SIGTERM ------------------------------------------------------------------------
def _interrupt_run(fmu_dir: Path, root: Path, signum: int) -> tuple[subprocess.CompletedProcess, Path, Path]:
    """`armcosim run --stop 30`, signalled once rows are streaming: SIGINT to the process group (as
    Ctrl-C does), SIGTERM to the process (as a batch scheduler does)."""
    out, scratch = root / "out", root / "tmp"
    scratch.mkdir(parents=True)
    process = subprocess.Popen(_command("run", str(PAPER), "--stop", "30", *_run_options(fmu_dir, out)), cwd=ROOT,
                               env={**os.environ, "TMPDIR": str(scratch)}, start_new_session=True,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    partial = out / ".result.csv.partial"
    _wait_for(lambda: partial.exists() and partial.stat().st_size > 50_000 or process.poll() is not None)
    if signum == signal.SIGINT:
        os.killpg(process.pid, signum)
    else:
        process.send_signal(signum)
    stdout, stderr = process.communicate(timeout=120)
    return subprocess.CompletedProcess(process.args, process.returncode, stdout, stderr), out, scratch


@pytest.mark.repeated
@pytest.mark.parametrize("processes", FRESH_PROCESSES)
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_signal_stops_a_run_at_a_communication_point_in_fresh_processes(processes, tmp_path, fmu_dir, signum):
    with ThreadPoolExecutor(max_workers=2) as pool:
        outcomes = list(pool.map(lambda i: _interrupt_run(fmu_dir, tmp_path / str(i), signum), range(processes)))
    name = signal.Signals(signum).name
    for completed, out, scratch in outcomes:
        assert completed.returncode == 128 + signum, f"exit {completed.returncode}: {completed.stderr}"
        # One line to the user, no traceback.
        lines = completed.stderr.splitlines()
        assert len(lines) == 1 and lines[0].startswith(f"paper: interrupted by {name} at t = "), completed.stderr
        outcome = json.loads((out / "run.json").read_text())["outcome"]
        assert outcome["status"] == "interrupted" and outcome["signal"] == name
        assert 0 < outcome["last_time"] < 30.0 and outcome["rows"] == round(outcome["last_time"] / 1e-3) + 1
        assert f"at t = {outcome['last_time']:.9g} s; {outcome['rows']} rows in " in lines[0]
        # result.csv holds every row up to the last communication point, each one whole.
        assert _whole_rows(out / "result.csv") == outcome["rows"]
        assert read_csv(out / "result.csv").time[-1] == outcome["last_time"]
        assert sorted(p.name for p in out.iterdir()) == [".armcosim.lock", "index.html", "result.csv", "run.json"]
        assert not any(scratch.iterdir()), "the extracted FMUs were left in the temporary folder"


def test_sigterm_stops_reproduce_keeping_the_runs_done(tmp_path, fmu_dir):
    out = tmp_path / "out"
    process = subprocess.Popen(_command("reproduce", str(PAPER), "--stop", "30", *_run_options(fmu_dir, out)),
                               cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    partial = out / ".controller1_result.csv.partial"
    _wait_for(lambda: partial.exists() and partial.stat().st_size > 50_000 or process.poll() is not None)
    process.send_signal(signal.SIGTERM)
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 143, stderr
    assert stderr.splitlines()[-1].startswith("controller 1: interrupted by SIGTERM at t = ") and "Traceback" not in stderr
    outcome = json.loads((out / "controller1_run.json").read_text())["outcome"]
    assert outcome["status"] == "interrupted"
    assert _whole_rows(out / "controller1_result.csv") == outcome["rows"]
    assert not (out / "table1.csv").exists() and not (out / "controller2_result.csv").exists()


SLOW_SWEEP = f"""
[sweep]
scenario = {str(PAPER)!r}
[set]
"simulation.stop_time" = 2.0
[grid]
"controller.variant" = [1, 2, 3, 4, 1, 2, 3, 4]
"""


# slow: a real 2-worker sweep (about 6 s)
@pytest.mark.slow
def test_sigint_stops_a_sweep_keeping_every_finished_run(tmp_path, fmu_dir):
    sweep = tmp_path / "slow.toml"
    sweep.write_text(SLOW_SWEEP)
    out = tmp_path / "out"
    process = subprocess.Popen(_command("sweep", str(sweep), "--workers", "2", "--save-results",
                                        *_run_options(fmu_dir, out)),
                               cwd=ROOT, start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True)
    _wait_for(lambda: _finished_runs(out) or process.poll() is not None, timeout=300)
    os.killpg(process.pid, signal.SIGINT)                      # Ctrl-C: the workers get it too
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 130, stderr
    said = [line for line in stderr.splitlines() if not line.startswith("Dask dashboard: http://")]
    assert said == [line for line in said if line.startswith("slow: interrupted by SIGINT; runs.csv holds")]
    with (out / "runs.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert 1 <= len(rows) < 8 and all(row["outcome"] == "ok" for row in rows)
    # results.parquet holds the rows of every run finished before the signal
    assert {int(row["run"]) for row in rows} <= set(pd.read_parquet(out / "results.parquet", columns=["run"])["run"])
    _wait_for(lambda: not _session_processes(process.pid), timeout=30)   # no worker left behind


def _finished_runs(out: Path) -> int:
    """Runs in runs.csv so far (a line each, written as it finishes)."""
    try:
        return max(0, len((out / "runs.csv").read_text().splitlines()) - 1)
    except OSError:
        return 0


def _session_processes(session: int) -> list[int]:
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                if os.getsid(int(entry.name)) == session:
                    found.append(int(entry.name))
            except (ProcessLookupError, PermissionError):
                pass
    return found


# ----- exceptions in every kind of FMU callback ------------------------------------------------
TRAJECTORY_OVERFLOW = {"angular_frequency[1]": 1e295, "phase[1]": 1.7976931348623157e308}
#: case -> (FMU, parameters, what the FMU logs with status error)
CALLBACK_CASES = {
    "getReal of an unknown value reference": ("TwoLinkArm.fmu", {}, "fmi2GetReal: 99999 is not the value reference of a Real variable"),
    "getInteger of a Real": ("TwoLinkArm.fmu", {}, "fmi2GetInteger: 20 is not the value reference of an Integer variable"),
    "getBoolean of a Real": ("TwoLinkArm.fmu", {}, "fmi2GetBoolean: 20 is not the value reference of a Boolean variable"),
    "getString of a Real": ("TwoLinkArm.fmu", {}, "fmi2GetString: 20 is not the value reference of a String variable"),
    "setReal of an unknown value reference": ("TwoLinkArm.fmu", {}, "fmi2SetReal: 99999 is not the value reference of a Real parameter or input"),
    "setInteger of a Real": ("TwoLinkArm.fmu", {}, "fmi2SetInteger: 18 is not the value reference of an Integer parameter or input"),
    "setBoolean of a Real": ("TwoLinkArm.fmu", {}, "fmi2SetBoolean: 18 is not the value reference of a Boolean parameter or input"),
    "setString of a Real": ("TwoLinkArm.fmu", {}, "fmi2SetString: 18 is not the value reference of a String parameter or input"),
    "getReal of outputs whose model raises": ("SineTrajectory.fmu", TRAJECTORY_OVERFLOW,
                                              "failed: ValueError: math domain error (sine.py"),
    "state: not JSON": ("TwoLinkArm.fmu", {}, "could not restore the FMU state: the serialized state is not readable"),
    "state: a list": ("TwoLinkArm.fmu", {}, "could not restore the FMU state: the state is a list, not a dict"),
    "state: a key missing": ("TwoLinkArm.fmu", {}, "could not restore the FMU state: the state has the keys"),
    "state: a parameter that is a string": ("TwoLinkArm.fmu", {}, "= 'fast' is not a number"),
    "state: adaptive gains as a table": ("FoNftsmController.fmu", {}, "state.law.k1_hat must be a list"),
    "state: torque of the wrong length": ("TwoLinkArm.fmu", {}, "state.tau must be a list of 2 numbers"),
    "state: inputs of the wrong type": ("FoNftsmController.fmu", {}, "state.inputs.q must be a list"),
}


def _probe(fmu_dir: Path, case: str) -> subprocess.CompletedProcess:
    fmu, parameters, _ = CALLBACK_CASES[case]
    return subprocess.run([sys.executable, str(PROBE), str(fmu_dir / fmu), case, json.dumps(parameters)],
                          cwd=ROOT / "tests", capture_output=True, text=True, timeout=120)


@pytest.mark.repeated
@pytest.mark.parametrize("processes", FRESH_PROCESSES)
@pytest.mark.parametrize("case", CALLBACK_CASES)
def test_exception_in_a_callback_is_contained_and_logged_in_fresh_processes(processes, fmu_dir, case):
    with ThreadPoolExecutor(max_workers=2) as pool:
        outcomes = list(pool.map(lambda _: _probe(fmu_dir, case), range(processes)))
    for completed in outcomes:
        assert completed.returncode == 0, f"probe ended with {completed.returncode}: {completed.stderr[-2000:]}"
        report = json.loads(completed.stdout)
        # The call returns fmi2Error (3): armcosim's wrapper checks the value references before Python
        # is called, and a slave's error (its exception contained) is the call's status; the cause is
        # logged with status error, and the instance refuses every later step (fmi2Discard, 2).
        assert report["call"] == 3 and report["step"] == 2 and report["terminate"] == "ok", report
        errors = [text for status, text in report["messages"] if status == 3]
        assert any(CALLBACK_CASES[case][2] in text for text in errors), errors
        refused = [text for status, text in report["messages"] if status == 2]     # logged as it returns
        assert refused[-1] == "step at t = 0.001 refused: an earlier error stopped this instance"


def _overflowing_trajectory(tmp_path: Path) -> Path:
    # sin(w t + phase) with phase the largest double: w t = 1e292 at t = 0.001 s pushes the angle to
    # inf and math.sin raises, inside the getReal that reads the outputs after the first step.
    path = tmp_path / "overflow.toml"
    path.write_text('[simulation]\nstop_time = 0.01\nstep_size = 0.001\n[instances.trajectory]\n'
                    'fmu = "SineTrajectory.fmu"\n[instances.trajectory.parameters]\n'
                    + "".join(f'"{key}" = {value!r}\n' for key, value in TRAJECTORY_OVERFLOW.items()))
    return path


@pytest.mark.repeated
@pytest.mark.parametrize("processes", FRESH_PROCESSES)
def test_getter_exception_during_a_run_stops_it_naming_the_call_in_fresh_processes(processes, tmp_path, fmu_dir):
    scenario = _overflowing_trajectory(tmp_path)

    def run(index: int) -> subprocess.CompletedProcess:
        # No figures: the failed run draws none, but asking for them imports matplotlib (half a run's time)
        return subprocess.run(_command("run", str(scenario), "--figures", "none",
                                       *_run_options(fmu_dir, tmp_path / str(index))),
                              cwd=ROOT, capture_output=True, text=True, timeout=120)

    with ThreadPoolExecutor(max_workers=2) as pool:
        runs = list(pool.map(run, range(processes)))
    for index, completed in enumerate(runs):
        assert completed.returncode == 1, f"exit {completed.returncode} (negative: a signal): {completed.stderr}"
        assert ("error: FMU 'trajectory' (SineTrajectory.fmu) failed in the value exchange after doStep at t = 0 s: "
                "fmi2GetReal of value reference(s) 8, 9, 10, 11, 12, 13 failed: ValueError: math domain error") \
            in completed.stderr
        # The row of t = 0.001 s could not be read: result.csv ends at t = 0.
        assert read_csv(tmp_path / str(index) / "result.csv").rows == 1


# ----- sweeps whose runs crash their workers ---------------------------------------------------
@pytest.fixture(scope="module")
def crasher_fmu(tmp_path_factory, fmu_dir) -> Path:
    from pythonfmu.builder import FmuBuilder

    FmuBuilder.build_FMU(CRASHER, dest=fmu_dir)
    return fmu_dir / "ArmcosimTestCrasher.fmu"


def _crasher_scenario(directory: Path) -> Path:
    text = PAPER.read_text()
    order = 'order = ["controller", "plant", "trajectory"]'
    assert order in text and "[connections]" in text
    text = text.replace(order, 'order = ["controller", "plant", "trajectory", "crasher"]').replace(
        "[connections]", '[instances.crasher]\nfmu = "ArmcosimTestCrasher.fmu"\n\n[connections]', 1)
    path = directory / "paper_crasher.toml"
    path.write_text(text)
    return path


@pytest.mark.slow                 # a Dask sweep whose workers die and are replaced: about a minute on a loaded machine
def test_crashing_runs_never_fail_other_runs_of_a_sweep(tmp_path, fmu_dir, crasher_fmu):
    # Modes (tests/crasher): 1 SIGSEGV in doStep at t = 0.1 s, 3 an exception escaping getReal there.
    _crasher_scenario(tmp_path)
    sweep = tmp_path / "crashing.toml"
    sweep.write_text('[sweep]\nscenario = "paper_crasher.toml"\n[set]\n"simulation.stop_time" = 0.3\n'
                     '[grid]\n"crasher.mode" = [0, 1, 0, 3]\n')
    out = tmp_path / "out"
    # --save-results: the runs record every output, so the crasher's (connected to nothing, read by no
    # metric) are read through getReal; without it a sweep reads only what its metrics need
    completed = subprocess.run(_command("sweep", str(sweep), "--workers", "2", "--save-results",
                                        *_run_options(fmu_dir, out)),
                               cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert completed.returncode == 1, completed.stderr          # some runs failed: the exit code says so
    assert "Traceback" not in completed.stderr
    with (out / "runs.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert [row["outcome"] for row in rows] == ["ok", "failed", "ok", "failed"]
    assert rows[1]["error"].startswith("its worker process died while running it, also when retried on a fresh worker")
    # armcosim's wrapper turns the exception into fmi2Error and the run fails with the FMU's message;
    # pythonfmu's own binary (no C compiler) took a fatal path that corrupts the heap, and the worker
    # died (twice, on a fresh worker too); either way it is recorded with its own cause.
    assert ("RuntimeError('getReal fails on purpose')" in rows[3]["error"] and "FMU 'crasher'" in rows[3]["error"]) \
        or rows[3]["error"].startswith("its worker process died while running it, also when retried")
    # The good runs are the same scenario: bit-identical metrics, whichever worker and neighbours they had.
    metrics = [{key: value for key, value in row.items() if "[" in key and key != "crasher.mode"} for row in rows]
    assert metrics[0] == metrics[2] and math.isfinite(float(metrics[0]["rmse[1]"]))


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


# slow: waits out a lost scheduler's time-out (about 15 s)
@pytest.mark.slow
def test_missing_or_lost_scheduler_ends_the_sweep_with_runs_csv_kept(tmp_path, fmu_dir):
    sweep = tmp_path / "slow.toml"
    sweep.write_text(SLOW_SWEEP)
    address = f"tcp://127.0.0.1:{_free_port()}"
    missing = subprocess.run(_command("sweep", str(sweep), "--scheduler", address,
                                      *_run_options(fmu_dir, tmp_path / "missing")),
                             cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert missing.returncode == 2
    assert missing.stderr.startswith(f"error: --scheduler {address}: no Dask scheduler answered within 10 s")
    dask = [sys.executable, "-m", "distributed.cli"]
    scheduler = subprocess.Popen([*dask[:2], "distributed.cli.dask_scheduler", "--port", address.rsplit(":", 1)[1],
                                  "--no-dashboard"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    worker = subprocess.Popen([*dask[:2], "distributed.cli.dask_worker", address, "--nthreads", "1",
                               "--no-dashboard"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    out = tmp_path / "out"
    try:
        sweep_process = subprocess.Popen(_command("sweep", str(sweep), "--scheduler", address, "--save-results",
                                                  *_run_options(fmu_dir, out)),
                                         cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        _wait_for(lambda: _finished_runs(out) or sweep_process.poll() is not None, timeout=300)
        scheduler.kill()
        _, stderr = sweep_process.communicate(timeout=120)
    finally:
        for process in (scheduler, worker):
            process.kill()
            process.wait()
    assert sweep_process.returncode == 1, stderr
    # the first error line says what happened (before it: the dashboard's address; distributed may
    # log the closed connections it saw, the scheduler having been killed under it)
    errors = [line for line in stderr.splitlines() if line.startswith("error:")]
    assert errors and errors[0].startswith("error: slow: the Dask scheduler was lost"), stderr
    assert "runs.csv holds the " in errors[0]
    with (out / "runs.csv").open() as handle:
        assert 1 <= len(list(csv.DictReader(handle))) < 8


# ----- the output folder --------------------------------------------------------------------
def _limit_file_size() -> None:
    resource.setrlimit(resource.RLIMIT_FSIZE, (1_000_000, resource.RLIM_INFINITY))


def test_a_write_that_fails_mid_run_keeps_whole_rows_and_says_so(tmp_path, fmu_dir):
    # A file-size limit of 1 MB stands for a full disk: the write fails with an OSError mid-run.
    out = tmp_path / "out"
    completed = subprocess.run(_command("run", str(PAPER), "--figures", "none", *_run_options(fmu_dir, out)), cwd=ROOT,
                               capture_output=True, text=True, timeout=120, preexec_fn=_limit_file_size)
    assert completed.returncode == 1, completed.stderr
    assert "error: writing the results failed at t = " in completed.stderr and "File too large" in completed.stderr
    outcome = json.loads((out / "run.json").read_text())["outcome"]
    assert outcome["status"] == "partial" and outcome["failed_in"] == "output"
    assert _whole_rows(out / "result.csv") == outcome["rows"] > 0
    assert not (out / ".result.csv.partial").exists()


def test_a_run_that_an_fmu_crashes_says_so_and_keeps_the_rows_written(tmp_path, fmu_dir, crasher_fmu):
    # The trial: the CLI died silently on an FMU that crashed the process: no message, no run.json, its
    # temporary folder left. The crash (SIGSEGV in doStep at t = 1.5 s) kills the forked child only.
    scenario = _crasher_scenario(tmp_path)
    out, temp = tmp_path / "out", tmp_path / "temp"
    temp.mkdir()
    completed = subprocess.run(_command("run", str(scenario), "--set", "crasher.mode=1", "--set", "crasher.at=1.5",
                                        "--stop", "2", "--figures", "none", *_run_options(fmu_dir, out)),
                               cwd=tmp_path, capture_output=True, text=True, timeout=300,
                               env={**os.environ, "TMPDIR": str(temp)})
    assert completed.returncode == 1, completed.stderr
    assert "Traceback" not in completed.stderr
    # The rows reach the file in blocks of 1024 (t = 0 to 1.023 s): the crash came at or after the last.
    assert "killed the co-simulation process with SIGSEGV while the FMUs (controller, plant, trajectory, crasher) " \
           "stepped, at or after t = 1.023 s" in completed.stderr, completed.stderr
    outcome = json.loads((out / "run.json").read_text())["outcome"]
    assert outcome["status"] == "partial" and outcome["failed_in"] == "doStep" and "SIGSEGV" in outcome["error"]
    assert _whole_rows(out / "result.csv") == outcome["rows"] == 1024 and outcome["last_time"] == 1023 * 1e-3   # t_k = k h
    assert not (out / ".result.csv.partial").exists() and list(temp.iterdir()) == []
    manifest = json.loads((out / ".armcosim.lock").read_text())         # the next run may replace them
    assert sorted(manifest["stamps"]) == ["result.csv", "run.json"]


def test_an_fmu_whose_library_crashes_on_load_is_named(tmp_path, fmu_dir, crasher_fmu):
    # The crasher FMU with a library whose constructor raises SIGSEGV as it is loaded, first in the order.
    with zipfile.ZipFile(crasher_fmu) as source, zipfile.ZipFile(tmp_path / "Crashing.fmu", "w") as target:
        for item in source.infolist():
            if not item.filename.endswith(".so"):
                target.writestr(item, source.read(item))
        crash = tmp_path / "crash.c"
        crash.write_text("#include <signal.h>\n__attribute__((constructor)) static void crash(void) { raise(SIGSEGV); }\n")
        library = tmp_path / "crash.so"
        subprocess.run(["cc", "-shared", "-fPIC", str(crash), "-o", str(library)], check=True)
        target.write(library, "binaries/linux64/ArmcosimTestCrasher.so")
    scenario = _crasher_scenario(tmp_path)
    text = scenario.read_text().replace('fmu = "ArmcosimTestCrasher.fmu"', f'fmu = "{tmp_path / "Crashing.fmu"}"')
    scenario.write_text(text.replace('order = ["controller", "plant", "trajectory", "crasher"]',
                                     'order = ["crasher", "controller", "plant", "trajectory"]'))
    out, temp = tmp_path / "out", tmp_path / "temp"
    temp.mkdir()
    completed = subprocess.run(_command("run", str(scenario), "--figures", "none", *_run_options(fmu_dir, out)),
                               cwd=tmp_path, capture_output=True, text=True, timeout=300,
                               env={**os.environ, "TMPDIR": str(temp)})
    assert completed.returncode == 1, completed.stderr
    assert f"FMU 'crasher' ({tmp_path / 'Crashing.fmu'}) killed the co-simulation process with SIGSEGV while it " \
           "was loaded or initialised at t = 0 s" in completed.stderr, completed.stderr
    outcome = json.loads((out / "run.json").read_text())["outcome"]
    assert (outcome["status"], outcome["rows"], outcome["failed_instance"]) == ("partial", 0, "crasher")
    assert not (out / "result.csv").exists() and list(temp.iterdir()) == []


def test_a_sweep_whose_result_files_fill_the_disk_stops_with_a_message(tmp_path, fmu_dir):
    # The trial: a disk that filled during `sweep --save-results` gave an OSError traceback. A run's rows
    # in results.parquet (6 s of the paper: 6001 rows of 30 doubles, 1.4 MB before compression) pass the
    # 1 MB file-size limit that stands for a full disk.
    sweep = tmp_path / "saving.toml"
    sweep.write_text(f'[sweep]\nscenario = "{PAPER}"\n[set]\n"simulation.stop_time" = 6.0\n'
                     '[grid]\n"controller.variant" = [1, 2]\n')
    out = tmp_path / "out"
    completed = subprocess.run(_command("sweep", str(sweep), "--workers", "1", "--save-results",
                                        *_run_options(fmu_dir, out)), cwd=ROOT, capture_output=True, text=True,
                               timeout=600, preexec_fn=_limit_file_size)
    assert completed.returncode == 1, completed.stderr
    assert "Traceback" not in completed.stderr
    assert "results.parquet failed: " in completed.stderr and "File too large" in completed.stderr
    assert "runs.csv holds the" in completed.stderr
