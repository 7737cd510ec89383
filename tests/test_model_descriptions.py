"""What other tools plan with, read back from the built FMUs: dependencies, initial unknowns,
default experiment, base units, variability of sampled outputs, documentation and licences."""
from __future__ import annotations

import zipfile

from fmpy import read_model_description

from armcosim.master.cosimulation import Master


def _outputs(fmu):
    return {u.variable.name: u for u in read_model_description(str(fmu)).outputs}


def test_only_the_plants_accelerations_feed_through(fmu_dir):
    plant = _outputs(fmu_dir / "TwoLinkArm.fmu")
    assert [v.name for v in plant["ddq[1]"].dependencies] == ["tau[1]", "tau[2]"]
    assert [v.name for v in plant["d[2]"].dependencies] == ["tau[1]", "tau[2]"]
    assert plant["q[1]"].dependencies == [] and plant["dq[2]"].dependencies == []
    for name in ("FoNftsmController.fmu", "SineTrajectory.fmu"):
        assert all(u.dependencies == [] for u in _outputs(fmu_dir / name).values()), name


def test_default_experiment_units_and_variability(fmu_dir):
    for name in ("TwoLinkArm.fmu", "FoNftsmController.fmu", "SineTrajectory.fmu"):
        description = read_model_description(str(fmu_dir / name))
        experiment = description.defaultExperiment
        assert (experiment.startTime, experiment.stopTime, experiment.stepSize) == ("0.0", "10.0", "0.001")
        initial = {u.variable.name for u in description.initialUnknowns}
        assert initial == {u.variable.name for u in description.outputs}
        with zipfile.ZipFile(fmu_dir / name) as archive:
            listed = set(archive.namelist())
            page = archive.read("documentation/index.html").decode()
        assert {"documentation/licenses/armcosim-LICENSE.txt", "documentation/licenses/pythonfmu-LICENSE.txt"} <= listed
        # The page lists every declared variable.
        assert all(f"<td>{v.name}</td>" in page for v in description.modelVariables), name
    units = {u.name: u.baseUnit for u in read_model_description(str(fmu_dir / "TwoLinkArm.fmu")).unitDefinitions}
    assert (units["N.m"].kg, units["N.m"].m, units["N.m"].s) == (1, 2, -2)
    assert (units["rad/s2"].rad, units["rad/s2"].s) == (1, -2)
    controller = read_model_description(str(fmu_dir / "FoNftsmController.fmu"))
    assert {v.variability for v in controller.modelVariables if v.causality == "output"} == {"discrete"}


def test_paper_step_plan_is_one_set_step_get_per_fmu(paper_scenario):
    # Dependencies declared: nothing is stale after a Gauss-Seidel step, so the loop makes no
    # extra calls (the controller feeds the plant's only feedthrough input and steps first).
    plan = [(kind, instance) for kind, instance, _ in Master(paper_scenario).step_plan]
    assert plan == [("set", "controller"), ("step", "controller"), ("get", "controller"),
                    ("set", "plant"), ("step", "plant"), ("get", "plant"),
                    ("step", "trajectory"), ("get", "trajectory")]
