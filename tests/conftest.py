"""Shared fixtures: the FMUs are built once per test session into a temporary directory."""
from __future__ import annotations

from pathlib import Path

import pytest

from armcosim.build.pythonfmu_build import ensure_built
from armcosim.master.scenario import Scenario, load_scenario

from helpers import PAPER


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory) -> Path:
    directory = tmp_path_factory.mktemp("fmus")
    ensure_built(directory, force=True)
    return directory


@pytest.fixture(scope="session")
def paper_scenario(fmu_dir) -> Scenario:
    return load_scenario(PAPER, fmu_dir=fmu_dir)


@pytest.fixture(scope="session")
def native_fmu_dir(fmu_dir) -> Path:
    """The native (C) FMUs, built from the session's pythonfmu FMUs into fmu_dir/native."""
    from armcosim.build.native import NativeBuildError, ensure_native_built, require_tools

    try:
        require_tools()
    except NativeBuildError as missing:
        pytest.skip(str(missing))
    ensure_native_built(fmu_dir, force=True)
    return fmu_dir / "native"
