"""What a command-line user expects of armcosim: folder names a shell takes unquoted, results/latest,
--quiet and --verbose, shell completion, suggestions of the right kind, and in the Python API every
input refused before the run as a ScenarioError with nothing printed beside it."""
from __future__ import annotations

import logging
import os
import shlex
import subprocess

import pytest

import armcosim
from armcosim.cli.main import EXIT_BAD_INPUT, main
from armcosim.locations import run_name

from helpers import CLI, ROOT, fmu_arguments


def _named(scenario: str, assignments: list[str]) -> str:
    """The run name of --set assignments (each read as `armcosim run` reads it)."""
    from armcosim.master.scenario import Override

    return run_name(scenario, [Override.parse(assignment) for assignment in assignments])


@pytest.mark.parametrize("assignments", [
    ["simulation.stop_time=5.0", 'simulation.algorithm="jacobi"'],
    ["plant.q0[2]=-0.5", "controller.variant=3"],
    ["controllers=[1, 4]", "native=true"],
    ['simulation.record=["plant.q*", "controller.tau[1]"]'],
    ["plant.model_error=1e-3", "trajectory.phase[1]=-1.5707963267948966"],
])
def test_run_names_need_no_quoting_in_a_shell(assignments):
    name = _named("paper", assignments)
    assert shlex.quote(name) == name and "=" not in name and "," not in name, name
    assert name == _named("paper", list(reversed(assignments)))        # key order, whatever the order given


def test_the_names_read_as_before_with_dashes():
    assert _named("paper", ["simulation.stop_time=3.0"]) == "paper__stop_time-3.0"
    assert _named("paper", ["plant.q0[2]=-0.5"]) == "paper__plant.q0_2--0.5"
    assert _named("reproduction", ["controllers=[1, 4]"]) == "reproduction__controllers-1+4"


def _run(fmu_dir, *words) -> int:
    return main(["run", *fmu_arguments(fmu_dir), "--figures", "none", *words])


def test_results_latest_points_at_the_newest_run_and_never_replaces_a_users_file(tmp_path, fmu_dir, monkeypatch,
                                                                               capsys):
    monkeypatch.chdir(tmp_path)
    latest = tmp_path / "results" / "latest"
    assert _run(fmu_dir, "--stop", "0.1") == 0
    assert os.readlink(latest) == "paper__stop_time-0.1" and (latest / "index.html").is_file()
    assert _run(fmu_dir, "--stop", "0.2") == 0
    assert os.readlink(latest) == "paper__stop_time-0.2"        # the link replaced, not its folder
    assert (tmp_path / "results" / "paper__stop_time-0.1" / "result.csv").is_file()
    # --out elsewhere: results/latest stays as it is
    assert _run(fmu_dir, "--stop", "0.1", "--out", "elsewhere") == 0
    assert os.readlink(latest) == "paper__stop_time-0.2"
    # a link the user made to outside results/: left alone, and said so
    latest.unlink()
    os.symlink(tmp_path / "elsewhere", latest)
    capsys.readouterr()
    assert _run(fmu_dir, "--stop", "0.3") == 0
    assert os.readlink(latest) == str(tmp_path / "elsewhere")
    assert "results/latest is not a link armcosim made: left as it is" in capsys.readouterr().err
    # a user's file of that name: left alone
    latest.unlink()
    latest.write_text("my list of runs")
    assert _run(fmu_dir, "--stop", "0.1") == 0
    assert latest.read_text() == "my list of runs"


def test_a_run_written_into_results_itself_keeps_its_files(tmp_path, fmu_dir, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert _run(fmu_dir, "--stop", "0.1", "--out", "results") == 0
    assert _run(fmu_dir, "--stop", "0.2") == 0
    assert (tmp_path / "results" / "result.csv").is_file() and (tmp_path / "results" / "run.json").is_file()
    assert not (tmp_path / "results" / "latest").exists()
    assert "results/latest: not made, results holds the files of a run written into it" in capsys.readouterr().err


def test_quiet_leaves_out_notes_and_verbose_shows_the_fmus_messages(tmp_path, fmu_dir, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert _run(fmu_dir, "--stop", "0.1", "--out", "out") == 0
    capsys.readouterr()
    assert _run(fmu_dir, "--stop", "0.1", "--out", "out") == 0
    assert "replacing the previous run in " in capsys.readouterr().err
    assert main(["-q", "run", "--fmu-dir", str(fmu_dir), "--no-build", "--figures", "none", "--stop", "0.1",
                 "--out", "out"]) == 0
    printed = capsys.readouterr()
    assert printed.err == "" and "RMSE (rad)" in printed.out          # the results, no notes
    # -q holds for that command only: main() run in this process leaves the levels as it found them
    from armcosim import notes
    assert notes.level() == notes.NORMAL and logging.getLogger().level != logging.ERROR
    # A run an FMU refuses: the error names the cause once; --verbose adds the FMU's own log line.
    refused = ["--stop", "0.1", "--out", "bad", "--set", "controller.l1=1.2", "--set", "controller.l2=1.5"]
    assert _run(fmu_dir, *refused) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert err.count("l1 = 1.2 must exceed l2 = 1.5") == 1 and "[controller]" not in err
    verbose = subprocess.run([*CLI, "run", "--fmu-dir", str(fmu_dir),
                              "--no-build", "--figures", "none", *refused, "--verbose"], cwd=tmp_path, timeout=120,
                             capture_output=True, text=True)     # a process of its own: its stderr as a shell shows it
    assert verbose.returncode == EXIT_BAD_INPUT
    assert "[controller] error: refusing to run: l1 = 1.2 must exceed l2 = 1.5" in verbose.stderr


def test_the_api_refuses_what_an_fmu_refuses_at_initialisation_as_a_scenario_error(fmu_dir, capfd):
    with pytest.raises(armcosim.ScenarioError, match=r"l1 = 1.2 must exceed l2 = 1.5 \(eq. 10"):
        armcosim.run("paper", stop=0.1, fmu_dir=fmu_dir, build=False,
                     set={"controller.l1": 1.2, "controller.l2": 1.5})
    assert "[controller]" not in capfd.readouterr().err             # not printed beside the exception


def test_sweep_suggests_sweeps_and_run_suggests_scenarios(capsys):
    assert main(["sweep", "robustnes"]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert "did you mean 'robustness'?" in err and "paper" not in err.split("(shipped: ")[1]
    assert main(["run", "robustnes", "--no-build"]) == EXIT_BAD_INPUT
    assert "did you mean 'robustness'" not in capsys.readouterr().err


def test_shell_completion_completes_commands_and_options(tmp_path):
    # argcomplete's protocol, as the shell hook (register-python-argcomplete armcosim) drives it
    out = tmp_path / "completions"
    for line, expected in (("armcosim sw", "sweep"), ("armcosim run --sto", "--stop"), ("armcosim re", "reproduce")):
        env = {**os.environ, "_ARGCOMPLETE": "1", "COMP_LINE": line, "COMP_POINT": str(len(line)),
               "_ARGCOMPLETE_STDOUT_FILENAME": str(out)}
        done = subprocess.run([*CLI], env=env, cwd=ROOT, timeout=60,
                              capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        assert expected in out.read_text().split(), (line, out.read_text())
