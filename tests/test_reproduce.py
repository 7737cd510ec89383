"""`armcosim reproduce`: the paper's qualitative claims of Section V on the FMU outputs of one reproduction.

One reproduction through the CLI (controllers 1-4, each its own co-simulation of the three FMUs) is
shared by the tests. It stops at 5 s instead of the paper's 10 s: every claim below is settled by
then (Table 1's settling times are under 1.6 s; controller 3 is still far outside the band at 5 s;
t > 2 s leaves 3 s, 1.4 periods of the 3 rad/s reference, to compare the steady state).
The tests measure from the controllerN_result.csv files, which hold the FMU outputs recorded
through FMI by the master, not from the plain-Python math.
"""
from __future__ import annotations

import contextlib
import csv
import io
import json
import math

import numpy as np
import pytest

from armcosim.cli.main import EXIT_BAD_INPUT, main
from armcosim.study.metrics import joint_metrics, rms, torque_chattering
from armcosim.study.paper_figures import PAPER_FIGURES
from armcosim.master.result import read_csv

from helpers import PAPER

STOP = 5.0
VARIANTS = (1, 2, 3, 4)


@pytest.fixture(scope="module")
def reproduction(fmu_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduction")
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        code = main(["reproduce", str(PAPER), "--fmu-dir", str(fmu_dir), "--no-build", "--no-progress",
                     "--stop", str(STOP), "--out", str(out)])
    assert code == 0
    results = {v: read_csv(out / f"controller{v}_result.csv") for v in VARIANTS}
    metrics = {v: {m.joint: m for m in joint_metrics(results[v])} for v in VARIANTS}
    return out, printed.getvalue(), results, metrics


def test_cli_writes_every_file(reproduction):
    out, printed, results, _ = reproduction
    for name in ["table1.csv", "table1.md", "report.md", *PAPER_FIGURES,
                 *(f"controller{v}_result.csv" for v in VARIANTS), *(f"controller{v}_run.json" for v in VARIANTS)]:
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    for name in PAPER_FIGURES:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    for result in results.values():      # every communication point of 5 s at 1 ms, t_0 included
        assert result.complete and len(result.times) == 5001 and result.times[-1] == pytest.approx(STOP)
    report = (out / "report.md").read_text()
    assert (out / "table1.md").read_text().split("\n\n")[0] in report
    for name in PAPER_FIGURES:
        assert f"]({name})" in report
    assert "## Where and why our numbers differ from the paper" in report
    assert f"--stop {STOP}" in report                # the command that regenerates it


def test_table_is_measured_from_the_runs_and_printed(reproduction):
    out, printed, _, metrics = reproduction
    with (out / "table1.csv").open() as handle:
        rows = list(csv.reader(handle))
    header, body = rows[0], rows[1:]
    assert header[2] == "settling, band 0.02 rad (s)"        # the band is stated in the header
    assert [(int(r[0]), int(r[1])) for r in body] == [(v, j) for v in VARIANTS for j in (1, 2)]
    for row in body:
        m = metrics[int(row[0])][int(row[1])]
        assert float(row[4]) == pytest.approx(m.rmse, abs=5e-5)   # printed with 4 decimals
        assert row[2] == (f">{STOP:g}" if math.isinf(m.settling_time) else f"{m.settling_time:.3f}")
    paper = {(int(r[0]), int(r[1])): (r[3], r[5]) for r in body}
    assert paper[(1, 1)] == ("1.20", "0.026") and paper[(2, 2)] == ("1.52", "0.040")   # Table 1 as printed
    assert paper[(3, 2)] == (">10", "0.113") and paper[(4, 1)] == ("-", "-")             # C4 is not in Table 1
    for row in body:                       # the terminal summary is the same table
        assert any(line.split() == row for line in printed.splitlines()), row


def test_rmse_of_controller_1_below_2_below_3_on_both_joints(reproduction):
    metrics = reproduction[3]
    for joint in (1, 2):
        assert metrics[1][joint].rmse < metrics[2][joint].rmse < metrics[3][joint].rmse


def test_controller_1_settles_before_controller_2(reproduction):
    metrics = reproduction[3]
    # Joint 2's margin is small (both remove the same 1 rad initial error, paper note 10), but the
    # run is deterministic, so a strict comparison is a fair test of the claim on these outputs.
    for joint in (1, 2):
        assert metrics[1][joint].settling_time < metrics[2][joint].settling_time < 1.6   # Table 1: <= 1.52 s


def test_controller_3_does_not_settle_within_the_run(reproduction):
    metrics = reproduction[3]
    for joint in (1, 2):
        assert math.isinf(metrics[3][joint].settling_time)


def test_controller_1_beats_controller_4_after_the_transient(reproduction):
    metrics = reproduction[3]
    # Judged by the RMSE for t > 2 s: over the whole run joint 2's figure is dominated by removing the
    # same 1 rad initial error, where controller 4 is marginally quicker. With d_hat in the law the
    # lumped disturbance is cancelled up to the observer's error (a few % of d, see the next test),
    # without it the surface alone must reject d, so the residual error must shrink at least tenfold.
    for joint in (1, 2):
        assert 10 * metrics[1][joint].rmse_after_transient < metrics[4][joint].rmse_after_transient


def test_observer_estimate_tracks_the_lumped_disturbance(reproduction):
    results = reproduction[2]
    result = results[1]
    late = result.times > 1.0
    for joint in (1, 2):
        d = result.column(f"plant.d[{joint}]")[late]
        error = result.column(f"controller.d_hat[{joint}]")[late] - d
        # After its fixed-time transient (b1 = b2 = 80 s^-1: over within a fraction of a second) the
        # estimate must follow d as closely as Fig. 7 shows, where the two curves are not told apart:
        # RMS error below 5 % of d's own RMS variation, and no excursion beyond 5 % of d's range.
        assert rms(error) < 0.05 * rms(d - np.mean(d))
        assert np.max(np.abs(error)) < 0.05 * np.ptp(d)


@pytest.mark.parametrize("arguments, culprit", [
    (["--set", "controller.variant=2"], "controller.variant"),
    (["--band", "0"], "--band"),
    (["--stop", "1.5"], "stop_time"),
])
def test_bad_input_is_refused_before_running(fmu_dir, tmp_path, capsys, arguments, culprit):
    code = main(["reproduce", str(PAPER), "--fmu-dir", str(fmu_dir), "--no-build", "--out", str(tmp_path / "out"),
                 *arguments])
    assert code == EXIT_BAD_INPUT
    assert culprit in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_torque_chattering_measures_step_to_step_jumps():
    h = 0.001
    time = np.arange(0, 3 + h / 2, h)
    # A torque flipping by +-delta every sample changes by 2 delta per step.
    assert torque_chattering(time, 0.25 * (-1.0) ** np.arange(len(time)), after=2.0) == pytest.approx(0.5)
    # A smooth ramp of slope 40 N.m/s changes by 40 h per step, and only steps after t = 2 s count.
    ramp = np.where(time > 1.0, 40.0 * time, 0.0)
    assert torque_chattering(time, ramp, after=2.0) == pytest.approx(40 * h)


def test_fmu_refusing_its_parameters_stops_before_any_step(fmu_dir, tmp_path, capsys):
    # l1 > l2 is required by eq. 10; the controller FMU refuses at initialisation, which is bad input.
    out = tmp_path / "out"
    code = main(["reproduce", str(PAPER), "--fmu-dir", str(fmu_dir), "--no-build", "--no-progress", "--out", str(out),
                 "--set", "controller.l1=1.2", "--set", "controller.l2=1.5"])
    assert code == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert "controller 1" in err and "FoNftsmController.fmu" in err and "l1 = 1.2" in err
    record = json.loads((out / "controller1_run.json").read_text())
    assert record["outcome"]["status"] == "partial" and record["outcome"]["failed_in"] == "initialisation"
    assert not (out / "table1.csv").exists()
