"""The output folder of a command, checked and claimed before the first step.

`OutputFolder(path, expected_bytes, replaces)` as a context manager:
- refuses (ScenarioError, so exit 2 before anything runs) a path that is an existing file, a folder
  that cannot be created or written, and a disk with less free space than the run will write;
- holds an exclusive lock (fcntl.flock on `.armcosim.lock`) for as long as the command runs, so a
  second run into the same folder is refused while the first one runs;
- removes, before the run, the files of the previous run there (armcosim.locations.clear_run_folder,
  the one place that knows them): those listed in the lock file's manifest (every file a run claims
  is listed before it is written), those named in `replaces` (the names this command writes), and a
  run's result files, run.json and figures; with their hidden partial files. `removed` lists them. A folder thus never holds
  files of two different runs. Other files in the folder are left alone.
"""
from __future__ import annotations

import fcntl
import json
import os
import shutil
from pathlib import Path
from typing import Iterable

from armcosim.master.scenario import ScenarioError

LOCK_FILE = ".armcosim.lock"
SPACE_MARGIN = 1 << 20           # bytes beyond the expected size: run.json, figures, file-system slack


class OutputFolder:
    def __init__(self, path: Path | str, expected_bytes: int, replaces: Iterable[str] = (),
                 option: str = "--out") -> None:
        self.path = Path(path)
        self.expected_bytes = int(expected_bytes)
        self.replaces = list(replaces)
        self.option = option
        self.files: list[str] = []
        self.removed: list[Path] = []        # the previous run's files, removed on entering
        self._lock = None

    def __enter__(self) -> "OutputFolder":
        where = f"{self.option} {self.path}"
        if self.path.exists() and not self.path.is_dir():
            raise ScenarioError(f"{where}: is an existing file, not a folder; choose a folder for the results")
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise ScenarioError(f"{where}: cannot create the output folder: {error.strerror or error}") from None
        if not os.access(self.path, os.W_OK | os.X_OK):
            raise ScenarioError(f"{where}: the output folder is not writable")
        try:
            self._lock = open(self.path / LOCK_FILE, "a+")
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
            self._check_space(where)
            self._remove_previous_run()
            self._save_manifest()
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def __exit__(self, *exc) -> None:
        if self._lock is not None:
            self._lock.close()           # releases the lock; the manifest stays for the next run
            self._lock = None

    def claim(self, name: str) -> Path:
        """The path of a file (or folder, name ending in /) this run writes, listed before it is written."""
        if name not in self.files:
            self.files.append(name)
            self._save_manifest()
        return self.path / name.rstrip("/")

    def _check_space(self, where: str) -> None:
        free = shutil.disk_usage(self.path).free
        if self.expected_bytes + SPACE_MARGIN > free:
            raise ScenarioError(f"{where}: the results need about {_size(self.expected_bytes + SPACE_MARGIN)}, "
                                f"only {_size(free)} free there; free some space, choose another folder or "
                                "shorten the run")

    def _manifest(self) -> dict:
        try:
            self._lock.seek(0)
            data = json.loads(self._lock.read() or "{}")
            return data if isinstance(data, dict) else {}
        except (OSError, ValueError):
            return {}

    def _remove_previous_run(self) -> None:
        from armcosim.locations import clear_run_folder

        self.removed = clear_run_folder(self.path, [*self._manifest().get("files", []), *self.replaces])

    def _save_manifest(self) -> None:
        self._lock.seek(0)
        self._lock.truncate()
        self._lock.write(json.dumps({"pid": os.getpid(), "files": self.files}) + "\n")
        self._lock.flush()


def _size(count: float) -> str:
    for unit in ("bytes", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if count < 1024 or unit == "PiB":
            return f"{count:.0f} {unit}" if unit == "bytes" else f"{count:.3g} {unit}"
        count /= 1024
    return ""
