"""FMUs are built under a temporary name and moved into place under a lock: never written through a
link, never half-written under their name, never swapped for another robot's while a run loads them."""
from __future__ import annotations

import json
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from armcosim.builder.fmu_files import fresh_under_lock, release_held, staged
from armcosim.builder.pythonfmu_build import ensure_built, slave_module_of

TRY_LOCK = """import fcntl, os, sys
descriptor = os.open(sys.argv[1], os.O_RDWR)
try:
    fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
    print("free")
except BlockingIOError:
    print("held")
"""


def _lock_state(lock: Path) -> str:
    return subprocess.run([sys.executable, "-c", TRY_LOCK, str(lock)], capture_output=True, text=True,
                          check=True).stdout.strip()


def test_an_fmu_is_moved_over_a_link_never_written_through_it(tmp_path):
    # The trial: fmus/TwoLinkArm.fmu a link to the user's SSH key; `armcosim run` overwrote the key with a zip.
    key = tmp_path / "id_ed25519"
    key.write_bytes(b"-----BEGIN OPENSSH PRIVATE KEY-----\n")
    fmus = tmp_path / "fmus"
    fmus.mkdir()
    (fmus / "SineTrajectory.fmu").symlink_to(key)
    [(path, rebuilt)] = ensure_built(fmus, ["SineTrajectory.fmu"])
    assert rebuilt and not path.is_symlink() and zipfile.is_zipfile(path)
    assert slave_module_of(path) is not None
    assert key.read_bytes() == b"-----BEGIN OPENSSH PRIVATE KEY-----\n"
    assert sorted(p.name for p in fmus.iterdir()) == [".SineTrajectory.fmu.lock", "SineTrajectory.fmu"]


def test_a_failed_build_leaves_the_fmu_as_it_was(tmp_path):
    target = tmp_path / "X.fmu"
    target.write_bytes(b"the FMU before")
    with pytest.raises(RuntimeError, match="compiler failed"):
        with staged(target) as partial:
            partial.write_bytes(b"half an FMU")
            raise RuntimeError("compiler failed")
    assert target.read_bytes() == b"the FMU before" and [p.name for p in tmp_path.iterdir()] == ["X.fmu"]


def test_a_held_fmu_cannot_be_rebuilt_by_another_process_until_released(tmp_path):
    target = tmp_path / "R.fmu"
    built = []

    def build() -> None:
        with staged(target) as partial:
            partial.write_bytes(b"robot A")
        built.append(1)

    assert fresh_under_lock(target, lambda: target.exists(), build, hold=True) is True
    lock = tmp_path / ".R.fmu.lock"
    assert _lock_state(lock) == "held"                  # another robot's build waits for this run
    assert fresh_under_lock(target, lambda: target.exists(), build) is False and built == [1]
    assert _lock_state(lock) == "held"                  # still this run's
    release_held()
    assert _lock_state(lock) == "free"


FIRST_RUN = """import sys
from armcosim.cli.main import main
sys.exit(main(["run", "--stop", "0.02", "--fmu-dir", sys.argv[1], "--figures", "none", "--out", sys.argv[2]]))
"""


