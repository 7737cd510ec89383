"""The Python API's warm child process: one child serves a loop of calls with the same results as fresh
processes, the caller never maps an FMU library, and a child that died is replaced."""
from __future__ import annotations

import subprocess
import sys

SCRIPT = """
import os, signal, sys
import numpy as np
import armcosim
from armcosim.application import child_run

def run(variant):
    return armcosim.run("paper", set={"controller.variant": variant}, stop=0.05, fmu_dir=sys.argv[1], build=False)

first = run(3)
pid = child_run._CHILD[0].process.pid
other, again = run(1), run(3)          # the child's FMUs reset between runs: run 3 again gives the same bits
print("same child:", child_run._CHILD[0].process.pid == pid)
print("same result:", np.array_equal(first.result.values, again.result.values),
      not np.array_equal(first.result.values, other.result.values))
print("FMU libraries here:", [line.split()[-1] for line in open("/proc/self/maps") if sys.argv[1] in line])
os.kill(pid, signal.SIGKILL)
child_run._CHILD[0].process.wait()
print("after a kill:", np.array_equal(run(3).result.values, first.result.values),
      child_run._CHILD[0].process.pid != pid)
"""


def test_one_warm_child_serves_the_calls_with_the_results_of_fresh_ones(fmu_dir):
    done = subprocess.run([sys.executable, "-c", SCRIPT, str(fmu_dir)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines() == ["same child: True", "same result: True True", "FMU libraries here: []",
                                        "after a kill: True True"]
