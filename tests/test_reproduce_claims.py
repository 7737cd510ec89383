"""report.md of reproductions with other inputs than the paper's, read against their own data.

Two short reproductions through the CLI: the four controllers with the arm started on the reference
(q(0) = q_d(0) = [sin 0, cos 0], dq(0) = dq_d(0) = [3, 0]), and controller 3 alone. Every claim the
report states is recomputed here from table1.csv, studies.csv and the controllers' result CSVs, with
an implementation of the report's rules (settled: study_checks; tie: the noise rule below) written
apart from armcosim.study. 2.5 s is the shortest stop reproduce takes (t > 2 s must hold samples)
and still leaves the 1.1 s dwell after Table 1's settling times of about 1.4 s.
"""
from __future__ import annotations

import contextlib
import io
import math
import re

import numpy as np
import pytest

from armcosim.cli.main import main

from helpers import PAPER, fmu_arguments
from study_checks import check_markdown_against_csv, check_settling, columns, csv_rows

#: Slow (two reproductions of their own, five runs each with their studies): the report's rules, its
#: tables and settling checks run in the default set on the paper's reproduction (test_reproduce.py).
pytestmark = pytest.mark.slow

STOP = 2.5
H = 0.001                       # the paper scenario's step: a time is resolved to one sample
ON_REFERENCE = ["--set", "plant.q0[2]=1", "--set", "plant.dq0[1]=3"]


def _reproduce(tmp_path_factory, fmu_dir, name: str, *arguments: str):
    out = tmp_path_factory.mktemp(name)
    with contextlib.redirect_stdout(io.StringIO()):
        code = main(["reproduce", str(PAPER), *fmu_arguments(fmu_dir),
                     "--stop", str(STOP), "--out", str(out), *arguments])
    assert code == 0
    return out


@pytest.fixture(scope="module")
def on_reference(fmu_dir, tmp_path_factory):
    return _reproduce(tmp_path_factory, fmu_dir, "on_reference", *ON_REFERENCE)


@pytest.fixture(scope="module")
def controller_3_alone(fmu_dir, tmp_path_factory):
    return _reproduce(tmp_path_factory, fmu_dir, "controller_3", "--controllers", "3")


def _table(out) -> dict[tuple[int, int], dict[str, str]]:
    return {(int(row["controller"]), int(row["joint"])): row for row in csv_rows(out / "table1.csv")}


MEASURES = {"rmse": "RMSE (rad)", "settling_time": "settling, band 0.02 rad (s)",
            "rmse_after_transient": "RMSE t>2s (rad)"}


def _noise(out, controller: int, joint: int, measure: str) -> float:
    """The report's noise rule, recomputed: |main - the run with 4x substeps|, plus one sample for a time."""
    main_value = float(_table(out)[(controller, joint)][MEASURES[measure]])
    refined = next(float(row[measure]) for row in csv_rows(out / "studies.csv")
                   if row["study"] == "noise" and int(row["controller"]) == controller and int(row["joint"]) == joint)
    change = 0.0 if main_value == refined else abs(main_value - refined)
    return change + (H if measure == "settling_time" else 0.0)


def _verdict(out, measure: str, joint: int, values: dict[int, float]) -> str:
    """values[c1] < values[c2] < ...: 'holds', 'tie' (a step within the pair's summed noise) or 'does not hold'."""
    steps = []
    for a, b in zip(values, list(values)[1:]):
        x, y = values[a], values[b]
        noise = _noise(out, a, joint, measure) + _noise(out, b, joint, measure)
        steps.append("tie" if math.isinf(x) and math.isinf(y) or abs(y - x) <= noise * (1 + 1e-9)
                     else "holds" if x < y else "does not hold")
    return "does not hold" if "does not hold" in steps else "tie" if "tie" in steps else "holds"


def _claim(report: str, start: str) -> tuple[str, str]:
    """(verdict, the rest) of the claim line that begins with `start`."""
    line = next(line for line in report.splitlines() if line.startswith(start))
    verdict = re.match(r"(\*\*does not hold\*\*|holds|tie)", line[len(start):].lstrip()).group(1)
    return verdict.strip("*"), line


def _same_to_3_digits(text: str, value: float) -> bool:
    return float(text) == pytest.approx(value, rel=5e-3, abs=1e-15)


