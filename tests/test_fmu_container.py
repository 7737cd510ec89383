"""Our FMUs in another tool that plans with their model descriptions: fmu-manipulation-toolbox
builds one FMU container of the three from the exported SSP (FMI 2.0 co-simulation, its own C
runtime shipped in the package), which fmpy then runs."""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from fmpy import simulate_fmu

from armcosim.cli.main import main
from armcosim.master.cosimulation import Master

from helpers import PAPER

pytest.importorskip("fmu_manipulation_toolbox", reason="fmu-manipulation-toolbox (test extra) builds the container")


def test_container_of_the_three_matches_our_jacobi_master(fmu_dir, paper_scenario, tmp_path):
    common = ["--fmu-dir", str(fmu_dir), "--stop", "0.2", "--algorithm", "jacobi"]
    assert main(["export-ssp", str(PAPER), *common, "-o", str(tmp_path / "paper.ssp")]) == 0
    for fmu in fmu_dir.glob("*.fmu"):
        (tmp_path / fmu.name).symlink_to(fmu)
    built = subprocess.run([sys.executable, "-c", "from fmu_manipulation_toolbox.cli.fmucontainer import "
                            "fmucontainer; fmucontainer()", "-container", "paper.ssp"],
                           cwd=tmp_path, capture_output=True, text=True, timeout=120)
    log = built.stdout + built.stderr
    assert built.returncode == 0 and (tmp_path / "paper.fmu").is_file(), log
    # The step, start and stop time come from the FMUs' DefaultExperiment (without one the tool
    # falls back to 0.1 s and no start or stop time).
    assert "step_size=0.001" in log and "start_time=0.0" in log and "stop_time=10.0" in log
    # fmu-manipulation-toolbox 2.0 warns of a "Loop of links" for any closed loop of FMUs, reading
    # no ModelStructure (docs/other-tools.md); the loop here has no direct feedthrough.
    container = simulate_fmu(str(tmp_path / "paper.fmu"), stop_time=0.2, step_size=0.001, output_interval=0.001,
                             validate=False)
    ours = Master(paper_scenario.with_overrides(['simulation.algorithm="jacobi"', "simulation.stop_time=0.2"])).run()
    for joint in (1, 2):
        for name in (f"q[{joint}]", f"dq[{joint}]"):
            # Same FMUs, same exchange (Jacobi from the outputs of t_k), same step: bit-identical.
            assert np.array_equal(container[f"twolinkarm.{name}"], ours.column(f"plant.{name}")), name
