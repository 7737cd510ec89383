"""Input that used to end in a traceback ends with exit 2 and a message that names what exists."""
from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from armcosim.cli.main import main


def _armcosim(*words: str, **options) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", "from armcosim.cli.entry import console_main; console_main()",
                           *words], capture_output=True, text=True, timeout=120, **options)


def test_an_integer_of_5000_digits_is_refused(tmp_path, fmu_dir, capsys):
    digits = "1" * 5000
    assert main(["run", "--fmu-dir", str(fmu_dir), "--no-build", "--out", str(tmp_path / "o"),
                 "--set", f"controller.variant={digits}"]) == 2
    assert "exceeds the limit (4300 digits) for integer string conversion; refused" in capsys.readouterr().err
    scenario = tmp_path / "big.toml"
    scenario.write_text(f'base = "paper"\n[instances.controller.parameters]\nvariant = {digits}\n')
    assert main(["run", str(scenario), "--fmu-dir", str(fmu_dir), "--no-build", "--out", str(tmp_path / "p")]) == 2
    assert "big.toml: exceeds the limit (4300 digits)" in capsys.readouterr().err


def test_a_robot_file_of_an_unknown_encoding_is_refused_naming_the_option(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    urdf = tmp_path / "enc.urdf"
    urdf.write_text('<?xml version="1.0" encoding="no-such-encoding"?><robot name="x"/>')
    assert main(["run", "--robot", str(urdf), "--fmu-dir", str(tmp_path / "fmus")]) == 2
    said = capsys.readouterr().err
    assert f"--robot {urdf}: unknown encoding: no-such-encoding" in said and "enc.toml" not in said


def test_a_robot_run_names_the_option_not_a_scenario_file_that_does_not_exist(tmp_path, monkeypatch, capsys):
    # The trial: `run --robot r3.urdf --joints ...` named r3.toml in the working folder, which does not exist.
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--robot", "ur5e", "--joints", "a,b", "--fmu-dir", str(tmp_path / "fmus")]) == 2
    said = capsys.readouterr().err
    assert said.startswith("error: --robot ur5e: joint a: named in --joints but not in the description")
    assert "ur5e.toml" not in said
    assert main(["run", "--robot", "ur5e", "--name", "A" * 300, "--fmu-dir", str(tmp_path / "fmus")]) == 2
    assert "at most 200 characters" in capsys.readouterr().err and not (tmp_path / "fmus").exists()


@pytest.mark.parametrize("words", [["scenarios"], ["--version"]])
def test_a_command_with_stdout_closed_ends_without_a_traceback(words):
    done = subprocess.run([sys.executable, "-c", "from armcosim.cli.entry import console_main; console_main()",
                           *words], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, timeout=120,
                          preexec_fn=lambda: __import__("os").close(1))
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr


def _catches(pid: int, signum: int) -> bool:
    """The process has a handler of its own for signum (/proc/PID/status: SigCgt)."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    caught = int(next(line.split()[1] for line in status.splitlines() if line.startswith("SigCgt:")), 16)
    return bool(caught >> (signum - 1) & 1)


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP, signal.SIGINT])
@pytest.mark.parametrize("delay", [0.0, 0.03, 0.1])
def test_a_stop_signal_in_the_first_moments_ends_the_command_cleanly(tmp_path, fmu_dir, signum, delay):
    # The trial: signals in the first 0.15 s still gave a traceback or a death by the signal. Python's
    # own start (about 20 ms, before any armcosim code) cannot be helped: the signal comes `delay`
    # after the console script's first line (armcosim.cli.entry) installed its handlers, while the
    # command line is still being imported; the command then ends with 128 + signum.
    process = subprocess.Popen([sys.executable, "-c", "from armcosim.cli.entry import console_main; console_main()",
                                "run", "--fmu-dir", str(fmu_dir), "--no-build", "--stop", "0.5", "--figures", "none",
                                "--out", str(tmp_path / "out")], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True)
    deadline = time.monotonic() + 60
    while not _catches(process.pid, signal.SIGTERM):    # (Python itself catches SIGINT from its start)
        assert time.monotonic() < deadline and process.poll() is None
        time.sleep(0.001)
    time.sleep(delay)
    process.send_signal(signum)
    _, err = process.communicate(timeout=120)
    assert process.returncode in (0, 128 + signum), err      # 0: it was done before the signal came
    assert "Traceback" not in err
