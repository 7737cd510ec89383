"""Scenarios that build on one another (base = "..."): what a base gives and what is refused."""
from __future__ import annotations

import re
from pathlib import Path

import pytest

from armcosim.master.scenario import ScenarioError, merged

from armcosim.application.scenario_files import load_scenario
from armcosim.robot_scenario import RobotBases

from helpers import PAPER


def write(folder: Path, name: str, text: str) -> Path:
    path = folder / f"{name}.toml"
    path.write_text(text)
    return path


def test_a_scenario_with_a_base_is_the_base_with_its_differences(tmp_path):
    # The shipped paper scenario by name, one parameter and the stop time changed: the same Scenario
    # as paper.toml with those two overrides, instance order and every other value kept.
    child = write(tmp_path, "faster", 'base = "paper"\n[simulation]\nstop_time = 2.0\n'
                                      '[instances.controller.parameters]\nvariant = 3\n')
    ours = load_scenario(child, fmu_dir=tmp_path)
    expected = load_scenario(PAPER, fmu_dir=tmp_path).with_overrides(["controller.variant=3", "simulation.stop_time=2.0"])
    assert (ours.name, ours.source) == ("faster", child)
    ours.name, ours.source = expected.name, expected.source
    assert ours == expected


def test_bases_chain_and_a_file_beside_wins_over_a_shipped_one(tmp_path):
    write(tmp_path, "paper", 'base = "../paper-original"\n[simulation]\nstop_time = 3.0\n')  # shadows the shipped paper
    (tmp_path.parent / "paper-original.toml").write_text(PAPER.read_text())
    child = write(tmp_path, "child", 'base = "paper"\n[instances.plant.parameters]\n"q0[2]" = 0.5\n')
    scenario = load_scenario(child, fmu_dir=tmp_path)
    assert scenario.stop_time == 3.0 and scenario.instances["plant"].parameters["q0[2]"] == 0.5
    assert scenario.instances["plant"].parameters["model_error"] == 0.1


def test_a_bases_own_fmu_path_stays_beside_the_base_whatever_path_names_the_scenario(tmp_path, monkeypatch):
    # The engine's reader alone: a base's relative FMU path is beside the base, also when the scenario
    # that builds on it is named by a relative path with a folder (it once got that folder twice).
    from armcosim.master.scenario import load_scenario as engine_load_scenario

    (tmp_path / "sub").mkdir()
    write(tmp_path / "sub", "base", '[instances.a]\nfmu = "models/X.fmu"\n')
    write(tmp_path / "sub", "top", 'base = "base"\n')
    monkeypatch.chdir(tmp_path)
    for given in ("sub/top.toml", tmp_path / "sub" / "top.toml"):
        assert engine_load_scenario(given, check=False).instances["a"].fmu == tmp_path / "sub" / "models" / "X.fmu"


def test_the_fmu_directory_s_folders_are_what_the_caller_names(tmp_path):
    # armcosim's reader finds native/X.fmu in the FMU directory (its builder writes there) and tells the
    # engine its FMUs' refused-step category; the engine's reader, told neither, finds bare names in
    # fmu_dir only and takes native/X.fmu as a path beside the file.
    from armcosim.fmu_support.log_categories import STEP_REFUSED_CATEGORY
    from armcosim.master.scenario import FmuDirectory, load_scenario as engine_load_scenario

    path = write(tmp_path, "twins", '[instances.a]\nfmu = "native/X.fmu"\n[instances.b]\nfmu = "Y.fmu"\n')
    fmus = tmp_path / "fmus"
    ours, engine = load_scenario(path, fmu_dir=fmus), engine_load_scenario(path, fmu_dir=fmus)
    assert (ours.instances["a"].fmu, ours.instances["b"].fmu) == (fmus / "native" / "X.fmu", fmus / "Y.fmu")
    assert (engine.instances["a"].fmu, engine.instances["b"].fmu) == (tmp_path / "native" / "X.fmu", fmus / "Y.fmu")
    assert ours.refused_step_categories == {STEP_REFUSED_CATEGORY} and engine.refused_step_categories == set()
    told = engine_load_scenario(path, fmu_dir=FmuDirectory(fmus, (Path("."), Path("native"))))
    assert told.instances["a"].fmu == fmus / "native" / "X.fmu"


def test_tables_merge_and_other_values_replace():
    base = {"simulation": {"order": ["a", "b"], "stop_time": 1.0}, "tracking": {"joints": [{"x": 1}, {"x": 2}]}}
    over = {"simulation": {"order": ["b", "a"]}, "tracking": {"joints": [{"x": 3}]}}
    assert merged(base, over) == {"simulation": {"order": ["b", "a"], "stop_time": 1.0},
                                  "tracking": {"joints": [{"x": 3}]}}
    assert base["simulation"]["order"] == ["a", "b"]          # the base is not modified


@pytest.mark.parametrize("text, message", [
    ('base = "nosuch"\n', "base = 'nosuch': no such scenario"),
    ('base = 3\n', "must be the name or path of a scenario"),
    ('base = "loop"\n', "scenarios may not build on themselves"),
    ('base = "robot"\n', 'base = "robot" needs [robot] description'),
    ('base = "robot"\n[robot]\ndescription = "no_such_robot"\n', "armcosim ships no robot of that name"),
    ('base = "robot"\n[robot]\ndescription = "ur5e"\njoints = ["elbow"]\n', "joint elbow"),
    ('base = "robot"\n[robot]\ndescription = "ur5e"\ncolour = "red"\n', "robot: unknown key(s) colour"),
])
def test_bad_bases_are_refused_naming_the_file_and_the_key(tmp_path, text, message):
    path = write(tmp_path, "loop", text)
    with pytest.raises(ScenarioError, match=re.escape(message)) as refused:
        load_scenario(path, fmu_dir=tmp_path, generated=RobotBases().generated)
    assert str(path) in str(refused.value)


def test_the_robot_base_wires_every_joint(tmp_path):
    bases = RobotBases()
    scenario = load_scenario(write(tmp_path, "arm", 'base = "robot"\n[robot]\ndescription = "panda"\n'),
                             fmu_dir=tmp_path, generated=bases.generated)
    [(robot, prefix)] = bases.robots
    assert (robot.n, prefix) == (7, "Panda")
    assert scenario.instances["plant"].fmu == tmp_path / "PandaArm.fmu"
    assert len(scenario.tracking) == 7 and scenario.signal("controller.q[7]") == "plant.q[7]"
    assert scenario.signal("plant.tau[7]") == "controller.tau[7]" and len(scenario.connections) == 6 * 7
