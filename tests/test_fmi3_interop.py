"""describe and export-ssp with FMI 3.0 FMUs: arrays and structural parameters shown, an SSP 1.0
package that passes the SSP 1.0 schema, names what SSP 1.0 cannot hold, and runs back to the same
results as the scenario it was exported from."""
from __future__ import annotations

import zipfile

import numpy as np
import pytest

from armcosim.cli.main import main
from armcosim.interop.ssp import SSD_NAME
from armcosim.interop.ssp_import import load_ssp
from armcosim.master.cosimulation import Master
from armcosim.application.scenario_files import load_scenario
from helpers import ROOT


def test_describe_shows_fmi3_arrays_by_their_structural_parameter(native_fmi3_dir, capsys):
    assert main(["describe", str(native_fmi3_dir / "SineTrajectory.fmu")]) == 0
    text = capsys.readouterr().out
    assert "SineTrajectory, FMI 3.0 co-simulation" in text and "event mode: no" in text
    lines = {line.split()[0]: line.split() for line in text.splitlines() if line.startswith("  ") and line.split()}
    assert lines["n_joints"][1:] == ["fixed", "UInt64", "2"]
    # phase = [0, pi/2] for the paper's q_d2 = cos 3t, shown as a person writes it (12 digits)
    assert lines["phase"][1:] == ["fixed", "Float64[n_joints]", "rad", "0", "1.57079632679"]


def test_describe_finds_the_built_fmi3_and_native_fmus_by_name(native_fmi3_dir, capsys):
    # native_fmi3_dir is FMU_DIR/fmi3/native of the session's FMU directory
    fmu_dir = native_fmi3_dir.parent.parent
    assert main(["describe", "SineTrajectory", "--fmi3", "--native", "--fmu-dir", str(fmu_dir)]) == 0
    assert "SineTrajectory, FMI 3.0 co-simulation" in capsys.readouterr().out
    # a path to one of ours that is not there: the command that finds it, not "names none of armcosim's FMUs"
    assert main(["describe", "fmus/fmi3/native/FoNftsmController.fmu", "--fmu-dir", str(fmu_dir)]) == 2
    said = capsys.readouterr().err
    assert "`armcosim describe FoNftsmController --fmi3 --native`" in said and "names none" not in said


def test_a_mixed_scenario_exports_as_ssp_1_0_and_runs_back_identically(fmu_dir, python_fmi3_dir, tmp_path, capsys):
    path, ssp = ROOT / "scenarios" / "paper-fmi3-mixed.toml", tmp_path / "mixed.ssp"
    assert main(["export-ssp", str(path), "--fmu-dir", str(fmu_dir), "--no-build", "-o", str(ssp),
                 "--stop", "0.2"]) == 0
    printed = capsys.readouterr().out
    assert "note: controller: SSP 1.0 has no arrays; b3_hat, d_hat, ddq_ref" in printed
    assert "note: plant" not in printed                                     # the FMI 2.0 plant has no arrays
    ssd = pytest.importorskip("pyssp_standard.ssd", reason="pyssp-standard (test extra) checks the SSP schema")
    with zipfile.ZipFile(ssp) as archive:
        (tmp_path / SSD_NAME).write_bytes(archive.read(SSD_NAME))
    with ssd.SSD(tmp_path / SSD_NAME) as checked:
        checked.__check_compliance__()                 # raises on any schema violation
    scenario = load_scenario(path, fmu_dir=fmu_dir).with_overrides(["simulation.stop_time=0.2"])
    back = load_ssp(ssp, fmu_dir=tmp_path / "unused").with_overrides(['simulation.algorithm="gauss-seidel"'])
    assert np.array_equal(Master(back).run().values, Master(scenario).run().values)


@pytest.mark.parametrize("scenario, warned", [("paper-fmi3-mixed", "controller is an FMI 3.0 FMU"), ("paper", None)])
def test_export_ssp_warns_of_ecos_and_fmi3_before_it_writes(fmu_dir, python_fmi3_dir, tmp_path, capsys, monkeypatch,
                                                           scenario, warned):
    import armcosim.interop.ssp as ssp_module

    written = ssp_module.export_ssp
    seen_before_writing = []

    def export(*arguments):
        seen_before_writing.append(capsys.readouterr().err)
        return written(*arguments)

    monkeypatch.setattr(ssp_module, "export_ssp", export)
    assert main(["export-ssp", str(ROOT / "scenarios" / f"{scenario}.toml"), "--fmu-dir", str(fmu_dir), "--no-build",
                 "-o", str(tmp_path / "out.ssp"), "--stop", "0.01"]) == 0
    (before,) = seen_before_writing
    if warned:
        assert before.startswith(f"warning: {warned}: Ecos 0.7.2 cannot run this package"), before
    else:
        assert "warning" not in before
