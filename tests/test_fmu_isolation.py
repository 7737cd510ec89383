"""Each FMU runs the Python it bundles, whatever else the process has loaded.

All pythonfmu FMUs of a process share one interpreter and one sys.modules, so the builder gives each
FMU's code a package name private to that FMU and its sources (armcosim.builder.pythonfmu_build). Here
two builds of the plant with different arm math run side by side in one process that has also
imported armcosim's own copy of the arm model.
"""
from __future__ import annotations

import shutil
import sys
import zipfile

from armcosim.robot_model.closed_form import ArmParameters  # the host's own copy of the arm model, loaded first
from armcosim.builder.pythonfmu_build import build_fmu, package_folders, slave_module_of
from armcosim.builder.recipes import RECIPES
from armcosim.robot_model.disturbance import SECTION_V_DISTURBANCE
from armcosim.robot_model.closed_form_manipulator import Manipulator

from helpers import SingleFmu

PLANT = RECIPES["TwoLinkArm.fmu"]
STEP = 1e-3


def _heavy_arm_sources(tmp_path):
    """A copy of the plant's packages whose gravity vector uses 2 g (a different 'release' of the math)."""
    folders = {}
    for name, folder in package_folders(PLANT.packages).items():
        folders[name] = tmp_path / "sources" / name
        shutil.copytree(folder, folders[name], ignore=shutil.ignore_patterns("__pycache__"))
    dynamics = folders["robot_model"] / "closed_form.py"
    text = dynamics.read_text()
    line = "    return (arm.p4 * arm.g * math.cos(q1) + arm.p5 * arm.g * c12, arm.p5 * arm.g * c12)"
    assert line in text, "the gravity line moved: update this test's patch"
    dynamics.write_text(text.replace(line, line.replace("arm.g", "(2.0 * arm.g)")))
    return folders


def _free_motion(fmu: SingleFmu, steps: int) -> list[list[float]]:
    """(t, q1, q2, dq1, dq2, ddq1, ddq2, d1, d2) with no torque, from rest at q = 0 (gravity moves the arm)."""
    rows = []
    for k in range(steps):
        fmu.set(**{"tau[1]": 0.0, "tau[2]": 0.0})
        fmu.step(k * STEP, STEP)
        rows.append([(k + 1) * STEP, *fmu.get("q[1]", "q[2]", "dq[1]", "dq[2]", "ddq[1]", "ddq[2]", "d[1]", "d[2]")])
    return rows


def _lumped_disturbance(row: list[float], gravity: float) -> list[float]:
    """The plant's output d (eq. 7) for the row's state, computed by the host's own armcosim arm model."""
    t, q1, q2, dq1, dq2, ddq1, ddq2 = row[:7]
    arm = Manipulator(arm=ArmParameters(g=gravity), model_error=0.1, disturbance=SECTION_V_DISTURBANCE)
    return list(arm.lumped_disturbance(t, (q1, q2), (dq1, dq2), (ddq1, ddq2)))


def test_two_builds_with_different_arm_math_each_run_their_own(fmu_dir, tmp_path):
    heavy_path = build_fmu(PLANT, tmp_path / "heavy", folders=_heavy_arm_sources(tmp_path))
    normal_path = fmu_dir / PLANT.file_name
    assert slave_module_of(heavy_path) != slave_module_of(normal_path)     # other sources, other private name
    with zipfile.ZipFile(heavy_path) as archive:                           # nothing bundled under a shared name
        bundled = {name.split("/")[1] for name in archive.namelist() if name.startswith("resources/")}
    # (pythonfmu's and the wrapper's settings files are read by path, never imported)
    assert bundled - {"pythonfmu", "slavemodule.txt", "armcosim_wrapper.txt"} == {slave_module_of(heavy_path).removesuffix("_slave"),
                                                            f"{slave_module_of(heavy_path)}.py"}

    with SingleFmu(normal_path) as normal, SingleFmu(heavy_path) as heavy:
        normal_rows, heavy_rows = _free_motion(normal, 200), _free_motion(heavy, 200)
    # The plant integrates with its own inlined acceleration, so both builds move alike; the output d
    # goes through robot_model.closed_form.gravity_vector, which the heavy build doubles. Each build's d must be the
    # host's arm model at that build's gravity: within 1e-9 (the FMU's time is t + h accumulated, the
    # reference's k h, which moves the last bits of sin(2 pi t)), while the two gravities differ in d by
    # more than 1 rad/s2 (G is about 30 N.m at q = 0).
    assert [row[:7] for row in heavy_rows] == [row[:7] for row in normal_rows]
    for rows, own, other in ((normal_rows, 9.8, 19.6), (heavy_rows, 19.6, 9.8)):
        assert max(abs(a - b) for row in rows for a, b in zip(row[7:], _lumped_disturbance(row, own))) < 1e-9
        assert min(max(abs(a - b) for a, b in zip(row[7:], _lumped_disturbance(row, other))) for row in rows) > 1.0
    # ...and both ran beside the host's armcosim.robot_model, each from its own private package.
    private = {name.split(".")[0] for name in sys.modules if name.startswith("armcosim_twolinkarm_")}
    assert {slave_module_of(heavy_path).removesuffix("_slave"),
            slave_module_of(normal_path).removesuffix("_slave")} <= private
