"""The cached C step-loop library is loaded only when its checksum proves it whole; otherwise it is
compiled anew, or the master steps in Python; either way the run says which loop ran."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from helpers import ROOT

RUN = """import sys
from armcosim.cli.main import main
sys.exit(main(["run", sys.argv[1], "--stop", "0.05", "--fmu-dir", sys.argv[2], "--no-build", "--figures", "none",
               "--out", sys.argv[3]]))
"""


def _run(tmp_path: Path, fmu_dir: Path, name: str, **env: str) -> tuple[subprocess.CompletedProcess, dict, Path]:
    out = tmp_path / name
    done = subprocess.run([sys.executable, "-c", RUN, str(ROOT / "scenarios" / "paper-native.toml"), str(fmu_dir),
                           str(out)], capture_output=True, text=True, timeout=300,
                          env={**os.environ, "XDG_CACHE_HOME": str(tmp_path / "cache"), **env})
    record = json.loads((out / "run.json").read_text()) if (out / "run.json").exists() else {}
    return done, record, out


def test_a_truncated_cached_library_is_compiled_anew_not_loaded(native_fmu_dir, tmp_path):
    # The trial: a truncated step_loop .so in the cache killed every native run with SIGBUS and no message.
    fmus = native_fmu_dir.parent
    done, record, out = _run(tmp_path, fmus, "first")
    assert done.returncode == 0, done.stderr
    assert record["outcome"]["step_loop"] == "C"
    [library] = (tmp_path / "cache" / "armcosim" / "step-loop").glob("step_loop_*.so")
    assert Path(f"{library}.sha256").is_file()
    reference = (out / "result.csv").read_bytes()
    library.write_bytes(library.read_bytes()[:4096])          # truncated
    done, record, out = _run(tmp_path, fmus, "truncated")
    assert done.returncode == 0, done.stderr
    assert "is damaged (its checksum differs): compiling it anew" in done.stderr
    assert record["outcome"]["step_loop"] == "C" and (out / "result.csv").read_bytes() == reference
    library.unlink()
    library.symlink_to("/bin/true")                             # a link to something else entirely
    done, record, out = _run(tmp_path, fmus, "linked")
    assert done.returncode == 0 and record["outcome"]["step_loop"] == "C"
    assert not library.is_symlink() and (out / "result.csv").read_bytes() == reference


def test_without_a_c_compiler_the_python_loop_runs_and_says_so(native_fmu_dir, tmp_path):
    done, record, out = _run(tmp_path, native_fmu_dir.parent, "nocc", CC="/nonexistent/cc")
    assert done.returncode == 0, done.stderr
    assert "no C step loop (no C compiler '/nonexistent/cc' found): the master steps in Python" in done.stderr
    assert record["outcome"]["step_loop"] == "Python (no C compiler '/nonexistent/cc' found)"
    done, record, _ = _run(tmp_path, native_fmu_dir.parent, "asked", ARMCOSIM_PYTHON_LOOP="1")
    assert record["outcome"]["step_loop"] == "Python (ARMCOSIM_PYTHON_LOOP=1)"
