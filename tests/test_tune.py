"""`armcosim tune`: a tiny tune of the paper arm's robot FMUs (paper-urdf, 1 s runs) on a 2-worker
Dask cluster, its files, its resumption and its refusals; and the objective's and the report's math.

The tune is small (a few trials of 2 draws) so that it costs seconds; what it checks is exact: the
tuned scenario, run again over the same draws, gives the study's best value to the bit (the same
FMUs, inputs and arithmetic), and a resumed study adds exactly the trials asked for.
"""
from __future__ import annotations

import csv
import math
import sqlite3
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from armcosim.tuning.objective import draw_score, quantile
from armcosim.tuning.report import clopper_pearson
from armcosim.tuning.space import Objective, TuneError
from helpers import CLI, ROOT

ROBOT = "paper-urdf"
STOP = 1.0                       # s: the transient below is 0.5 s, so every draw has 500 rows after it
SPACE = """
[gains]
k4 = { low = 0.01, high = 1.0, log = true }
# l1 must also exceed l2 = 4/3 (eq. 10), which the FMU checks at initialisation: a trial below it fails
l1 = { low = 1.05, high = 2.5 }
[objective]
transient = 0.5
error_bound = 0.2
[draws]
seed = 7
"plant.model_error" = "uniform(0.0, 0.3)"
"plant.q0[*]" = { shifted = "uniform(-0.1, 0.1)" }
"""


def _tune(fmu_dir, out, space, **options):
    from armcosim.tuning.session import tune

    # TPE draws its first 10 trials at random, in the order they are asked (whatever order they finish
    # in); with seed 2, optuna 4-5's generator gives trial 1 l1 = 1.088, which the FMU refuses
    arguments = dict(stop=STOP, trials=4, samples=2, held_out=2, space=space, workers=2, out=out, fmu_dir=fmu_dir,
                     sampler="tpe", seed=2, show_progress=False)
    arguments.update(options)
    return tune(ROBOT, **arguments)


def _rows(path):
    with path.open(newline="") as handle:
        return list(csv.DictReader(handle))


@pytest.fixture(scope="module")
def tuned(fmu_dir, tmp_path_factory):
    folder = tmp_path_factory.mktemp("tune")
    space = folder / "space.toml"
    space.write_text(SPACE)
    result = _tune(fmu_dir, folder / "out", space, trials=6)
    return result, space


def test_tiny_tune_writes_its_files_and_a_failed_trial_does_not_stop_it(tuned):
    result, _ = tuned
    out = result.out_dir
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) == [
        "gains_vs_objective.png", "index.html", "objective_per_trial.png", "report.md", "trials.csv", "tune.db",
        "tuned.toml"]
    rows = _rows(out / "trials.csv")
    assert [row["trial"] for row in rows] == [str(i) for i in range(6)] and result.trials == 6
    # trial 0 is the scenario's own gains (the paper's k4 = 0.1, l1 = 2)
    assert float(rows[0]["k4"]) == 0.1 and float(rows[0]["l1"]) == 2.0 and rows[0]["state"] == "complete"
    # a trial with l1 <= 4/3 is refused by the controller FMU: failed, with the reason, and the tune went on
    failed = [row for row in rows if row["state"] == "fail"]
    assert failed and all(float(row["l1"]) <= 4 / 3 and "l1" in row["error"] and row["objective"] == "" for row in failed)
    complete = [row for row in rows if row["state"] == "complete"]
    assert all(float(row["l1"]) > 4 / 3 for row in complete)
    assert result.best_value == min(float(row["objective"]) for row in complete)
    assert result.best_value <= float(rows[0]["objective"])
    report = (out / "report.md").read_text()
    assert "Clopper-Pearson" in report and "| default |" in report and "| tuned |" in report
    assert result.tuned.draws == 2 and result.default is not None


