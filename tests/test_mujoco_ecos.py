"""The MuJoCo plant in Ecos 0.7.2, a third-party FMI master (ecospy's API and its `ecos` command
line), through `armcosim export-ssp`: panda-mujoco (the Python MuJoCo plant FMU with the Panda's
Python controller and trajectory) and its native trio (the C MuJoCo plant, which carries libmujoco,
with the native controller and trajectory). Ecos steps every FMU from the outputs of t_k, as
`armcosim run --algorithm jacobi` does, and advances t += h; at h = 2^-9 s every such sum is exact.
"""
from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
import sysconfig
from pathlib import Path

import numpy as np
import pytest

from armcosim.cli.main import main

from test_ssp_libcosim import EXACT_STEP

STOP = 0.25
STEPS = round(STOP / EXACT_STEP)           # 128
NAMES = [f"plant.q[{i}]" for i in range(1, 8)] + [f"plant.dq[{i}]" for i in range(1, 8)] + \
        [f"controller.tau[{i}]" for i in range(1, 8)]
NATIVE_TRIO = """base = "panda-mujoco"
[instances.plant]
fmu = "native/PandaMujocoArm.fmu"
[instances.controller]
fmu = "native/PandaController.fmu"
[instances.trajectory]
fmu = "native/PandaTrajectory.fmu"
"""
TBB = Path(sys.prefix) / "lib"             # the tbb wheel's libtbb, which Ecos links


# the native plant's build (C with libmujoco) makes its case slow
@pytest.fixture(scope="module", params=["python", pytest.param("native", marks=pytest.mark.slow)])
def exported(request, tmp_path_factory):
    """(kind, package, our Jacobi run's columns of NAMES) for the Python or the native MuJoCo plant."""
    folder = tmp_path_factory.mktemp(request.param)
    scenario = "panda-mujoco"
    if request.param == "native":
        scenario = str(folder / "panda-mujoco-native.toml")
        Path(scenario).write_text(NATIVE_TRIO)
    common = ["--fmu-dir", str(folder / "fmus"), "--stop", repr(STOP), "--step", repr(EXACT_STEP)]
    assert main(["export-ssp", scenario, *common, "-o", str(folder / "panda.ssp")]) == 0
    assert main(["run", scenario, *common, "--algorithm", "jacobi", "--figures", "none",
                 "--out", str(folder / "ours")]) == 0
    with open(folder / "ours" / "result.csv") as file:
        rows = csv.reader(file)
        header = next(rows)
        table = np.array([[float(value) for value in row] for row in rows])
    ours = {name: table[:, header.index(name)] for name in ["time", *NAMES]}
    assert ours["time"].shape == (STEPS + 1,)
    return request.param, folder / "panda.ssp", ours


def test_panda_mujoco_in_ecospy_equals_our_jacobi_master_to_the_bit(exported):
    # Same FMUs, same times (exact), same scheme: every value of q, dq and tau equal.
    _, package, ours = exported
    done = subprocess.run([sys.executable, str(Path(__file__).parent / "ecos_host.py"), str(package), str(STEPS),
                           repr(EXACT_STEP), *[name.replace(".", "::", 1) for name in NAMES]],
                          env={**os.environ, "LD_LIBRARY_PATH": str(TBB)}, capture_output=True, text=True,
                          timeout=300, check=False)
    assert done.returncode == 0, done.stderr
    theirs = np.array(json.loads(done.stdout.splitlines()[-1]))
    assert np.array_equal(theirs[:, 0], ours["time"])
    assert np.ptp(ours["plant.q[1]"]) > 0.05 and np.max(np.abs(ours["controller.tau[2]"])) > 20   # it moved
    for column, name in enumerate(NAMES, start=1):
        assert np.array_equal(theirs[:, column], ours[name]), name


def test_panda_mujoco_in_the_ecos_command_line(exported, tmp_path):
    # The ecos command line is a native host. The native trio runs under an empty environment but for
    # Ecos' own TBB; the pythonfmu FMUs need libpython preloaded, PYTHONHOME and the environment's
    # site-packages (numpy, mujoco) on PYTHONPATH (docs/other-tools.md), and no MUJOCO_GL: the plant
    # turns MuJoCo's OpenGL off itself there (before, glfw's version check failed, Ecos ignored the
    # refusal and the plant stayed at q = 0 to the end, exit 0).
    kind, package, ours = exported
    ecos = Path(__import__("importlib").util.find_spec("ecospy").origin).parent / "binaries" / "ecos"
    ecos.chmod(ecos.stat().st_mode | 0o111)
    env = {"LD_LIBRARY_PATH": str(TBB)}
    if kind == "python":
        import numpy

        env.update(LD_PRELOAD=str(Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("INSTSONAME")),
                   PYTHONHOME=sys.base_prefix, PYTHONPATH=str(Path(numpy.__file__).parent.parent))
    done = subprocess.run([str(ecos), "simulate", "--path", str(package), "--stopTime", repr(STOP), "--stepSize",
                           repr(EXACT_STEP), "-l", "warn"], env=env, cwd=tmp_path, capture_output=True, text=True,
                          timeout=300, check=False)
    assert done.returncode == 0, done.stdout + done.stderr
    (table,) = tmp_path.glob("*.csv")
    header, *rows = [line.split(",") for line in table.read_text().splitlines()]
    columns = {name.strip().removesuffix("[REAL]").replace("::", "."): i for i, name in enumerate(header)}
    theirs = {name: np.array([float(row[columns[name]]) for row in rows]) for name in ["time", *NAMES]}
    k = np.rint(theirs["time"] / EXACT_STEP).astype(int)
    assert list(k) == list(range(STEPS + 1))
    # Ecos' CSV prints 6 decimals: agreement to that precision (half a unit in the last place, plus
    # the rounding of the value itself) is all the file can show.
    for name in NAMES:
        assert np.max(np.abs(theirs[name] - ours[name][k])) <= 5.1e-7, name
