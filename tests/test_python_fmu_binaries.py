"""The Python FMUs' binaries need exactly what docs/other-tools.md says: the highest GLIBC, GLIBCXX
and CXXABI symbol versions, read with objdump -T from the binaries inside the FMUs armcosim builds
(armcosim's own wrapper) and from pythonfmu's and pythonfmu3's prebuilt binaries, which the FMUs keep
where no C compiler is found. "none" in the table: no symbol of that family. An upgrade that needs a
newer C library or C++ runtime fails here until the page says so."""
from __future__ import annotations

import re
import subprocess
import zipfile
from pathlib import Path

import pytest

from helpers import ROOT

PAGE = ROOT / "docs" / "other-tools.md"
PREFIXES = ("GLIBC", "GLIBCXX", "CXXABI")


def _prebuilt(package: str, platform: str):
    def installed(request, tmp_path: Path, member: str) -> Path:
        import importlib

        folder = Path(importlib.import_module(package).__file__).parent
        return folder / "resources" / "binaries" / platform / "libpythonfmu-export.so"
    return installed


def _in_fmu(fixture: str):
    def extract(request, tmp_path: Path, member: str) -> Path:
        with zipfile.ZipFile(Path(request.getfixturevalue(fixture)) / "TwoLinkArm.fmu") as archive:
            return Path(archive.extract(member.replace("MODEL", "TwoLinkArm"), tmp_path))
    return extract


#: the page's row (its first cell's start) -> how to get the binary it describes
KINDS = {
    "FMI 2.0 Python (armcosim's wrapper)": _in_fmu("fmu_dir"),
    "FMI 3.0 Python (armcosim's wrapper)": _in_fmu("python_fmi3_dir"),
    "FMI 2.0 Python without a C compiler": _prebuilt("pythonfmu", "linux64"),
    "FMI 3.0 Python without a C compiler": _prebuilt("pythonfmu3", "x86_64-linux"),
}


def documented(kind: str) -> tuple[str, dict[str, str]]:
    """(binary path in the FMU, {prefix: highest version or "none"}) of the page's table row for `kind`."""
    for line in PAGE.read_text().splitlines():
        cells = [cell.strip() for cell in line.strip().strip("|").split("|")]
        if cells and cells[0].startswith(kind):
            return cells[1].strip("`"), dict(zip(PREFIXES, cells[2:5]))
    raise AssertionError(f"{PAGE.name} has no row for {kind}")


def highest_versions(binary: Path) -> dict[str, str]:
    table = subprocess.run(["objdump", "-T", str(binary)], capture_output=True, text=True, check=True).stdout
    assert "GLIBC_" in table, f"{binary.name} uses no glibc symbol version: objdump read nothing"
    found = {}
    for prefix in PREFIXES:
        versions = {tuple(int(p) for p in v.split(".")) for v in re.findall(rf"\b{prefix}_([0-9.]+)\b", table)}
        found[prefix] = f"{prefix}_" + ".".join(map(str, max(versions))) if versions else "none"
    return found


@pytest.mark.parametrize("kind", KINDS)
def test_the_documented_requirements_are_the_binaries(request, kind, tmp_path):
    member, expected = documented(kind)
    assert highest_versions(KINDS[kind](request, tmp_path, member)) == expected
