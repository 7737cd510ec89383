"""Shared fixtures: the FMUs are built once per test session into a temporary directory.

The FMU-level tests of the math (tests/test_control_law_math.py, test_observer_convergence.py,
test_declared_ranges.py, the plant tests of test_fmus.py) take the FMU to test from the fixtures
`controller_fmu`, `plant_fmu` and `trajectory_fmu`, parametrized over FMU_IMPLEMENTATIONS: they run
against the pythonfmu FMUs and the native C FMUs alike; another build of the same FMUs is one more entry
there, naming a session fixture that returns the directory holding that build.
"""
from __future__ import annotations

import os
from pathlib import Path

import pytest

from armcosim.builder.pythonfmu_build import ensure_built
from armcosim.master.scenario import Scenario
from armcosim.application.scenario_files import load_scenario

from helpers import PAPER, ROOT
from installed_sources import stale_files

def pytest_configure(config) -> None:
    """Stop before any test when the installed armcosim is not built from this checkout's sources: the
    suite would test the installed (old) code instead of the edited files (tests/installed_sources.py)."""
    global _EXIT_STATUS
    installed, stale = stale_files(ROOT)
    if stale:
        _EXIT_STATUS = int(pytest.ExitCode.USAGE_ERROR)         # pytest_unconfigure below leaves with it
        shown = "\n  ".join(stale[:10]) + (f"\n  ... and {len(stale) - 10} more" if len(stale) > 10 else "")
        pytest.exit(f"the installed armcosim ({installed}) is not built from this checkout's sources; these differ:"
                    f"\n  {shown}\nThe tests would run the installed code, not the checkout's. Reinstall: "
                    f"pip install -e '{ROOT}[test]' (editable: later edits of its modules need no reinstall, a "
                    f"package added to pyproject.toml does), or pip install '{ROOT}[test]' again after each edit.", returncode=pytest.ExitCode.USAGE_ERROR)


#: implementation name -> the session fixture giving the directory of that build of the three FMUs.
FMU_IMPLEMENTATIONS = {"python": "fmu_dir", "native": "native_fmu_dir"}


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory) -> Path:
    # ARMCOSIM_TEST_FMU_DIR: FMUs built beforehand from clean sources (tools/mutation_test.py sets
    # it, so that each mutant's test run does not rebuild them from mutated code).
    prebuilt = os.environ.get("ARMCOSIM_TEST_FMU_DIR")
    if prebuilt:
        return Path(prebuilt)
    directory = tmp_path_factory.mktemp("fmus")
    ensure_built(directory, force=True)
    return directory


@pytest.fixture(scope="session")
def paper_scenario(fmu_dir) -> Scenario:
    return load_scenario(PAPER, fmu_dir=fmu_dir)


def _native_build(fmu_dir: Path, ensure, folder: str) -> Path:
    """fmu_dir/folder with the native FMUs built by `ensure`; the test is skipped without a C compiler."""
    from armcosim.builder.native import NativeBuildError, require_tools

    try:
        require_tools()
    except NativeBuildError as missing:
        pytest.skip(str(missing))
    ensure(fmu_dir, force=True)
    return fmu_dir / folder


@pytest.fixture(scope="session")
def native_fmu_dir(fmu_dir) -> Path:
    """The native (C) FMUs, built from the session's pythonfmu FMUs into fmu_dir/native."""
    from armcosim.builder.native import ensure_native_built

    return _native_build(fmu_dir, ensure_native_built, "native")


@pytest.fixture(scope="session")
def python_fmi3_dir(fmu_dir) -> Path:
    """The pythonfmu3 (FMI 3.0) versions of the FMUs, built into fmu_dir/fmi3."""
    ensure_built(fmu_dir, force=True, fmi3=True)
    return fmu_dir / "fmi3"


@pytest.fixture(scope="session")
def native_fmi3_dir(fmu_dir) -> Path:
    """The native FMUs as FMI 3.0 FMUs, built from the session's pythonfmu FMUs into fmu_dir/fmi3/native."""
    from armcosim.builder.native_fmi3 import ensure_native_fmi3_built

    return _native_build(fmu_dir, ensure_native_fmi3_built, "fmi3/native")


