"""The output folder of a command, checked and claimed before the first step.

`OutputFolder(path, expected_bytes, writes)` as a context manager:
- refuses (ScenarioError, so exit 2 before anything runs) a path that is an existing file, a folder
  that cannot be created or written, a disk with less free space than the command will write, and a
  folder holding a file that the command would overwrite (`writes`: every name it may write) and that
  armcosim did not write there (naming the file);
- holds an exclusive lock (fcntl.flock on `.armcosim.lock`) for as long as the command runs, so a
  second command into the same folder is refused while the first one runs;
- deletes, before the command writes, exactly the files the previous command there wrote: the lock
  file holds their list (a file is listed before it is written, so a killed run's files are known)
  and, once that command ended, each file's size and modification time; a listed file changed since
  (a user's edit, a user's file under that name) is no longer taken as ours and is left alone.
  A file is proved ours only by its stamp (size, modification time in ns, inode), recorded after it
  was written; a listed file without a stamp (a killed run, a run.json or lock file anyone could
  have written, a folder copied from elsewhere) is left alone, and so is every name whose path
  crosses a symbolic link (a linked sub-folder is never entered, neither to delete nor to write).
  A link armcosim made under a claimed name (results/latest) is proved by the stamp of the link
  itself (lstat), and only the link is ever deleted, never what it points to.
  Hidden partial files of listed names go too; folders that only held listed files are removed.
  `removed` lists what was deleted, `left_alone` what was listed but not proved ours. A folder thus
  never holds files of two different runs, and no file armcosim did not write is ever deleted or
  overwritten.
"""
from __future__ import annotations

import fcntl
import json
import os
import shutil
from pathlib import Path, PurePosixPath
from collections.abc import Iterable

from armcosim.master.result import partial_path
from armcosim.master.scenario import ScenarioError

LOCK_FILE = ".armcosim.lock"
SPACE_MARGIN = 1 << 20           # bytes beyond the expected size: run.json, figures, file-system slack


