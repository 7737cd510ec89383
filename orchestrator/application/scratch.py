"""The one temporary folder of a command: every temporary file lives in it and goes with it.

`session_temp_dir()` makes $TMPDIR/armcosim-session-PID-XXXX, points Python's tempfile module and
$TMPDIR (inherited by Dask's worker processes, a child run, a compiler) at it for the command's
life, and removes it when the command ends, however it ends. A killed process (SIGKILL) cannot
clean up: its folder holds `.alive`, locked (flock) by the process that made it, and the lock goes
with the process, so the next command removes every session folder whose lock it can take: proof
that its owner is dead.
"""
from __future__ import annotations

import fcntl
import os
import shutil
import signal
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path
from collections.abc import Iterator

from armcosim.master.interrupt import STOP_SIGNALS

PREFIX = "armcosim-session-"
ALIVE = ".alive"
#: A folder this young without its lock file may be one being made this instant: left alone.
YOUNG_SECONDS = 60

_active: list[Path] = []


@contextmanager
def session_temp_dir() -> Iterator[Path]:
    """The command's temporary folder (re-entrant: an inner block gets the outer one's)."""
    if _active:
        yield _active[-1]
        return
    base = Path(tempfile.gettempdir())
    remove_dead_sessions(base)
    # A stop signal while the folder is made would leave it behind: the signals wait (blocked) until
    # it is made, and are let through inside the block that removes it.
    blocked = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
    saved = tempfile.tempdir, os.environ.get("TMPDIR")
    folder = alive = None
    try:
        folder = Path(tempfile.mkdtemp(prefix=f"{PREFIX}{os.getpid()}-", dir=base))
        alive = open(folder / ALIVE, "w")
        fcntl.flock(alive, fcntl.LOCK_EX)
        tempfile.tempdir, os.environ["TMPDIR"] = str(folder), str(folder)
        _active.append(folder)
        signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
        yield folder
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
        if _active and _active[-1] == folder:
            _active.pop()
        tempfile.tempdir = saved[0]
        if saved[1] is None:
            os.environ.pop("TMPDIR", None)
        else:
            os.environ["TMPDIR"] = saved[1]
        if folder is not None:
            shutil.rmtree(folder, ignore_errors=True)
        if alive is not None:
            alive.close()


def remove_dead_sessions(base: Path) -> list[Path]:
    """Remove the session folders in `base` whose process is gone (their lock can be taken)."""
    removed = []
    for folder in base.glob(f"{PREFIX}*"):
        if folder.is_dir() and not folder.is_symlink() and _owner_dead(folder):
            shutil.rmtree(folder, ignore_errors=True)
            removed.append(folder)
    return removed


def _owner_dead(folder: Path) -> bool:
    try:
        descriptor = os.open(folder / ALIVE, os.O_RDONLY)
    except FileNotFoundError:
        try:
            return time.time() - folder.stat().st_mtime > YOUNG_SECONDS
        except OSError:
            return False
    except OSError:
        return False                      # not ours to judge (another user's, say)
    try:
        fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
        return True
    except OSError:
        return False
    finally:
        os.close(descriptor)
