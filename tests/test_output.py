"""Results stream to disk as the run goes, the output folder is checked before the first step, and
malformed scenario and sweep files of any shape are refused naming the key."""
from __future__ import annotations

import fcntl
import json
import math
import tomllib

import numpy as np
import pytest

from armcosim.cli.main import main
from armcosim.master.cosimulation import Master
from armcosim.application.output_folder import LOCK_FILE
from armcosim.master.result import ResultWriter, read_csv
from armcosim.master.scenario import ScenarioError
from armcosim.application.scenario_files import load_scenario
from armcosim.study.plot_sample import PlotSample
from armcosim.study.metrics import PAPER_JOINTS, MetricsAccumulator
from armcosim.sweeps.spec import SweepError, load_sweep

from helpers import PAPER, fmu_arguments


def _run(fmu_dir, out, *options: str) -> list[str]:
    return ["run", str(PAPER), *fmu_arguments(fmu_dir), "--out", str(out), *options]


# ----- streaming ----------------------------------------------------------------------------
def test_streamed_result_is_the_in_memory_result_byte_for_byte(tmp_path, fmu_dir, paper_scenario):
    # 1.5 s = 1501 rows: more than one block of the master (1024 rows), so block joins are covered.
    assert main(_run(fmu_dir, tmp_path / "out", "--stop", "1.5", "--figures", "none")) == 0      # result.csv alone
    result = Master(paper_scenario.with_overrides(["simulation.stop_time=1.5"])).run()
    result.write_csv(tmp_path / "memory.csv")
    assert (tmp_path / "out" / "result.csv").read_bytes() == (tmp_path / "memory.csv").read_bytes()
    assert read_csv(tmp_path / "memory.csv").rows == 1501 and not list(tmp_path.glob("out/.*.partial"))


def _whole_run_metrics(result, tracked, band=0.02, transient=2.0, observer_transient=1.0):
    """The metrics straight from the whole columns, with the helpers of study.metrics (not the accumulator)."""
    from armcosim.study.metrics import (OBSERVER_BAND, REACHING_BAND, controller_samples, estimate_error, rms,
                                        settling_time)

    time = result.times
    error = result.column(tracked.reference) - result.column(tracked.measured)
    observer_time, observer = estimate_error(result, tracked)
    surface_time, surface = controller_samples(result, tracked.surface, tracked)
    return {"rmse": rms(error), "rmse_after_transient": rms(error[time > transient]),
            "settling_time": settling_time(time, error, band),
            "peak_torque": float(np.max(np.abs(result.column(tracked.torque)))),
            "observer_error_rms": rms(observer[observer_time > observer_transient]),
            "reaching_time": settling_time(surface_time, surface, REACHING_BAND),
            "observer_settling_time": settling_time(observer_time, observer, OBSERVER_BAND)}


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_metrics_fed_block_by_block_equal_the_whole_run(paper_scenario, algorithm):
    # Jacobi delays the controller's samples differently from Gauss-Seidel: both sample lags are followed.
    result = Master(paper_scenario.with_overrides(["simulation.stop_time=3.0",
                                                   f'simulation.algorithm="{algorithm}"'])).run()
    accumulator = MetricsAccumulator(result.names)
    for first in range(0, result.rows, 700):         # blocks that split the run at arbitrary rows
        accumulator.write(result.time[first:first + 700], result.values[first:first + 700])
    for streamed, tracked in zip(accumulator.metrics(), PAPER_JOINTS):
        whole = _whole_run_metrics(result, tracked)
        for name in ("settling_time", "peak_torque", "reaching_time", "observer_settling_time"):
            assert getattr(streamed, name) == whole[name], name          # the same comparisons: exact
        for name in ("rmse", "rmse_after_transient", "observer_error_rms"):
            # Sums of squares added per block: only the order of the additions differs (3001 terms of one
            # sign, relative rounding below 3001 x 2^-53 = 3.3e-13).
            assert math.isclose(getattr(streamed, name), whole[name], rel_tol=1e-12), name


def test_plot_sample_keeps_every_kth_whole_row():
    names = ["a", "b"]
    sample = PlotSample(names, total_rows=10_001, max_rows=1000)
    time = np.arange(10_001) * 1e-3
    values = np.column_stack([time * 2, -time])
    for first in range(0, 10_001, 333):                 # blocks that do not line up with the stride
        sample.write(time[first:first + 333], values[first:first + 333])
    kept = sample.result
    assert sample.every == 11 and kept.rows == 910 and kept.rows <= 1000
    assert np.array_equal(kept.times, time[::11]) and np.array_equal(kept.values[:kept.rows], values[::11])


def test_writer_abort_keeps_whole_rows_and_discard_leaves_nothing(tmp_path):
    writer = ResultWriter(tmp_path / "r.csv", ["x"])
    writer.append_row(0.0, [1.5])
    writer.append_row(0.1, [math.nan])
    assert not (tmp_path / "r.csv").exists()               # not under its final name until whole
    assert writer.abort() == tmp_path / "r.csv"
    assert (tmp_path / "r.csv").read_text() == "time,x\n0,1.5\n0.10000000000000001,nan\n"
    other = ResultWriter(tmp_path / "s.csv", ["x"])
    other.append_row(0.0, [1.0])
    other.discard()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.csv"]


