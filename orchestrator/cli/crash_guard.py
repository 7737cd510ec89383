"""`armcosim run` survives an FMU that crashes the process: the co-simulation runs in a forked child.

An FMU's library runs inside the process that loads it; a segmentation fault there (while it loads,
initialises or steps) kills that process by the signal, with no word of armcosim's. The command
therefore forks once the scenario is checked, its FMUs built and the output folder claimed (a fork
costs a few milliseconds; the child inherits every import, the output folder's lock and the
session's temporary folder), runs the co-simulation and its report in the child, and waits. A child
that ends by itself gives the command its exit code. A child killed by a signal is reported by the
parent (crashed_run): the signal, how far the run got (the FMUs unpacked so far, the last row the
result file holds), run.json finished as partial with the whole rows written so far kept; the
session's temporary folder (the child's unpacked FMUs) goes when the command ends; exit code 1.

The child's log records go to the parent's handlers through a pipe (each printed once, by the
parent), and a standard stream that is no file of the process (a test's capture) gets the child's
text through a pipe too; a real terminal or file is written by the child directly (a progress bar
stays a terminal's).

Stop signals sent to the parent (a batch system's SIGTERM, say) are passed on to the child, which
stops at its next communication point as an unforked run does; the terminal's Ctrl-C reaches both,
and a second request changes nothing (armcosim.master.interrupt keeps the first).
"""
from __future__ import annotations

import codecs
import json
import logging
import os
import select
import signal
import sys
import traceback
from pathlib import Path
from collections.abc import Callable

from armcosim.master.interrupt import STOP_SIGNALS, StopSignal, exit_code

_LOG = "log"                                 # the pipe of the child's log records


def run_in_fork(body: Callable[[], int]) -> tuple[int | None, int | None]:
    """(exit code, None) of body() run in a forked child, or (None, signal) when a signal killed it.
    The child never returns here: it ends with os._exit after flushing its streams. A standard stream
    that is no file of the process (a test's capture, say) gets the child's text through a pipe."""
    for stream in (sys.stdout, sys.stderr):
        _flush(stream)                        # else the child would print the parent's buffered text again
    relays = {name: os.pipe() for name in ("stdout", "stderr") if not _is_a_file(getattr(sys, name))}
    relays[_LOG] = os.pipe()
    parent = os.getpid()
    pid = os.fork()
    if pid == 0:                              # pragma: no cover - the child's coverage is not collected
        _die_with(parent)
        for name, (reading, writing) in relays.items():
            os.close(reading)
            stream = open(writing, "w", buffering=1, encoding="utf-8", errors="backslashreplace")
            if name == _LOG:
                _log_to(stream)
            else:
                _replace_stream(name, stream)
        os._exit(_child(body))
    for _, writing in relays.values():
        os.close(writing)
    previous = {signum: signal.getsignal(signum) for signum in STOP_SIGNALS}

    def forward(signum: int, frame) -> None:
        try:
            os.kill(pid, signum)
        except ProcessLookupError:
            pass
        handler = previous[signum]
        if callable(handler):
            try:
                handler(signum, frame)        # the parent records it too (interrupt.requested)
            except StopSignal:                # outside a stop_on_signals block: the child decides
                pass

    for signum in STOP_SIGNALS:
        signal.signal(signum, forward)
    try:
        _relay({reading: name for name, (reading, _) in relays.items()})
        _, status = os.waitpid(pid, 0)        # restarted after each forwarded signal (PEP 475)
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
    if os.WIFSIGNALED(status):
        return None, os.WTERMSIG(status)
    return os.waitstatus_to_exitcode(status), None


def _die_with(parent: int) -> None:
    """The child ends when the parent does (Linux's PR_SET_PDEATHSIG): a parent killed by SIGKILL
    leaves no run going on that no command waits for or reports."""
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    except (OSError, AttributeError):         # not Linux: the child finishes its run alone
        return
    if os.getppid() != parent:                # the parent died before the request took effect
        os._exit(1)


#: prctl's option that sends the child a signal when its parent dies (linux/prctl.h).
_PR_SET_PDEATHSIG = 1


def _child(body: Callable[[], int]) -> int:
    """body()'s exit code, with the command line's own handling of what escapes it."""
    from armcosim.master.scenario import ScenarioError

    try:
        code = body()
    except StopSignal as stop:
        print(f"{stop}", file=sys.stderr)
        code = exit_code(stop.signal)
    except ScenarioError as error:
        print(f"error: {error}", file=sys.stderr)
        code = 2
    except SystemExit as leaving:
        code = leaving.code if isinstance(leaving.code, int) else 1
    except BaseException:                     # noqa: BLE001 - told, as the unforked command would
        traceback.print_exc()
        code = 1
    for stream in (sys.stdout, sys.stderr):
        _flush(stream)
    return code