def test_tune_page_shows_the_report_and_its_figures_in_a_browser(tuned):
    from browser import open_page

    result, space = tuned
    page = open_page(result.out_dir / "index.html")
    assert page.console_errors == [] and page.page_errors == [] and page.dialogs == [] and page.requests == []
    assert page.image_widths.keys() == {"objective_per_trial.png", "gains_vs_objective.png"}
    assert all(width > 0 for width in page.image_widths.values())
    report = (result.out_dir / "report.md").read_text()
    for row in (line for line in report.splitlines() if line.startswith("| default |") or line.startswith("| tuned |")):
        assert "\t".join(cell.strip() for cell in row.strip("| ").split("|")) in page.text   # the same cells as report.md
    assert f"{result.best_value!r} (trial {result.best_trial})" in page.text
    assert "Held-out draws (2 plants the search never saw)" in page.text
    # the command that runs it again: every option given, so the rerun finds the same study
    assert f"armcosim tune {ROBOT} --trials 6 --samples 2 --space {space} --seed 2 --sampler tpe --held-out 2 " \
           f"--stop {STOP}" in page.text and f"--out {result.out_dir}" in page.text


def test_tuned_scenario_runs_and_gives_the_best_value_again(tuned, fmu_dir, tmp_path):
    from armcosim.application.run_options import RunOptions
    from armcosim.sweeps.runner import dask_client
    from armcosim.tuning.problem import build_problem
    from armcosim.tuning.runner import evaluate_on
    from armcosim.tuning.space import load_space

    result, space = tuned
    text = result.tuned_scenario.read_text()
    assert f'"k4[1]" = {result.best_params["k4"]!r}' in text and f'"l1[2]" = {result.best_params["l1"]!r}' in text
    done = subprocess.run([*CLI, "run", str(result.tuned_scenario),
                           "--figures", "none", "--fmu-dir", str(fmu_dir), "--out", str(tmp_path / "run")],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "run" / "result.csv").is_file()
    # the tuned scenario's own gains (its defaults) on the search's draws: the best trial's value, bit for bit
    scenario = RunOptions(scenario=str(result.tuned_scenario), fmu_dir=fmu_dir).check().scenario
    problem = build_problem("tuned.toml", scenario, load_space(space), 2)
    assert problem.defaults == result.best_params
    with dask_client(1) as client:
        again = evaluate_on(client, problem, problem.defaults, problem.draws.search(2), 0)
    assert again.value(problem.space.objective) == result.best_value


# Slow (a second study run on its own Dask cluster): the default run opens the same study again and
# compares its identity in test_refusals_before_any_trial_leave_the_folder_as_it_was, and runs its
# trials in the tiny tune; the Ctrl-C test (slow) resumes with the same command too.
@pytest.mark.slow
def test_a_rerun_resumes_the_study_and_adds_the_trials_asked_for(tuned, fmu_dir):
    result, space = tuned
    more = _tune(fmu_dir, result.out_dir, space, trials=8)
    assert (more.trials, more.added) == (8, 2)
    assert len(_rows(result.out_dir / "trials.csv")) == 8
    assert more.best_value <= result.best_value


def test_refusals_before_any_trial_leave_the_folder_as_it_was(tuned, fmu_dir, tmp_path, monkeypatch):
    from armcosim.tuning import study

    result, space = tuned
    before = {p.name: p.read_bytes() for p in result.out_dir.iterdir() if p.is_file()}
    cases = {
        "k4 = { low = -1.0, high = 1.0 }": "reaches outside the range TwoLinkPaperController.fmu declares for k4[1]",
        "k5 = { low = 0.1, high = 1.0 }": "unknown gain 'k5'",
        "l2 = { low = 1.5, high = 2.5 }": "declares for l2[1]: [1.0000000000000002, 1.9999999999999998]",
    }
    for gain, message in cases.items():
        bad = tmp_path / "bad.toml"
        bad.write_text(SPACE.replace("k4 = { low = 0.01, high = 1.0, log = true }", gain))
        with pytest.raises(TuneError, match=message.replace("[", r"\[").replace("(", r"\(")):
            _tune(fmu_dir, result.out_dir, bad)
    bad.write_text(SPACE.replace("l1 = { low = 1.05, high = 2.5 }", "l1 = { low = 1.05, high = 1.3 }"))
    with pytest.raises(TuneError, match="no trial could run: l1 must exceed l2"):     # l2 is 4/3 (eq. 10)
        _tune(fmu_dir, result.out_dir, bad)
    with pytest.raises(TuneError, match="--samples 0"):
        _tune(fmu_dir, result.out_dir, space, samples=0)
    with pytest.raises(TuneError, match="made for another tune .* differs in: draws"):
        _tune(fmu_dir, result.out_dir, space, samples=3)           # other draws than the study's
    with pytest.raises(TuneError, match="differs in: robot"):
        _tune(fmu_dir, result.out_dir, space, stop=1.5)
    linked = tmp_path / "linked"
    linked.mkdir()
    (linked / "tune.db").symlink_to(result.out_dir / "tune.db")       # nothing is written through a link
    with pytest.raises(TuneError, match="is a link or not a file"):
        _tune(fmu_dir, linked, space)
    monkeypatch.setattr(study, "SQLITE_TIMEOUT", 0.2)
    holder = sqlite3.connect(result.out_dir / "tune.db")
    holder.execute("BEGIN EXCLUSIVE")
    try:
        with pytest.raises(TuneError, match="database is locked"):
            _tune(fmu_dir, result.out_dir, space)
    finally:
        holder.rollback()
        holder.close()
    assert {p.name: p.read_bytes() for p in result.out_dir.iterdir() if p.is_file()} == before


