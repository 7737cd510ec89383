"""The API keeps a call's checks for the next call with the same arguments (application.kept_checks),
and checks again whenever what they were made of changed: the scenario file, a base it names, a file
that takes a base's or a shipped scenario's name, an FMU file; values that compare equal but are not
the same bits are other arguments. Every kept call gives the bits of a checked one."""
from __future__ import annotations

import os
import shutil
from pathlib import Path

import numpy as np
import pytest

import armcosim
from armcosim.application import kept_checks
from armcosim.application.run_options import RunOptions
from armcosim.application.overrides import override
from armcosim.locations import shipped_scenarios

STOP = 0.05


@pytest.fixture
def checks(monkeypatch, tmp_path):
    """The number of RunOptions.check() calls made, kept checks forgotten before and after; files
    written by the test count as settled at once (STILL_NS = 0), as they would a second later."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(kept_checks, "STILL_NS", 0)
    kept_checks.forget()
    made = []
    check = RunOptions.check

    def counted(self):
        made.append(self)
        return check(self)

    monkeypatch.setattr(RunOptions, "check", counted)
    yield made
    kept_checks.forget()


def test_the_same_call_again_is_not_checked_again_and_gives_the_same_bits(checks, fmu_dir):
    first = armcosim.run("paper", set={"controller.variant": 3}, stop=STOP, fmu_dir=fmu_dir, build=False)
    assert len(checks) == 2 and (checks[1].overrides, checks[1].stop) == ((), None)    # the call's, then its base's
    again = armcosim.run("paper", set={"controller.variant": 3}, stop=STOP, fmu_dir=fmu_dir, build=False)
    assert len(checks) == 2
    assert np.array_equal(first.result.values, again.result.values) and np.array_equal(first.time, again.time)
    assert again.run_name == first.run_name == "paper__controller.variant-3__stop_time-0.05"
    assert again.parameters_used == first.parameters_used
    # each result's scenario is its own: changing one changes neither the kept check nor the next result
    first.scenario.instances["controller"].parameters["variant"] = 1
    third = armcosim.run("paper", set={"controller.variant": 3}, stop=STOP, fmu_dir=fmu_dir, build=False)
    assert third.scenario.instances["controller"].parameters["variant"] == 3 and third.scenario is not again.scenario
    assert np.array_equal(third.result.values, first.result.values) and len(checks) == 2


def test_other_values_are_set_over_the_kept_base_with_the_bits_and_refusals_of_a_whole_check(checks, fmu_dir):
    def run(**values):
        return armcosim.run("paper", fmu_dir=fmu_dir, build=False, **values)

    first = run(set={"controller.variant": 3}, stop=STOP)
    assert len(checks) == 2
    others = [run(set={"controller.variant": 1}, stop=STOP), run(set={"plant.q0[2]": 0.25}, stop=0.02),
              run(set=["controller.variant=2"], stop=STOP, algorithm="jacobi")]
    assert len(checks) == 2                                  # none of them read the files or the FMUs again
    with pytest.raises(armcosim.ScenarioError) as from_base:
        run(set={"plant.model_error": 1.5}, stop=STOP)
    with pytest.raises(armcosim.ScenarioError, match=r"simulation.step_size = -0.001 must be > 0"):
        run(step=-0.001, stop=STOP)
    with pytest.raises(armcosim.ScenarioError, match=r"record entry 'plant.nope\*' matches no output"):
        run(record=["plant.nope*"], stop=STOP)               # what the record names: checked by a Master of its own
    assert run(record=["plant.q*"], stop=STOP).names == ["plant.q[1]", "plant.q[2]"] and len(checks) == 2
    kept_checks.forget()                                     # the same calls, each checked the whole way
    whole = [run(set={"controller.variant": 1}, stop=STOP), run(set={"plant.q0[2]": 0.25}, stop=0.02),
             run(set=["controller.variant=2"], stop=STOP, algorithm="jacobi")]
    for kept, checked in zip(others, whole):
        assert np.array_equal(kept.result.values, checked.result.values) and kept.run_name == checked.run_name
        assert kept.parameters_used == checked.parameters_used and kept.scenario == checked.scenario
    assert len(whole[1]) == 21 and not np.array_equal(others[0].result.values, first.result.values)
    kept_checks.forget()
    with pytest.raises(armcosim.ScenarioError) as whole_way:
        run(set={"plant.model_error": 1.5}, stop=STOP)
    assert str(from_base.value) == str(whole_way.value) and "allowed range (-1, 1)" in str(whole_way.value)


def test_an_edited_scenario_file_and_its_base_are_read_again(checks, fmu_dir, tmp_path):
    (tmp_path / "base.toml").write_text('base = "paper"\n[simulation]\nstop_time = 0.05\n')
    (tmp_path / "mine.toml").write_text('base = "base"\n[instances.controller.parameters]\nvariant = 3\n')
    first = armcosim.run("mine.toml", fmu_dir=fmu_dir, build=False)
    assert len(first) == 51 and armcosim.run("mine.toml", fmu_dir=fmu_dir, build=False) and len(checks) == 1
    (tmp_path / "base.toml").write_text('base = "paper"\n[simulation]\nstop_time = 0.1\n')     # the base edited
    assert len(armcosim.run("mine.toml", fmu_dir=fmu_dir, build=False)) == 101 and len(checks) == 2
    (tmp_path / "mine.toml").write_text('base = "base"\n[instances.controller.parameters]\nvariant = 1\n')
    edited = armcosim.run("mine.toml", fmu_dir=fmu_dir, build=False)
    assert edited.parameters_used["controller"]["variant"] == 1 and len(checks) == 3


def test_a_new_file_that_takes_a_name_is_seen(checks, fmu_dir, tmp_path):
    shipped = shipped_scenarios()["paper"]
    (tmp_path / "mine.toml").write_text('base = "paper"\n[simulation]\nstop_time = 0.05\n')
    assert armcosim.run("mine.toml", fmu_dir=fmu_dir, build=False).parameters_used["controller"]["variant"] == 1
    # a paper.toml beside the file now is its base, no longer the shipped paper scenario
    (tmp_path / "paper.toml").write_text(f'base = "{shipped}"\n[instances.controller.parameters]\nvariant = 2\n')
    assert armcosim.run("mine.toml", fmu_dir=fmu_dir, build=False).parameters_used["controller"]["variant"] == 2
    assert len(checks) == 2
    # and a file in the working directory named as the shipped scenario given by name is that file
    assert armcosim.run("paper", stop=STOP, fmu_dir=fmu_dir, build=False).scenario.source == shipped
    (tmp_path / "paper").write_text(f'base = "{shipped}"\n')
    assert armcosim.run("paper", stop=STOP, fmu_dir=fmu_dir, build=False).scenario.source == Path("paper")
    assert len(checks) == 6                  # each call with stop= checked with and without it: no base taken


def test_an_fmu_file_rebuilt_in_place_is_checked_again(checks, fmu_dir, tmp_path):
    fmus = tmp_path / "fmus"
    shutil.copytree(fmu_dir, fmus, ignore=shutil.ignore_patterns("native", "fmi3", "robots"))
    first = armcosim.run("paper", stop=STOP, fmu_dir=fmus, build=False)
    armcosim.run("paper", stop=STOP, fmu_dir=fmus, build=False)
    assert len(checks) == 2                  # the call's and its base's
    plant = fmus / "TwoLinkArm.fmu"
    os.utime(plant, ns=(plant.stat().st_atime_ns, plant.stat().st_mtime_ns + 1_000_000_000))
    again = armcosim.run("paper", stop=STOP, fmu_dir=fmus, build=False)
    assert len(checks) == 4 and np.array_equal(again.result.values, first.result.values)
    plant.unlink()
    with pytest.raises(armcosim.ScenarioError, match="TwoLinkArm.fmu"):
        armcosim.run("paper", stop=STOP, fmu_dir=fmus, build=False)


def test_values_equal_to_python_but_not_the_same_are_other_arguments():
    def key(value):
        return kept_checks._key(RunOptions(overrides=(override("plant.q0[2]", value),)))

    assert len({key(1), key(1.0), key(True)}) == 3            # 1 == 1.0 == True, yet other FMU values
    assert key(0.0) != key(-0.0) and key(0.5) == key(0.5)     # -0.0 is other bits
    assert key([1, 2]) != key([1.0, 2.0]) and key(float("nan")) == key(float("nan"))


def test_a_check_during_which_a_file_changed_is_not_kept(checks, fmu_dir, tmp_path, monkeypatch):
    monkeypatch.setattr(kept_checks, "STILL_NS", 10**12)        # every file "just changed"
    (tmp_path / "mine.toml").write_text('base = "paper"\n[simulation]\nstop_time = 0.05\n')
    armcosim.run("mine.toml", fmu_dir=fmu_dir, build=False)
    armcosim.run("mine.toml", fmu_dir=fmu_dir, build=False)
    assert len(checks) == 2


def test_the_child_sets_only_the_values_that_changed_and_nothing_else_that_way(paper_scenario):
    from armcosim.application.kept_master import _changed_parameters

    def varied(**values):
        return paper_scenario.with_values([override(key, value) for key, value in values.items()])

    base = varied(**{"controller.variant": 1})
    assert _changed_parameters(base, varied(**{"controller.variant": 1})) == {}
    assert _changed_parameters(base, varied(**{"controller.variant": 3, "plant.q0[2]": 0.5})) == {
        "controller": ["variant"], "plant": ["q0[2]"]}
    assert _changed_parameters(base, varied(**{"controller.variant": 1.0})) == {"controller": ["variant"]}
    negative = varied(**{"controller.variant": 1, "plant.q0[2]": -0.0})
    assert _changed_parameters(varied(**{"controller.variant": 1, "plant.q0[2]": 0.0}), negative) == {"plant": ["q0[2]"]}
    for other in ({"simulation.stop_time": 0.5}, {"simulation.record": ["plant.q*"]}, {"simulation.algorithm": "jacobi"}):
        assert _changed_parameters(base, varied(**{"controller.variant": 1, **other})) is None   # all checked again
    fewer = varied(**{"controller.variant": 1})
    del fewer.instances["plant"].parameters["q0[2]"]
    assert _changed_parameters(base, fewer) is None                                # a value no longer set
