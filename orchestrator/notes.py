"""What a command says beside its results, on stderr: notes (a folder replaced, the Dask dashboard's
address, each reproduction run done), left out with `--quiet`; details, only with `--verbose`.
Errors and warnings are printed whatever the level. The level is the process's, as logging's is."""
from __future__ import annotations

import sys

QUIET, NORMAL, VERBOSE = 0, 1, 2
_level = NORMAL


def set_level(level: int) -> None:
    global _level
    _level = level


def level() -> int:
    return _level


def note(text: str) -> None:
    """A note for the user on stderr, unless --quiet."""
    if _level >= NORMAL:
        print(text, file=sys.stderr)


def detail(text: str) -> None:
    """A detail on stderr, only with --verbose."""
    if _level >= VERBOSE:
        print(text, file=sys.stderr)
