"""Unpacking zip archives (FMUs, SSP packages) that can neither reach outside nor sink the machine.

Before anything is written, `checked_members` refuses (ScenarioError, exit 2) an archive that is not
a zip, a member whose name is absolute, holds `..` or a drive letter, more than MAX_MEMBERS members,
an FMU whose model description is over 64 MiB, or more than the unpacked-size limit in all
(default 1 GiB; `--max-unpacked MIB` or $ARMCOSIM_MAX_UNPACKED_MIB raise it). Extraction counts the bytes it writes against the same limit
(a header that lies about a size is caught), checks the free space first, and stops between chunks
when a stop signal arrives. A failed or stopped extraction leaves nothing behind.
"""
from __future__ import annotations

import os
import shutil
import tempfile
import zipfile
from contextlib import contextmanager
from pathlib import Path, PurePosixPath
from collections.abc import Callable, Iterator

from armcosim.master.interrupt import requested
from armcosim.master.scenario import ScenarioError

LIMIT_VARIABLE = "ARMCOSIM_MAX_UNPACKED_MIB"
DEFAULT_LIMIT_MIB = 1024
MAX_MEMBERS = 10_000
DESCRIPTION = "modelDescription.xml"
MAX_DESCRIPTION_BYTES = 64 << 20      # an FMU's model description, read whole into memory by fmpy
CHUNK = 1 << 20


class ExtractionInterrupted(Exception):
    """A stop signal arrived during an extraction (which left nothing behind)."""


class ExtractionFailed(OSError):
    """Writing an archive's members failed (a full disk, say); the message names the file and why."""


def unpacked_limit() -> int:
    """The most bytes one archive may unpack to."""
    text = os.environ.get(LIMIT_VARIABLE, "")
    try:
        mib = float(text) if text else DEFAULT_LIMIT_MIB
    except ValueError:
        raise ScenarioError(f"${LIMIT_VARIABLE} = {text!r}: give the limit in MiB, a number > 0") from None
    if not mib > 0:
        raise ScenarioError(f"${LIMIT_VARIABLE} = {text!r}: give the limit in MiB, a number > 0")
    return int(mib * (1 << 20))


@contextmanager
def unpacked_limit_set(mib: float | None) -> Iterator[None]:
    """Within the block the unpacked-size limit is `mib` MiB (None: unchanged), in child processes too."""
    if mib is None:
        yield
        return
    saved = os.environ.get(LIMIT_VARIABLE)
    os.environ[LIMIT_VARIABLE] = repr(float(mib))
    try:
        yield
    finally:
        if saved is None:
            os.environ.pop(LIMIT_VARIABLE, None)
        else:
            os.environ[LIMIT_VARIABLE] = saved


def safe_member_name(name: str) -> str | None:
    """The member's path inside the archive, or None when it is absolute, climbs with `..` or names a drive."""
    path = PurePosixPath(name.replace("\\", "/"))
    if path.is_absolute() or ".." in path.parts or (path.parts and ":" in path.parts[0]):
        return None
    return str(path) if path.parts else None


def checked_members(path: Path, archive: zipfile.ZipFile, what: str = "archive") -> list[zipfile.ZipInfo]:
    """Every member of `archive` (the file at `path`), refused as a whole if any is unsafe or too big."""
    members = archive.infolist()
    if len(members) > MAX_MEMBERS:
        raise ScenarioError(f"{path}: the {what} has {len(members)} members, more than the {MAX_MEMBERS} allowed")
    total, limit = 0, unpacked_limit()
    for member in members:
        if safe_member_name(member.filename) is None:
            raise ScenarioError(f"{path}: member {member.filename!r} of the {what} points outside it (an absolute "
                                "path or ..); refused")
        total += member.file_size
    description = next((member for member in members if member.filename == DESCRIPTION), None)
    if what == "FMU" and description is not None and description.file_size > MAX_DESCRIPTION_BYTES:
        raise ScenarioError(f"{path}: its {DESCRIPTION} unpacks to {_mib(description.file_size)}, more than the "
                            f"{_mib(MAX_DESCRIPTION_BYTES)} armcosim reads; refused")
    if total > limit:
        raise ScenarioError(f"{path}: the {what} unpacks to {_mib(total)}, more than the limit of {_mib(limit)}; "
                            f"if you trust it, raise the limit with --max-unpacked MIB (or ${LIMIT_VARIABLE})")
    return members


