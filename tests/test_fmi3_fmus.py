"""The FMUs as FMI 3.0 co-simulation FMUs: the pythonfmu3 ones (`armcosim build --fmi3`, the FMI 2.0
slave classes behind fmu_support/fmi3_slave.py) and the native ones (`armcosim build --fmi3 --native`,
the same C models behind native/fmi/fmi3_glue.c). Each must validate, declare what the FMI 2.0 FMUs
declare (joint signals as arrays sized by n_joints; both FMI 3.0 builds the same variables), run the
paper bit for bit as the FMI 2.0 FMUs do, alone and mixed with FMI 2.0 ones, refuse bad parameters
as they do, and save, restore and serialize state. Values are compared exactly: the same Python, or
the same C code compiled with the same flags, behind another FMI version's glue.
"""
from __future__ import annotations

import math
import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from armcosim.cli.main import main
from armcosim.master.cosimulation import CoSimulationError, Master
from armcosim.application.scenario_files import load_scenario
from helpers import ROOT

H = 0.001
K, N = 40, 120            # save the state at step K, compare the steps K .. N - 1
BUILDS = {"python": "python_fmi3_dir", "native": "native_fmi3_dir"}


@pytest.fixture(params=sorted(BUILDS))
def fmi3_dir(request) -> Path:
    """The folder of one FMI 3.0 build of the three FMUs."""
    return request.getfixturevalue(BUILDS[request.param])


@pytest.mark.parametrize("name", ["TwoLinkArm", "FoNftsmController", "SineTrajectory"])
def test_fmi3_fmus_validate_and_declare_what_the_fmi2_ones_declare(fmu_dir, fmi3_dir, name):
    assert validate_fmu(str(fmi3_dir / f"{name}.fmu")) == []
    fmi2 = {v.name: v for v in read_model_description(str(fmu_dir / f"{name}.fmu")).modelVariables}
    fmi3 = read_model_description(str(fmi3_dir / f"{name}.fmu"))
    assert fmi3.fmiVersion == "3.0" and fmi3.coSimulation.canGetAndSetFMUstate
    joints = next(v for v in fmi3.modelVariables if v.name == "n_joints")
    assert (joints.causality, joints.type, joints.start) == ("structuralParameter", "UInt64", "2")
    elements = {}
    for variable in fmi3.modelVariables:
        if variable.name in ("time", "n_joints"):
            continue
        if variable.shape:
            assert variable.shape == (2,) and variable.dimensions[0].valueReference == joints.valueReference
            starts = (variable.start or "").split() or [None, None]
            elements.update({f"{variable.name}[{i + 1}]": (variable, starts[i]) for i in range(2)})
        else:
            elements[variable.name] = (variable, variable.start)
    assert set(elements) == set(fmi2)                     # every FMI 2.0 scalar, as a scalar or an element
    for element, (variable, start) in elements.items():
        old = fmi2[element]
        assert {"Real": "Float64", "Integer": "Int32"}[old.type] == variable.type
        assert (variable.causality, variable.unit, variable.min, variable.max) == \
            (old.causality, old.unit, old.min, old.max), element
        assert start == old.start, element


def test_paper_on_fmi3_fmus_alone_and_mixed_is_bit_identical_to_fmi2(fmu_dir, fmi3_dir, paper_scenario):
    short = paper_scenario.with_overrides(["simulation.stop_time=0.3"])
    reference = Master(short).run()
    for replaced in (("controller", "plant", "trajectory"), ("controller",)):
        instances = dict(short.instances)
        for name in replaced:
            instances[name] = type(instances[name])(name, fmi3_dir / instances[name].fmu.name,
                                                    instances[name].parameters)
        result = Master(replace(short, instances=instances)).run()
        assert result.names == reference.names
        assert np.array_equal(result.values, reference.values), replaced


@pytest.mark.parametrize("name, folder, changed", [
    ("paper-fmi3", "fmi3", {"controller", "plant", "trajectory"}),
    ("paper-fmi3-native", "fmi3/native", {"controller", "plant", "trajectory"}),
    ("paper-fmi3-mixed", "fmi3", {"controller"})])
def test_the_shipped_fmi3_scenarios_are_paper_toml_but_for_the_fmus(tmp_path, name, folder, changed):
    # They build on paper.toml (base = "paper") and change only the FMUs: the loaded scenarios are
    # the paper's in every other field, so they follow its changes.
    fmi3 = load_scenario(ROOT / "scenarios" / f"{name}.toml", fmu_dir=tmp_path)
    paper = load_scenario(ROOT / "scenarios" / "paper.toml", fmu_dir=tmp_path)
    assert {n for n in paper.instances if fmi3.instances[n].fmu != paper.instances[n].fmu} == changed
    for n in changed:
        assert fmi3.instances[n].fmu == tmp_path / folder / paper.instances[n].fmu.name
        fmi3.instances[n].fmu = paper.instances[n].fmu
    fmi3.name, fmi3.source = paper.name, paper.source
    assert fmi3 == paper


