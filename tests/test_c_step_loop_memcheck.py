"""The C step loop and the C row formatter under valgrind's memcheck: a run of the native FMI 2.0 and
FMI 3.0 paper FMUs in the C loop, its rows written through csv_rows.c, makes no invalid read or write
and uses no uninitialised value inside the loop's library or the FMUs (the interpreter's own reports,
which CPython without valgrind support makes by the hundred, are not ours and are not counted)."""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import ROOT

RUN = """import sys
from pathlib import Path
from armcosim.master.cosimulation import Master
from armcosim.master.result import ResultWriter
from armcosim.application.scenario_files import load_scenario
master = Master(load_scenario(Path(sys.argv[1]), fmu_dir=Path(sys.argv[2])).with_overrides(["simulation.stop_time=0.2"]))
writer = ResultWriter(sys.argv[3], master.record_names)
summary = master.run(sinks=[writer])
writer.close()
print("loop:", summary.step_loop, "rows:", summary.rows)
"""
#: a memcheck report's first line, then its stack (" at 0x...: function (in object)" / " by ...")
_REPORT = re.compile(r"^==\d+== (Invalid (read|write|free)|Conditional jump|Use of uninitialised|Syscall param)")
OURS = ("step_loop_", "armcosim-unpacked")     # the loop's library, the extracted FMUs' binaries


def _our_reports(log: str) -> list[str]:
    """The reports whose stack passes through the loop's library or an FMU's binary."""
    reports, current = [], None
    for line in log.splitlines():
        if _REPORT.match(line):
            current = [line]
            reports.append(current)
        elif current is not None and re.match(r"^==\d+==\s+(at|by) ", line):
            current.append(line)
        else:
            current = None
    return ["\n".join(report) for report in reports if any(mark in line for line in report[1:] for mark in OURS)]


@pytest.mark.slow
@pytest.mark.parametrize("name, fixture, depth", [("paper-native", "native_fmu_dir", 1),
                                                  ("paper-fmi3-native", "native_fmi3_dir", 2)])
def test_the_c_loop_and_row_formatter_make_no_memory_error(name, fixture, depth, request, tmp_path):
    valgrind = shutil.which("valgrind")
    assert valgrind is not None, "valgrind is needed for the memory check (apt-get install valgrind)"
    folder = Path(request.getfixturevalue(fixture))
    for _ in range(depth):
        folder = folder.parent
    done = subprocess.run([valgrind, "--error-limit=no", sys.executable, "-c", RUN,
                           str(ROOT / "scenarios" / f"{name}.toml"), str(folder), str(tmp_path / "result.csv")],
                          capture_output=True, text=True, timeout=1200, check=False,
                          env={**os.environ, "PYTHONMALLOC": "malloc", "XDG_CACHE_HOME": str(tmp_path / "cache")})
    assert done.returncode == 0, done.stderr[-3000:]
    assert "loop: C rows: 201" in done.stdout           # the C loop ran, 0.2 s at h = 1 ms
    assert "ERROR SUMMARY" in done.stderr                 # memcheck ran and reported
    assert _our_reports(done.stderr) == []


def test_the_report_filter_keeps_ours_and_drops_the_interpreters():
    log = """==7== Invalid write of size 8
==7==    at 0x4C2: armcosim_step_loop (in /home/u/.cache/armcosim/step-loop/step_loop_0123.so)
==7==    by 0x5D1: ffi_call (in /usr/lib/libffi.so.8)
==7== Conditional jump or move depends on uninitialised value(s)
==7==    at 0x3A1: _PyObject_Free (obmalloc.c:1234)
==7==    by 0x3B2: PyEval_EvalCode (ceval.c:1)
==7== Invalid read of size 4
==7==    at 0x111: fmi3GetFloat64 (in /tmp/armcosim-unpacked-x1/binaries/x86_64-linux/TwoLinkArm.so)
"""
    found = _our_reports(log)
    assert len(found) == 2 and "step_loop_0123.so" in found[0] and "TwoLinkArm.so" in found[1]
