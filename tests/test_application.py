"""The application layer between the faces and the engine (armcosim.application): an option's value
travels typed from the face to the FMU, the scenario is checked once, and a prepared run gives the
numbers a fresh Master gives."""
from __future__ import annotations

import tomllib

import numpy as np
import pytest

from armcosim.application.checked_run import PreparedRun
from armcosim.application.overrides import override
from armcosim.application.run_options import RunOptions
from armcosim.builder.generated_text import toml_value
from armcosim.master.cosimulation import Master
from armcosim.master.scenario import Override, ScenarioError

from helpers import PAPER, ROOT

#: Text that a TOML round trip through hand-made quoting gets wrong: a newline, quotes, a backslash,
#: a tab and a character beyond ASCII.
AWKWARD = 'line one\nline "two" \\ end\tü'


def test_a_string_value_reaches_the_scenario_as_itself_never_reparsed(tmp_path):
    checked = RunOptions(scenario=PAPER, overrides=(override("controller.label", AWKWARD),),
                         fmu_dir=tmp_path, build=False).check()
    assert checked.scenario.instances["controller"].parameters["label"] == AWKWARD
    # its text (for messages and run names) is TOML that reads back as the value, quotes outside it
    key, _, text = checked.overrides[0].text.partition("=")
    assert key == "controller.label" and tomllib.loads(f"v = {text}")["v"] == AWKWARD


def test_the_api_hands_its_set_values_over_typed(monkeypatch):
    """armcosim.run(set={...}): the values as they are (numpy's as Python's), never TOML text read back."""
    import armcosim

    seen = {}

    def stop_before_loading(options):
        seen["overrides"] = options.all_overrides()
        raise ScenarioError("stopped before loading")

    monkeypatch.setattr(RunOptions, "check", stop_before_loading)
    with pytest.raises(ScenarioError, match="stopped before loading"):
        armcosim.run(set={"controller.label": AWKWARD, "plant.q0[2]": np.float64(0.5)}, stop=1)
    assert [(o.key, o.value, type(o.value)) for o in seen["overrides"]] == [
        ("controller.label", AWKWARD, str), ("plant.q0[2]", 0.5, float), ("simulation.stop_time", 1.0, float)]


@pytest.mark.parametrize("value", [AWKWARD, 0.1, 1e-300, -0.0, 3, True, ["a\nb", "c"]])
def test_the_one_toml_serialiser_reads_back_bit_for_bit(value):
    read = tomllib.loads(f"v = {toml_value(value)}")["v"]
    assert read == value and type(read) is type(value)
    if isinstance(value, float):
        assert np.float64(read).tobytes() == np.float64(value).tobytes()     # -0.0 stays -0.0


def test_numpy_values_of_the_api_become_plain_python_values():
    assert override("plant.q0[2]", np.float64(0.25)).value.__class__ is float
    assert override("controller.variant", np.int64(3)) == Override("controller.variant", 3, "controller.variant=3")
    assert override("simulation.record", ("plant.q*",)).value == ["plant.q*"]
    with pytest.raises(ScenarioError, match=r"set 'plant.q0\[2\]' = .*number, true/false, a string"):
        override("plant.q0[2]", object())


def test_the_options_set_their_simulation_values_typed_after_the_overrides(tmp_path):
    options = RunOptions(scenario="paper", overrides=(Override.parse("controller.variant=3"),), stop=2,
                         algorithm="jacobi", record=("plant.q*",), fmu_dir=tmp_path, build=False)
    assert [(o.key, o.value) for o in options.all_overrides()] == [
        ("controller.variant", 3), ("simulation.stop_time", 2.0), ("simulation.algorithm", "jacobi"),
        ("simulation.record", ["plant.q*"])]
    checked = options.check()
    assert (checked.scenario.stop_time, checked.scenario.algorithm, checked.scenario.record) == \
        (2.0, "jacobi", ["plant.q*"])
    # the folder's name as `armcosim run paper --set controller.variant=3 --stop 2 ...` names it
    assert checked.run_name.startswith("paper__algorithm-jacobi__controller.variant-3__record-")
    assert checked.run_name.endswith("__stop_time-2.0")


def test_a_bad_override_is_refused_naming_it_as_the_user_wrote_it(tmp_path):
    options = RunOptions(scenario="paper", overrides=(Override.parse("nosuch.gain = 2"),), fmu_dir=tmp_path,
                         build=False)
    with pytest.raises(ScenarioError, match=r"--set 'nosuch.gain = 2': unknown instance 'nosuch'"):
        options.check()


def test_a_file_value_an_override_replaces_is_checked_only_as_overridden(tmp_path):
    """The scenario is checked once, after the overrides: --stop may mend a file's stop time."""
    broken = tmp_path / "broken.toml"
    broken.write_text('base = "paper"\n[simulation]\nstop_time = "soon"\n')
    with pytest.raises(ScenarioError, match="simulation.stop_time = 'soon' must be a finite number"):
        RunOptions(scenario=broken, fmu_dir=tmp_path, build=False).check()
    assert RunOptions(scenario=broken, stop=0.5, fmu_dir=tmp_path, build=False).check().scenario.stop_time == 0.5


def test_a_prepared_run_gives_a_fresh_masters_numbers_for_each_set_of_values(paper_scenario):
    """A sweep worker's PreparedRun (FMUs loaded once, values typed) against a fresh Master on the
    same values as --set text: bit-identical columns (the same FMU calls on the same doubles)."""
    base = paper_scenario.with_overrides(["simulation.stop_time=0.2"])
    prepared = PreparedRun(base)
    for values in ({"controller.variant": 3, "plant.q0[2]": 0.5}, {"controller.variant": 1}):
        kept = prepared.run(values)
        text = [f"{key}={toml_value(value)}" for key, value in values.items()]
        fresh = Master(base.with_overrides(text)).run()
        assert kept.names == fresh.names
        for name in fresh.names:
            assert kept.column(name).tobytes() == fresh.column(name).tobytes(), name
    assert not np.array_equal(prepared.run({"controller.variant": 3}).column("controller.tau[1]"),
                              prepared.run({"controller.variant": 1}).column("controller.tau[1]"))


def test_the_sweep_command_builds_its_options_not_a_namespace():
    assert "Namespace(" not in (ROOT / "orchestrator" / "cli" / "sweep.py").read_text()