def _is_a_file(stream) -> bool:
    try:
        stream.fileno()
        return True
    except (AttributeError, OSError, ValueError):
        return False


def _replace_stream(name: str, stream) -> None:
    """sys.stdout or sys.stderr replaced, in the logging handlers that wrote to it too."""
    old = getattr(sys, name)
    setattr(sys, name, stream)
    for handler in logging.getLogger().handlers:
        if getattr(handler, "stream", None) is old:
            handler.setStream(stream)


class _ToParent(logging.Handler):
    """The child's log records, as JSON lines for the parent's handlers (its stderr, a test's capture)."""

    def __init__(self, stream) -> None:
        super().__init__()
        self.stream = stream

    def emit(self, record: logging.LogRecord) -> None:
        try:
            self.stream.write(json.dumps({"name": record.name, "levelno": record.levelno,
                                          "levelname": record.levelname, "msg": record.getMessage()}) + "\n")
        except Exception:  # noqa: BLE001 - logging must not fail the run
            self.handleError(record)


def _log_to(stream) -> None:
    root = logging.getLogger()
    for handler in list(root.handlers):
        root.removeHandler(handler)           # the parent's handlers print each record once
    root.addHandler(_ToParent(stream))


def _relay(pipes: dict[int, str]) -> None:
    """Copy the child's text from each pipe to this process's stream of that name, and its log
    records to this process's loggers, until the child closes them all (it ends)."""
    decoders = {reading: codecs.getincrementaldecoder("utf-8")("replace") for reading in pipes}
    pending = ""                              # a log line not yet whole
    while pipes:
        ready, _, _ = select.select(list(pipes), [], [])
        for reading in ready:
            data = os.read(reading, 65536)
            text = decoders[reading].decode(data, final=not data)
            if pipes[reading] == _LOG:
                *lines, pending = (pending + text).split("\n")
                for line in lines:
                    fields = json.loads(line)
                    logging.getLogger(fields["name"]).handle(logging.makeLogRecord({**fields, "args": None}))
            else:
                getattr(sys, pipes[reading]).write(text)
            if not data:
                os.close(reading)
                del pipes[reading]


def _flush(stream) -> None:
    try:
        if stream is not None:
            stream.flush()
    except (OSError, ValueError):
        pass


def unpacked_count(session: Path) -> int:
    """How many FMUs the child unpacked into the session's temporary folder (armcosim.master.archive)."""
    return sum(1 for path in session.glob("armcosim-unpacked-*") if path.is_dir())


def kept_rows(partial: Path, final: Path) -> tuple[int, float | None]:
    """The whole rows of a CSV result file the child was writing (its hidden file `partial`), moved to
    `final` (removed when it holds no row): (rows, time of the last)."""
    try:
        data = partial.read_bytes()
    except OSError:
        return 0, None
    whole = data[:data.rfind(b"\n") + 1]
    lines = whole.split(b"\n")[1:-1]          # the header, then the rows
    if not lines:
        partial.unlink(missing_ok=True)
        return 0, None
    with open(partial, "r+b") as handle:
        handle.truncate(len(whole))
    os.replace(partial, final)
    return len(lines), float(lines[-1].split(b",", 1)[0])


def crash_message(scenario, signum: int, unpacked: int, rows: int,
                  last_time: float | None) -> tuple[str | None, float, str, str]:
    """(instance or None, time, stage, message) of a run whose process a signal killed, as far as the
    parent can tell: the FMU that was loading (instances load one by one in the scenario's order,
    each unpacked first), or the steps after the last row written (rows reach the file in blocks:
    the crash came at or after that time)."""
    name = signal.Signals(signum).name
    order = list(scenario.order)
    start = f"t = {scenario.start_time:.9g} s"
    if rows:
        return (None, last_time, "doStep",
                f"an FMU killed the co-simulation process with {name} while the FMUs ({', '.join(order)}) "
                f"stepped, at or after t = {last_time:.9g} s (the last row written)")
    if not 0 < unpacked <= len(order):
        return (None, scenario.start_time, "set-up",
                f"an FMU killed the co-simulation process with {name} at {start}, before the first row was "
                f"written (FMUs {', '.join(order)})")
    instance = order[unpacked - 1]
    fmu = f"FMU {instance!r} ({scenario.instances[instance].fmu})"
    if unpacked < len(order):                 # the next one was never unpacked: this one was loading
        return (instance, scenario.start_time, "set-up",
                f"{fmu} killed the co-simulation process with {name} while it was loaded or initialised at "
                f"{start} ({unpacked} of the {len(order)} FMUs unpacked, in the order {', '.join(order)})")
    return (None, scenario.start_time, "set-up",
            f"an FMU killed the co-simulation process with {name} at {start}, before the first row was "
            f"written: {fmu}, the last of {', '.join(order)} to load, while it was loaded or initialised, "
            "or the FMUs in their first steps")