def test_tables_and_settling_agree_with_the_data(on_reference, controller_3_alone):
    for out in (on_reference, controller_3_alone):
        check_markdown_against_csv(out)
        check_settling(out)
    assert set(_table(controller_3_alone)) == {(3, 1), (3, 2)}


def test_the_start_on_the_reference_is_described_from_the_data(on_reference):
    report = (on_reference / "report.md").read_text()
    data = columns(on_reference / "controller1_result.csv")
    e0 = [data[f"trajectory.q_ref[{j}]"][0] - data[f"plant.q[{j}]"][0] for j in (1, 2)]
    assert max(map(abs, e0)) < 1e-12                                 # q0 = [sin 0, cos 0]: on the reference
    assert "**The arm starts within the 0.02 rad band of its reference.**" in report
    assert "rad from its reference" not in report and "starts 1 rad" not in report
    assert "cannot approach" not in report and "lands near" not in report
    printed = re.search(r"so e\(0\) = \[([^\]]*)\] rad", report).group(1).split(", ")
    assert [float(x) for x in printed] == pytest.approx(e0, abs=1e-12)
    # Whole-run RMSE and its ratio to Table 1, per joint, and "measures mostly the removal of the initial
    # error" only where most of the sum of e^2 lies before t = 2 s.
    table = _table(on_reference)
    for joint in (1, 2):
        match = re.search(rf"joint {joint}'s whole-run RMSE is (\S+) rad \((\S+) times the paper's (\S+) rad\)"
                          rf"([^;]*); (\S+) % of its sum of e\^2 accumulates before t = 2 s(, so that RMSE measures "
                          rf"mostly)?(, so that RMSE is mostly that of the first 2 s)?", report)
        rmse = float(table[(1, joint)]["RMSE (rad)"])
        assert _same_to_3_digits(match.group(1), rmse)
        assert _same_to_3_digits(match.group(2), rmse / float(match.group(3)))
        error = data[f"trajectory.q_ref[{joint}]"] - data[f"plant.q[{joint}]"]
        before = np.sum(error[data["time"] <= 2.0] ** 2) / np.sum(error ** 2)
        assert _same_to_3_digits(match.group(5), 100 * before)
        # Started on the reference, there is no initial error to remove, whatever the share.
        assert match.group(6) is None and (", so that RMSE is mostly that of the first 2 s" in match.group(0)) == \
            (before > 0.5), (joint, before)
    assert "0.0000 " not in report and "0.0000)" not in report          # significant digits, not 4 decimals


def test_every_comparison_follows_the_one_tie_rule(on_reference):
    report = (on_reference / "report.md").read_text()
    table = _table(on_reference)

    def value(controller, joint, measure):
        return float(table[(controller, joint)][MEASURES[measure]])

    for joint in (1, 2):
        verdict, _ = _claim(report, f"- Joint {joint}, RMSE controller 1 < controller 2 < controller 3 (Table 1):")
        assert verdict == _verdict(on_reference, "rmse", joint, {c: value(c, joint, "rmse") for c in (1, 2, 3)})
        verdict, _ = _claim(report, f"- Joint {joint}, controller 1 settles before controller 2:")
        assert verdict == _verdict(on_reference, "settling_time", joint,
                                   {c: value(c, joint, "settling_time") for c in (1, 2)})
        verdict, _ = _claim(report, f"- Joint {joint}, controller 3 does not settle within the run (Table 1: >10 s):")
        assert verdict == ("holds" if math.isinf(value(3, joint, "settling_time")) else "does not hold")
        verdict, line = _claim(report, f"- Joint {joint}, controller 1 beats controller 4 (Fig. 5-6), judged by the "
                                       "RMSE for t > 2 s:")
        assert verdict == _verdict(on_reference, "rmse_after_transient", joint,
                                   {c: value(c, joint, "rmse_after_transient") for c in (1, 4)})
        whole = _verdict(on_reference, "rmse", joint, {c: value(c, joint, "rmse") for c in (1, 4)})
        assert {"holds": "RMSE is lower", "tie": "the same within the noise", "does not hold": "is not lower"}[whole] \
            in line
    # The study runs' columns ("What the paper leaves open") are judged by the same rule.
    open_runs = [row for row in csv_rows(on_reference / "studies.csv") if row["study"] == "open"]
    settings = {}                  # one column per k_hat(0) and start (the controllers' runs share its overrides)
    for row in open_runs:
        settings.setdefault((row["overrides"], int(row["joint"])), {})[int(row["controller"])] = float(row["rmse"])
    for joint in (1, 2):
        line = next(line for line in report.splitlines() if line.startswith(f"- Joint {joint}: the RMSE spans"))
        counted = {verb: int(n) for verb, n in re.findall(r"(holds|is a tie|does not hold) in (\d+)", line)}
        verdicts = [_verdict(on_reference, "rmse", joint, dict(sorted(cells.items())))
                    for (_, j), cells in settings.items() if j == joint]
        assert len(verdicts) == 4
        expected = {"holds": verdicts.count("holds"), "is a tie": verdicts.count("tie"),
                    "does not hold": verdicts.count("does not hold")}
        assert {verb: n for verb, n in expected.items() if n or verb == "holds"} == counted, (line, verdicts)


