"""`armcosim run FILE.ssp`: our exported packages run back bit for bit; packages written by hand
in the way other tools write them (other prefixes, .ssv files, system-level parameter bindings, no
step annotation) run like the equivalent scenario file."""
from __future__ import annotations

import sys
import zipfile
from pathlib import Path

import pytest

from armcosim.cli.main import main
from armcosim.master.scenario import ScenarioError
from armcosim.interop.ssp_import import load_ssp

sys.path.insert(0, str(Path(__file__).parent / "fmus_src"))
from build import build_test_fmu  # noqa: E402

from helpers import PAPER


@pytest.fixture(scope="module")
def c_fmus(tmp_path_factory) -> Path:
    directory = tmp_path_factory.mktemp("c_fmus")
    for model in ("gain", "labels"):
        build_test_fmu(model, directory)
    return directory


def test_exported_paper_scenario_runs_back_bit_identical(fmu_dir, tmp_path):
    common = ["--fmu-dir", str(fmu_dir), "--stop", "0.2", "--set", "controller.variant=2"]
    assert main(["export-ssp", str(PAPER), *common, "-o", str(tmp_path / "paper.ssp")]) == 0
    # No figures (the comparison is of result.csv): drawing them was most of each run's time.
    assert main(["run", str(PAPER), *common, "--figures", "none", "--out", str(tmp_path / "direct")]) == 0
    assert main(["run", str(tmp_path / "paper.ssp"), "--fmu-dir", str(tmp_path / "cache"), "--figures", "none",
                 "--out", str(tmp_path / "from_ssp")]) == 0
    direct = (tmp_path / "direct" / "result.csv").read_bytes()
    assert direct == (tmp_path / "from_ssp" / "result.csv").read_bytes()     # same file, byte for byte


def test_export_and_run_with_fmus_from_elsewhere(c_fmus, tmp_path):
    scenario = tmp_path / "labels.toml"
    scenario.write_text(f"""
[simulation]
stop_time = 0.004
step_size = 0.001
order = ["second", "first", "gain"]
[instances.first]
fmu = "{c_fmus / 'Labels.fmu'}"
[instances.second]
fmu = "{c_fmus / 'Labels.fmu'}"
[instances.gain]
fmu = "{c_fmus / 'Gain.fmu'}"
parameters = {{ k = 0.25 }}
[connections]
"second.text_in" = "first.label"
"second.mode_in" = "first.mode"
"gain.u" = "first.t_out"
""")
    assert main(["export-ssp", str(scenario), "-o", str(tmp_path / "labels.ssp")]) == 0
    with zipfile.ZipFile(tmp_path / "labels.ssp") as archive:
        ssd = archive.read("SystemStructure.ssd").decode()
    assert '<ssc:Enumeration name="Mode"' in ssd and '<ssc:Item name="High" value="2"' in ssd
    assert main(["run", str(scenario), "--figures", "none", "--out", str(tmp_path / "direct")]) == 0
    assert main(["run", str(tmp_path / "labels.ssp"), "--fmu-dir", str(tmp_path / "cache"), "--figures", "none",
                 "--out", str(tmp_path / "from_ssp")]) == 0
    assert (tmp_path / "direct" / "result.csv").read_bytes() == (tmp_path / "from_ssp" / "result.csv").read_bytes()


FOREIGN_SSD = """<?xml version="1.0" encoding="UTF-8"?>
<s:SystemStructureDescription xmlns:s="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:c="http://ssp-standard.org/SSP1/SystemStructureCommon" version="1.0" name="chain">
  <s:System name="root">
    <s:ParameterBindings>
      <s:ParameterBinding source="resources/chain.ssv"/>
    </s:ParameterBindings>
    <s:Elements>
      <s:Component name="a" source="./resources/Gain.fmu">
        <s:ParameterBindings><s:ParameterBinding><s:ParameterValues>
          <v:ParameterSet xmlns:v="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="a">
            <v:Parameters><v:Parameter name="rate"><v:Real value="1.5"/></v:Parameter></v:Parameters>
          </v:ParameterSet>
        </s:ParameterValues></s:ParameterBinding></s:ParameterBindings>
      </s:Component>
      <s:Component name="b" type="application/x-fmu-sharedlibrary" source="resources/Gain.fmu"/>
    </s:Elements>
    <s:Connections>
      <s:Connection startElement="a" startConnector="y" endElement="b" endConnector="u"/>
    </s:Connections>
  </s:System>
  <s:DefaultExperiment startTime="0" stopTime="0.5"/>
</s:SystemStructureDescription>
"""
FOREIGN_SSV = """<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="p">
  <ssv:Parameters>
    <ssv:Parameter name="a.k"><ssv:Real value="1"/></ssv:Parameter>
    <ssv:Parameter name="b.k"><ssv:Real value="-3"/></ssv:Parameter>
  </ssv:Parameters>
</ssv:ParameterSet>
"""


def test_package_of_another_tool(c_fmus, tmp_path):
    package = tmp_path / "chain.ssp"
    with zipfile.ZipFile(package, "w") as archive:
        archive.writestr("SystemStructure.ssd", FOREIGN_SSD)
        archive.writestr("resources/chain.ssv", FOREIGN_SSV)
        archive.write(c_fmus / "Gain.fmu", "resources/Gain.fmu")
    scenario = load_ssp(package, fmu_dir=tmp_path / "cache")
    assert scenario.algorithm == "jacobi" and scenario.order == ["a", "b"]      # SSP 1.0 has no algorithm
    assert scenario.step_size == 0.001                      # the FMU's DefaultExperiment stepSize
    assert scenario.instances["a"].parameters == {"k": 1.0, "rate": 1.5}
    assert scenario.instances["b"].parameters == {"k": -3.0}
    assert main(["run", str(package), "--fmu-dir", str(tmp_path / "cache"), "--figures", "none",
                 "--out", str(tmp_path / "out")]) == 0
    rows = (tmp_path / "out" / "result.csv").read_text().splitlines()
    assert rows[0] == "time,a.y,b.y" and rows[1] == "0,1,-3"       # a.y = 1 u + 1.5 t with u = 1; b.y = -3 a.y
    assert len(rows) == 502


def test_nested_system_is_refused(c_fmus, tmp_path):
    package = tmp_path / "nested.ssp"
    text = FOREIGN_SSD.replace('<s:Component name="b" type="application/x-fmu-sharedlibrary" source="resources/Gain.fmu"/>',
                               '<s:System name="inner"/>')
    with zipfile.ZipFile(package, "w") as archive:
        archive.writestr("SystemStructure.ssd", text)
        archive.writestr("resources/chain.ssv", FOREIGN_SSV)
        archive.write(c_fmus / "Gain.fmu", "resources/Gain.fmu")
    with pytest.raises(ScenarioError, match="element 'inner' is a System; only components"):
        load_ssp(package, fmu_dir=tmp_path / "cache")
    assert main(["run", str(tmp_path / "missing.ssp")]) == 2
