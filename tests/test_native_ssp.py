"""The native scenarios as SSP packages, run by libcosim: the native trio, and the native controller
on the Python plant. Same method as tests/test_ssp_libcosim.py (h = 2^-9 s, so every time is exact
in both masters, and our master's Jacobi scheme, which is libcosim's)."""
from __future__ import annotations

import subprocess
import zipfile

import numpy as np
import pytest

from armcosim.cli.main import main
from armcosim.master.cosimulation import Master
from armcosim.application.scenario_files import load_scenario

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


def test_ecos_command_line_runs_the_native_ssp_with_an_empty_environment(native_fmu_dir, tmp_path):
    # The Ecos CLI is a native host: the native FMUs need no Python in it (the pythonfmu ones need
    # LD_PRELOAD, PYTHONHOME and PYTHONPATH, docs/other-tools.md). Only Ecos' own TBB is on the path.
    import importlib.util
    import sys
    from pathlib import Path

    spec = importlib.util.find_spec("ecospy")      # not imported: it needs TBB on LD_LIBRARY_PATH to load
    if spec is None:
        pytest.skip("ecospy (pip install ecospy tbb) provides the ecos command line")
    ecos = Path(spec.origin).parent / "binaries" / "ecos"
    tbb = Path(sys.prefix) / "lib"
    if not ecos.is_file() or not list(tbb.glob("libtbb.so*")):
        pytest.skip("the ecos binary or TBB (pip install tbb) is missing")
    fmu_dir, ssp = native_fmu_dir.parent, tmp_path / "native.ssp"
    assert main(["export-ssp", str(SCENARIOS["native"]), "--fmu-dir", str(fmu_dir), "--no-build", "-o", str(ssp),
                 "--stop", "1", "--step", repr(EXACT_STEP)]) == 0
    ecos.chmod(ecos.stat().st_mode | 0o111)
    done = subprocess.run(["env", "-i", f"LD_LIBRARY_PATH={tbb}", str(ecos), "simulate", "--path", str(ssp),
                           "--stopTime", "1", "--stepSize", repr(EXACT_STEP), "-l", "warn"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr
    (table,) = tmp_path.glob("*.csv")
    header, *rows = [line.split(",") for line in table.read_text().splitlines()]
    columns = {name.strip().removesuffix("[REAL]").replace("::", "."): i for i, name in enumerate(header)}
    theirs = np.array([[float(row[columns[n]]) for n in ("time", "plant.q[1]", "controller.tau[1]")] for row in rows])
    scenario = load_scenario(SCENARIOS["native"], fmu_dir=fmu_dir).with_overrides(
        ["simulation.stop_time=1.0", f"simulation.step_size={EXACT_STEP!r}", 'simulation.algorithm="jacobi"'])
    ours = Master(scenario).run()
    k = np.rint(theirs[:, 0] / EXACT_STEP).astype(int)          # Ecos writes rows at its own times
    assert len(k) > 500 and np.ptp(theirs[:, 1]) > 0.3
    # Ecos' CSV prints 6 decimals: agreement to that precision (half a unit in the last place, plus
    # the rounding of the value itself) is all the file can show.
    for column, name in ((1, "plant.q[1]"), (2, "controller.tau[1]")):
        assert np.max(np.abs(theirs[:, column] - ours.column(name)[k])) <= 5.1e-7, name


@pytest.mark.parametrize("which", SCENARIOS)
def test_native_scenarios_are_paper_toml_but_for_the_fmus(which, tmp_path):
    # paper-native.toml and paper-mixed.toml build on paper.toml (base = "paper") and change only
    # the FMUs: the loaded scenarios are the paper's in every other field, so they follow its changes.
    native, paper = load_scenario(SCENARIOS[which], fmu_dir=tmp_path), load_scenario(ROOT / "scenarios" / "paper.toml",
                                                                                      fmu_dir=tmp_path)
    changed = {name for name in paper.instances if native.instances[name].fmu != paper.instances[name].fmu}
    assert changed == ({"plant", "controller", "trajectory"} if which == "native" else {"controller"})
    for name in changed:
        assert native.instances[name].fmu == tmp_path / "native" / paper.instances[name].fmu.name
        native.instances[name].fmu = paper.instances[name].fmu
    native.name, native.source = paper.name, paper.source
    assert native == paper
