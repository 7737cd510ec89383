"""Entries of a per-user cache that are trusted only as far as the sha256 recorded beside them proves:
the C step loop's library and the native build's objects.

An entry is read without following a link, and used only when its bytes have the sha256 in
`ENTRY.sha256` (itself not a link); it is written under a fresh name and moved over its own name
(a link there is replaced, never written through), its checksum after it; checking and writing one
entry happen under its lock (`.ENTRY.lock` beside it), so that a process never reads an entry
between another's two moves.
"""
from __future__ import annotations

import contextlib
import fcntl
import hashlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path


def usable_folder(cache: Path) -> Path:
    """The cache folder, made if missing; refused (OSError) when it is a link."""
    cache.mkdir(parents=True, exist_ok=True)
    if cache.is_symlink():
        raise OSError(f"{cache} is a link")
    return cache


@contextlib.contextmanager
def entry_lock(entry: Path) -> Iterator[None]:
    """Hold the entry's exclusive lock (OSError when its lock file cannot be opened)."""
    descriptor = os.open(entry.with_name(f".{entry.name}.lock"), os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC,
                         0o600)
    try:
        fcntl.flock(descriptor, fcntl.LOCK_EX)
        yield
    finally:
        os.close(descriptor)


def intact_bytes(entry: Path) -> bytes | None:
    """The entry's bytes when it is a file (not a link) whose sha256 is the one recorded beside it."""
    try:
        descriptor = os.open(entry, os.O_RDONLY | os.O_NOFOLLOW | os.O_CLOEXEC)
    except OSError:
        return None
    try:
        with os.fdopen(descriptor, "rb") as file:
            data = file.read()
        if Path(f"{entry}.sha256").is_symlink():
            return None
        recorded = Path(f"{entry}.sha256").read_text().strip()
    except (OSError, UnicodeDecodeError):
        return None
    return data if recorded == hashlib.sha256(data).hexdigest() else None


def was_there(entry: Path) -> bool:
    """Something stood at the entry or its checksum: an entry found not intact was damaged, not missing."""
    return entry.exists() or entry.is_symlink() or Path(f"{entry}.sha256").exists()


def store(entry: Path, data: bytes) -> None:
    """Write the entry and then its checksum, each under a fresh name moved over its own (OSError)."""
    for path, content in ((entry, data), (Path(f"{entry}.sha256"), (hashlib.sha256(data).hexdigest() + "\n").encode())):
        descriptor, partial = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
        try:
            with os.fdopen(descriptor, "wb") as file:
                file.write(content)
            os.replace(partial, path)
        finally:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(partial)
