"""The MuJoCo plant's native C FMU (armcosim build --robot FILE --plant mujoco --native): it carries
the build environment's libmujoco and MuJoCo's licence, passes fmpy validate, runs with no Python in
an empty environment, and gives the Python MuJoCo plant's numbers. Both plants make the same calls
into the same libmujoco on the same compiled model (the same MJCF text), in the same order, so the
results agree far inside the 1e-12 asked (they are bit-identical here)."""
from __future__ import annotations

import csv
import json
import math
import re
import shutil
import subprocess
import zipfile
from pathlib import Path

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from armcosim.cli.main import main

from helpers import ROOT, SingleFmu
from test_native_state_and_hosts import c_host  # noqa: F401 - the plain C host fixture

PLANT = "PandaMujocoArm.fmu"
H = 1e-3
#: The closed-loop results agree to this (rad, rad/s): both plants run the same
#: MuJoCo operations on the same model, so any difference is a defect of the C twin, not rounding.
TOLERANCE = 1e-12
SUPPRESSIONS = ROOT / "native" / "tests" / "mujoco.supp"
LD_SO_SUPPRESSIONS = ROOT / "native" / "tests" / "ld_so.supp"


@pytest.fixture(scope="module")
def mujoco_fmus(tmp_path_factory) -> Path:
    """The Panda's pythonfmu FMUs on the MuJoCo plant and their native twins (fmus/native/)."""
    from armcosim.builder.native import NativeBuildError, require_tools
    try:
        require_tools()
    except NativeBuildError as missing:
        pytest.skip(str(missing))
    directory = tmp_path_factory.mktemp("mujoco-native")
    assert main(["build", "--robot", "panda", "--plant", "mujoco", "--native", "--fmu-dir", str(directory)]) == 0
    return directory


@pytest.fixture(scope="module")
def robot_folder(mujoco_fmus) -> Path:
    """The Panda's own FMU folder (fmu_dir/robots/Panda-DIGEST), where the build wrote its FMUs."""
    (folder,) = (mujoco_fmus / "robots").glob("Panda-*")
    return folder


def test_the_native_plant_carries_libmujoco_found_through_origin_and_mujocos_licence(robot_folder):
    fmu = robot_folder / "native" / PLANT
    assert validate_fmu(str(fmu)) == []
    with zipfile.ZipFile(fmu) as archive:
        names = set(archive.namelist())
        licence_list = archive.read("documentation/licenses/license.txt").decode()
        licence = archive.read("documentation/licenses/mujoco-LICENSE").decode()
    libraries = [name for name in names if re.fullmatch(r"binaries/linux64/libmujoco\.so\.[0-9.]+", name)]
    assert len(libraries) == 1
    assert "Apache License" in licence and Path(libraries[0]).name in licence_list
    description = read_model_description(str(fmu))
    assert description.coSimulation.needsExecutionTool is not True
    python = {v.name for v in read_model_description(str(robot_folder / PLANT)).modelVariables}
    assert {v.name for v in description.modelVariables} == python          # the same variables


def _binary(robot_folder: Path, directory: Path) -> Path:
    with zipfile.ZipFile(robot_folder / "native" / PLANT) as archive:
        archive.extractall(directory)
    return directory / "binaries" / "linux64" / PLANT.replace(".fmu", ".so")


def test_the_binary_loads_libmujoco_from_its_own_folder_in_an_empty_environment(robot_folder, tmp_path):
    binary = _binary(robot_folder, tmp_path)
    dynamic = subprocess.run(["readelf", "-d", str(binary)], capture_output=True, text=True, check=True).stdout
    assert re.search(r"\((RUNPATH|RPATH)\).*\[\$ORIGIN\]", dynamic)
    listed = subprocess.run(["env", "-i", "/usr/bin/ldd", str(binary)], capture_output=True, text=True,
                            check=True).stdout
    found = re.search(r"libmujoco\.so\.\S+ => (\S+)", listed)
    assert found and Path(found.group(1)).parent.resolve() == binary.parent.resolve()
    assert "python" not in listed.lower()


def _rows(folder: Path) -> list[dict[str, str]]:
    with open(folder / "result.csv", newline="") as file:
        return list(csv.DictReader(file))


def _step_loop(value) -> list[str]:
    """The step_loop entries of a run.json (which loop ran the run)."""
    if isinstance(value, dict):
        return [v for k, v in value.items() if k == "step_loop"] + [x for v in value.values() for x in _step_loop(v)]
    return [x for v in value for x in _step_loop(v)] if isinstance(value, list) else []


