"""A robot on its task through the native (C) twins (docs/tasks.md, docs/native-fmus.md): `run --native`
with --reference and --sensor, and a scenario's [robot] reference, swap the motion's table trajectory
and the joint sensor for their C twins as they do the robot's three FMUs, and give the Python FMUs'
result.csv byte for byte."""
from __future__ import annotations

import hashlib
from pathlib import Path

import pytest

from helpers import ROOT
from armcosim.builder.robot_fmus import motion_file_name, robot_fmu_folder, sensor_file_name
from armcosim.robot_model.urdf_reader import load_urdf
from armcosim.robots import shipped_robot
from armcosim.cli.main import main
from armcosim.master.scenario import ScenarioError
from armcosim.application.run_options import RunOptions

TASKS = ROOT / "scenarios" / "tasks"


def panda_folder(fmu_dir: Path) -> Path:
    """Where the Panda's FMUs live in fmu_dir (robot_fmus.robot_fmu_folder)."""
    return robot_fmu_folder(fmu_dir, load_urdf(shipped_robot("panda")), "Panda")
SENSOR = "counts=4096,noise=1e-4,delay=1,seed=3"


def test_native_swaps_the_motion_and_the_sensor_for_their_twins(tmp_path):
    """Without a build: each of the robot run's five FMUs named in FMU_DIR/native/, the parameters
    and connections those of the Python run."""
    options = dict(robot=Path("panda"), reference=TASKS / "panda-pick-and-place.csv",
                   sensor=(("counts", 4096), ("noise", 1e-4)), fmu_dir=tmp_path, build=False)
    python = RunOptions(**options).check().scenario
    native = RunOptions(**options, native=True).check().scenario
    motion = motion_file_name("Panda", "panda-pick-and-place")
    folder = panda_folder(tmp_path)
    assert python.instances["trajectory"].fmu == folder / motion
    assert python.instances["sensor"].fmu == folder / sensor_file_name("Panda")
    for name, spec in native.instances.items():
        assert spec.fmu == folder / "native" / python.instances[name].fmu.name, name
        assert spec.parameters == python.instances[name].parameters, name
    assert sorted(native.instances) == ["controller", "plant", "sensor", "trajectory"]
    assert native.connections == python.connections and native.stop_time == python.stop_time


def test_native_refuses_an_fmu_without_a_twin_naming_the_instance(tmp_path):
    scenario = tmp_path / "s.toml"
    scenario.write_text('base = "robot"\n[robot]\ndescription = "panda"\nreference = '
                        f'"{TASKS / "panda-pick-and-place.csv"}"\n[instances.trajectory]\nfmu = "Elsewhere.fmu"\n')
    with pytest.raises(ScenarioError, match="instance 'trajectory' runs .*Elsewhere.fmu, which has no native twin"):
        RunOptions(scenario=scenario, fmu_dir=tmp_path, build=False, native=True).check()


def _result(arguments: list[str], out: Path, fmu_dir: Path) -> str:
    assert main(["run", *arguments, "--fmu-dir", str(fmu_dir), "--out", str(out), "--figures", "none"]) == 0
    return hashlib.sha256((out / "result.csv").read_bytes()).hexdigest()


@pytest.mark.slow
def test_run_native_with_a_motion_and_a_sensor_gives_the_python_result_csv(tmp_path):
    """The shipped Panda pick-and-place with a noisy, delayed sensor, and the shipped UR5e tool circle
    (tool poses through IK, passed through), 0.3 s each: the native twins build on the first run and
    give the pythonfmu FMUs' result.csv, byte for byte (the C computes the same operations in the same
    order, docs/native-fmus.md), and write it beside the Python run's folder, not over it."""
    from armcosim.builder.native import NativeBuildError, require_tools

    try:
        require_tools()
    except NativeBuildError as missing:
        pytest.skip(str(missing))
    fmus = tmp_path / "fmus"
    pick = ["--robot", "panda", "--reference", str(TASKS / "panda-pick-and-place.csv"), "--sensor", SENSOR,
            "--stop", "0.3"]
    assert _result(pick + ["--native"], tmp_path / "pick-native", fmus) == _result(pick, tmp_path / "pick", fmus)
    assert {p.name for p in (panda_folder(fmus) / "native").iterdir() if p.suffix == ".fmu"} >= {
        "PandaArm.fmu", "PandaController.fmu", "PandaSensor.fmu", motion_file_name("Panda", "panda-pick-and-place")}
    circle = [str(ROOT / "scenarios" / "ur5e-tool-circle.toml"), "--stop", "0.3"]
    assert _result(circle + ["--native"], tmp_path / "circle-native", fmus) == \
        _result(circle, tmp_path / "circle", fmus)
    assert RunOptions(robot=Path("panda"), native=True).folder_name() == "panda-native"



@pytest.mark.slow
def test_a_motion_and_a_sensor_on_fmi3_fmus_give_the_fmi2_result_csv(tmp_path, capsys):
    """The Panda's plant, controller, pick-and-place table trajectory and sensor as pythonfmu3 FMUs
    (fmi3/, built by the run that names them) and as native FMI 3.0 FMUs (fmi3/native/, built by
    `build --fmi3 --native`, fresh for the run) give the pythonfmu FMUs' result.csv, 0.3 s, byte for byte: the FMI 3.0
    slave is a thin adapter calling the same Python, the native FMUs the same C models behind the
    FMI 3.0 glue (docs/fmi3.md)."""
    from armcosim.builder.native import NativeBuildError, require_tools

    try:
        require_tools()
    except NativeBuildError as missing:
        pytest.skip(str(missing))
    motion = motion_file_name("Panda", "panda-pick-and-place")
    files = {"plant": "PandaArm.fmu", "controller": "PandaController.fmu", "trajectory": motion,
             "sensor": sensor_file_name("Panda")}
    fmus = tmp_path / "fmus"
    pick = ["--robot", "panda", "--reference", str(TASKS / "panda-pick-and-place.csv"), "--sensor", SENSOR]
    assert main(["build", *pick, "--fmi3", "--native", "--fmu-dir", str(fmus)]) == 0
    printed = capsys.readouterr().out.split()
    assert {str(panda_folder(fmus) / "fmi3" / "native" / name) for name in files.values()} <= set(printed)
    expected = _result(pick + ["--stop", "0.3"], tmp_path / "fmi2", fmus)
    for folder in ("fmi3", "fmi3/native"):                # the run builds what is missing or stale
        sections = "".join(f'[instances.{name}]\nfmu = "{folder}/{file}"\n' for name, file in files.items())
        scenario = tmp_path / f"pick-{folder.replace('/', '-')}.toml"
        scenario.write_text(f'base = "robot"\n[robot]\ndescription = "panda"\nreference = '
                            f'"{TASKS / "panda-pick-and-place.csv"}"\n'
                            f"sensor = {{ counts = 4096, noise = 1e-4, delay = 1, seed = 3 }}\n{sections}")
        out = tmp_path / f"run-{folder.replace('/', '-')}"
        assert _result([str(scenario), "--stop", "0.3"], out, fmus) == expected, folder
        assert {p.name for p in (panda_folder(fmus) / folder).iterdir()} >= set(files.values())
