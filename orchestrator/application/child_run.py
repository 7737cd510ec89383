"""Run a scenario's Master in a child Python process and hand its Result back.

A Python host that loads pythonfmu FMUs keeps their libraries until it exits, and their finalizer
can then abort the host (armcosim.application.process_exit). The Python API therefore runs every
co-simulation in a child process started with `python -m armcosim.application.child_run`, so a notebook or
a script never loads an FMU library itself: the child leaves through os._exit, and a crash inside an
FMU ends the child, not the caller.

The child stays warm between calls: it keeps its imports and its FMUs loaded (application.kept_master:
the next run over the same FMU files resets the instances), so a loop of API calls pays the
process start, the imports and the loading once. Scenarios and results go as pickles over a socket
pair of their own (not stdout, which an FMU may print to); a result's arrays go beside the pickle in
an anonymous memory file whose descriptor crosses the socket (master.shared_result), so the caller
reads them with one system call instead of unpickling megabytes. Every request carries a number that its
answer repeats, and a call that ends without its answer (a KeyboardInterrupt, any exception) ends
the child: an interrupted call's answer can never be taken for the next call's. The child ends when
the caller closes its end (at exit) or dies, quietly (no traceback for a closed connection); a child
that died running a scenario is reported as such and replaced at the next call. It unpacks its FMUs
into a session folder of its own (armcosim.application.scratch), removed when it leaves.
"""
from __future__ import annotations

import atexit
import itertools
import os
import pickle
import signal
import socket
import subprocess
import sys
import threading
from multiprocessing.connection import Connection
from multiprocessing.reduction import recv_handle

from armcosim.master.cosimulation import CoSimulationError
from armcosim.master.result import Result
from armcosim.master.scenario import Scenario
from armcosim.master.shared_result import imported


class _WarmChild:
    """The child process and the caller's end of its connection; one call at a time."""

    def __init__(self) -> None:
        ours, theirs = socket.socketpair()
        self.process = subprocess.Popen([sys.executable, "-m", "armcosim.application.child_run", str(theirs.fileno())],
                                        stdin=subprocess.DEVNULL, pass_fds=(theirs.fileno(),))
        theirs.close()
        self.connection = Connection(ours.detach())
        self.requests = itertools.count(1)

    def ask(self, scenario: bytes) -> dict | None:
        """The child's outcome of the pickled scenario, or None when the child died before answering (or
        answered another request, which cannot happen while every unanswered call ends the child)."""
        tag = next(self.requests)
        try:
            self.connection.send((tag, scenario))
            answered, outcome = self.connection.recv()
            if outcome.get("shared") is not None:         # the arrays' memory file follows
                outcome["result"] = imported(outcome["result"], outcome["shared"], recv_handle(self.connection))
        except (EOFError, OSError, ValueError, TypeError, RuntimeError):
            return None
        return outcome if answered == tag else None

    def close(self, wait: float = 10) -> int | None:
        self.connection.close()               # the child sees EOF and leaves
        try:
            return self.process.wait(timeout=wait)
        except subprocess.TimeoutExpired:
            self.process.kill()
            return self.process.wait()

    def discard(self) -> None:
        """End the child at once: its answer to an abandoned call must never reach a later one."""
        self.connection.close()
        self.process.kill()
        self.process.wait()


_CHILD: list[_WarmChild] = []
_ONE_CALL = threading.Lock()


def _after_fork_in_child() -> None:
    """A process forked while another thread was inside a call: the lock that thread held and the
    parent's warm child are not this process's; it starts with a free lock and no child. (Nor may a
    module lock be held: what a call imports is imported with this module, so no call imports while
    it holds the lock, and a forked process never waits on an import its parent's thread began.)"""
    global _ONE_CALL
    _ONE_CALL = threading.Lock()
    _CHILD.clear()                           # the parent's: never closed or killed from here


os.register_at_fork(after_in_child=_after_fork_in_child)


def run_in_child(scenario: Scenario | bytes, name: str | None = None) -> tuple[Result, dict[str, dict[str, object]]]:
    """(result, parameters used) of the scenario, or of its pickle named `name`, run in the warm child
    process; a failed run raises CoSimulationError with the rows recorded until then, as Master.run does."""
    if not isinstance(scenario, bytes):
        name, scenario = scenario.name, pickle.dumps(scenario, protocol=pickle.HIGHEST_PROTOCOL)
    with _ONE_CALL:
        if _CHILD and _CHILD[0].process.poll() is not None:    # it died since the last call: a new one
            _CHILD.pop().close()
        if not _CHILD:
            _CHILD.append(_WarmChild())
        try:
            outcome = _CHILD[0].ask(scenario)
        except BaseException:                # KeyboardInterrupt mid-call: the child's answer is nobody's
            _CHILD.pop().discard()
            raise
        if outcome is None:
            code = _CHILD.pop().close()
            raise RuntimeError(f"the co-simulation process of {name!r} ended with exit code {code} "
                               "before it could report (an FMU crashed the process?)")
    if outcome["error"] is not None:
        message, instance, time, stage = outcome["error"]
        raise CoSimulationError(message, instance, time, outcome["result"], stage)
    return outcome["result"], outcome["parameters_used"]


@atexit.register
def _close_child() -> None:
    while _CHILD:
        _CHILD.pop().close()


def _outcome(scenario: bytes) -> dict:
    from armcosim.application.kept_master import master_for_pickled
    from armcosim.master.shared_result import recording_result

    master = master_for_pickled(scenario)
    outcome: dict[str, object] = {"error": None}
    try:
        outcome["result"] = master.run(allocate=recording_result)     # the rows recorded into a memory file
    except CoSimulationError as error:
        outcome["result"] = error.result
        outcome["error"] = (str(error), error.instance, error.time, error.stage)
    outcome["parameters_used"] = master.parameters_used()
    return outcome


def _serve(connection: Connection) -> None:
    """Answer scenarios, each with its request's number, until the caller closes the connection."""
    from multiprocessing.reduction import send_handle

    from armcosim.master.shared_result import exported

    while True:
        try:
            tag, scenario = connection.recv()
        except (EOFError, OSError):
            return
        outcome = _outcome(scenario)
        outcome["result"], outcome["shared"], descriptor = exported(outcome["result"])
        try:
            connection.send((tag, outcome))
            if descriptor is not None:
                send_handle(connection, descriptor, os.getppid())
        except OSError:                      # the caller gave up on this call (and ends this process)
            return
        finally:
            if descriptor is not None:
                os.close(descriptor)         # the caller's copy of the descriptor keeps the memory


if __name__ == "__main__":
    import traceback

    from armcosim.application.process_exit import exit_process
    from armcosim.application.scratch import session_temp_dir

    # The caller's terminal sends Ctrl-C to this process too: the caller decides (it ends the child).
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    code = 0
    try:
        with session_temp_dir():             # the unpacked FMUs go with the child
            _serve(Connection(int(sys.argv[1])))
    except Exception:  # noqa: BLE001 - told on stderr; the caller reports the missing answer
        traceback.print_exc()
        code = 1
    exit_process(code)
