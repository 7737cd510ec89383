"""The Python FMUs' binaries need exactly what docs/other-tools.md says: the highest GLIBC, GLIBCXX
and CXXABI symbol versions of pythonfmu's and pythonfmu3's prebuilt wrappers, read with objdump -T
from the binaries inside the FMUs armcosim builds. An upgrade of either wrapper that needs a newer C
library or C++ runtime fails here until the page says so."""
from __future__ import annotations

import re
import subprocess
import zipfile
from pathlib import Path

import pytest

from helpers import ROOT

PAGE = ROOT / "docs" / "other-tools.md"
KINDS = {"FMI 2.0 Python": "fmu_dir", "FMI 3.0 Python": "python_fmi3_dir"}
PREFIXES = ("GLIBC", "GLIBCXX", "CXXABI")


def documented(kind: str) -> tuple[str, dict[str, str]]:
    """(binary path in the FMU, {prefix: highest version}) of the page's table row for `kind`."""
    for line in PAGE.read_text().splitlines():
        cells = [cell.strip() for cell in line.strip().strip("|").split("|")]
        if cells and cells[0].startswith(kind):
            return cells[1].strip("`"), dict(zip(PREFIXES, cells[2:5]))
    raise AssertionError(f"{PAGE.name} has no row for {kind}")


def highest_versions(binary: Path) -> dict[str, str]:
    table = subprocess.run(["objdump", "-T", str(binary)], capture_output=True, text=True, check=True).stdout
    found = {}
    for prefix in PREFIXES:
        versions = {tuple(int(p) for p in v.split(".")) for v in re.findall(rf"\b{prefix}_([0-9.]+)\b", table)}
        assert versions, f"{binary.name} uses no {prefix} symbol version: the table would be wrong"
        found[prefix] = f"{prefix}_" + ".".join(map(str, max(versions)))
    return found


@pytest.mark.parametrize("kind", KINDS)
def test_the_documented_requirements_are_the_binaries(request, kind, tmp_path):
    member, expected = documented(kind)
    with zipfile.ZipFile(Path(request.getfixturevalue(KINDS[kind])) / "TwoLinkArm.fmu") as archive:
        binary = Path(archive.extract(member.replace("MODEL", "TwoLinkArm"), tmp_path))
    assert highest_versions(binary) == expected