def test_both_fmi3_builds_declare_the_same_variables(python_fmi3_dir, native_fmi3_dir):
    def declared(path):
        return [(v.name, v.type, v.valueReference, v.causality, v.variability, v.unit, v.min, v.max, v.start,
                 v.shape, v.description) for v in read_model_description(str(path)).modelVariables]

    for name in ("TwoLinkArm.fmu", "FoNftsmController.fmu", "SineTrajectory.fmu"):
        assert declared(python_fmi3_dir / name) == declared(native_fmi3_dir / name), name


def test_parameters_no_arm_has_are_refused_at_initialisation_as_in_fmi2(fmi3_dir, paper_scenario):
    # p1 p2 < p3^2 is inside every declared range but no arm: the FMU itself refuses it.
    scenario = paper_scenario.with_overrides(["plant.p3=2.0", "simulation.stop_time=0.01"])
    plant = scenario.instances["plant"]
    fmi3 = replace(scenario, instances={**scenario.instances,
                                        "plant": type(plant)("plant", fmi3_dir / "TwoLinkArm.fmu", plant.parameters)})
    errors = []
    for chosen in (fmi3, scenario):
        with pytest.raises(CoSimulationError) as caught:
            Master(chosen).run()
        errors.append(caught.value)
    assert [error.stage for error in errors] == ["initialisation"] * 2
    assert str(errors[0]) == str(errors[1]) and "positive definite" in str(errors[0])


class _Fmu3:
    """One native FMI 3.0 FMU through fmpy's FMU3Slave, its Float64 arrays read and set by name."""

    def __init__(self, path: Path, name: str) -> None:
        self.description = read_model_description(str(path))
        self.unzip = extract(str(path))
        self.fmu = FMU3Slave(guid=self.description.guid, unzipDirectory=self.unzip, instanceName=name,
                             modelIdentifier=self.description.coSimulation.modelIdentifier)
        self.fmu.instantiate(loggingOn=False)
        self.fmu.enterInitializationMode(startTime=0.0, stopTime=1.0)
        self.fmu.exitInitializationMode()
        self.variables = {v.name: v for v in self.description.modelVariables}

    def outputs(self) -> list[float]:
        chosen = [v for v in self.description.modelVariables if v.causality == "output"]
        return list(self.fmu.getFloat64([v.valueReference for v in chosen], sum(math.prod(v.shape) for v in chosen)))

    def run(self, first: int, last: int) -> list[list[float]]:
        rows = []
        for k in range(first, last):
            self.fmu.doStep(k * H, H)
            rows.append(self.outputs())
        return rows

    def close(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.unzip, ignore_errors=True)


@pytest.mark.parametrize("name, inputs", [("TwoLinkArm", {"tau": [30.0, -5.0]}),
                                          ("FoNftsmController", {"q_ref": [1.0, 0.5], "dq": [0.1, 0.0]})])
def test_state_get_set_and_serialize_replay_bit_identically(fmi3_dir, name, inputs):
    fmu = _Fmu3(fmi3_dir / f"{name}.fmu", "one")
    fresh = None
    try:
        for input_name, values in inputs.items():
            fmu.fmu.setFloat64([fmu.variables[input_name].valueReference], values)
        fmu.run(0, K)
        state = fmu.fmu.getFMUState()
        serialized = fmu.fmu.serializeFMUState(state)
        first = fmu.run(K, N)
        assert first[0] != first[-1]                     # the state moves: a replay that did nothing would fail
        fmu.fmu.setFMUState(state)
        assert fmu.run(K, N) == first
        fmu.fmu.freeFMUState(state)
        fresh = _Fmu3(fmi3_dir / f"{name}.fmu", "two")  # another instance continues from the serialized state
        fresh.fmu.setFMUState(fresh.fmu.deserializeFMUState(serialized))
        assert fresh.run(K, N) == first
    finally:
        fmu.close()
        if fresh is not None:
            fresh.close()


def test_build_fmi3_from_the_command_line(fmu_dir, python_fmi3_dir, native_fmi3_dir, capsys):
    for options, folder in ((["--fmi3"], python_fmi3_dir), (["--fmi3", "--native"], native_fmi3_dir)):
        assert main(["build", *options, "--fmu-dir", str(fmu_dir)]) == 0
        printed = capsys.readouterr().out
        for name in ("TwoLinkArm", "FoNftsmController", "SineTrajectory"):
            assert f"up to date: {folder / name}.fmu" in printed
