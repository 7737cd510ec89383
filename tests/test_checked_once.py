"""A run checks its scenario once: Scenario.check gives a CheckedScenario, which the engine takes as
checked (docs/architecture.md, "One parameter from the command line to the FMI call").

Every check of a scenario runs Scenario._check (Scenario.check and every CheckedScenario made, by
dataclasses.replace too, run it); the tests count its calls through each face: the command line (a
scenario, a robot description), the Python API (both its processes), a sweep (its base and a
worker's runs), reproduce, and a script of the engine's own.
"""
from __future__ import annotations

import dataclasses
import pickle

import pytest

from armcosim.application.overrides import override
from armcosim.application.run_options import RunOptions
from armcosim.cli.main import main
from armcosim.master.cosimulation import Master
from armcosim.master.scenario import CheckedScenario, Scenario, ScenarioError, load_scenario

from helpers import PAPER, fmu_arguments


@pytest.fixture
def checks(monkeypatch) -> list[tuple[str, float]]:
    """(name, stop time) of the scenarios checked from now on, one entry per check."""
    checked: list[tuple[str, float]] = []
    original = Scenario._check

    def counted(scenario: Scenario) -> None:
        checked.append((scenario.name, scenario.stop_time))
        original(scenario)

    monkeypatch.setattr(Scenario, "_check", counted)
    return checked


def test_armcosim_run_checks_its_scenario_once(fmu_dir, tmp_path, checks):
    # RunOptions.check checks it; the Master the command builds takes the CheckedScenario as it is
    code = main(["-q", "run", "paper", *fmu_arguments(fmu_dir), "--figures", "none", "--stop", "0.01",
                 "--set", "controller.variant=2", "--out", str(tmp_path / "run")])
    assert code == 0 and checks == [("paper", 0.01)]


def test_armcosim_run_robot_checks_its_scenario_once(tmp_path, checks):
    # --robot: the robot's default scenario, made from the description, built, checked once
    from robot_urdfs import MIXED_ARM

    urdf = tmp_path / "mixed.urdf"
    urdf.write_text(MIXED_ARM)
    code = main(["-q", "run", "--robot", str(urdf), "--fmu-dir", str(tmp_path / "fmus"), "--no-progress",
                 "--figures", "none", "--stop", "0.01", "--out", str(tmp_path / "run")])
    assert code == 0 and checks == [("mixed", 0.01)]


def test_the_api_checks_its_scenario_once_in_both_processes(fmu_dir, checks):
    import armcosim
    from armcosim.application.child_run import _outcome
    from armcosim.application.kept_checks import forget

    forget()                                     # no check kept from another test's call
    result = armcosim.run("paper", set={"controller.variant": 3}, stop=0.01, fmu_dir=fmu_dir, build=False)
    # The caller's process: RunOptions.check of the call's scenario; besides, at most once, the
    # scenario without the call's values (stop 10 s), kept for later calls (application.kept_checks)
    assert len(result) == 11 and checks.count(("paper", 0.01)) == 1
    assert set(checks) <= {("paper", 0.01), ("paper", 10.0)} and checks.count(("paper", 10.0)) <= 1
    before = list(checks)
    # The child process gets the CheckedScenario pickled and runs it unchecked (what _serve does)
    sent = pickle.dumps(result.scenario, protocol=pickle.HIGHEST_PROTOCOL)
    assert isinstance(pickle.loads(sent), CheckedScenario)
    outcome = _outcome(sent)
    assert outcome["error"] is None and outcome["result"].rows == 11 and checks == before


def test_a_sweep_checks_its_base_once_and_its_runs_values_alone(fmu_dir, tmp_path, checks):
    from armcosim.sweeps.runner import FmuFiles, check_keys, run_one
    from armcosim.sweeps.spec import load_sweep

    sweep = tmp_path / "tiny.toml"
    sweep.write_text(f'[sweep]\nscenario = "{PAPER}"\n[set]\n"simulation.stop_time" = 0.01\n'
                     '[grid]\n"controller.variant" = [1, 2, 3]\n"plant.model_error" = [0.0, 0.1]\n')
    spec = load_sweep(sweep)
    base = RunOptions(scenario=spec.scenario, overrides=spec.fixed_overrides(), fmu_dir=fmu_dir,
                      build=False).check().scenario
    check_keys(spec, base)                       # the base's Master: the keys against the FMUs
    fmus = FmuFiles.of(base)                     # a worker's runs, in this process
    outcomes = [run_one(base, fmus, run, spec.band, False) for run in spec.runs()]
    assert len(outcomes) == 6 and all(outcome.ok for outcome in outcomes), outcomes
    assert checks == [("paper", 0.01)]


@pytest.mark.slow
def test_reproduce_checks_its_scenario_once(fmu_dir, tmp_path, checks):
    # controller 1 and its study runs (noise, open, observer): each run's values checked, never the scenario
    code = main(["-q", "reproduce", *fmu_arguments(fmu_dir), "--controllers", "1", "--stop", "2.1",
                 "--out", str(tmp_path / "reproduce")])
    assert code == 0 and checks == [("paper", 2.1)]


def test_the_engine_checks_a_scenario_given_unchecked_once(fmu_dir, checks):
    scenario = load_scenario(PAPER, fmu_dir=fmu_dir, check=False).with_values([override("simulation.stop_time", 0.01)])
    master = Master(scenario)
    assert checks == [("paper", 0.01)] and isinstance(master.scenario, CheckedScenario)
    master.reuse_for(master.scenario.with_parameters([override("controller.variant", 2)]))
    Master(scenario.check())                    # checked by the caller: not again by the engine
    assert checks == [("paper", 0.01)] * 2


def test_a_checked_scenario_does_not_change(paper_scenario, checks):
    checked = paper_scenario.check()
    for change in (lambda: setattr(checked, "stop_time", 1e9), lambda: checked.order.append("plant"),
                   lambda: checked.connections.update({"plant.tau[1]": "plant.q[1]"}),
                   lambda: checked.instances["controller"].parameters.update(variant=[1]),
                   lambda: setattr(checked.instances["plant"], "step", 0.3)):
        with pytest.raises((AttributeError, TypeError), match="checked scenario"):
            change()
    assert checked == paper_scenario             # the same values as the scenario it was made of
    with pytest.raises(ScenarioError, match="stop_time = -1.0 must be after"):
        dataclasses.replace(checked, stop_time=-1.0)          # a copy with another value is checked again
    changed = checked.with_values([override("simulation.stop_time", 2.0)])
    assert type(changed) is Scenario             # unchecked: the caller may change it, the Master checks it
    changed.stop_time = 3.0
    # with_parameters: checked, the new values alone, as the scenario check checks them
    assert checks == [("paper", 10.0), ("paper", -1.0)]
    assert checked.with_parameters([override("controller.variant", 2)]).instances["controller"].parameters["variant"] == 2
    with pytest.raises(ScenarioError, match=r"paper.toml: instance 'controller', parameter 'variant' = \[1\] must be "
                                            "a number, true/false or a string, not a list"):
        checked.with_parameters([override("controller.variant", [1])])
    with pytest.raises(ScenarioError, match="unknown instance 'controler'"):
        checked.with_parameters([override("controler.variant", 1)])
    assert checks == [("paper", 10.0), ("paper", -1.0)] and checked.instances["controller"].parameters["variant"] == 1