def test_no_workers_is_refused_before_the_storage_and_the_folder_are_made(fmu_dir, tmp_path):
    from armcosim.sweeps.spec import SweepError

    out = tmp_path / "out"
    with pytest.raises(SweepError, match="--workers 0: needs at least 1 worker"):
        _tune(fmu_dir, out, tmp_path / "space.toml", workers=0)
    assert not out.exists()                          # no tune.db, no lock


def test_the_cost_of_a_draw_by_hand():
    objective = Objective(transient=1.0, chattering_weight=0.5, torque_weight=2.0)
    times = np.array([0.0, 1.0, 2.0, 3.0])
    errors = [np.array([9.0, 9.0, 3.0, 4.0]), np.array([0.0, 0.0, 1.0, 1.0])]   # after t = 1: rows 2, 3
    torques = [np.array([0.0, 1.0, 5.0, 1.0]), np.array([12.0, 0.0, 0.0, 0.0])]
    score = draw_score(times, errors, torques, [10.0, 10.0], objective)
    assert score.rmse == (math.sqrt(12.5), 1.0)
    # joint 1: |1 - 5| over the 2 s from the transient to the end, per 10 N.m; joint 2: no change after it
    assert score.chattering == (0.2, 0.0)
    assert score.excess == (0.0, 0.19999999999999996)          # 12 / 10 - 1
    assert score.cost == math.sqrt(12.5) + 0.5 * 0.2 + 2.0 * 0.19999999999999996
    # a diverged run (NaN in its record) has a NaN cost, and a NaN cost makes the trial's value NaN
    errors[0][3] = math.nan
    assert math.isnan(draw_score(times, errors, torques, [10.0, 10.0], objective).cost)
    assert math.isnan(quantile([1.0, math.nan], 0.9))
    # inverted_cdf: the smallest value with at least 90 % of the draws at or below it
    assert quantile(list(range(1, 11)), 0.9) == 9.0 and quantile(list(range(1, 21)), 0.9) == 18.0


def test_clopper_pearson_ends():
    low, high = clopper_pearson(0, 20)
    assert low == 0.0 and high == pytest.approx(1 - 0.025 ** (1 / 20), rel=1e-12)   # the exact 0-of-n end
    low, high = clopper_pearson(20, 20)
    assert high == 1.0 and low == pytest.approx(0.025 ** (1 / 20), rel=1e-12)


def _complete_trials(database) -> int:
    try:
        with sqlite3.connect(f"file:{database}?mode=ro", uri=True, timeout=1) as connection:
            return connection.execute("SELECT COUNT(*) FROM trials WHERE state = 'COMPLETE'").fetchone()[0]
    except sqlite3.Error:                   # not created yet, or being written
        return 0