class OutputFolder:
    def __init__(self, path: Path | str, expected_bytes: int, writes: Iterable[str] = (),
                 option: str = "--out") -> None:
        self.path = Path(path)
        self.expected_bytes = int(expected_bytes)
        self.writes = list(writes)
        self.option = option
        self.files: list[str] = []
        self.removed: list[Path] = []        # the previous run's files, removed on entering
        self.left_alone: list[str] = []      # listed by the previous run's record, not proved ours
        self._lock = None

    def __enter__(self) -> OutputFolder:
        where = f"{self.option} {self.path}"
        try:
            if self.path.exists() and not self.path.is_dir():
                raise ScenarioError(f"{where}: is an existing file, not a folder; choose a folder for the results")
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as error:            # a name too long for the file system, say
            raise ScenarioError(f"{where}: cannot create the output folder: {error.strerror or error}") from None
        if not os.access(self.path, os.W_OK | os.X_OK):
            raise ScenarioError(f"{where}: the output folder is not writable")
        lock_path = self.path / LOCK_FILE
        if lock_path.is_symlink() or (lock_path.exists() and not lock_path.is_file()):
            raise ScenarioError(f"{where}: {lock_path} is not armcosim's lock file; move it or choose another folder")
        created = not lock_path.exists()
        try:
            self._lock = open(lock_path, "a+", encoding="utf-8")
        except OSError as error:
            raise ScenarioError(f"{where}: the output folder is not writable: {error.strerror or error}") from None
        try:
            fcntl.flock(self._lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            owner = self._manifest().get("pid", "?")
            self._lock.close()
            self._lock = None
            raise ScenarioError(f"{where}: another armcosim run (process {owner}) is writing into this folder; "
                                "wait for it to finish or choose another folder") from None
        try:
            previous = self._manifest()
            if previous is None:
                raise ScenarioError(f"{where}: {lock_path} is not armcosim's lock file (it holds something "
                                    "else); move it or choose another folder")
            ours = self._ours(previous)
            self._refuse_foreign(where, ours)
            self._check_space(where)
            self.removed = self._remove(ours)
            self._save_manifest()
        except BaseException:
            self._lock.close()
            self._lock = None
            if created:                  # refused: the folder is left as it was found
                lock_path.unlink(missing_ok=True)
            raise
        return self

    def __exit__(self, *exc) -> None:
        if self._lock is not None:
            try:
                self._save_manifest(stamps=True)     # what the next command may take as ours
            except OSError:
                pass
            self._lock.close()           # releases the lock; the manifest stays for the next run
            self._lock = None

    def claim(self, name: str) -> Path:
        """The path of a file this command writes, listed (as ours) before it is written. A file already
        there under a name not claimed before is not ours (the previous run's went on entering):
        ScenarioError naming it, and it stays as it is."""
        if _relative(name) is None:
            raise ValueError(f"{name!r} is not a name inside the output folder")
        path = self.path / name
        crossing = _link_on_the_way(self.path, name)
        if crossing is not None:
            raise ScenarioError(f"{self.option} {self.path}: {crossing} is a symbolic link; armcosim writes "
                                f"{name} only into folders of its own, never through a link; move it or choose "
                                "another folder")
        if name not in self.files:
            if path.exists() or path.is_symlink():
                raise ScenarioError(f"{self.option} {self.path}: {path} is not a file of an earlier armcosim run "
                                    "here, and this command would overwrite it; move it or choose another folder")
            self.files.append(name)
            self._save_manifest(stamps=True)         # the files written so far are proved ours
        return path

    def stamp_written(self) -> None:
        """Record the stamps of the claimed files as they are now: a file written before the command
        ends (run.json's record of a run under way) is then ours to replace even if the process is
        killed before it ends."""
        self._save_manifest(stamps=True)

    def adopt(self, names: Iterable[str]) -> None:
        """Take as claimed the files of `names` that a forked child of this command claimed and wrote
        (the child's claims never reach this process's list)."""
        for name in names:
            if name not in self.files and _relative(name) is not None and (self.path / name).is_file() \
                    and _link_on_the_way(self.path, name) is None:
                self.files.append(name)

    def left_alone_notice(self) -> str | None:
        """A line saying which listed files were left alone (not proved to be the previous run's)."""
        if not self.left_alone:
            return None
        return (f"{self.option} {self.path}: left alone (listed by an earlier run's record, but not proved "
                f"to be its files, or reached through a link): {', '.join(self.left_alone)}")

    def present(self) -> list[str]:
        """The files claimed so far that exist."""
        return [name for name in self.files if (self.path / name).is_file()]

    def _ours(self, manifest: dict) -> set[str]:
        """The names the previous command wrote that provably still hold what it wrote: a regular file
        inside the folder, reached without crossing a link, whose stamp is the one recorded after it
        was written. Every other listed name that exists goes to left_alone."""
        stamps = manifest.get("stamps") if isinstance(manifest.get("stamps"), dict) else {}
        ours = set()
        for name in manifest.get("files") or ():
            if not isinstance(name, str) or _relative(name.rstrip("/")) is None:
                continue                                   # a manifest never reaches outside
            name = name.rstrip("/")
            path = self.path / name
            if _link_on_the_way(self.path, name) is not None:
                self.left_alone.append(name)               # a linked sub-folder is never entered
            elif not path.exists() and not path.is_symlink():
                ours.add(name)                             # nothing there: only its partial file can go
            elif (path.is_symlink() or path.is_file()) and _stamp(path) == stamps.get(name):
                ours.add(name)          # a regular file, or a link armcosim made (results/latest): its own stamp
            else:
                self.left_alone.append(name)
        return ours

    def _refuse_foreign(self, where: str, ours: set[str]) -> None:
        for name in self.writes:
            path = self.path / name
            crossing = _link_on_the_way(self.path, name)
            if crossing is not None:
                raise ScenarioError(f"{where}: {crossing} is a symbolic link, and this command would write "
                                    f"{name} through it; armcosim writes only into folders of its own: move "
                                    "the link or choose another folder")
            if (path.exists() or path.is_symlink()) and name not in ours:
                raise ScenarioError(f"{where}: {path} is not a file of an earlier armcosim run here (armcosim "
                                    "did not write it, or it changed since), and this command would overwrite "
                                    "it; move it or choose another folder")

    def _check_space(self, where: str) -> None:
        free = shutil.disk_usage(self.path).free
        if self.expected_bytes + SPACE_MARGIN > free:
            raise ScenarioError(f"{where}: the results need about {_size(self.expected_bytes + SPACE_MARGIN)}, "
                                f"only {_size(free)} free there; free some space, choose another folder or "
                                "shorten the run")

    def _manifest(self) -> dict | None:
        """The lock file's manifest ({} when empty), None when the file holds something else."""
        try:
            self._lock.seek(0)
            text = self._lock.read(1 << 22)
        except (OSError, UnicodeDecodeError):
            return None
        if not text.strip():
            return {}
        try:
            data = json.loads(text)
        except ValueError:
            return None
        return data if isinstance(data, dict) and isinstance(data.get("files", []), list) else None

    def _remove(self, names: set[str]) -> list[Path]:
        removed = []
        for name in sorted(names):
            path = self.path / name
            if _link_on_the_way(self.path, name) is not None:
                continue
            for candidate in (path, partial_path(path)):
                if candidate.is_symlink() or candidate.is_file():
                    candidate.unlink(missing_ok=True)     # a link itself, never what it points to
                    if candidate == path:
                        removed.append(path)
            for parent in PurePosixPath(name).parents:        # runs/run_03/ when it held only ours
                if str(parent) == ".":
                    break
                try:
                    (self.path / parent).rmdir()
                except OSError:
                    break
        return removed

    def _save_manifest(self, stamps: bool = False) -> None:
        manifest: dict[str, object] = {"pid": os.getpid(), "files": self.files}
        if stamps:
            manifest["stamps"] = {name: _stamp(self.path / name) for name in self.files
                                  if (self.path / name).is_symlink() or (self.path / name).is_file()}
        self._lock.seek(0)
        self._lock.truncate()
        self._lock.write(json.dumps(manifest) + "\n")
        self._lock.flush()


def _relative(name: str) -> str | None:
    """`name` when it is a plain relative path inside a folder (no .., not absolute), else None."""
    path = PurePosixPath(name)
    if not name or path.is_absolute() or ".." in path.parts or "\\" in name or name != str(path):
        return None
    return name


def _stamp(path: Path) -> list[int]:
    """What proves a file is the one armcosim wrote: its size, modification time (ns) and inode."""
    status = path.lstat()
    return [status.st_size, status.st_mtime_ns, status.st_ino]


def _link_on_the_way(folder: Path, name: str) -> Path | None:
    """The first sub-folder of `folder` on the way to `name` that is a symbolic link (or not a
    folder), None when the path stays inside folder's own folders."""
    here = folder
    for part in PurePosixPath(name).parts[:-1]:
        here = here / part
        if here.is_symlink() or (here.exists() and not here.is_dir()):
            return here
    return None


def _size(count: float) -> str:
    for unit in ("bytes", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if count < 1024 or unit == "PiB":
            return f"{count:.0f} {unit}" if unit == "bytes" else f"{count:.3g} {unit}"
        count /= 1024
    return ""