def check_archive(path: Path, what: str = "FMU") -> None:
    """Refuse an archive that is not a zip or whose members are unsafe or too big (ScenarioError)."""
    try:
        with zipfile.ZipFile(path) as archive:
            checked_members(path, archive, what)
    except (zipfile.BadZipFile, OSError) as error:
        raise ScenarioError(f"{path}: not a readable {what} (zip file): {error}") from None


def extract_archive(path: Path, what: str = "FMU") -> Path:
    """Unpack the archive into a new temporary folder (the command's: armcosim.application.scratch) and
    return it; nothing is left behind when it fails."""
    folder = Path(tempfile.mkdtemp(prefix="armcosim-unpacked-"))
    try:
        with zipfile.ZipFile(path) as archive:
            members = checked_members(path, archive, what)
            _check_space(path, folder, sum(member.file_size for member in members))
            budget = [unpacked_limit()]
            for member in members:
                target = folder / safe_member_name(member.filename)
                if member.is_dir():
                    target.mkdir(parents=True, exist_ok=True)
                    continue
                target.parent.mkdir(parents=True, exist_ok=True)
                _copy(path, archive, member, target, budget)
    except OSError as error:                  # the disk's failure, not the archive's
        shutil.rmtree(folder, ignore_errors=True)
        if isinstance(error, ExtractionFailed):
            raise
        raise ExtractionFailed(f"unpacking {path} into {folder} failed: {error.strerror or error}") from None
    except BaseException:                      # a damaged archive (BadZipFile), a stop: as they are
        shutil.rmtree(folder, ignore_errors=True)
        raise
    return folder


def extract_member(path: Path, archive: zipfile.ZipFile, member: zipfile.ZipInfo, target: Path) -> None:
    """Write one member to `target` atomically (a hidden partial file, then a rename): the file
    appears whole or not at all."""
    partial = target.with_name(f".{target.name}.{os.getpid()}.part")
    target.parent.mkdir(parents=True, exist_ok=True)
    try:
        _check_space(path, target.parent, member.file_size)
        _copy(path, archive, member, partial, [unpacked_limit()])
        os.replace(partial, target)
    except BaseException:
        partial.unlink(missing_ok=True)
        raise


def remove_dead_partials(folder: Path) -> None:
    """Remove the partial files extract_member left in `folder` (and below) when its process was killed:
    those whose process (the PID in their name) no longer exists."""
    for partial in folder.rglob(".*.part") if folder.is_dir() else ():
        pid = partial.name.rsplit(".", 2)[-2]
        if pid.isdigit() and not _alive(int(pid)):
            partial.unlink(missing_ok=True)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:                      # another user's process: alive
        return True
    return True


def _copy(path: Path, archive: zipfile.ZipFile, member: zipfile.ZipInfo, target: Path, budget: list[int],
          stop: Callable[[], object] = requested) -> None:
    with archive.open(member) as source, open(target, "wb") as sink:
        while chunk := source.read(CHUNK):
            budget[0] -= len(chunk)
            if budget[0] < 0:
                raise ScenarioError(f"{path}: {member.filename!r} unpacks to more than its header says and than "
                                    f"the limit of {_mib(unpacked_limit())}; refused")
            if stop() is not None:
                raise ExtractionInterrupted(f"unpacking {path} was interrupted")
            sink.write(chunk)


def _check_space(path: Path, folder: Path, size: int) -> None:
    free = shutil.disk_usage(folder).free
    if size > free:
        raise ExtractionFailed(f"unpacking {path} needs {_mib(size)}, only {_mib(free)} free in {folder}")


def _mib(count: int) -> str:
    return f"{count / (1 << 20):.1f} MiB"
