"""The native scenarios as SSP packages, run by libcosim: the native trio, and the native controller
on the Python plant. Same method as tests/test_ssp_libcosim.py (h = 2^-9 s, so every time is exact
in both masters, and our master's Jacobi scheme, which is libcosim's)."""
from __future__ import annotations

import zipfile

import numpy as np
import pytest

from armcosim.cli.main import main
from armcosim.master.cosimulation import Master
from armcosim.master.scenario import load_scenario

from helpers import ROOT
from test_ssp_libcosim import EXACT_STEP, OVERRIDES, run_in_libcosim

SCENARIOS = {"native": ROOT / "scenarios" / "paper-native.toml", "mixed": ROOT / "scenarios" / "paper-mixed.toml"}


@pytest.mark.parametrize("which", SCENARIOS)
def test_native_scenario_exports_and_runs_in_libcosim(native_fmu_dir, tmp_path, which):
    pytest.importorskip("libcosimpy", reason="libcosimpy (test extra) is the third-party FMI master")
    fmu_dir = native_fmu_dir.parent
    path, ssp = SCENARIOS[which], tmp_path / f"{which}.ssp"
    args = ["export-ssp", str(path), "--fmu-dir", str(fmu_dir), "--no-build", "-o", str(ssp), "--stop", "1",
            "--step", repr(EXACT_STEP)]
    for override in OVERRIDES:
        args += ["--set", override]
    assert main(args) == 0
    scenario = load_scenario(path, fmu_dir=fmu_dir).with_overrides(
        OVERRIDES + ["simulation.stop_time=1.0", f"simulation.step_size={EXACT_STEP!r}", 'simulation.algorithm="jacobi"'])
    with zipfile.ZipFile(ssp) as archive:               # the native FMUs themselves went into the package
        for spec in scenario.instances.values():
            assert archive.read(f"resources/{spec.fmu.name}") == spec.fmu.read_bytes()
    native = {name for name, spec in scenario.instances.items() if spec.fmu.parent == native_fmu_dir}
    assert native == ({"controller", "plant", "trajectory"} if which == "native" else {"controller"})
    ours = Master(scenario).run()
    names = [n for n in ours.names if n.startswith(("plant.", "controller."))]
    theirs = run_in_libcosim(ssp, names, scenario.stop_time)
    worst = {name: float(np.max(np.abs(theirs[name] - ours.column(name)))) for name in names}
    assert theirs["plant.q[2]"][0] == 0.3 and theirs["controller.k1_hat[1]"][0] == 7.5
    assert np.max(np.abs(theirs["controller.tau[1]"])) > 50 and np.ptp(theirs["plant.q[1]"]) > 0.3
    # As in test_ssp_libcosim: the same FMUs at the same exact times; 1e-9 is far below every signal.
    assert max(worst.values()) <= 1e-9, worst
