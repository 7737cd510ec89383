"""Where a built FMU lands, and who may build it: one process at a time, never through a link.

- `staged(target)`: an FMU is written under a temporary name in its own folder (a hidden folder
  `.NAME.XXXX.building/`) and moved over the target with os.replace, which replaces a link at the
  target instead of writing through it (fmus/TwoLinkArm.fmu a link to someone's key file: the link
  goes, the file stays) and never leaves a half-written FMU under the target's name.
- `fresh_under_lock(target, is_fresh, build)`: each FMU file name has a lock file beside it
  (`.NAME.lock`, flock). The FMU is checked under a shared lock and built under an exclusive one,
  then checked again under the shared lock (another process may have built another FMU of that name
  in between: two robots whose names give one prefix, `my-arm` and `my_arm`). With hold=True the
  shared lock stays until `release_held()`, so while a run unpacks and loads the FMU no other
  process can replace it with a different one; two runs that only read it share it.
"""
from __future__ import annotations

import fcntl
import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path
from collections.abc import Callable, Iterator

from armcosim.master.scenario import ScenarioError

#: How often an FMU is built again when another process keeps replacing it with another one.
ATTEMPTS = 4

_HELD: dict[Path, int] = {}           # lock file -> descriptor, shared locks this process holds


class FmuBuildRefused(ScenarioError):
    """An FMU that cannot be built: another process keeps building a different one under its name, or
    its folder cannot hold the lock (read-only, or the lock file is a link)."""


@contextmanager
def staged(target: Path) -> Iterator[Path]:
    """The path to write target's FMU to (in a temporary folder beside it); moved over target when
    the block ends without an exception, removed with its folder either way."""
    target.parent.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".building", dir=target.parent))
    try:
        yield work / target.name
        publish(work / target.name, target)
    finally:
        shutil.rmtree(work, ignore_errors=True)


def publish(built: Path, target: Path) -> None:
    """Move a whole FMU over target: a link there is replaced, never followed; a folder is refused."""
    if target.is_dir() and not target.is_symlink():
        raise IsADirectoryError(f"{target} is a folder, not an FMU: move it away so that the FMU can be built")
    os.replace(built, target)


def _descriptor(target: Path) -> tuple[Path, int | None]:
    """The lock file beside target and its descriptor (None: the folder cannot hold one, read-only)."""
    lock = target.parent / f".{target.name}.lock"
    if lock not in _HELD:
        try:
            target.parent.mkdir(parents=True, exist_ok=True)
            _HELD[lock] = os.open(lock, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC, 0o644)
        except OSError:
            return lock, None
    return lock, _HELD[lock]


def fresh_under_lock(target: Path, is_fresh: Callable[[], bool], build: Callable[[], object],
                     force: bool = False, hold: bool = False) -> bool:
    """Make target fresh (built once anew with force), under its lock; whether it was built. With
    hold, the shared lock is kept until release_held()."""
    was_held = target.parent / f".{target.name}.lock" in _HELD
    lock, descriptor = _descriptor(target)
    if descriptor is None:                 # a folder nobody can build in: fresh FMUs are still used
        if not force and is_fresh():
            return False
        raise FmuBuildRefused(f"{target.parent}: cannot write the FMU directory to build {target.name} (it is "
                           "read-only, or its .lock file is a link); choose another with --fmu-dir")
    rebuilt = False
    try:
        for _ in range(ATTEMPTS):
            fcntl.flock(descriptor, fcntl.LOCK_SH)
            if (rebuilt or not force) and is_fresh():
                return rebuilt
            fcntl.flock(descriptor, fcntl.LOCK_EX)
            if (force and not rebuilt) or not is_fresh():
                build()
                rebuilt = True
        raise FmuBuildRefused(f"{target}: another armcosim process keeps building a different FMU under this name "
                           "(two robot descriptions whose names give one FMU name prefix?); give each robot "
                           "its own prefix with --name (or name = ... in [robot])")
    finally:
        if not hold and not was_held:
            _release(lock)


def _release(lock: Path) -> None:
    descriptor = _HELD.pop(lock, None)
    if descriptor is not None:
        os.close(descriptor)                  # the lock goes with the descriptor


def release_held() -> None:
    """Let other processes rebuild the FMUs this process held for its run."""
    for lock in list(_HELD):
        _release(lock)


def _after_fork_in_child() -> None:
    _HELD.clear()                             # the parent's descriptors; the locks stay the parent's


os.register_at_fork(after_in_child=_after_fork_in_child)
