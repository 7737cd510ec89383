"""A new plant kind is its module in plant_fmu/ and one entry in builder.robot_fmus.PLANTS
(docs/architecture.md, "where a new plant goes"): nothing else in the tool names the plants.

The entry registered here reuses the Newton-Euler plant's slave module under a name and a file of its
own, so the one thing tested is the registration: `--plant` offers it, its FMU is built under its own
name, its run gets a folder of its own, `--native` refuses it (no C twin) before anything is built, and
`run --robot` without --native takes its Python FMUs with a warning saying why. Its result.csv is
byte-identical to the Newton-Euler plant's (the same slave: the same bits, whatever the file's name).
The robot is the paper's arm as a URDF (2 joints), 20 steps."""
from __future__ import annotations

import json
import logging

import pytest
from armcosim.builder import robot_fmus
from armcosim.builder.robot_fmus import RobotPlant
from armcosim.cli.main import main

NEW = RobotPlant("newton-euler-again", "AgainArm", "plant_fmu.robot_arm_slave:RobotArm")


@pytest.fixture()
def registered(monkeypatch):
    monkeypatch.setitem(robot_fmus.PLANTS, NEW.name, NEW)


def _run(tmp_path, out: str, *extra: str) -> int:
    return main(["run", "--robot", "two_link_paper", "--stop", "0.02", "--figures", "none", "--fmu-dir",
                 str(tmp_path / "fmus"), "--out", str(tmp_path / out), *extra])


def test_a_registered_plant_runs_under_its_own_name_with_its_modules_numbers(registered, tmp_path):
    assert _run(tmp_path, "again", "--plant", NEW.name, "--python-fmus") == 0
    assert _run(tmp_path, "default", "--python-fmus") == 0
    instances = json.loads((tmp_path / "again" / "run.json").read_text())["scenario"]["instances"]
    assert instances["plant"]["fmu"].endswith("/TwoLinkPaperAgainArm.fmu"), instances["plant"]
    assert (tmp_path / "again" / "result.csv").read_bytes() == (tmp_path / "default" / "result.csv").read_bytes()


def test_a_registered_plant_gets_a_results_folder_of_its_own(registered):
    from armcosim.application.run_options import RunOptions
    from pathlib import Path

    assert RunOptions(robot=Path("ur5e.urdf"), plant=NEW.name).folder_name() == f"ur5e-{NEW.name}"
    assert RunOptions(robot=Path("ur5e.urdf"), plant="mujoco").folder_name() == "ur5e-mujoco"   # as before
    assert RunOptions(robot=Path("ur5e.urdf")).folder_name() == "ur5e"


def test_a_plant_without_a_c_twin_is_refused_natively_and_run_in_python_by_default(registered, tmp_path, capsys,
                                                                                     caplog):
    assert _run(tmp_path, "native", "--plant", NEW.name, "--native") == 2
    error = capsys.readouterr().err
    assert f"--plant {NEW.name}: this plant has no native (C) twin" in error, error
    assert not (tmp_path / "native").exists()
    with caplog.at_level(logging.WARNING, logger="armcosim.cli"):
        assert _run(tmp_path, "python", "--plant", NEW.name) == 0
    assert caplog.text.count("running the robot's Python FMUs, not their native twins: --plant "
                             f"{NEW.name}: this plant has no native (C) twin") == 1, caplog.text


def test_an_unregistered_plant_is_refused_naming_the_registered_ones(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_:
        _run(tmp_path, "none", "--plant", NEW.name)
    assert exit_.value.code == 2
    assert "invalid choice" in capsys.readouterr().err
