"""Helpers of the safety tests (tests/test_safety_*.py): run options, file-tree snapshots, hostile SSP packages."""
from __future__ import annotations

import re
import zipfile
from pathlib import Path

import pytest

from armcosim.cli.main import main
from helpers import fmu_arguments

STOP = "0.05"      # s: 50 steps; the safety checks are about files and messages, not about tracking


def common(fmu_dir: Path, stop: bool = True) -> list[str]:
    return [*(["--stop", STOP] if stop else []), *fmu_arguments(fmu_dir)]


def tree(root: Path) -> dict[str, bytes]:
    """Every file under root with its bytes (a snapshot to compare before and after)."""
    return {str(path.relative_to(root)): path.read_bytes() for path in sorted(root.rglob("*")) if path.is_file()}


@pytest.fixture(scope="module")
def paper_ssp(tmp_path_factory, fmu_dir) -> Path:
    path = tmp_path_factory.mktemp("ssp") / "paper.ssp"
    assert main(["export-ssp", *common(fmu_dir), "-o", str(path)]) == 0
    return path


def hostile_ssp(package: Path, target: Path, ssd_edit=None, extra: dict[str, bytes] | None = None,
                replace: dict[str, bytes] | None = None) -> Path:
    """A copy of `package` with its SystemStructure.ssd edited, members added or replaced."""
    with zipfile.ZipFile(package) as source, zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as out:
        for name in source.namelist():
            data = (replace or {}).get(name, source.read(name))
            if name == "SystemStructure.ssd" and ssd_edit is not None:
                data = ssd_edit(data.decode()).encode()
            out.writestr(name, data)
        for name, data in (extra or {}).items():
            out.writestr(name, data)
    return target


def system_named(name: str):
    return lambda text: re.sub(r'(<ssd:SystemStructureDescription[^>]*? name=)"[^"]*"', rf'\1"{name}"', text, count=1)