def test_the_native_closed_loop_gives_the_python_mujoco_plants_q_and_dq(mujoco_fmus, tmp_path):
    """The shipped panda-mujoco for 1 s, on the pythonfmu trio and on the native trio (the master's C
    step loop), q and dq compared at every communication point."""
    native = tmp_path / "native.toml"
    native.write_text('base = "panda-mujoco"\n' + "".join(
        f'[instances.{role}]\nfmu = "native/Panda{name}.fmu"\n'
        for role, name in (("plant", "MujocoArm"), ("controller", "Controller"), ("trajectory", "Trajectory"))))
    common = ["--stop", "1", "--figures", "none", "--fmu-dir", str(mujoco_fmus)]
    assert main(["run", "panda-mujoco", *common, "--out", str(tmp_path / "python")]) == 0
    assert main(["run", str(native), *common, "--out", str(tmp_path / "c")]) == 0
    assert _step_loop(json.loads((tmp_path / "c" / "run.json").read_text())) == ["C"]   # the C loop ran it
    python, c = _rows(tmp_path / "python"), _rows(tmp_path / "c")
    assert len(python) == len(c) == 1001
    columns = [name for name in python[0] if re.fullmatch(r"plant\.d?q\[\d+\]", name)]
    assert len(columns) == 14
    worst = max(abs(float(a[name]) - float(b[name])) for a, b in zip(python, c) for name in columns)
    assert worst <= TOLERANCE
    moved = max(abs(float(c[-1][name]) - float(c[0][name])) for name in columns if ".q[" in name)
    assert moved > 1e-3                                                # the arm moved: the comparison means something


STEPS = 200


