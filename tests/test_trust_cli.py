"""Smaller points of trust, each through the command line or the Python API as a user meets it."""
from __future__ import annotations

import numpy as np
import pytest

import armcosim
from armcosim.cli.main import main
from armcosim.interop.result_plot import select_signals, signal_units
from armcosim.locations import shipped_scenarios

from helpers import PAPER, fmu_arguments


def test_scenarios_lists_each_description_whole(capsys):
    assert main(["scenarios"]) == 0
    printed = " ".join(capsys.readouterr().out.split())
    # The three paper scenarios share their first sentences; what tells them apart comes later.
    assert "The same scenario on the native (C) FMUs" in printed
    assert "The native (C) controller on the Python plant and trajectory" in printed
    assert "..." not in printed


def test_a_recorded_subset_gets_the_measures_its_signals_allow(fmu_dir, tmp_path, capsys):
    assert main(["run", "--record", "plant.q*", "trajectory.q_ref*", "paper", "--stop", "0.3", *fmu_arguments(fmu_dir),
                 "--out", str(tmp_path / "out")]) == 0
    printed = capsys.readouterr().out
    assert "joint  RMSE (rad)" in printed and "n/a: peak |tau|: no torque signal" in printed
    assert "no figures: they draw controller.tau[1]" in printed and "(--record)" in printed
    assert not list((tmp_path / "out").glob("*.png"))
    header = (tmp_path / "out" / "result.csv").read_text().splitlines()[0]
    assert header.split(",") == ["time", "plant.q[1]", "plant.q[2]", "trajectory.q_ref[1]", "trajectory.q_ref[2]"]


def test_errors_name_a_shipped_scenario_not_its_installed_path(fmu_dir, capsys):
    code = main(["run", "paper", "--set", "simulation.record=['nope']", "--fmu-dir", str(fmu_dir), "--no-build"])
    err = capsys.readouterr().err
    assert code == 2 and str(shipped_scenarios()["paper"]) not in err
    assert str(PAPER) not in err


def test_compare_says_when_the_runs_cover_different_times(fmu_dir, tmp_path, capsys):
    for stop in ("0.2", "0.1"):
        assert main(["run", "--stop", stop, *fmu_arguments(fmu_dir), "--figures",
                     "none", "--out", str(tmp_path / stop)]) == 0
    capsys.readouterr()
    code = main(["compare", str(tmp_path / "0.2"), str(tmp_path / "0.1")])
    captured = capsys.readouterr()
    assert code == 1          # the same up to 0.1 s, but one run goes on: not the same result
    assert "every common signal agrees within 0 over t = 0..0.1 s" in captured.out
    assert "A t = 0..0.2 s, B t = 0..0.1 s; compared over t = 0..0.1 s only" in captured.err


def test_plot_keeps_the_order_given_and_labels_units(fmu_dir, tmp_path):
    names = ["time", "plant.q[1]", "plant.q[2]", "controller.tau[1]", "controller.tau[2]"][1:]
    assert select_signals(names, ["controller.tau*", "plant.q[2]"]) == ["controller.tau[1]", "controller.tau[2]",
                                                                         "plant.q[2]"]
    assert main(["run", "--stop", "0.05", *fmu_arguments(fmu_dir), "--figures",
                 "none", "--out", str(tmp_path / "run")]) == 0
    units = signal_units(tmp_path / "run" / "result.csv")        # from the FMUs' model descriptions
    assert units["plant.q[1]"] == "rad" and units["controller.tau[2]"] == "N.m"


def test_a_failed_api_run_holds_its_rows_as_a_run_result(fmu_dir):
    # At h = 15 ms the sampled observer diverges (docs/fmus.md): the run fails after some steps.
    with pytest.raises(armcosim.CoSimulationError) as failed:
        armcosim.run("paper", step=0.015, stop=3, fmu_dir=fmu_dir, build=False)
    rows = failed.value.result
    assert isinstance(rows, armcosim.RunResult) and len(rows) > 1
    assert np.all(np.isfinite(rows["plant.q[1]"])) and rows.time[-1] < 3


def test_the_api_and_the_command_line_share_options_from_below_both():
    import ast

    from helpers import ROOT

    def imports(path):
        tree = ast.parse((ROOT / path).read_text())
        return {node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)} | \
            {alias.name for node in ast.walk(tree) if isinstance(node, ast.Import) for alias in node.names}

    for below in ("orchestrator/api.py", "orchestrator/application/run_options.py"):
        assert not any(name.startswith("armcosim.cli") for name in imports(below)), below
    assert "armcosim.application.run_options" in imports("orchestrator/api.py")
    assert "armcosim.application.run_options" in imports("orchestrator/cli/options.py")
