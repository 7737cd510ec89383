"""Sweeps: the sweep file is checked before anything runs, and a sweep on a 2-worker Dask cluster gives
each run's metrics bit for bit as a sequential in-process run, with bad samples recorded as failed."""
from __future__ import annotations

import csv
import math
import sys

import numpy as np
import pandas as pd
import pytest

from armcosim.cli.main import main
from armcosim.master.cosimulation import Master
from armcosim.study.metrics import joint_metrics
from armcosim.master.scenario import ScenarioError
from armcosim.sweeps.runner import check_keys
from armcosim.sweeps.spec import SweepError, load_sweep

from helpers import PAPER

# 2 controllers x 4 disturbance offsets on joint 2 = 8 runs of 1.2 s (long enough for the observer
# metric, which starts at t = 1 s). Offset 1e5 N.m drives the arm past the plant's divergence limit
# within a few steps (a failure inside the FMU, mid-run); nan is refused before the run starts.
SWEEP = f"""
[sweep]
scenario = {str(PAPER)!r}
seed = 11
error_bound = 0.01

[set]
"simulation.stop_time" = 1.2

[grid]
"controller.variant" = [1, 4]
"plant.disturbance_offset[2]" = [0.0, 1.0, 1e5, nan]

[random]
"plant.q0[2]" = "uniform(-0.5, 0.5)"

[linked]
"plant.disturbance_offset[1]" = "plant.disturbance_offset[2]"
"""
METRICS = ("rmse", "rmse_after_transient", "settling_time", "peak_torque", "observer_error_rms")
VARIED = ("controller.variant", "plant.disturbance_offset[2]", "plant.q0[2]", "plant.disturbance_offset[1]")