def test_a_plain_c_host_with_an_empty_environment_steps_it_as_the_python_plant(robot_folder, c_host, tmp_path):
    """No Python in the process: the C host steps the plant under a torque that moves the arm; the
    pythonfmu plant stepped the same way through fmpy gives the same q, dq."""
    binary = _binary(robot_folder, tmp_path / "fmu")
    description = read_model_description(str(robot_folder / "native" / PLANT))
    vr = {v.name: v.valueReference for v in description.modelVariables}
    inputs = [f"tau[{i}]" for i in range(1, 8)]
    outputs = [f"q[{i}]" for i in range(1, 8)] + [f"dq[{i}]" for i in range(1, 8)]
    torques = [[3.0 * math.sin(0.05 * k + i) for i in range(7)] for k in range(STEPS)]
    table = [description.guid, "0", str(len(inputs)), *(str(vr[n]) for n in inputs),
             str(len(outputs)), *(str(vr[n]) for n in outputs), H.hex(), str(STEPS)]
    table += [" ".join(value.hex() for value in row) for row in torques]
    (tmp_path / "table.txt").write_text("\n".join(table) + "\n")
    completed = subprocess.run(["env", "-i", str(c_host), str(binary), "run", str(tmp_path / "table.txt")],
                               capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert completed.returncode == 0, completed.stderr
    printed = [[float.fromhex(x) for x in line.split()] for line in completed.stdout.splitlines()]
    with SingleFmu(robot_folder / PLANT) as python:
        expected = [python.get(*outputs)]
        for k in range(STEPS):
            python.set_values(dict(zip(inputs, torques[k])))
            python.step(k * H, H)
            expected.append(python.get(*outputs))
    assert len(printed) == STEPS + 1
    assert max(abs(a - b) for row, other in zip(printed, expected) for a, b in zip(row, other)) <= TOLERANCE
    assert max(abs(a - b) for a, b in zip(printed[-1][:7], printed[0][:7])) > 1e-3
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


def _leaks(report: str) -> tuple[str, str]:
    return tuple(re.search(rf"{kind} lost: ([\d,]+) bytes", report).group(1) for kind in ("definitely", "indirectly"))


@pytest.mark.slow
def test_instances_leak_nothing_per_cycle_and_make_no_memory_error_under_valgrind(robot_folder, c_host, tmp_path):
    """Instantiate, initialise, step, save and restore the state, free: 2 and 12 cycles. No memory
    error (beyond the dynamic loader's $ORIGIN report, native/tests/mujoco.supp) and the same
    unfreed bytes after 12 cycles as after 2: what libmujoco keeps for the process (its registries
    and parser, allocated once) is MuJoCo's own; an instance that leaked would add to it per cycle."""
    valgrind = shutil.which("valgrind")
    if valgrind is None:
        pytest.skip("valgrind is not installed")
    binary = _binary(robot_folder, tmp_path)
    guid = read_model_description(str(robot_folder / "native" / PLANT)).guid
    reports = []
    for cycles in (2, 12):
        completed = subprocess.run([valgrind, "--keep-debuginfo=yes", f"--suppressions={SUPPRESSIONS}",
                                    f"--suppressions={LD_SO_SUPPRESSIONS}",
                                    "--leak-check=full", "--errors-for-leak-kinds=none", "--error-exitcode=9",
                                    str(c_host), str(binary), "cycles", str(cycles), guid],
                                   capture_output=True, text=True, timeout=600, cwd=tmp_path)
        assert completed.returncode == 0, completed.stderr[-3000:]
        assert f"{cycles} cycles" in completed.stdout
        assert "ERROR SUMMARY: 0 errors" in completed.stderr
        reports.append(_leaks(completed.stderr))
    assert reports[0] == reports[1]


def test_without_the_mujoco_package_native_is_refused_before_anything_is_built(tmp_path, monkeypatch, capsys):
    from armcosim.builder import mujoco_native
    from armcosim.robot_model.mujoco_model import MujocoMissing

    def missing():
        raise MujocoMissing("the MuJoCo plant needs the mujoco package: pip install 'armcosim[mujoco]'")

    monkeypatch.setattr(mujoco_native, "import_mujoco", missing)
    code = main(["build", "--robot", "panda", "--plant", "mujoco", "--native", "--fmu-dir", str(tmp_path)])
    assert code == 2
    assert "--plant mujoco --native: the MuJoCo plant needs the mujoco package" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


def test_native_studies_swap_the_mujoco_plant_for_its_c_twin(mujoco_fmus, robot_folder):
    """--native of sweep, tune and reproduce (RunOptions.native) on a MuJoCo scenario: every instance on
    its native twin, the MuJoCo plant's included, and it runs."""
    from armcosim.master.cosimulation import Master
    from armcosim.application.run_options import RunOptions

    scenario = RunOptions(scenario="panda-mujoco", native=True, stop=0.05, fmu_dir=mujoco_fmus).check().scenario
    assert {spec.fmu for spec in scenario.instances.values()} == {
        robot_folder / "native" / name for name in (PLANT, "PandaController.fmu", "PandaTrajectory.fmu")}
    result = Master(scenario).run()
    assert result.rows == 51


def test_the_native_mujoco_plant_is_refused_as_fmi3(tmp_path, capsys):
    code = main(["build", "--robot", "panda", "--plant", "mujoco", "--native", "--fmi3", "--fmu-dir", str(tmp_path)])
    assert code == 2
    assert "the native MuJoCo plant is an FMI 2.0 FMU only" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


def test_a_sweeps_prepared_runs_keep_the_native_mujoco_plant_loaded_and_give_fresh_masters_bits(mujoco_fmus):
    """What a sweep or tune worker does on the MuJoCo plant: one checked base, each run its values set
    into it (application.prepared_base), the FMUs kept loaded and reset between the runs. Each run is
    a fresh Master's to the bit, the payload picked up inside the run (the plant's model changes at
    payload_time, and must be the unloaded one again after the reset), and the FMUs load once."""
    import numpy as np

    from armcosim.application.checked_run import PreparedRun
    from armcosim.application.prepared_base import prepared_base
    from armcosim.application.run_options import RunOptions
    from armcosim.master.cosimulation import Master

    base = RunOptions(scenario="panda-mujoco", native=True, stop=0.3, fmu_dir=mujoco_fmus).check().scenario
    runs = [{"plant.armature[2]": 0.15, "plant.frictionloss[7]": 0.8, "plant.payload_mass": 2.5,
             "plant.payload_time": 0.1, "plant.model_error": 0.2},
            {"plant.armature[2]": 0.0, "plant.frictionloss[7]": 0.0, "plant.payload_mass": 0.0,
             "plant.payload_time": 0.0, "plant.model_error": 0.0},
            {"plant.armature[2]": 0.05, "plant.frictionloss[7]": 0.3, "plant.payload_mass": 1.0,
             "plant.payload_time": 0.25, "plant.model_error": 0.1}]
    prepared = PreparedRun(base)
    loaded, results = None, []
    for values in [*runs, runs[0]]:
        kept = prepared.run(values)
        master = prepared_base(base, None).master_for(values)   # the kept Master (set for the same values)
        where = {name: instance.unzip_dir for name, instance in master.instances.items()}
        loaded = loaded or where
        assert where == loaded                                   # not extracted and loaded again
        fresh = Master(prepared.scenario(values)).run()
        assert kept.names == fresh.names and np.array_equal(kept.values, fresh.values)
        results.append(kept.values)
    # the values reach the plant (the runs differ), and the first one's again gives its bits
    assert not np.array_equal(results[0], results[1]) and np.array_equal(results[0], results[3])
