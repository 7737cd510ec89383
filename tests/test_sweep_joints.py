"""A sweep measures every joint its base scenario tracks: a robot's n joints in runs.csv, the summary
and the Monte Carlo exceedance, each run's metrics bit for bit those of the same run outside the
sweep; the paper's sweeps keep their two joints."""
from __future__ import annotations

import csv

import pytest

import armcosim
from armcosim.cli.main import main
from armcosim.master.scenario import load_scenario
from armcosim.study.metrics import PAPER_JOINTS
from armcosim.sweeps.joints import joint_numbers, sweep_joints
from armcosim.sweeps.ledger import metric_names
from armcosim.sweeps.montecarlo import exceedance, montecarlo_table
from armcosim.sweeps.outcome import RunOutcome
from armcosim.sweeps.spec import SweepRun, load_sweep
from armcosim.sweeps.summary import summary_table

from helpers import PAPER
from robot_urdfs import MIXED_ARM


def _outcome(index: int, errors: list[float]) -> RunOutcome:
    metrics = {f"rmse_after_transient[{joint}]": error for joint, error in enumerate(errors, start=1)}
    return RunOutcome(SweepRun(index, index, {"controller.variant": 1}), metrics=metrics)


def test_the_paper_scenario_is_measured_on_the_paper_joints_as_before():
    # The sweep's joints come from [tracking]; the paper's name the signals joint_metrics always used,
    # so its runs.csv keeps its columns and numbers.
    paper = load_scenario(PAPER)
    assert sweep_joints(paper) == PAPER_JOINTS
    assert joint_numbers(paper) == (1, 2)
    assert metric_names(joint_numbers(paper)) == metric_names()


def test_the_error_bound_is_exceeded_when_any_joint_exceeds_it(tmp_path):
    # Three joints, bound 0.01: run 0 within on all, run 1 over on joint 3 only, run 2 over on joint 1.
    outcomes = [_outcome(0, [0.001, 0.002, 0.009]), _outcome(1, [0.001, 0.002, 0.02]),
                _outcome(2, [0.05, 0.002, 0.001])]
    assert exceedance(outcomes, 0.01, (1, 2, 3)).exceeding == 2
    assert exceedance(outcomes, 0.01, (1, 2)).exceeding == 1        # joint 3 not looked at
    spec_path = tmp_path / "sweep.toml"
    spec_path.write_text(f"[sweep]\nscenario = {str(PAPER)!r}\nerror_bound = 0.01\n"
                         "[grid]\n\"controller.variant\" = [1]\n")
    spec = load_sweep(spec_path)
    table = montecarlo_table(spec, outcomes, (1, 2, 3))
    assert "e3 p95" in table and "any of e1 ... e3 > 0.01" in table
    assert "0.6667" in table                                         # P = 2 of 3
    assert "worst e3" in summary_table(spec, outcomes, (1, 2, 3))
    paper_footer = montecarlo_table(spec, outcomes).splitlines()[-2]
    assert paper_footer.startswith("e1, e2: RMSE") and "with e1 or e2 > 0.01 rad" in paper_footer


@pytest.mark.slow
def test_a_robot_sweep_has_every_joints_metrics_bit_for_bit_as_its_runs(tmp_path):
    # The 3-joint test arm, two controllers, 0.3 s: runs.csv has metric[1..3] and each run's values
    # equal the metrics of the same scenario run by the Python API outside the sweep (same FMUs).
    (tmp_path / "mixed.urdf").write_text(MIXED_ARM)
    (tmp_path / "arm.toml").write_text('base = "robot"\n[robot]\ndescription = "mixed.urdf"\n'
                                       '[simulation]\nstop_time = 0.3\n')
    (tmp_path / "sweep.toml").write_text('[sweep]\nscenario = "arm.toml"\nerror_bound = 0.01\n'
                                         '[grid]\n"controller.variant" = [1, 3]\n')
    out, fmus = tmp_path / "out", tmp_path / "fmus"
    assert main(["sweep", str(tmp_path / "sweep.toml"), "--fmu-dir", str(fmus), "--out", str(out),
                 "--workers", "1", "--no-progress"]) == 0
    with (out / "runs.csv").open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert [row["outcome"] for row in rows] == ["ok", "ok"]
    assert "rmse_after_transient[3]" in rows[0] and "rmse_after_transient[4]" not in rows[0]
    for row in rows:
        direct = armcosim.run(tmp_path / "arm.toml", set={"controller.variant": int(row["controller.variant"])},
                              fmu_dir=fmus, build=False).metrics(band=0.02)
        assert len(direct) == 3
        for metrics in direct:
            assert row[f"rmse[{metrics.joint}]"] == repr(metrics.rmse)
            assert row[f"peak_torque[{metrics.joint}]"] == repr(metrics.peak_torque)

