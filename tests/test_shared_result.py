"""Results cross from the API's warm child to its caller in an anonymous memory file, not a pickle:
the same bits, writable arrays of the caller's own, and nothing left anywhere (no /dev/shm entry, no
descriptor in the caller), also when the child is killed."""
from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from armcosim.master.result import Result
from armcosim.master import shared_result
from armcosim.master.shared_result import SHARED_FROM_BYTES, exported, imported, recording_result


def _result(rows: int, columns: int) -> Result:
    values = np.random.default_rng(7).normal(size=(rows, columns))
    return Result(names=[f"x[{i}]" for i in range(columns)], time=np.arange(rows) * 1e-3, values=values, rows=rows - 1,
                  ended_by="terminated by FMU 'plant' at t = 1 s", step_loop="C")


@pytest.mark.skipif(not hasattr(os, "memfd_create"), reason="memfd_create is Linux's")
def test_a_result_through_a_memory_file_is_the_same_bits_and_its_own():
    original = _result(10_001, 24)                 # the paper's 10 s: 2 MB of doubles
    shell, shape, descriptor = exported(original)
    assert shell.time is None and shell.values is None and descriptor is not None
    back = imported(shell, shape, descriptor)
    with pytest.raises(OSError):
        os.fstat(descriptor)                       # closed on import: the kernel frees the file
    assert np.array_equal(back.time, original.time) and np.array_equal(back.values, original.values)
    assert (back.names, back.rows, back.ended_by, back.step_loop) == (original.names, 10_000, original.ended_by, "C")
    back.values[0, 0] = 1e300                      # arrays of the caller's own
    assert original.values[0, 0] != 1e300
    small = _result(10, 3)
    assert small.values.nbytes < SHARED_FROM_BYTES and exported(small) == (small, None, None)


SCRIPT = """
import os, signal, sys
import numpy as np
import armcosim
from armcosim.application import child_run

def fds():
    return sorted(os.listdir("/proc/self/fd"))

def shm():      # not the semaphores of multiprocessing (sem.mp-*) that other processes on the machine make
    return sorted(name for name in os.listdir("/dev/shm") if not name.startswith("sem.mp-"))

before_shm = shm()
first = armcosim.run("paper", stop=2.0, fmu_dir=sys.argv[1], build=False)
before = fds()
again = armcosim.run("paper", stop=2.0, fmu_dir=sys.argv[1], build=False)
print("same bits:", np.array_equal(first.result.values, again.result.values), first.result.values.flags.writeable)
print("no descriptor left:", fds() == before)
os.kill(child_run._CHILD[0].process.pid, signal.SIGKILL)
child_run._CHILD[0].process.wait()
after_kill = armcosim.run("paper", stop=2.0, fmu_dir=sys.argv[1], build=False)
print("after a kill:", np.array_equal(after_kill.result.values, first.result.values))
del first, again, after_kill
print("/dev/shm as before:", shm() == before_shm)
"""


@pytest.mark.skipif(not hasattr(os, "memfd_create"), reason="memfd_create is Linux's")
def test_the_api_takes_its_results_from_the_child_through_memory_and_leaves_nothing(fmu_dir):
    done = subprocess.run([sys.executable, "-c", SCRIPT, str(fmu_dir)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines() == ["same bits: True True", "no descriptor left: True", "after a kill: True",
                                        "/dev/shm as before: True"]


@pytest.mark.skipif(not hasattr(os, "memfd_create"), reason="memfd_create is Linux's")
def test_rows_recorded_into_the_kept_file_are_sent_as_they_are_and_read_into_the_callers_own(paper_scenario):
    from armcosim.master.cosimulation import Master
    from armcosim.master.scenario import Scenario

    scenario: Scenario = paper_scenario.with_values([])
    scenario.stop_time = 0.5
    master = Master(scenario, keep_loaded=True)
    try:
        plain = master.run()
        recorded = master.run(allocate=recording_result)
        assert np.array_equal(recorded.time, plain.time) and np.array_equal(recorded.values, plain.values)
        assert (recorded.names, recorded.rows, recorded.step_loop) == (plain.names, plain.rows, plain.step_loop)
        shell, shape, descriptor = exported(recorded)
        kept_file = os.fstat(shared_result._RECORDING[0][0])
        sent = os.fstat(descriptor)
        assert (sent.st_ino, sent.st_dev) == (kept_file.st_ino, kept_file.st_dev)   # the file itself: no copy
        back = imported(shell, shape, descriptor)
        assert np.array_equal(back.values, plain.values) and np.array_equal(back.time, plain.time)
        scenario.instances["controller"].parameters["variant"] = 3
        master.reuse_for(scenario)
        other = master.run(allocate=recording_result)          # the same memory, recorded again
        assert os.fstat(shared_result._RECORDING[0][0]).st_ino == kept_file.st_ino
        assert not np.array_equal(other.values, plain.values)
        assert np.array_equal(back.values, plain.values)       # the caller's copy is its own
    finally:
        master.close()