@pytest.mark.slow
def test_ctrl_c_keeps_the_finished_trials_and_the_same_command_resumes(fmu_dir, tmp_path):
    import signal
    import time

    space = tmp_path / "space.toml"
    space.write_text(SPACE)
    out = tmp_path / "out"
    command = [*CLI, "tune", "--robot", ROBOT, "--stop", str(STOP),
               "--trials", "30", "--samples", "2", "--held-out", "2", "--space", str(space), "--out", str(out),
               "--fmu-dir", str(fmu_dir), "--workers", "2", "--sampler", "tpe", "--no-progress"]
    tuning = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 240
    while _complete_trials(out / "tune.db") < 3 and time.monotonic() < deadline and tuning.poll() is None:
        time.sleep(0.2)
    tuning.send_signal(signal.SIGINT)
    _, err = tuning.communicate(timeout=120)
    assert tuning.returncode == 130, err
    assert "finished trials are kept" in err and "the same command resumes" in err
    kept = _rows(out / "trials.csv")
    finished = [row for row in kept if row["state"] in ("complete", "fail")]
    assert len(finished) >= 3 and all(row["objective"] for row in finished if row["state"] == "complete")
    interrupted = [row for row in kept if row["state"] == "fail (interrupted)"]
    assert interrupted              # the loop keeps every worker busy: a trial was running at the signal
    assert (out / "tuned.toml").is_file()
    resumed = subprocess.run([*command[:command.index("--trials") + 1], str(len(finished) + 2),
                              *command[command.index("--trials") + 2:]], capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    rows = _rows(out / "trials.csv")
    again = [row for row in rows if row["state"] in ("complete", "fail")]
    assert len(again) == len(finished) + 2 and again[:len(finished)] == finished     # the kept ones unchanged
    # an interrupted trial's gains are evaluated first on resuming
    later = [(row["k4"], row["l1"]) for row in rows[len(kept):]]
    assert [(row["k4"], row["l1"]) for row in interrupted] == later[:len(interrupted)]


@pytest.mark.slow
def test_a_native_tune_on_dask_scheduler_workers_gives_the_python_fmus_trials(fmu_dir, tmp_path):
    """--native on the robot FMUs' C twins and --scheduler on `dask scheduler` + two `dask worker`
    processes: the same trials, values to the bit, as the pythonfmu FMUs on the local cluster (the twins
    compute the same doubles; TPE's first trials do not depend on the order they finish in)."""
    import json
    import time

    dask = str(Path(sys.executable).with_name("dask"))
    space = tmp_path / "space.toml"
    space.write_text(SPACE)
    address_file = tmp_path / "scheduler.json"
    processes = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", "0", "--dashboard-address",
                                   ":0", "--scheduler-file", str(address_file)],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        for _ in range(2):
            processes.append(subprocess.Popen(
                [dask, "worker", "--scheduler-file", str(address_file), "--nthreads", "1", "--no-dashboard",
                 "--preload", "armcosim.sweeps.worker_setup"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        deadline = time.monotonic() + 60
        while not address_file.is_file() and time.monotonic() < deadline:
            time.sleep(0.2)
        address = json.loads(address_file.read_text())["address"]
        native = _tune(fmu_dir, tmp_path / "native", space, native=True, scheduler=address, workers=2)
    finally:
        for process in processes:
            process.terminate()
        for process in processes:
            process.wait(timeout=60)
    python = _tune(fmu_dir, tmp_path / "python", space)
    assert _rows(native.out_dir / "trials.csv") == _rows(python.out_dir / "trials.csv")
    assert native.tuned.costs == python.tuned.costs and native.default.costs == python.default.costs
    assert '[instances.controller]\nfmu = "native/TwoLinkPaperController.fmu"' in native.tuned_scenario.read_text()


PICK_AND_PLACE = ROOT / "scenarios" / "tasks" / "panda-pick-and-place.csv"
MUJOCO_SPACE = """
[gains]
k4 = { low = 0.01, high = 1.0, log = true }
[objective]
transient = "auto"
error_bound = 0.2
[draws]
seed = 11
"plant.armature[*]" = "uniform(0.0, 0.2)"
"plant.frictionloss[*]" = "uniform(0.0, 1.0)"
"plant.payload_mass" = "uniform(0.0, 3.0)"
"""


def test_robot_reference_and_plant_are_the_runs_options_and_refused_where_they_do_not_apply(tmp_path, capsys):
    from armcosim.application.run_options import RunOptions
    from armcosim.tuning.session import robot_options

    motion = PICK_AND_PLACE
    # the very options `armcosim run --robot panda --reference M --plant mujoco` makes (one code path)
    assert robot_options("panda", False, None, None, tmp_path, True, reference=motion, plant="mujoco") == RunOptions(
        robot=Path("panda"), reference=motion, plant="mujoco", fmu_dir=tmp_path)
    for option in ({"reference": motion}, {"plant": "mujoco"}):
        with pytest.raises(TuneError, match=f"--{next(iter(option))} goes with --robot FILE.urdf .* not a scenario"):
            robot_options("panda-pick-and-place", False, None, None, None, True, **option)
    with pytest.raises(TuneError, match="--plant 'bullet': choose one of newton-euler, mujoco"):
        robot_options("panda", False, None, None, None, True, plant="bullet")
    from armcosim.cli.main import main

    assert main(["tune", "panda-pick-and-place", "--robot", "panda", "--out", str(tmp_path / "out")]) == 2
    assert "give the scenario once" in capsys.readouterr().err and not (tmp_path / "out").exists()
    bad = tmp_path / "space.toml"
    bad.write_text(MUJOCO_SPACE.replace('"auto"', '"later"'))
    from armcosim.tuning.space import load_space

    with pytest.raises(TuneError, match="transient = 'later' must be a number of seconds >= 0 or 'auto'"):
        load_space(bad)


def _mujoco_pick_and_place(fmu_dir, space, stop=None):
    from armcosim.tuning.problem import build_problem
    from armcosim.tuning.session import robot_options
    from armcosim.tuning.space import load_space

    scenario = robot_options("panda", False, stop, None, fmu_dir, True, reference=PICK_AND_PLACE,
                             plant="mujoco").check().scenario
    return scenario, build_problem("panda", scenario, load_space(space), 1)


def test_the_mujoco_pick_and_place_problem_is_the_runs_scenario_with_its_unmodelled_dynamics_drawn(fmu_dir, tmp_path):
    """--robot panda --reference pick-and-place --plant mujoco: the scenario `armcosim run` builds from
    the same options (the MuJoCo plant, the motion's trajectory, the motion's end as stop time), the
    MuJoCo plant's armature[*] and frictionloss[*] drawn per joint, the transient 0 on a motion."""
    from armcosim.application.run_options import RunOptions

    space = tmp_path / "space.toml"
    space.write_text(MUJOCO_SPACE)
    scenario, problem = _mujoco_pick_and_place(fmu_dir, space)
    # the motion's end, where the shipped scenario of the same motion (on Newton-Euler) stops too
    assert scenario.stop_time == RunOptions(scenario="panda-pick-and-place", fmu_dir=fmu_dir).check().scenario.stop_time > 5.0
    assert problem.space.objective.transient == 0.0
    assert scenario.instances["plant"].fmu.name == "PandaMujocoArm.fmu"
    assert scenario.instances["trajectory"].fmu.name == "PandaPandaPickAndPlaceTrajectory.fmu"
    assert [key.key for key in problem.draws.keys] == ([f"plant.armature[{i}]" for i in range(1, 8)]
                                                        + [f"plant.frictionloss[{i}]" for i in range(1, 8)]
                                                        + ["plant.payload_mass"])


@pytest.mark.slow
def test_a_tune_on_the_mujoco_pick_and_place_and_its_tuned_scenario_give_the_same_value(fmu_dir, tmp_path):
    """The tune of that problem (0.2 s runs) writes a tuned.toml that runs the same scenario (the same
    models, stop time and tracked signals): its gains on the search's draws give the best value to the bit."""
    from armcosim.application.run_options import RunOptions
    from armcosim.sweeps.runner import dask_client
    from armcosim.tuning.problem import build_problem
    from armcosim.tuning.runner import evaluate_on
    from armcosim.tuning.session import tune
    from armcosim.tuning.space import load_space

    space = tmp_path / "space.toml"
    space.write_text(MUJOCO_SPACE)
    result = tune("panda", reference=PICK_AND_PLACE, plant="mujoco", stop=0.2, trials=2, samples=1, held_out=1,
                  space=space, workers=1, out=tmp_path / "out", fmu_dir=fmu_dir, sampler="tpe", show_progress=False)
    text = result.tuned_scenario.read_text()
    assert 'plant = "mujoco"' in text and f'reference = "{PICK_AND_PLACE}"' in text
    again = build_problem("tuned.toml", RunOptions(scenario=str(result.tuned_scenario), fmu_dir=fmu_dir).check().scenario,
                          load_space(space), 1)
    assert again.fingerprint() == _mujoco_pick_and_place(fmu_dir, space, stop=0.2)[1].fingerprint()
    with dask_client(1) as client:
        repeated = evaluate_on(client, again, again.defaults, again.draws.search(1), 0)
    assert repeated.value(again.space.objective) == result.best_value
