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

Stop signals sent to the parent (a batch system's SIGTERM, say) are passed on to the child, which
stops at its next communication point as an unforked run does; the terminal's Ctrl-C reaches both,
and a second request changes nothing (armcosim.master.interrupt keeps the first).
"""
from __future__ import annotations

import codecs
import logging
import os
import select
import signal
import sys
import traceback
from pathlib import Path
from typing import Callable

from armcosim.master.interrupt import STOP_SIGNALS, StopSignal, exit_code


def run_in_fork(body: Callable[[], int]) -> tuple[int | None, int | None]:
    """(exit code, None) of body() run in a forked child, or (None, signal) when a signal killed it.
    The child never returns here: it ends with os._exit after flushing its streams. A standard stream
    that is no file of the process (a test's capture, say) gets the child's text through a pipe."""
    for stream in (sys.stdout, sys.stderr):
        _flush(stream)                        # else the child would print the parent's buffered text again
    relays = {name: os.pipe() for name in ("stdout", "stderr") if not _is_a_file(getattr(sys, name))}
    pid = os.fork()
    if pid == 0:                              # pragma: no cover - the child's coverage is not collected
        for name, (reading, writing) in relays.items():
            os.close(reading)
            _replace_stream(name, open(writing, "w", buffering=1, encoding="utf-8", errors="backslashreplace"))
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


def _relay(pipes: dict[int, str]) -> None:
    """Copy the child's text from each pipe to this process's stream of that name until the child
    closes them all (it ends)."""
    decoders = {reading: codecs.getincrementaldecoder("utf-8")("replace") for reading in pipes}
    while pipes:
        ready, _, _ = select.select(list(pipes), [], [])
        for reading in ready:
            data = os.read(reading, 65536)
            stream = getattr(sys, pipes[reading])
            stream.write(decoders[reading].decode(data, final=not data))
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