def _write(tmp_path, text: str, name: str = "sweep.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_sweep_on_two_workers_equals_sequential_runs_bit_for_bit(tmp_path, fmu_dir, paper_scenario, capsys):
    out = tmp_path / "out"
    code = main(["sweep", str(_write(tmp_path, SWEEP)), "--fmu-dir", str(fmu_dir), "--out", str(out),
                 "--workers", "2", "--save-results", "--no-progress"])
    assert code == 1                 # four runs failed (by design, below): the exit code says so
    printed = capsys.readouterr()
    # The summary per controller: 4 runs each, 2 of them failed; 1.2 s runs have no RMSE after 2 s.
    table = {line.split()[0]: line.split()[1:] for line in printed.out.splitlines()
             if line.split()[:1] in (["1"], ["4"]) and "[" not in line}           # "[": the Monte Carlo table
    assert table == {"1": ["4", "2", "n/a", "n/a", "n/a", "n/a"], "4": ["4", "2", "n/a", "n/a", "n/a", "n/a"]}
    assert "n/a: runs that end by t = 2 s have no sample after the transient" in printed.out
    assert "Port 8787" not in printed.err and "Warning" not in printed.err
    with (out / "runs.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert [int(row["run"]) for row in rows] == list(range(8))
    outcomes = {(row["controller.variant"], row["plant.disturbance_offset[2]"]): row["outcome"] for row in rows}
    assert outcomes == {(v, d): "failed" if d in ("100000.0", "nan") else "ok"
                        for v in ("1", "4") for d in ("0.0", "1.0", "100000.0", "nan")}
    for row in rows:
        if row["plant.disturbance_offset[2]"] == "nan":
            assert "disturbance_offset[" in row["error"] and "nan is not finite" in row["error"]
        elif row["outcome"] == "failed":
            assert "FMU 'plant'" in row["error"] and "doStep" in row["error"]
            partial = pd.read_parquet(out / "results.parquet", filters=[("run", "==", int(row["run"]))])
            assert 1 <= len(partial) < 1201            # a full run has 1.2 s / 1 ms + 1 rows
    # One sample, so every grid point gets the same draw (common random numbers) inside the stated range.
    draws = {row["plant.q0[2]"] for row in rows}
    assert len(draws) == 1 and -0.5 < float(draws.pop()) < 0.5

    metric_columns = [f"{name}[{joint}]" for joint in (1, 2) for name in METRICS]
    assert set(metric_columns) <= set(rows[0])
    for row in rows:
        if row["outcome"] != "ok":
            continue
        # The same scenario run sequentially here, from the values runs.csv reports (floats are
        # written by repr, so the text reads back to the same double).
        scenario = paper_scenario.with_overrides(
            ["simulation.stop_time=1.2", *(f"{key}={row[key]}" for key in VARIED)])
        result = Master(scenario).run()
        expected = {f"{name}[{m.joint}]": getattr(m, name) for m in joint_metrics(result) for name in METRICS}
        assert {name: float(row[name]).hex() for name in metric_columns} == \
               {name: value.hex() for name, value in expected.items()}
        assert all(math.isfinite(float(row[f"rmse[{joint}]"])) for joint in (1, 2))
        saved = pd.read_parquet(out / "results.parquet", filters=[("run", "==", int(row["run"]))])
        assert list(saved.columns) == ["run", "time", *result.names]
        assert np.array_equal(saved[result.names].to_numpy(), result.values)
    assert (out / "rmse_distribution.png").stat().st_size > 0
    # error_bound: the Monte Carlo summary; 1.2 s runs have no error after 2 s, so every run counts
    # as exceeding the bound (as the failed ones do): 4 of 4 per controller.
    assert all((out / name).stat().st_size > 0 for name in
               ("percentiles.csv", "montecarlo_distributions.png", "montecarlo_sensitivity.png"))
    summary = {line.split()[0]: line.split()[-4:] for line in printed.out.splitlines()
               if line.split()[:2] in (["1", "4"], ["4", "4"]) and "[" in line}
    # 4 of 4: P = 1, Wilson [0.5101, 1], and the one-sided Clopper-Pearson upper bound 1
    assert summary == {"1": ["1.0000", "[0.5101,", "1.0000]", "1.0000"], "4": ["1.0000", "[0.5101,", "1.0000]", "1.0000"]}


def test_a_master_kept_loaded_reruns_bit_for_bit_as_a_fresh_one(paper_scenario):
    # What a sweep worker does between its runs: fmi2Reset and the next run's parameters. A value
    # set in one run and absent from the next returns to the FMU's default (model_error 0.1), and
    # a run that fails mid-way frees the instances, so the next one loads them again.
    import dataclasses

    short = paper_scenario.with_overrides(["simulation.stop_time=0.3"])
    plant = short.instances["plant"]
    without_model_error = dataclasses.replace(short, instances={
        **short.instances, "plant": dataclasses.replace(plant, parameters={
            k: v for k, v in plant.parameters.items() if k != "model_error"})})
    runs = [short.with_overrides(["controller.variant=3", "plant.model_error=0.3"]), without_model_error,
            short.with_overrides(["plant.disturbance_offset[1]=1e5"]),       # diverges: frees the FMUs
            short.with_overrides(["controller.variant=2", "simulation.stop_time=0.2"])]
    master = Master(short, keep_loaded=True)
    try:
        master.run()
        for scenario in runs:
            master.reuse_for(scenario)
            try:
                again = master.run().values
            except Exception as error:  # noqa: BLE001 - the diverging run fails in both
                again = type(error).__name__
            try:
                fresh = Master(scenario).run().values
            except Exception as error:  # noqa: BLE001
                fresh = type(error).__name__
            assert type(again) is type(fresh) and np.array_equal(again, fresh)
        assert all(instance.instantiated for instance in master.instances.values())
    finally:
        master.close()
    assert not any(instance.instantiated for instance in master.instances.values())


def test_draws_depend_only_on_seed_and_sample(tmp_path):
    text = SWEEP.replace("seed = 11", "seed = 11\nsamples = 3")
    runs = load_sweep(_write(tmp_path, text)).runs()
    assert len(runs) == 2 * 4 * 3
    again = load_sweep(_write(tmp_path, text, "b.toml")).runs()
    assert [repr(run.values) for run in runs] == [repr(run.values) for run in again]    # repr: nan == nan
    # The grid's first key varies slowest; every grid point sees the same three draws.
    assert [run.values["controller.variant"] for run in runs] == [1] * 12 + [4] * 12
    per_point = [[run.values["plant.q0[2]"] for run in runs[i:i + 3]] for i in range(0, 24, 3)]
    assert all(draws == per_point[0] for draws in per_point) and len(set(per_point[0])) == 3
    assert all(repr(run.values["plant.disturbance_offset[1]"]) == repr(run.values["plant.disturbance_offset[2]"])
               for run in runs)
    more = load_sweep(_write(tmp_path, text.replace("samples = 3", "samples = 5"), "c.toml"))
    assert [more.draws(s) for s in range(3)] == [load_sweep(tmp_path / "sweep.toml").draws(s) for s in range(3)]
    other = load_sweep(_write(tmp_path, text.replace("seed = 11", "seed = 12"), "d.toml"))
    assert other.draws(0) != more.draws(0)


HEAD = f"[sweep]\nscenario = {str(PAPER)!r}\n"


@pytest.mark.parametrize("text, message", [
    (HEAD + "runs = 3\n[grid]\n'plant.g' = [9.8]", "unknown key(s) sweep.runs"),
    (HEAD + "[grids]\n'plant.g' = [9.8]", "unknown section(s) grids"),
    (HEAD + "[grid]\n'plant.g' = []", "grid.'plant.g' = [] must be a non-empty list"),
    (HEAD + "[grid]\n'plant.g' = 9.8", "grid.'plant.g' = 9.8 must be a non-empty list"),
    (HEAD + "seed = 1\n[random]\n'plant.g' = 'gauss(9, 1)'", "'gauss(9, 1)' is not a known distribution"),
    (HEAD + "seed = 1\n[random]\n'plant.g' = 'uniform(10, 9)'", "uniform needs low < high"),
    (HEAD + "seed = 1\n[random]\n'plant.g' = 'normal(9.8)'", "normal takes 2 numbers (mean, std)"),
    (HEAD + "seed = 1\n[random]\n'plant.g' = 'normal(9.8, -1)'", "normal needs std > 0"),
    (HEAD + "[random]\n'plant.g' = 'uniform(9, 10)'", "[random] needs sweep.seed"),
    (HEAD + "samples = 4\n[grid]\n'plant.g' = [9.8]", "sweep.samples = 4 repeats identical runs"),
    (HEAD + "[grid]\n'plant.g' = [9.8]\n[linked]\n'plant.p1' = 'plant.p2'", "must name a key of [grid] or [random]"),
    (HEAD + "[grid]\n'plant.g' = [9.8]\n[set]\n'plant.g' = 9.7", "'plant.g' is in both [set] and [grid]"),
    (HEAD + "[set]\n'plant.g' = 9.7", "nothing is varied"),
    (HEAD + "[grid]\ngravity = [9.8]", "grid.'gravity' is not of the form INSTANCE.NAME"),
])
def test_sweep_file_errors_name_the_key(tmp_path, text, message):
    with pytest.raises(SweepError) as error:
        load_sweep(_write(tmp_path, text))
    assert message in str(error.value)


@pytest.mark.parametrize("key, message", [
    ("plant.gravity", "has no variable 'gravity'"),
    ("arm.g", "unknown instance 'arm'"),
    ("plant.q[1]", "q[1] is an 'output' variable of TwoLinkArm.fmu, not a parameter"),
    ("simulation.stop", "unknown simulation key 'stop'"),
])
def test_varied_keys_are_checked_against_the_fmus_before_running(tmp_path, paper_scenario, key, message):
    spec = load_sweep(_write(tmp_path, HEAD + f"[grid]\n{key!r} = [1.0]"))
    with pytest.raises(ScenarioError) as error:      # a SweepError, or the master's own ScenarioError
        check_keys(spec, paper_scenario)
    assert message in str(error.value) and key.split(".")[1] in str(error.value)


def test_set_on_a_varied_key_is_refused_before_running(tmp_path, fmu_dir, capsys):
    out = tmp_path / "out"
    code = main(["sweep", str(_write(tmp_path, SWEEP)), "--fmu-dir", str(fmu_dir), "--out", str(out),
                 "--set", "controller.variant=2"])
    assert code == 2
    assert "--set controller.variant" in capsys.readouterr().err
    assert not out.exists()


def test_no_workers_is_refused_before_the_output_folder_is_made(tmp_path, fmu_dir, capsys):
    out = tmp_path / "out"
    code = main(["sweep", str(_write(tmp_path, SWEEP)), "--fmu-dir", str(fmu_dir), "--out", str(out), "--workers", "0"])
    assert code == 2
    assert "--workers 0: needs at least 1 worker" in capsys.readouterr().err
    assert not out.exists()                          # neither runs.csv's header nor the folder's lock


def test_a_sweep_without_pyarrow_is_refused_before_running(tmp_path, fmu_dir, capsys, monkeypatch):
    # pyarrow is looked for, not imported (its import stood before the first row): a Python without it
    # (sys.modules' None is how importlib tells "not there") is refused with the extra to install.
    monkeypatch.setitem(sys.modules, "pyarrow", None)
    out = tmp_path / "out"
    code = main(["sweep", str(_write(tmp_path, SWEEP)), "--fmu-dir", str(fmu_dir), "--out", str(out)])
    assert code == 2
    assert "pyarrow, which is not installed: pip install 'armcosim[sweep]'" in capsys.readouterr().err
    assert not out.exists()
