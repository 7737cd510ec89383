"""results/latest: a symbolic link to the folder the last run, reproduce or sweep wrote under
results/, so `open results/latest/index.html` shows the newest results.

It is armcosim's file of the folder results/ through the same OutputFolder as every output
(claimed there, so the next command replaces it, and nothing armcosim did not write is touched):
- only for an output folder directly inside results/ (not results/ itself, nor results/latest);
- results/latest is replaced only when it is absent or a link armcosim made (a link to a plain
  name of results/); a user's file, folder or link there is left alone, and said so;
- results/ is used so only while its lock file lists nothing but `latest` (a run written straight
  into results/ keeps its files);
- the link is made under a hidden name and renamed over the old one: a rename replaces the link
  itself, it never follows it.
A link that cannot be made (a file system without them, another command holding results/) is a
note, never a failure of the command.
"""
from __future__ import annotations

import json
import os
from pathlib import Path

from armcosim.locations import RESULTS_DIR
from armcosim.application.output_folder import LOCK_FILE, OutputFolder
from armcosim.master.result import partial_path
from armcosim.master.scenario import ScenarioError
from armcosim.notes import note

LATEST = "latest"


def _ours(link: Path, results: Path) -> bool:
    """Whether results/latest is absent or a link armcosim made: to a plain name of results/."""
    if not link.is_symlink():
        return not link.exists()
    target = os.readlink(link)
    return "/" not in target and target not in ("", ".", "..") and (results / target).is_dir()


def _only_latest_listed(results: Path) -> bool:
    try:
        manifest = json.loads((results / LOCK_FILE).read_text(encoding="utf-8") or "{}")
    except FileNotFoundError:
        return True
    except (OSError, ValueError):
        return False
    return isinstance(manifest, dict) and set(manifest.get("files", [])) <= {LATEST}


def point_latest(out_dir: Path, results: Path = RESULTS_DIR) -> Path | None:
    """Make results/latest point at out_dir when it is a folder directly inside results/; the link, or None."""
    out_dir, results = Path(out_dir), Path(results)
    try:
        if out_dir.name in ("", LATEST) or out_dir.resolve().parent != results.resolve() or results.is_symlink():
            return None
    except OSError:
        return None
    link = results / LATEST
    if not _ours(link, results):
        note(f"{link} is not a link armcosim made: left as it is")
        return None
    if not _only_latest_listed(results):
        note(f"{link}: not made, {results} holds the files of a run written into it")
        return None
    try:
        with OutputFolder(results, 0, [LATEST], option=str(link)) as folder:
            path = folder.claim(LATEST)
            hidden = partial_path(path)
            hidden.unlink(missing_ok=True)
            os.symlink(out_dir.name, hidden, target_is_directory=True)
            os.replace(hidden, path)
    except (ScenarioError, OSError) as error:
        note(f"{link}: not made ({getattr(error, 'strerror', None) or error})")
        return None
    return link