def test_the_settling_order_is_stated_for_each_run_of_the_papers_unknowns(on_reference):
    # "controller 1 settles before 2" may hold at one initial adaptive gain and reverse at another: the
    # claim says so for each run of the open study, by the same tie rule
    report = (on_reference / "report.md").read_text()
    open_runs = [row for row in csv_rows(on_reference / "studies.csv") if row["study"] == "open"]
    worded = {"holds": "holds", "tie": "is a tie", "does not hold": "**reverses**"}
    for joint in (1, 2):
        _, line = _claim(report, f"- Joint {joint}, controller 1 settles before controller 2:")
        cells: dict[str, dict[int, float]] = {}
        for row in (row for row in open_runs if int(row["joint"]) == joint):
            cells.setdefault(row["overrides"], {})[int(row["controller"])] = float(row["settling_time"])
        verdicts = [_verdict(on_reference, "settling_time", joint, {c: cell[c] for c in (1, 2)})
                    for cell in cells.values()]
        assert len(verdicts) == 4
        if len(set(verdicts)) == 1:
            assert f"the same ({verdicts[0]}) in every run of the paper's unknowns below" in line, line
        else:
            stated = re.findall(r"(holds|is a tie|\*\*reverses\*\*) with k_hat\(0\) = ", line)
            assert sorted(stated) == sorted(worded[v] for v in verdicts), (line, verdicts)


def test_the_observer_gain_sentence_follows_its_verdict(on_reference):
    report = (on_reference / "report.md").read_text()
    line = next(line for line in report.splitlines() if line.startswith("- The fixed-time proof needs"))
    assert "which is why" not in line
    assert line.endswith("the condition holds.") or \
        line.endswith("the condition **does not hold**, so the proof's premise is not met in these runs.")
    data = columns(on_reference / "controller1_result.csv")
    printed = re.search(r"b3_hat \(controller FMU output\) ends at (\S+) / (\S+) ", line).groups()
    for joint, text in zip((1, 2), printed):
        assert _same_to_3_digits(text, data[f"controller.b3_hat[{joint}]"][-1])


def test_a_single_controller_states_only_what_it_can_test(controller_3_alone):
    report = (controller_3_alone / "report.md").read_text()
    claims = report.split("## The paper's claims, checked")[1].split("## Figures")[0]
    statements = [line for line in claims.splitlines() if line.startswith("- ")]
    assert [line.split(":")[0] for line in statements] == [
        "- Joint 1, controller 3 does not settle within the run (Table 1", 
        "- Joint 2, controller 3 does not settle within the run (Table 1",
        "- The sliding variable reaches the surface in finite time (Theorem 1), measured as the first sample time "
        "after which |s| <= 0.001 to the end of the run, for at least 1.1 s (joint 1 / joint 2)"]
    for joint in (1, 2):
        verdict, _ = _claim(report, f"- Joint {joint}, controller 3 does not settle within the run (Table 1: >10 s):")
        assert verdict == ("holds" if math.isinf(float(_table(controller_3_alone)[(3, joint)][MEASURES[
            "settling_time"]])) else "does not hold")
    figures = sorted(path.name for path in controller_3_alone.glob("fig*.png"))
    assert figures == ["fig2_tracking.png", "fig3_position_error.png", "fig4_control_input.png",
                       "fig7_disturbance_estimate.png", "fig9_sliding_variable.png"]
    for name in figures:
        assert f"]({name})" in report
    assert not list(controller_3_alone.glob("controller[124]_*"))
    assert "controller 1" not in report.split("## Where and why")[1].split("## What the paper")[0].replace(
        "controller 1 without", "")