@pytest.fixture(scope="session")
def robot_fmu_dir(tmp_path_factory) -> Path:
    """The 3-joint test arm of robot_urdfs as pythonfmu FMUs (MixedArm.fmu, ...), its native FMUs in native/."""
    from armcosim.builder.native import NativeBuildError, require_tools
    from armcosim.builder.robot_native import ensure_robot_native_built
    from armcosim.robot_model.urdf_reader import load_urdf

    from robot_urdfs import MIXED_ARM

    try:
        require_tools()
    except NativeBuildError as missing:
        pytest.skip(str(missing))
    folder = tmp_path_factory.mktemp("conformance_robot")
    urdf = folder / "mixed.urdf"
    urdf.write_text(MIXED_ARM)
    ensure_robot_native_built(folder, load_urdf(urdf), "Mixed")
    return folder


def _task_fmus(folder: Path, robot, urdf: Path, prefix: str, header: str, fmi3: bool):
    """The robot's table trajectory through three waypoints ({prefix}WaveTrajectory.fmu, docs/tasks.md)
    and its sensor ({prefix}Sensor.fmu) as pythonfmu FMUs in folder (fmi3: pythonfmu3 ones in
    folder/fmi3 too); the motion, the two FMI 2.0 FMUs."""
    from armcosim.builder.robot_fmus import ensure_motion_built, ensure_sensor_built
    from armcosim.tasks.motion import load_motion

    rows = ["0,0,0", "0.4,0.1,-0.5", "-0.2,0.0,0.3"] if robot.n == 3 else ["0,0", "0.4,-0.5", "-0.2,0.3"]
    waypoints = folder / "wave.csv"
    waypoints.write_text("# acceleration = 2.0\n# jerk = 20.0\n# velocity = 1.0\n" + "\n".join([header, *rows]) + "\n")
    motion = load_motion(waypoints, robot, urdf)
    table, _ = ensure_motion_built(folder, robot, prefix, motion)
    sensor, _ = ensure_sensor_built(folder, robot, prefix)
    if fmi3:
        ensure_motion_built(folder, robot, prefix, motion, fmi3=True)
        ensure_sensor_built(folder, robot, prefix, fmi3=True)
    return motion, table, sensor


@pytest.fixture(scope="session")
def task_fmu_dir(robot_fmu_dir) -> Path:
    """robot_fmu_dir with the 3-joint arm's task FMUs (MixedWaveTrajectory.fmu, MixedSensor.fmu) as
    pythonfmu FMUs and native ones in native/."""
    from armcosim.builder.robot_native import motion_native_built, sensor_native_built
    from armcosim.robot_model.urdf_reader import load_urdf

    urdf = robot_fmu_dir / "mixed.urdf"
    robot = load_urdf(urdf)
    motion, table, sensor = _task_fmus(robot_fmu_dir, robot, urdf, "Mixed", "j1,j2,j3", fmi3=False)
    motion_native_built(motion, table, robot_fmu_dir / "native")
    sensor_native_built(robot, sensor, robot_fmu_dir / "native")
    return robot_fmu_dir


def _revolute_arm(folder: Path):
    """The test arm of robot_urdfs on its two revolute joints (j1, j3): FMI 3.0 arrays have one unit,
    so armcosim builds FMI 3.0 FMUs only for a robot whose joints are of one type."""
    from armcosim.robot_model.urdf_reader import load_urdf

    from robot_urdfs import MIXED_ARM

    urdf = folder / "mixed.urdf"
    urdf.write_text(MIXED_ARM)
    return load_urdf(urdf, joints=["j1", "j3"]), urdf


@pytest.fixture(scope="session")
def robot_fmi3_dir(tmp_path_factory) -> Path:
    """The 2-joint revolute arm's three FMUs and its task FMUs (RevArm.fmu, ..., RevWaveTrajectory.fmu,
    RevSensor.fmu) as FMI 3.0 (pythonfmu3) FMUs in the folder's fmi3/, their FMI 2.0 sources beside."""
    from armcosim.builder.robot_fmus import ensure_robot_built

    folder = tmp_path_factory.mktemp("conformance_fmi3")
    robot, urdf = _revolute_arm(folder)
    ensure_robot_built(folder, robot, "Rev")
    ensure_robot_built(folder, robot, "Rev", fmi3=True)
    _task_fmus(folder, robot, urdf, "Rev", "j1,j3", fmi3=True)
    return folder


