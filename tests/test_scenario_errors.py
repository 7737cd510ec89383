"""Bad scenarios are refused before anything runs, with a message that names the culprit."""
from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from armcosim.cli.main import main
from armcosim.master.cosimulation import Master
from armcosim.master.scenario import ScenarioError
from armcosim.application.scenario_files import load_scenario

from helpers import CLI, PAPER, ROOT


def _write(tmp_path: Path, replace: tuple[str, str]) -> Path:
    text = PAPER.read_text()
    assert replace[0] in text
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(*replace, 1))
    return path


@pytest.mark.parametrize("replace, expected", [
    (('fmu = "TwoLinkArm.fmu"', 'fmu = "NoSuchArm.fmu"'), "NoSuchArm.fmu"),
    (('"plant.tau[1]" = "controller.tau[1]"', '"plant.tau[1]" = "controller.torque[1]"'), "torque[1]"),
    (('"plant.tau[1]" = "controller.tau[1]"', '"plant.tau[1]" = "robot.tau[1]"'), "robot"),
    (('"plant.tau[1]" = "controller.tau[1]"', '"plant.tau[1]" = "controller.q[1]"'), "not an output"),
    (("k4 = 0.1", "k44 = 0.1"), "k44"),
    (("variant = 1 ", 'variant = "one" '), "'one'"),
    (("variant = 1 ", "variant = 7 "), "range [1, 4]"),
    (("step_size = 0.001", "step_size = 0.0"), "step_size"),
    (("step_size = 0.001", "step_size = -0.001"), "step_size"),
    (("stop_time = 10.0", "stop_time = -1.0"), "stop_time"),
    (("stop_time = 10.0", "stop_time = 10.0005"), "whole number of steps"),
    (('algorithm = "gauss-seidel"', 'algorithm = "euler"'), "algorithm"),
])
def test_bad_scenario_is_refused_naming_it(tmp_path, fmu_dir, replace, expected):
    path = _write(tmp_path, replace)
    with pytest.raises(ScenarioError) as error:
        Master(load_scenario(path, fmu_dir=fmu_dir))
    assert expected in str(error.value)


def test_bad_override_is_refused(paper_scenario):
    with pytest.raises(ScenarioError, match="unknown instance 'robot'"):
        paper_scenario.with_overrides(["robot.variant=2"])
    with pytest.raises(ScenarioError, match=r"no variable .q0\[3\]"):
        Master(paper_scenario.with_overrides(["plant.q0[3]=0.5"]))


def test_cli_exits_non_zero_with_the_message(tmp_path, fmu_dir, capsys):
    code = main(["run", str(PAPER), "--fmu-dir", str(fmu_dir), "--no-build", "--set", "controller.variant=9",
                 "--out", str(tmp_path)])
    assert code == 2
    assert "variant" in capsys.readouterr().err
    assert not (tmp_path / "result.csv").exists()


def test_cli_run_writes_csv_table_and_figures(tmp_path, fmu_dir):
    # The installed console script, as a user runs it: a short run with every kind of override.
    out = tmp_path / "out"
    completed = subprocess.run(
        [*CLI, "run", str(PAPER), "--fmu-dir", str(fmu_dir),
         "--set", "controller.variant=3", "--set", "plant.q0[2]=0.5", "--stop", "0.2", "--step", "0.002",
         "--algorithm", "jacobi", "--out", str(out)],
        cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert completed.returncode == 0, completed.stderr
    assert "RMSE" in completed.stdout and "settling" in completed.stdout
    lines = (out / "result.csv").read_text().splitlines()
    assert lines[0].startswith("time,trajectory.q_ref[1],")
    assert len(lines) == 1 + 101                       # 0.2 s at 2 ms, both ends included
    first = dict(zip(lines[0].split(","), lines[1].split(",")))
    assert float(first["plant.q[2]"]) == 0.5
    for name in ("tracking.png", "tracking_error.png", "control_torque.png", "disturbance_estimate.png"):
        assert (out / name).stat().st_size > 10_000
