"""`armcosim reproduce`: the paper's qualitative claims of Section V on the FMU outputs of one reproduction.

One reproduction through the CLI (controllers 1-4, each its own co-simulation of the three FMUs) is
shared by the tests. It stops at 3 s instead of the paper's 10 s: every claim below is settled by
then (Table 1's settling times are under 1.6 s, which leaves the 1.1 s dwell of "settled" before 3 s;
controller 3 is still far outside the band at 3 s; t > 2 s leaves 1 s, half a period of the 3 rad/s
reference, to compare the steady state). tests/test_reproduce_claims.py reads the reports of
reproductions with other inputs against their data; the 10 s reproduction of docs/paper.md is a slow
case of tests/test_docs_numbers.py.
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
from armcosim.study.metrics import OBSERVER_BAND, joint_metrics, rms, torque_chattering
from armcosim.study.paper_studies import OBSERVER_INITIAL_ESTIMATES, compare
from armcosim.master.result import read_csv

from helpers import PAPER, fmu_arguments
from study_checks import check_markdown_against_csv, check_settling

STOP = 3.0
#: Every figure of a reproduction of the four controllers: the paper's Fig. 2 to 7, then Fig. 8 and 9.
PAPER_FIGURES = ("fig2_tracking.png", "fig3_position_error.png", "fig4_control_input.png", "fig5_tracking_c1_c4.png",
                 "fig6_position_error_c1_c4.png", "fig7_disturbance_estimate.png",
                 "fig8_observer_initial_error.png", "fig9_sliding_variable.png")
VARIANTS = (1, 2, 3, 4)


@pytest.fixture(scope="module")
def reproduction(fmu_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduction")
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        code = main(["reproduce", str(PAPER), *fmu_arguments(fmu_dir),
                     "--stop", str(STOP), "--out", str(out)])
    assert code == 0
    results = {v: read_csv(out / f"controller{v}_result.csv") for v in VARIANTS}
    metrics = {v: {m.joint: m for m in joint_metrics(results[v])} for v in VARIANTS}
    return out, printed.getvalue(), results, metrics


def test_cli_writes_every_file(reproduction):
    out, printed, results, _ = reproduction
    figures = [*PAPER_FIGURES, *(name.replace(".png", ".pdf") for name in PAPER_FIGURES)]
    for name in ["table1.csv", "table1.md", "report.md", "studies.csv", *figures,
                 *(f"controller{v}_result.csv" for v in VARIANTS), *(f"controller{v}_run.json" for v in VARIANTS)]:
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    for name in PAPER_FIGURES:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
        assert (out / name.replace(".png", ".pdf")).read_bytes()[:5] == b"%PDF-", name
    for result in results.values():      # every communication point of 3 s at 1 ms, t_0 included
        assert result.complete and len(result.times) == 3001 and result.times[-1] == pytest.approx(STOP)
    report = (out / "report.md").read_text()
    assert (out / "table1.md").read_text().split("\n\n")[0] in report
    for name in PAPER_FIGURES:
        assert f"]({name})" in report
    assert "## Where and why our numbers differ from the paper" in report
    assert "## What the paper leaves open" in report
    assert f"--stop {STOP}" in report                # the command that regenerates it


def test_table_is_measured_from_the_runs_and_printed(reproduction):
    out, printed, _, metrics = reproduction
    with (out / "table1.csv").open() as handle:
        body = list(csv.DictReader(handle))
    header = list(body[0])
    assert header[2] == "settling, band 0.02 rad (s)"        # the band is stated in the header
    assert len(set(header)) == len(header)                   # one name per column
    assert [(int(r["controller"]), int(r["joint"])) for r in body] == [(v, j) for v in VARIANTS for j in (1, 2)]
    for row in body:                       # numbers with every digit: equal to the measured values
        m = metrics[int(row["controller"])][int(row["joint"])]
        assert float(row["RMSE (rad)"]) == m.rmse and float(row["RMSE t>2s (rad)"]) == m.rmse_after_transient
        assert float(row["settling, band 0.02 rad (s)"]) == m.settling_time      # "inf": not settled
        assert float(row["observer within 0.1 (s)"]) == m.observer_settling_time
    paper = {(int(r["controller"]), int(r["joint"])): (r["paper settling (s)"], r["paper RMSE (rad)"]) for r in body}
    assert paper[(1, 1)] == ("1.2", "0.026") and paper[(2, 2)] == ("1.52", "0.04")      # Table 1
    assert paper[(3, 2)] == ("inf", "0.113")        # Table 1 prints ">10": it never settles
    assert paper[(4, 1)] == ("", "")                 # controller 4 is not in Table 1
    table = (out / "table1.md").read_text()
    for row in body:                       # the terminal summary is the table of table1.md
        line = next(line for line in table.splitlines() if line.startswith(f"| {row['controller']} | {row['joint']} |"))
        cells = [cell.strip() for cell in line.strip("|").split("|")]
        assert any(text.split() == cells for text in printed.splitlines()), cells


def test_rmse_of_controller_1_below_2_below_3_on_both_joints(reproduction):
    metrics = reproduction[3]
    for joint in (1, 2):
        assert metrics[1][joint].rmse < metrics[2][joint].rmse < metrics[3][joint].rmse


def test_controller_1_settles_before_controller_2(reproduction):
    metrics = reproduction[3]
    # Joint 1: controller 1's gains adapt up from k_hat(0) while controller 2's stay there; the margin
    # must exceed 10 samples, far beyond the 1-sample resolution and the substep noise.
    assert metrics[1][1].settling_time + 0.01 < metrics[2][1].settling_time
    # Joint 2: both remove the same 1 rad initial error (paper note 10) and settle a few samples
    # apart, which the report judges against the noise (test_a_difference_inside_the_noise_is_a_tie).
    for joint in (1, 2):
        assert max(metrics[1][joint].settling_time, metrics[2][joint].settling_time) < 1.6   # Table 1: <= 1.52 s


def test_sliding_variable_reaches_the_surface_before_the_error_settles(reproduction):
    metrics = reproduction[3]
    # On s = 0 the surface dynamics (eq. 10) drive e to zero, so |s| must be small before |e| enters
    # its band: the reaching time comes first for the controllers with the observer in the law.
    for controller in (1, 2):
        for joint in (1, 2):
            m = metrics[controller][joint]
            assert m.reaching_time < m.settling_time, (controller, joint)
    # Without d_hat the surface alone must absorb the lumped disturbance (~1 rad/s^2), and |s| stays
    # of order 1e-2 (paper-notes: controller 4's s never reaches zero): no reaching within the run.
    for joint in (1, 2):
        assert math.isinf(metrics[4][joint].reaching_time)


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


def _studies(out) -> list[dict[str, str]]:
    with (out / "studies.csv").open() as handle:
        return list(csv.DictReader(handle))


def test_observer_converges_from_every_initial_estimate(reproduction):
    rows = [row for row in _studies(reproduction[0]) if row["study"] == "observer"]
    estimates = {float(row["overrides"].split("=")[1]) for row in rows}
    assert estimates == set(OBSERVER_INITIAL_ESTIMATES) and len(rows) == 2 * len(estimates)
    for row in rows:
        # Initial errors of about -22 to +20 rad/s^2 (d(0) is -0.5 / 2.3). Near the estimate, eq. 18's
        # b1, b2 = 80 terms shrink the error at ~80 s^-1, so 20 rad/s^2 fall to the 0.1 band in well
        # under 0.1 s; the control transient keeps d itself moving for the first ~0.3 s (Table 1 settles
        # by 1.5 s). 0.5 s bounds a fixed-time convergence that does not depend on the initial error.
        assert float(row["observer_settling_time"]) < 0.5, row
        assert float(row["observer_error_rms"]) < OBSERVER_BAND, row


def test_starting_on_the_reference_removes_the_initial_error(reproduction):
    rows = [row for row in _studies(reproduction[0]) if row["study"] == "open"]
    assert len(rows) == 3 * 4 * 2        # controllers 1-3, 4 cells, 2 joints (the default cell is the main run)
    for row in rows:
        if "plant.q0[2]=1.0" in row["overrides"] and row["controller"] in ("1", "2"):
            # e(0) = 0 and de(0) = 0: nothing to remove, so the whole-run RMSE is of the after-transient
            # order (1e-5 rad, Table 1 of the default run), far below the paper's 0.026-0.040 rad.
            assert float(row["rmse"]) < 1e-3, row
    report = (reproduction[0] / "report.md").read_text()
    assert "| controller | joint | paper | k_hat(0) = 5, at rest at q = 0 |" in report


def test_a_difference_inside_the_noise_is_a_tie():
    assert compare(1.399, 1.401, noise=0.002) == "tie"          # two samples of 1 ms apart, one each
    assert compare(1.399, 1.402, noise=0.002) == "holds"
    assert compare(1.402, 1.399, noise=0.002) == "does not hold"
    assert compare(math.inf, math.inf, noise=0.0) == "tie"


@pytest.mark.parametrize("arguments, culprit", [
    (["--set", "controller.variant=2"], "controller.variant"),
    (["--band", "0"], "--band"),
    (["--stop", "1.5"], "stop_time"),
    (["--controllers", "1,5"], "--controllers '1,5': give controllers of 1, 2, 3, 4"),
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
    code = main(["reproduce", str(PAPER), *fmu_arguments(fmu_dir), "--out", str(out),
                 "--set", "controller.l1=1.2", "--set", "controller.l2=1.5"])
    assert code == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert "controller 1" in err and "FoNftsmController.fmu" in err and "l1 = 1.2" in err
    record = json.loads((out / "controller1_run.json").read_text())
    assert record["outcome"]["status"] == "partial" and record["outcome"]["failed_in"] == "initialisation"
    assert not (out / "table1.csv").exists()


def test_every_cell_of_table1_md_is_the_value_of_table1_csv(reproduction):
    # Read by header, not by position: the CSV has the Markdown table's columns, every one.
    assert check_markdown_against_csv(reproduction[0]) == 8 * 12


def test_settled_means_inside_the_band_to_the_end_for_the_dwell(reproduction):
    check_settling(reproduction[0])
    # Controller 4's joint 2 leaves the 0.02 rad band about every 1.05 s (half the reference's period):
    # inside only since 2.22 s, 0.78 s before the end of this 3 s run, it has not settled.
    assert math.isinf(reproduction[3][4][2].settling_time)


def test_the_report_describes_the_start_at_rest_from_the_data(reproduction):
    report = (reproduction[0] / "report.md").read_text()
    # q(0) = 0 while q_d2(0) = cos 0 = 1: joint 2 starts 1 rad off, joint 1 on its reference (sin 0 = 0).
    assert "**The arm starts 1 rad from its reference (joint 2 outside the 0.02 rad band).**" in report
    assert "so e(0) = [0, 1] rad" in report
    assert "joint 2's whole-run RMSE" in report and "measures mostly how fast the initial error is removed" in report


# slow: a second, native reproduction (about 10 s)
@pytest.mark.slow
def test_native_reproduction_writes_the_same_tables_and_report(reproduction, fmu_dir, native_fmu_dir, tmp_path):
    # --native swaps the three FMUs for their C twins, which compute the same bits (docs/native-fmus.md):
    # every number the reproduction writes must be the same to the last digit; only the command line
    # that regenerates the folder says --native, and the run records name other FMU files and GUIDs.
    out, printed, _, _ = reproduction
    native = tmp_path / "native"
    with contextlib.redirect_stdout(io.StringIO()) as native_printed:
        code = main(["reproduce", str(PAPER), "--native", *fmu_arguments(fmu_dir),
                     "--stop", str(STOP), "--out", str(native)])
    assert code == 0
    assert native_printed.getvalue().replace(str(native), str(out)) == printed
    for name in ("table1.csv", "table1.md", "studies.csv", *(f"controller{v}_result.csv" for v in VARIANTS)):
        assert (native / name).read_bytes() == (out / name).read_bytes(), name
    report = (native / "report.md").read_text().replace(" --native", "").replace(str(native), str(out))
    assert report == (out / "report.md").read_text()
    assert "--native" in (native / "report.md").read_text()


def test_reproduction_page_opens_in_a_browser(reproduction):
    # index.html: Table 1, every figure inline, the report and the command, loaded offline in
    # Chromium (tests/browser.py) with no console error and every image drawn.
    from browser import open_page

    out = reproduction[0]
    page = open_page(out / "index.html")
    assert page.console_errors == [] and page.page_errors == [] and page.requests == []
    assert page.image_widths.keys() == set(PAPER_FIGURES) and all(w > 0 for w in page.image_widths.values())
    assert "Table 1" in page.text and "## Where and why our numbers differ from the paper" in page.text
    assert f"--stop {STOP}" in page.text


def test_report_says_its_window_and_what_its_rules_measure(reproduction):
    out, _, results, _ = reproduction
    report = (out / "report.md").read_text()
    # a 3 s reproduction says at the top that its numbers are not the paper's 10 s window
    top = report.split("Regenerate everything")[0]
    assert f"This reproduction stops at t = {STOP:g} s, before the paper's 10 s" in top
    assert "The rule measures numerical reproducibility" in report
    # the observer's spread over the initial errors is stated per joint, from studies.csv's times
    rows = [row for row in _studies(out) if row["study"] == "observer"]
    said = report.split("The spread of these times over the initial errors, per joint")[1].split(" (both")[0]
    for joint in (1, 2):
        times = [float(row["observer_settling_time"]) for row in rows if row["joint"] == str(joint)]
        assert len(times) == len(OBSERVER_INITIAL_ESTIMATES)
        assert f"joint {joint}: {max(times) - min(times):.3g} s" in said, said