@pytest.fixture(scope="session")
def native_fmi3_robot_dir(robot_fmi3_dir) -> Path:
    """robot_fmi3_dir's five FMUs as native FMI 3.0 FMUs, in its fmi3/native."""
    from armcosim.builder.robot_fmus import robot_file_names
    from armcosim.builder.robot_native import motion_native_built, robot_native_fmi3_built, sensor_native_built
    from armcosim.builder.native import NativeBuildError, require_tools
    from armcosim.tasks.motion import load_motion

    try:
        require_tools()
    except NativeBuildError as missing:
        pytest.skip(str(missing))
    robot, urdf = _revolute_arm(robot_fmi3_dir)
    folder = robot_fmi3_dir / "fmi3" / "native"
    robot_native_fmi3_built(robot, [robot_fmi3_dir / name for name in robot_file_names("Rev")], folder)
    motion = load_motion(robot_fmi3_dir / "wave.csv", robot, urdf)
    motion_native_built(motion, robot_fmi3_dir / "RevWaveTrajectory.fmu", folder, fmi3=True)
    sensor_native_built(robot, robot_fmi3_dir / "RevSensor.fmu", folder, fmi3=True)
    return folder


@pytest.fixture(scope="session")
def mujoco_fmu_dir(tmp_path_factory) -> Path:
    """The 2-joint revolute test arm's plant stepped by MuJoCo (RevMujocoArm.fmu) as a pythonfmu FMU,
    its FMI 3.0 version in fmi3/ and its native (C, FMI 2.0) twin in native/."""
    from armcosim.builder.native import NativeBuildError, require_tools
    from armcosim.builder.pythonfmu_build import ensure_recipe_built
    from armcosim.builder.robot_fmus import robot_recipes
    from armcosim.builder.native import build_native_fmu
    from armcosim.builder.robot_native import mujoco_native_recipe

    try:
        require_tools()
    except NativeBuildError as missing:
        pytest.skip(str(missing))
    folder = tmp_path_factory.mktemp("conformance_mujoco")
    robot, urdf = _revolute_arm(folder)
    recipes = robot_recipes(robot, "Rev", "mujoco", urdf)
    plant, _ = ensure_recipe_built(recipes[0], folder)
    ensure_recipe_built(recipes[0], folder, fmi3=True)
    build_native_fmu(mujoco_native_recipe(robot, plant), plant, folder / "native")
    return folder


def _fmu_of(request, file_name: str) -> Path:
    return Path(request.getfixturevalue(FMU_IMPLEMENTATIONS[request.param])) / file_name


@pytest.fixture(params=sorted(FMU_IMPLEMENTATIONS))
def controller_fmu(request) -> Path:
    return _fmu_of(request, "FoNftsmController.fmu")


@pytest.fixture(params=sorted(FMU_IMPLEMENTATIONS))
def plant_fmu(request) -> Path:
    return _fmu_of(request, "TwoLinkArm.fmu")


@pytest.fixture(params=sorted(FMU_IMPLEMENTATIONS))
def trajectory_fmu(request) -> Path:
    return _fmu_of(request, "SineTrajectory.fmu")


# pythonfmu's library finalizers can abort a normal exit of a process that loaded its FMUs
# (docs/fmi-notes.md), and this process loads them: after the summary, `corrupted double-linked
# list` and exit code 134 instead of pytest's. So the pytest command leaves as armcosim does, by
# os._exit with pytest's own exit status, once every other plugin has finished. Only when pytest is
# the program: a tool that calls pytest.main (mutmut) goes on after it.
_EXIT_STATUS = 0


@pytest.hookimpl(trylast=True)
def pytest_sessionfinish(session, exitstatus) -> None:
    global _EXIT_STATUS
    _EXIT_STATUS = int(exitstatus)


@pytest.hookimpl(trylast=True)
def pytest_unconfigure(config) -> None:
    import sys

    program = Path(sys.argv[0])
    if program.name in ("pytest", "py.test") or program.parent.name == "pytest":     # pytest, python -m pytest
        from armcosim.application.process_exit import exit_process

        exit_process(_EXIT_STATUS)