# ----- the output folder, before the first step ----------------------------------------------
def test_output_that_is_a_file_or_cannot_be_made_is_refused_before_running(tmp_path, fmu_dir, capsys):
    existing = tmp_path / "existing"
    existing.write_text("keep me")
    assert main(_run(fmu_dir, existing)) == 2
    assert f"error: --out {existing}: is an existing file, not a folder" in capsys.readouterr().err
    assert main(_run(fmu_dir, existing / "sub")) == 2
    assert f"error: --out {existing / 'sub'}: cannot create the output folder: Not a directory" in capsys.readouterr().err
    assert existing.read_text() == "keep me"


def test_a_run_too_large_for_the_disk_is_refused_before_running(tmp_path, fmu_dir, capsys):
    # 1e9 s at 1 ms: 1e12 rows of some 30 columns at up to 25 bytes each, hundreds of TiB: no disk here has that.
    assert main(_run(fmu_dir, tmp_path / "out", "--stop", "1e9")) == 2
    error = capsys.readouterr().err
    assert f"error: --out {tmp_path / 'out'}: the results need about " in error and " TiB, only " in error
    assert not (tmp_path / "out" / "result.csv").exists()


def test_a_folder_in_use_by_another_run_is_refused(tmp_path, fmu_dir, capsys):
    out = tmp_path / "out"
    out.mkdir()
    with open(out / LOCK_FILE, "a+") as lock:               # what a running armcosim holds
        fcntl.flock(lock, fcntl.LOCK_EX)
        lock.write(json.dumps({"pid": 4242, "files": []}))
        lock.flush()
        assert main(_run(fmu_dir, out, "--stop", "0.01")) == 2
    assert (f"error: --out {out}: another armcosim run (process 4242) is writing into this folder"
            in capsys.readouterr().err)
    assert main(_run(fmu_dir, out, "--stop", "0.01", "--figures", "none")) == 0   # free again


def test_a_folder_never_holds_files_of_two_runs(tmp_path, fmu_dir, capsys):
    out = tmp_path / "out"
    assert main(_run(fmu_dir, out, "--stop", "0.05")) == 0
    assert (out / "tracking.png").exists()
    (out / "notes.txt").write_text("the user's own file")
    # A second run into the same folder that fails at t = 0.001 s: no figure of the first one is left
    # beside its partial result.csv, and the user's file is untouched.
    assert main(_run(fmu_dir, out, "--stop", "0.05", "--set", "controller.eta1=1e12")) == 1
    assert sorted(p.name for p in out.iterdir()) == [".armcosim.lock", "index.html", "notes.txt", "result.csv", "run.json"]
    assert read_csv(out / "result.csv").rows == 2
    assert json.loads((out / "run.json").read_text())["scenario"]["instances"]["controller"]["parameters_set"][
        "eta1"] == 1e12


# ----- malformed files of any shape: refused naming the key ------------------------------------
BAD_VALUES = [5, "x", True, [1, 2], {"a": 1}, 10**400, -1e308, []]


def _toml(value) -> str:
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {_toml(v)}" for k, v in value.items()) + " }"
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return json.dumps(value) if isinstance(value, (str, bool)) else repr(value)


def _paths(table: dict, prefix: tuple = ()) -> list[tuple]:
    paths = []
    for key, value in table.items():
        paths.append((*prefix, key))
        if isinstance(value, dict):
            paths += _paths(value, (*prefix, key))
    return paths


def _dump(table: dict, prefix: str = "") -> str:
    scalars = "".join(f"{json.dumps(k)} = {_toml(v)}\n" for k, v in table.items() if not isinstance(v, dict))
    text = f"[{prefix}]\n{scalars}" if prefix and scalars else scalars
    for key, value in table.items():
        if isinstance(value, dict):
            text += _dump(value, f"{prefix}.{json.dumps(key)}" if prefix else json.dumps(key))
    return text


def test_every_key_of_the_paper_scenario_with_a_value_of_any_shape_is_refused_or_runs(tmp_path, fmu_dir):
    base = tomllib.loads(PAPER.read_text())
    refused = 0
    for path in _paths(base):
        for bad in BAD_VALUES:
            data = json.loads(json.dumps(base))
            table = data
            for key in path[:-1]:
                table = table[key]
            table[path[-1]] = bad
            file = tmp_path / "bad.toml"
            file.write_text(_dump(data))
            try:
                Master(load_scenario(file, fmu_dir=fmu_dir))          # every check before instantiating
            except ScenarioError as error:
                refused += 1
                assert str(error), path
    # Most shapes are wrong for most keys; what is accepted (a number for a number) is a valid scenario.
    assert refused > 0.8 * len(_paths(base)) * len(BAD_VALUES)


@pytest.mark.parametrize("override", ["simulation.order=5", "simulation.record=[1]", "simulation.algorithm=5",
                                      "simulation.stop_time=[1]", "simulation.step_size={a=1}",
                                      f"simulation.stop_time={10**400}", "simulation.step_size=1e-300",
                                      f"plant.q0[1]={10**400}", "plant.q0[1]=[1, 2]", f"controller.variant={2**40}",
                                      "plant.q0[1]={a=1}"])
