"""`armcosim run --robot FILE` runs the robot's native twins by default, the same numbers as its
Python FMUs (`--python-fmus`); without a C compiler it runs the Python FMUs and says why, once.

The robot is tests/robot_urdfs.py's MIXED_ARM (3 joints, one prismatic, a skewed axis), 50 steps:
result.csv must be byte-identical between the two FMU sets (the twins compute the same bits)."""
from __future__ import annotations

import json
import logging
import shutil

import pytest
from armcosim.builder.native import NativeBuildError, require_tools
from armcosim.cli.main import main
from robot_urdfs import MIXED_ARM


@pytest.fixture()
def urdf(tmp_path):
    path = tmp_path / "mixed.urdf"
    path.write_text(MIXED_ARM)
    return path


def _run(urdf, tmp_path, out: str, *extra: str) -> int:
    return main(["run", "--robot", str(urdf), "--stop", "0.05", "--figures", "none", "--fmu-dir",
                 str(tmp_path / "fmus"), "--out", str(tmp_path / out), *extra])


def _fmus(folder) -> list[str]:
    return sorted(instance["fmu"] for instance in json.loads((folder / "run.json").read_text())["scenario"]["instances"].values())


def test_run_robot_takes_the_native_twins_with_the_python_fmus_bits(urdf, tmp_path, caplog):
    try:
        require_tools()
    except NativeBuildError as missing:
        pytest.skip(str(missing))
    assert _run(urdf, tmp_path, "native") == 0
    assert _run(urdf, tmp_path, "python", "--python-fmus") == 0
    native, python = _fmus(tmp_path / "native"), _fmus(tmp_path / "python")
    assert len(native) == 3 and all("/native/" in fmu for fmu in native)
    assert all("/native/" not in fmu for fmu in python)
    assert (tmp_path / "native" / "result.csv").read_bytes() == (tmp_path / "python" / "result.csv").read_bytes()
    assert "Python FMUs" not in caplog.text


def test_without_a_compiler_the_python_fmus_run_and_a_warning_says_why_once(urdf, tmp_path, monkeypatch, caplog):
    monkeypatch.setattr(shutil, "which", lambda name: None)      # no C compiler on PATH
    with caplog.at_level(logging.WARNING, logger="armcosim.cli"):
        assert _run(urdf, tmp_path, "python") == 0
    said = caplog.text
    assert said.count("running the robot's Python FMUs, not their native twins: building the native FMUs needs a "
                      "C99 compiler") == 1, said
    assert all("/native/" not in fmu for fmu in _fmus(tmp_path / "python"))
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="armcosim.cli"):
        assert _run(urdf, tmp_path, "asked", "--python-fmus") == 0    # asked for: no warning
    assert "Python FMUs" not in caplog.text


@pytest.mark.parametrize("options, message", [
    (("--robot", "ur5e", "--native", "--python-fmus"), "--native and --python-fmus: give one"),
    (("paper", "--python-fmus"), "--python-fmus goes with --robot"),
])
def test_contradicting_fmu_choices_are_refused(options, message, tmp_path, capsys):
    assert main(["run", *options, "--fmu-dir", str(tmp_path), "--out", str(tmp_path / "out")]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
