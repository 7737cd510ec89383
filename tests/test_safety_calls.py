"""One API call, one answer: an interrupted call never answers the next one, the warm child leaves
nothing behind, and a fork while another thread runs does not inherit a held lock."""
from __future__ import annotations

import subprocess
import sys

INTERRUPTED = """
import glob, os, signal, sys, threading, time
import armcosim
from armcosim.application import child_run

fmus = sys.argv[1]
# Ctrl-C as a terminal's Python has it: a pytest started in the background (nohup, `&`) ignores SIGINT,
# and this interpreter would inherit that and never see the interrupt this trial is about.
signal.signal(signal.SIGINT, signal.default_int_handler)
armcosim.run("paper", stop=0.05, fmu_dir=fmus, build=False)       # the child warm, its FMUs loaded
threading.Timer(1.0, os.kill, (os.getpid(), signal.SIGINT)).start()
try:
    armcosim.run("paper", stop=120, fmu_dir=fmus, build=False)     # interrupted a second into it (it takes
                                                                 # several seconds even on a quiet machine)
    print("not interrupted")
except KeyboardInterrupt:
    print("interrupted")
print("child discarded:", not child_run._CHILD)
result = armcosim.run("paper", stop=0.5, fmu_dir=fmus, build=False)
print("own result:", float(result.time[-1]), len(result))
other = armcosim.run("paper", set={"controller.variant": 3}, stop=0.25, fmu_dir=fmus, build=False)
print("own result:", float(other.time[-1]), len(other))
pid = child_run._CHILD[0].process.pid
child_run._close_child()
print("session folders left:", glob.glob(os.path.join(os.environ["TMPDIR"], f"armcosim-session-{pid}-*")))
"""


def test_an_interrupted_call_never_answers_the_next_one(fmu_dir, tmp_path):
    # The trial: after a KeyboardInterrupt during run(stop=8), run(stop=0.5) returned the 8 s run.
    import os

    env = {**os.environ, "TMPDIR": str(tmp_path)}
    done = subprocess.run([sys.executable, "-c", INTERRUPTED, str(fmu_dir)], capture_output=True, text=True,
                          timeout=300, env=env)
    assert done.returncode == 0, done.stderr
    # 0.5 s at the paper's 1 ms step: 501 rows; 0.25 s: 251 rows (t = 0 is a row).
    assert done.stdout.splitlines() == ["interrupted", "child discarded: True", "own result: 0.5 501",
                                        "own result: 0.25 251", "session folders left: []"]
    assert "Traceback" not in done.stderr and "BrokenPipe" not in done.stderr
    # The trial: the warm child left three folders of unpacked FMUs in TMPDIR per program.
    assert sorted(path.name for path in tmp_path.iterdir()) == []


FORKED = """
import os, sys, threading, time
import armcosim
from armcosim.application import child_run

fmus = sys.argv[1]
worker = threading.Thread(target=armcosim.run, args=("paper",), kwargs=dict(stop=3, fmu_dir=fmus, build=False))
worker.start()
while not child_run._ONE_CALL.locked():
    time.sleep(0.01)
pid = os.fork()
if pid == 0:                      # the forked process: its own call, its own child
    result = armcosim.run("paper", stop=0.1, fmu_dir=fmus, build=False)
    print("forked call:", float(result.time[-1]), flush=True)
    child_run._close_child()
    os._exit(0)
_, status = os.waitpid(pid, 0)
worker.join()
print("forked exit:", os.waitstatus_to_exitcode(status))
"""


def test_a_fork_while_another_thread_runs_does_not_hang_the_forked_process(fmu_dir):
    # The trial: the API's lock was held across the fork and the forked process's next call hung.
    done = subprocess.run([sys.executable, "-c", FORKED, str(fmu_dir)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines() == ["forked call: 0.1", "forked exit: 0"]


NO_IMPORT_IN_A_CALL = """
import sys, threading
import armcosim
from armcosim.application import child_run

fmus = sys.argv[1]
held = []


class Watch:
    def find_spec(self, name, path=None, target=None):
        if child_run._ONE_CALL.locked() and threading.current_thread() is threading.main_thread():
            held.append(name)
        return None


sys.meta_path.insert(0, Watch())
armcosim.run("paper", stop=0.05, fmu_dir=fmus, build=False)      # the first call: the child started
print("imported holding the lock:", held)
"""


def test_a_call_imports_nothing_while_it_holds_the_apis_lock(fmu_dir):
    # A module lock held across a fork is never released in the forked process: an import the
    # call began under the API's lock hung the forked process's own call (the trial above, 2 in 15)
    done = subprocess.run([sys.executable, "-c", NO_IMPORT_IN_A_CALL, str(fmu_dir)], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines() == ["imported holding the lock: []"]
