"""What armcosim builds and reads is bounded before it is built or read, with exit 2 naming the limit."""
from __future__ import annotations

import zipfile
from pathlib import Path

import pytest

from armcosim.cli.main import main
from armcosim.master.archive import MAX_DESCRIPTION_BYTES
from armcosim.master.descriptions import MAX_ARRAY_ELEMENTS, MAX_ELEMENTS

DESCRIPTION = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="hostile" instantiationToken="{{00000000-0000-0000-0000-000000000000}}">
  <CoSimulation modelIdentifier="hostile"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <UInt64 name="n" valueReference="2" causality="structuralParameter" variability="fixed" start="{structural}"/>
    <Float64 name="y" valueReference="1" causality="output" variability="continuous">{dimensions}</Float64>
  </ModelVariables>
  <ModelStructure><Output valueReference="1"/></ModelStructure>
</fmiModelDescription>
"""


def _fmu(tmp_path: Path, dimensions: str, structural: int = 2, padding: int = 0) -> Path:
    path = tmp_path / "hostile.fmu"
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("modelDescription.xml", DESCRIPTION.format(dimensions=dimensions, structural=structural)
                         + "<!--" + " " * padding + "-->")
    return path


@pytest.mark.parametrize(("dimensions", "structural", "said"), [
    ('<Dimension start="1000000000"/>', 2, f"(1000000000 elements); armcosim takes arrays of at most {MAX_ARRAY_ELEMENTS}"),
    ('<Dimension start="100000"/><Dimension start="100000"/>', 2, "(10000000000 elements)"),
    ('<Dimension valueReference="2"/>', 10 ** 9, f"at most {MAX_ARRAY_ELEMENTS}"),         # a structural parameter
    ('<Dimension valueReference="777"/>', 2, "refers to valueReference 777, which no variable"),
])
def test_a_hostile_fmi3_dimension_is_refused_before_a_port_is_made(tmp_path, capsys, dimensions, structural, said):
    # The trial: a Dimension of 1e9 exhausted the master's memory (one port per element), two of 1e5 hung
    # it, and a Dimension of an unknown value reference said only "is not a readable FMU: 777".
    assert main(["describe", str(_fmu(tmp_path, dimensions, structural))]) == 2
    assert said in capsys.readouterr().err


def test_the_element_total_is_bounded_too(tmp_path, capsys):
    many = "".join(f'<Float64 name="y{i}" valueReference="{10 + i}" causality="output" variability="continuous">'
                   f'<Dimension start="{MAX_ARRAY_ELEMENTS}"/></Float64>' for i in range(MAX_ELEMENTS // MAX_ARRAY_ELEMENTS + 1))
    path = tmp_path / "many.fmu"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("modelDescription.xml", DESCRIPTION.format(dimensions="", structural=2).replace(
            "</ModelVariables>", many + "</ModelVariables>"))
    assert main(["describe", str(path)]) == 2
    assert f"more than {MAX_ELEMENTS} elements in all" in capsys.readouterr().err


def test_an_oversized_model_description_is_refused_before_it_is_parsed(tmp_path, capsys):
    assert main(["describe", str(_fmu(tmp_path, "", padding=MAX_DESCRIPTION_BYTES))]) == 2
    assert "its modelDescription.xml unpacks to 64.0 MiB, more than the 64.0 MiB armcosim reads" in \
        capsys.readouterr().err


CLOCKED = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="clocked" instantiationToken="{00000000-0000-0000-0000-000000000000}">
  <CoSimulation modelIdentifier="clocked"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Clock name="tick" valueReference="5" causality="output" variability="discrete" intervalVariability="constant"
           intervalDecimal="0.1"/>
    <Float64 name="y" valueReference="1" causality="output" variability="discrete" clocks="5" initial="exact" start="0"/>
  </ModelVariables>
  <ModelStructure><Output valueReference="5"/><Output valueReference="1"/></ModelStructure>
</fmiModelDescription>
"""


def test_a_clocked_output_is_read_with_a_remark(tmp_path, caplog):
    # The trial: a clocked output was read as a continuous one without a word.
    from armcosim.master.cosimulation import Master
    from armcosim.master.scenario import scenario_from_data

    path = tmp_path / "clocked.fmu"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("modelDescription.xml", CLOCKED)
    scenario = scenario_from_data({"simulation": {"stop_time": 0.1, "step_size": 0.01, "record": ["c.y"]},
                                   "instances": {"c": {"fmu": str(path)}}}, tmp_path / "s.toml", tmp_path)
    with caplog.at_level("WARNING"):
        Master(scenario)
    assert "y is clocked (by the clocks of value references 5); this master has no clocks" in caplog.text
