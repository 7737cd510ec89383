"""docs/api.md's example runs as written, from an empty directory, and prints what the page shows."""
from __future__ import annotations

import os
import re
import subprocess
import sys

from helpers import ROOT, user_cache_with

API_DOC = ROOT / "docs" / "api.md"


def test_api_example_prints_what_the_page_says(fmu_dir, tmp_path):
    text = API_DOC.read_text()
    (code,) = re.findall(r"^```python\n(.*?)^```", text, flags=re.S | re.M)
    expected = re.search(r"^It prints:\n\n```output\n(.*?)^```", text, flags=re.S | re.M).group(1)
    work = tmp_path / "work"
    work.mkdir()
    env = {**os.environ, "MPLBACKEND": "Agg", "XDG_CACHE_HOME": str(user_cache_with(fmu_dir, tmp_path / "cache"))}
    done = subprocess.run([sys.executable, "-c", code], cwd=work, env=env, capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout == expected
    folder = work / "results" / "paper__controller.variant-2__plant.q0_2-0.5__stop_time-3.0"
    assert sorted(p.name for p in folder.iterdir()) == [".armcosim.lock", "result.csv", "run.json"]
    assert (work / "controller2.png").read_bytes()[:4] == b"\x89PNG"