def test_override_of_any_shape_is_refused_before_running(tmp_path, fmu_dir, capsys, override):
    assert main(_run(fmu_dir, tmp_path / "out", "--set", override)) == 2
    error = capsys.readouterr().err
    assert error.startswith("error: ") and error.count("\n") == 1 and "Traceback" not in error
    key = override.split("=")[0].split(".")[1]
    assert key in error and not (tmp_path / "out").exists()


SWEEP_HEAD = f"[sweep]\nscenario = {str(PAPER)!r}\n"


@pytest.mark.parametrize("text, message", [
    ("sweep = 5\n", "sweep must be a table [sweep]"),
    (SWEEP_HEAD + "samples = 1000000000\nseed = 1\n[random]\n'plant.g' = 'uniform(9, 10)'\n",
     "1000000000 samples = 1000000000 runs; a sweep is limited to 100000 runs"),
    (SWEEP_HEAD + "[grid]\n'plant.q0[1]' = [" + ", ".join(["0.0"] * 400) + "]\n'plant.q0[2]' = ["
     + ", ".join(["0.0"] * 400) + "]\n", "400 x 400 x 1 samples = 160000 runs"),
    (SWEEP_HEAD + f"band = {10**400}\n[grid]\n'plant.g' = [9.8]\n", "sweep.band = 1000000000"),
    (SWEEP_HEAD + "[grid]\n'plant.g' = [[9.8]]\n", "grid.'plant.g' = [[9.8]] must be a non-empty list"),
    (SWEEP_HEAD + "[set]\n'plant.g' = {a = 1}\n[grid]\n'plant.q0[1]' = [0.0]\n", "set.'plant.g' = {'a': 1}"),
    (SWEEP_HEAD + "[linked]\n'plant.g' = 5\n[grid]\n'plant.q0[1]' = [0.0]\n", "linked.'plant.g' = 5 must name"),
])
def test_sweep_file_of_any_shape_is_refused_naming_the_key(tmp_path, text, message):
    path = tmp_path / "sweep.toml"
    path.write_text(text)
    with pytest.raises(SweepError) as error:
        load_sweep(path)
    assert message in str(error.value)


def test_workers_above_the_cores_are_capped_with_a_warning(capsys):
    from armcosim.sweeps.runner import default_worker_count, worker_count

    cores = default_worker_count()
    assert worker_count(cores + 98) == cores
    assert f"warning: --workers {cores + 98} is more than the {cores} cores here; using {cores}" in capsys.readouterr().err
    assert worker_count(1) == 1 and worker_count(None) == cores


def test_figures_missing_a_signal_write_nothing(tmp_path):
    # A figure's signal that was not recorded (here the observer's estimate) is found before any file
    # is written: a folder never holds some of a run's figures.
    from armcosim.master.result import Result
    from armcosim.study.figures import RunFigures, write_figures
    from armcosim.study.metrics import TrackedJoint

    names = ["q_ref", "q", "tau", "d"]
    result = Result.empty(names, 3)
    result.write(np.array([0.0, 0.1, 0.2]), np.arange(12.0).reshape(3, 4))
    joints = (TrackedJoint("q_ref", "q", "tau", estimate="d_hat", disturbance="d"),)
    with pytest.raises(KeyError, match="'d_hat' was not recorded"):
        write_figures(result, tmp_path / "figs", joints=joints)
    assert not (tmp_path / "figs").exists()
    figures = RunFigures()
    drawn = figures.draw(result, tmp_path / "ok", joints=(TrackedJoint("q_ref", "q", "tau", "q", "d"),), kinds=("png",))
    assert [path.name for path in drawn] == ["tracking.png", "tracking_error.png", "control_torque.png",
                                             "disturbance_estimate.png"]
    assert all(path.read_bytes()[:4] == b"\x89PNG" for path in drawn)
    with pytest.raises(RuntimeError, match="drawn already"):
        figures.draw(result, tmp_path / "again", joints=joints)


def test_figure_process_draws_then_ends_with_exit_code_0(tmp_path):
    from armcosim.master.result import Result
    from armcosim.study.figure_process import FigureProcess
    from armcosim.study.metrics import TrackedJoint

    result = Result.empty(["q_ref", "q", "tau", "d"], 3)
    result.write(np.array([0.0, 0.1, 0.2]), np.arange(12.0).reshape(3, 4))
    figures = FigureProcess()
    try:
        figures.draw(result, tmp_path, joints=(TrackedJoint("q_ref", "q", "tau", "q", "d"),), kinds=("pdf",))
        drawn = figures.wait()
    finally:
        figures.close()
    assert sorted(path.name for path in drawn) == ["control_torque.pdf", "disturbance_estimate.pdf",
                                                   "tracking.pdf", "tracking_error.pdf"]
    assert all(path.read_bytes()[:5] == b"%PDF-" for path in drawn)
    assert figures._process.exitcode == 0         # it ended by itself on close(), not killed
