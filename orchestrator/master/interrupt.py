"""SIGINT and SIGTERM as a request to stop at the next communication point, never inside an FMU call.

A KeyboardInterrupt raised while an FMU's Python code runs takes pythonfmu's fatal path and can
corrupt the heap (docs/fmi-notes.md), and the default SIGTERM ends the process with no result file
and the extracted FMUs left in the temporary folder. So, while `stop_on_signals()` is active, both
signals only record themselves; the master looks at `requested()` between steps (one attribute
read) and stops there, and the commands exit with 128 + the signal number (130, 143).

SIGXFSZ (a file-size limit reached) is ignored for the same time, so that such a limit shows as an
OSError on the write, handled like a full disk, instead of killing the process.
"""
from __future__ import annotations

import signal
import threading
from contextlib import contextmanager
from typing import Iterator

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class StopRequest:
    signal: int | None = None       # the first stop signal received while handling is active


STOP_REQUEST = StopRequest()     # read by the master between steps
_depth = 0


def _record(signum: int, frame) -> None:
    # One assignment and nothing else: this may run between two bytecodes of an FMU's Python code.
    if STOP_REQUEST.signal is None:
        STOP_REQUEST.signal = signum


def requested() -> int | None:
    """The stop signal received (signal.SIGINT or SIGTERM), or None."""
    return STOP_REQUEST.signal


def signal_name(signum: int) -> str:
    return signal.Signals(signum).name


def exit_code(signum: int) -> int:
    """The shell's convention for a process ended by a signal: 128 + its number (SIGINT 130, SIGTERM 143)."""
    return 128 + int(signum)


@contextmanager
def stop_on_signals() -> Iterator[None]:
    """Within the block, SIGINT/SIGTERM set requested() instead of raising or killing. Re-entrant; in a
    thread other than the main one (where Python cannot install handlers) it changes nothing. The
    request is cleared when the outermost block ends."""
    global _depth
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {}
    if _depth == 0:
        previous = {number: signal.signal(number, _record) for number in STOP_SIGNALS}
        if hasattr(signal, "SIGXFSZ"):
            previous[signal.SIGXFSZ] = signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    _depth += 1
    try:
        yield
    finally:
        _depth -= 1
        if _depth == 0:
            for number, handler in previous.items():
                signal.signal(number, handler)
            STOP_REQUEST.signal = None
