"""SIGINT, SIGTERM and SIGHUP: stop at once while nothing runs inside an FMU, else at the next
communication point.

Two modes, both installed by the command line for its whole life (`handle_stop_signals()`):
- outside any `stop_on_signals()` block (reading files, building, extracting, checking), the first
  stop signal raises StopSignal at once: the command unwinds (its temporary folders and locks go
  with it) and exits with 128 + the signal number, no traceback;
- inside `stop_on_signals()` (a co-simulation, the writing of its results, a sweep), a signal only
  records itself: a KeyboardInterrupt raised while an FMU's Python code runs takes pythonfmu's fatal
  path and can corrupt the heap (docs/fmi-notes.md). The master looks at `requested()` between
  steps (one attribute read) and stops there, keeping the rows so far.
A signal that arrives once the work is complete changes nothing: the command exits 0.

SIGHUP (a closed terminal, a dropped ssh session) is handled as SIGTERM; its exit code is 129.
SIGXFSZ (a file-size limit reached) is ignored meanwhile, so that such a limit shows as an OSError
on the write, handled like a full disk, instead of killing the process.
"""
from __future__ import annotations

import signal
import threading
from contextlib import contextmanager
from collections.abc import Iterator

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class StopRequest:
    signal: int | None = None       # the first stop signal received while handling is active


class StopSignal(BaseException):
    """Raised by the first stop signal outside a stop_on_signals() block (not an Exception: no
    `except Exception` of a check or a clean-up swallows it)."""

    def __init__(self, signum: int) -> None:
        super().__init__(f"interrupted by {signal_name(signum)}")
        self.signal = signum


STOP_REQUEST = StopRequest()     # read by the master between steps
_installed = 0                   # nesting of the blocks that installed the handlers
_deferring = 0                   # nesting of stop_on_signals() blocks


def _record(signum: int, frame) -> None:
    # Inside stop_on_signals() one assignment and nothing else: this may run between two bytecodes
    # of an FMU's Python code. Outside, the first signal unwinds the command at once.
    if STOP_REQUEST.signal is None:
        STOP_REQUEST.signal = signum
        if not _deferring:
            raise StopSignal(signum)


def requested() -> int | None:
    """The stop signal received (signal.SIGINT, SIGTERM or SIGHUP), or None."""
    return STOP_REQUEST.signal


def signal_name(signum: int) -> str:
    return signal.Signals(signum).name


def exit_code(signum: int) -> int:
    """The shell's convention for a process ended by a signal: 128 + its number (SIGHUP 129, SIGINT 130,
    SIGTERM 143)."""
    return 128 + int(signum)


@contextmanager
def _handlers() -> Iterator[None]:
    global _installed
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {}
    if _installed == 0:
        previous = {number: signal.signal(number, _record) for number in STOP_SIGNALS}
        if hasattr(signal, "SIGXFSZ"):
            previous[signal.SIGXFSZ] = signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    _installed += 1
    try:
        yield
    finally:
        _installed -= 1
        if _installed == 0:
            for number, handler in previous.items():
                signal.signal(number, handler)
            STOP_REQUEST.signal = None


@contextmanager
def handle_stop_signals() -> Iterator[None]:
    """The command line's whole life: a stop signal raises StopSignal, or inside stop_on_signals()
    asks to stop. The request is cleared when the outermost block ends."""
    with _handlers():
        yield


@contextmanager
def stop_on_signals() -> Iterator[None]:
    """Within the block, SIGINT/SIGTERM/SIGHUP set requested() instead of raising or killing.
    Re-entrant; in a thread other than the main one (where Python cannot install handlers) it
    changes nothing. Without an enclosing handle_stop_signals(), the request is cleared when the
    block ends."""
    global _deferring
    main = threading.current_thread() is threading.main_thread()
    with _handlers():
        _deferring += main
        try:
            yield
        finally:
            _deferring -= main