@pytest.mark.slow
def test_two_first_runs_at_once_on_a_fresh_cache_both_succeed(tmp_path):
    # The trial: two first runs at once failed on a half-written FMU.
    fmus = tmp_path / "fresh"
    runs = [subprocess.Popen([sys.executable, "-c", FIRST_RUN, str(fmus), str(tmp_path / f"out{i}")],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for i in range(2)]
    outcomes = [run.communicate(timeout=600) + (run.returncode,) for run in runs]
    assert [code for *_, code in outcomes] == [0, 0], outcomes
    first, second = ((tmp_path / f"out{i}" / "result.csv").read_bytes() for i in range(2))
    assert first == second
    assert not [p for p in fmus.rglob("*") if ".building" in p.name]


def _chain(path: Path, name: str, joints: int) -> Path:
    links = "".join(f'<link name="l{i}"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" '
                    f'iyz="0" izz="0.1"/></inertial></link>' for i in range(1, joints + 1))
    chain = "".join(f'<joint name="j{i}" type="revolute"><parent link="l{i - 1}"/><child link="l{i}"/>'
                    f'<origin xyz="0 0 0.3"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="50" '
                    f'velocity="2"/></joint>' for i in range(1, joints + 1))
    path.write_text(f'<?xml version="1.0"?><robot name="{name}"><link name="l0"/>{links}{chain}</robot>')
    return path


ROBOT_RUN = """import sys
from armcosim.cli.main import main
sys.exit(main(["run", "--robot", sys.argv[1], "--stop", "0.01", "--fmu-dir", sys.argv[2], "--figures", "none",
               "--out", sys.argv[3]]))
"""


def test_two_descriptions_of_one_prefix_get_fmu_folders_of_their_own(tmp_path):
    from armcosim.builder.robot_fmus import robot_fmu_folder, robot_prefix
    from armcosim.robot_model.urdf_reader import load_urdf

    two, three = load_urdf(_chain(tmp_path / "a.urdf", "my-arm", 2)), load_urdf(_chain(tmp_path / "b.urdf", "my_arm", 3))
    assert robot_prefix(two.name) == robot_prefix(three.name) == "MyArm"
    fmus = tmp_path / "fmus"
    folders = {robot_fmu_folder(fmus, two, "MyArm"), robot_fmu_folder(fmus, three, "MyArm"),
               robot_fmu_folder(fmus, load_urdf(tmp_path / "b.urdf", ["j1", "j2"]), "MyArm"),   # other joints
               robot_fmu_folder(fmus, two, "Other")}
    assert len(folders) == 4 and {folder.parent for folder in folders} == {fmus / "robots"}
    assert robot_fmu_folder(fmus, load_urdf(tmp_path / "a.urdf"), "MyArm") == robot_fmu_folder(fmus, two, "MyArm")
    assert robot_fmu_folder(fmus, two, "MyArm").name.startswith("MyArm-")


def test_a_shipped_robot_scenario_names_its_fmus_in_the_descriptions_folder(tmp_path):
    # scenarios/panda-native.toml names native/PandaArm.fmu etc.: the Panda's folder's native/ FMUs.
    from armcosim.builder.robot_fmus import robot_fmu_folder
    from armcosim.robot_model.urdf_reader import load_urdf
    from armcosim.robots import shipped_robot
    from armcosim.application.run_options import RunOptions

    folder = robot_fmu_folder(tmp_path, load_urdf(shipped_robot("panda")), "Panda")
    for scenario, inside in (("panda", folder), ("panda-native", folder / "native")):
        instances = RunOptions(scenario, fmu_dir=tmp_path, build=False).check().scenario.instances
        assert {name: spec.fmu for name, spec in instances.items()} == {
            "plant": inside / "PandaArm.fmu", "controller": inside / "PandaController.fmu",
            "trajectory": inside / "PandaTrajectory.fmu"}


@pytest.mark.slow
def test_two_robots_of_one_prefix_run_at_once_each_with_its_own_fmus(tmp_path):
    # The trial: my-arm (2 joints) and my_arm (3 joints) both became MyArm*.fmu; run at once, the
    # 2-joint robot exited 0 with the 3-joint robot's result (3 of 10 rounds). Each description now has
    # its FMUs in a folder of its own; the first round builds them at once, the others run them at once.
    fmus = tmp_path / "fmus"
    robots = {2: _chain(tmp_path / "a.urdf", "my-arm", 2), 3: _chain(tmp_path / "b.urdf", "my_arm", 3)}
    plants = {}
    for round_ in range(4):
        runs = {n: subprocess.Popen([sys.executable, "-c", ROBOT_RUN, str(urdf), str(fmus),
                                     str(tmp_path / f"out{n}-{round_}")], stdout=subprocess.PIPE,
                                    stderr=subprocess.PIPE, text=True) for n, urdf in robots.items()}
        for n, run in runs.items():
            _, err = run.communicate(timeout=600)
            assert run.returncode == 0, err
            header = (tmp_path / f"out{n}-{round_}" / "result.csv").read_text().splitlines()[0]
            assert f"plant.q[{n}]" in header and f"plant.q[{n + 1}]" not in header     # its own joints
            record = json.loads((tmp_path / f"out{n}-{round_}" / "run.json").read_text())
            assert record["outcome"]["status"] == "complete"
            plants.setdefault(n, set()).add(record["scenario"]["instances"]["plant"]["fmu"])
    assert all(len(paths) == 1 for paths in plants.values()) and plants[2] != plants[3], plants
    for n, (path,) in plants.items():         # the FMU itself is built for its robot's joints
        inside = Path(path).relative_to(fmus / "robots").parts   # FOLDER/[native/]MyArmArm.fmu: run --robot
        assert inside[1:] in (("MyArmArm.fmu",), ("native", "MyArmArm.fmu")), path   # takes the native twins
        with zipfile.ZipFile(path) as archive:
            description = archive.read("modelDescription.xml").decode()
        assert f'name="q[{n}]"' in description and f'name="q[{n + 1}]"' not in description


def test_a_lock_file_that_is_a_link_is_never_followed(tmp_path):
    fmus = tmp_path / "fmus"
    fmus.mkdir()
    victim = tmp_path / "victim"
    victim.write_bytes(b"mine")
    (fmus / ".SineTrajectory.fmu.lock").symlink_to(victim)
    from armcosim.master.scenario import ScenarioError

    with pytest.raises(ScenarioError, match="cannot write the FMU directory to build SineTrajectory.fmu"):
        ensure_built(fmus, ["SineTrajectory.fmu"])
    assert victim.read_bytes() == b"mine" and not (fmus / "SineTrajectory.fmu").exists()
