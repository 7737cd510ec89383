"""README.md's commands and Python example run as written, from an empty directory, and paste the
same into bash and zsh; every file it cites is in the repository. (The two Set-up commands create a
venv and install from the checkout: they are the CI's own steps, not rerun here.)"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from armcosim.interop.result_files import read_result
from helpers import ROOT, user_cache_with

README = ROOT / "README.md"
TEXT = README.read_text()
(COMMANDS,) = re.findall(r"^```sh\n(.*?)^```", TEXT, flags=re.S | re.M)
(PYTHON,) = re.findall(r"^```python\n(.*?)^```", TEXT, flags=re.S | re.M)
FIRST_RUN_TABLE = re.search(r"It prints, per joint:\n\n```\n(.*?)^```", TEXT, flags=re.S | re.M).group(1)


def test_readme_cites_only_files_in_the_repository():
    links = [link for link in re.findall(r"\]\(([^)#\s]+)", TEXT) if not link.startswith("http")]
    paths = re.findall(r"`((?:docs|tests|scenarios|orchestrator|benchmarks)/[^`\s]+)`", TEXT)
    assert links and paths
    assert [path for path in links + paths if not (ROOT / path).exists()] == []
    for private in ("PAPER-NOTES", "FMI-NOTES", "../shared"):
        assert private not in TEXT


def test_readme_commands_paste_the_same_into_bash_and_zsh(tmp_path):
    zsh = shutil.which("zsh")
    if zsh is None:
        pytest.skip("zsh is not installed")
    # A stub prints the words each shell hands to armcosim. zsh -f -i: an interactive zsh without
    # start-up files, as a pasted line meets it on macOS (no interactive comments, NOMATCH on globs).
    stub = "armcosim() { printf '[%s]' \"$@\"; printf '\\n'; }\n"
    outputs = {}
    for shell in (["bash", "-c"], [zsh, "-f", "-i", "-c"]):
        done = subprocess.run([*shell, stub + COMMANDS], cwd=tmp_path, capture_output=True, text=True, timeout=60)
        assert done.returncode == 0 and "zsh:" not in done.stderr, done.stderr
        outputs[shell[0]] = done.stdout
    assert outputs["bash"] == outputs[zsh]
    assert "[--set][plant.q0[2]=0.5]" in outputs["bash"] and "[plant.q*]" in outputs["bash"]


# slow: every README command as written (about 30 s); .ci/run runs it with -m slow
@pytest.mark.slow
def test_readme_commands_run_and_do_what_it_says(fmu_dir, tmp_path):
    env = {**os.environ, "MPLBACKEND": "Agg", "XDG_CACHE_HOME": str(user_cache_with(fmu_dir, tmp_path / "cache")),
           "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}"}
    work = tmp_path / "work"
    work.mkdir()

    def shell(line: str) -> str:
        done = subprocess.run(["bash", "-euo", "pipefail", "-c", line], cwd=work, env=env, capture_output=True,
                              text=True, timeout=600)
        assert done.returncode == 0, f"README command failed: {line}\n{done.stderr}"
        return done.stdout

    assert FIRST_RUN_TABLE in shell("armcosim run")            # A first run: the table as printed there
    figures = ["control_torque", "disturbance_estimate", "tracking", "tracking_error"]
    assert sorted(p.name for p in (work / "results" / "paper").iterdir()) == sorted(
        [".armcosim.lock", "index.html", "result.csv", "run.json", *(f"{name}.png" for name in figures)])
    printed = {line: shell(line) for line in COMMANDS.splitlines() if line.strip()}
    said = "\n".join(printed.values())
    assert "paper" in said and "robustness" in said and "sweep" in said                  # scenarios
    assert (work / "results" / "paper__stop_time-3.0" / "result.csv").is_file()
    assert re.search(r"\d+ of \d+ signals differ by more than 0.01", said)               # compare, exit 1
    assert (work / "q.png").read_bytes()[:4] == b"\x89PNG"                               # plot -o
    small = read_result(work / "results" / "small" / "result.mat")
    assert small.names == ["plant.q[1]", "plant.q[2]", "trajectory.q_ref[1]", "trajectory.q_ref[2]"]
    assert len(small.times) == 301                                 # 3 s at a row every 0.01 s, t = 0 included
    assert (work / "results" / "reproduction__stop_time-3.0" / "table1.csv").is_file()    # reproduce --stop 3
    assert "TwoLinkArm.fmu: TwoLinkArm, FMI 2.0 co-simulation" in said                   # describe
    assert "n/a" not in printed["armcosim run paper --stop 3"]

    done = subprocess.run([sys.executable, "-c", PYTHON], cwd=work, env=env, capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    folder = work / "results" / "paper__controller.variant-3__stop_time-3.0"
    assert str(folder.relative_to(work) / "result.csv") in done.stdout and (work / "q.png").is_file()
    assert f"results/{folder.name}/" in TEXT                       # the folder the README names
