"""Build the armcosim FMUs with pythonfmu, only when missing or older than their sources.

Each FMU bundles its slave script at the root of resources/ and the packages it imports beside it.
Script names are unique per FMU (FMI-NOTES: all FMUs of a process share one sys.modules).
"""
from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path

import controller_fmu
import fmu_support
import plant_fmu
import trajectory_fmu

PACKAGES = {module.__name__: Path(module.__file__).parent
            for module in (plant_fmu, controller_fmu, trajectory_fmu, fmu_support)}


@dataclass(frozen=True)
class FmuRecipe:
    """What goes into one FMU: the slave script, the bundled packages, capability flags."""

    file_name: str
    package: str
    script: str
    bundled: tuple[str, ...]
    options: dict[str, bool] = field(default_factory=dict)

    @property
    def script_path(self) -> Path:
        return PACKAGES[self.package] / self.script

    def sources(self) -> list[Path]:
        files = {self.script_path}
        for name in self.bundled:
            files.update(PACKAGES[name].rglob("*.py"))
        return sorted(files)


#: Every slave saves and restores its whole internal state, as JSON (ArmcosimSlave._get_fmu_state;
#: tests/test_state.py checks rollback and a restore in another process bit for bit).
STATE_OPTIONS = {"canGetAndSetFMUstate": True, "canSerializeFMUstate": True}

RECIPES: dict[str, FmuRecipe] = {recipe.file_name: recipe for recipe in (
    FmuRecipe("TwoLinkArm.fmu", "plant_fmu", "two_link_arm_slave.py", ("plant_fmu", "fmu_support"),
              dict(STATE_OPTIONS)),
    FmuRecipe("FoNftsmController.fmu", "controller_fmu", "fo_nftsm_controller_slave.py",
              ("controller_fmu", "plant_fmu", "fmu_support"),
              {"canHandleVariableCommunicationStepSize": False, **STATE_OPTIONS}),
    FmuRecipe("SineTrajectory.fmu", "trajectory_fmu", "sine_trajectory_slave.py",
              ("trajectory_fmu", "plant_fmu", "fmu_support"), dict(STATE_OPTIONS)),
)}


def is_stale(fmu_path: Path, recipe: FmuRecipe) -> bool:
    """True when the FMU is missing or any source is newer than it."""
    if not fmu_path.is_file():
        return True
    built = fmu_path.stat().st_mtime
    return any(source.stat().st_mtime > built for source in recipe.sources())


def build_fmu(recipe: FmuRecipe, fmu_dir: Path) -> Path:
    """Build one FMU into fmu_dir and return its path."""
    from pythonfmu.builder import FmuBuilder

    fmu_dir.mkdir(parents=True, exist_ok=True)
    saved_path = list(sys.path)        # pythonfmu inserts the script folder into sys.path for good
    try:
        return FmuBuilder.build_FMU(
            recipe.script_path,
            dest=fmu_dir / recipe.file_name,
            project_files=[PACKAGES[name] for name in recipe.bundled],
            **recipe.options,
        )
    finally:
        sys.path[:] = saved_path


def ensure_built(fmu_dir: Path | str = "fmus", names: list[str] | None = None,
                 force: bool = False) -> list[tuple[Path, bool]]:
    """Build the named FMUs (default: all) that are missing or stale; return (path, rebuilt) pairs."""
    fmu_dir = Path(fmu_dir)
    done = []
    for name in names if names is not None else list(RECIPES):
        recipe = RECIPES[name]
        path = fmu_dir / recipe.file_name
        rebuilt = force or is_stale(path, recipe)
        if rebuilt:
            build_fmu(recipe, fmu_dir)
        done.append((path, rebuilt))
    return done
