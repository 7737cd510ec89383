"""Bad input never crashes and never loses results.

- Bad parameters are refused before the run by `armcosim run` (exit 2) with the FMU, the parameter,
  the value and the allowed range; the FMUs refuse the same values themselves at initialisation when
  another tool sets them, through the logger, and every later step is refused.
- Bad values during a run (NaN or inf reaching an FMU, a diverging state) stop the run naming the
  FMU, the time and the cause; result.csv ends at the last good communication point and run.json
  says the run is partial.
- Each bad case, repeated in fresh subprocesses, ends with a clean error, never a signal
  (marker `repeated`; ARMCOSIM_REPEATS=50 for the full count; the first process in the default run,
  the others in the slow set: helpers.FRESH_PROCESSES).
"""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from armcosim.cli.main import main
from armcosim.master.result import read_csv

from helpers import CLI, FRESH_PROCESSES, PAPER, ROOT, fmu_arguments

PROBE = Path(__file__).with_name("fmu_probe.py")
CONTROLLER, PLANT = "FoNftsmController.fmu", "TwoLinkArm.fmu"

#: (override, FMU file, what the message must say after "error: instance 'NAME', parameter ")
BAD_PARAMETERS = [
    ("controller.k2=0", CONTROLLER, "'k2' of FoNftsmController.fmu: 0 is outside the allowed range (0, inf)"),
    ("controller.k1_hat0=-8", CONTROLLER, "'k1_hat0' of FoNftsmController.fmu: -8 is outside the allowed range (0, inf)"),
    ("controller.eta2=0.0", CONTROLLER, "'eta2' of FoNftsmController.fmu: 0.0 is outside the allowed range (0, inf)"),
    ("controller.l2=1.0", CONTROLLER, "'l2' of FoNftsmController.fmu: 1.0 is outside the allowed range (1, 2)"),
    ("controller.l2=2.0", CONTROLLER, "'l2' of FoNftsmController.fmu: 2.0 is outside the allowed range (1, 2)"),
    ("controller.a=0.0", CONTROLLER, "'a' of FoNftsmController.fmu: 0.0 is outside the allowed range (0, 1)"),
    ("controller.a=1.0", CONTROLLER, "'a' of FoNftsmController.fmu: 1.0 is outside the allowed range (0, 1)"),
    ("controller.h1=1.0", CONTROLLER, "'h1' of FoNftsmController.fmu: 1.0 is outside the allowed range (1, inf)"),
    ("controller.h2=1.0", CONTROLLER, "'h2' of FoNftsmController.fmu: 1.0 is outside the allowed range (0, 1)"),
    ("controller.variant=0", CONTROLLER, "'variant' of FoNftsmController.fmu: 0 is outside the allowed range [1, 4]"),
    ("controller.variant=5", CONTROLLER, "'variant' of FoNftsmController.fmu: 5 is outside the allowed range [1, 4]"),
    ("plant.substeps=-4", PLANT, "'substeps' of TwoLinkArm.fmu: -4 is outside the allowed range [1, 100000]"),
    ("plant.model_error=1.0", PLANT, "'model_error' of TwoLinkArm.fmu: 1.0 is outside the allowed range (-1, 1)"),
    ("controller.b1=nan", CONTROLLER, "'b1' of FoNftsmController.fmu: nan is not finite; allowed range (0, inf)"),
    ("plant.q0[1]=inf", PLANT, "'q0[1]' of TwoLinkArm.fmu: inf is not finite; allowed range (-inf, inf)"),
    ("controller.eta1=-inf", CONTROLLER, "'eta1' of FoNftsmController.fmu: -inf is not finite; allowed range (0, inf)"),
    ('controller.k4="fast"', CONTROLLER, "'k4' of FoNftsmController.fmu: 'fast' is not a number; allowed range (0, inf)"),
    ('plant.substeps="four"', PLANT, "'substeps' of TwoLinkArm.fmu: 'four' is not an integer; allowed range [1, 100000]"),
]
#: The same values set straight into the FMU through FMI, bypassing the master: what the FMU logs.
FMU_REFUSES = {
    "controller.k2=0": "k2 = 0.0 is outside the allowed range (0, inf)",
    "controller.k1_hat0=-8": "k1_hat0 = -8.0 is outside the allowed range (0, inf)",
    "controller.eta2=0.0": "eta2 = 0.0 is outside the allowed range (0, inf)",
    "controller.l2=1.0": "l2 = 1.0 is outside the allowed range (1, 2)",
    "controller.l2=2.0": "l2 = 2.0 is outside the allowed range (1, 2)",
    "controller.a=0.0": "a = 0.0 is outside the allowed range (0, 1)",
    "controller.a=1.0": "a = 1.0 is outside the allowed range (0, 1)",
    "controller.h1=1.0": "h1 = 1.0 is outside the allowed range (1, inf)",
    "controller.h2=1.0": "h2 = 1.0 is outside the allowed range (0, 1)",
    "controller.variant=0": "variant = 0 is outside the allowed range [1, 4]",
    "controller.variant=5": "variant = 5 is outside the allowed range [1, 4]",
    "plant.substeps=-4": "substeps = -4 is outside the allowed range [1, 100000]",
    "plant.model_error=1.0": "model_error = 1.0 is outside the allowed range (-1, 1)",
    "controller.b1=nan": "b1 = nan is not finite; allowed range (0, inf)",
    "plant.q0[1]=inf": "q0[1] = inf is not finite; allowed range (-inf, inf)",
    "controller.eta1=-inf": "eta1 = -inf is not finite; allowed range (0, inf)",
}
#: Bad inputs through FMI: (FMU file, probe case, what the FMU logs when it refuses the step)
BAD_INPUTS = {
    "NaN torque into the plant": (PLANT, {"inputs": {"tau[1]": math.nan}},
                                  "refused: torque input tau = [nan, 0.0] is not finite"),
    "inf torque into the plant": (PLANT, {"inputs": {"tau[2]": -math.inf}},
                                  "refused: torque input tau = [0.0, -inf] is not finite"),
    "NaN state into the controller": (CONTROLLER, {"inputs": {"q[2]": math.nan}},
                                      "refused: input q = [0.0, nan] is not finite"),
    "inf reference into the controller": (CONTROLLER, {"inputs": {"ddq_ref[1]": math.inf}},
                                          "refused: input ddq_ref = [inf, 0.0] is not finite"),
}


def _override_value(override: str) -> tuple[str, str, object]:
    key, text = override.split("=", 1)
    instance, name = key.split(".", 1)
    return instance, name, {"nan": math.nan, "inf": math.inf, "-inf": -math.inf}.get(text) or json.loads(text)


def _run(fmu_dir: Path, out: Path, *options: str, scenario: Path = PAPER) -> list[str]:
    """The run command without figures: these tests read result.csv, run.json and the messages, and
    matplotlib's import and drawing were most of each run's time (the figures' own tests:
    test_scenario_errors.py, test_usability.py, test_pages.py)."""
    return [*CLI, "run", str(scenario), *fmu_arguments(fmu_dir),
            "--out", str(out), "--figures", "none", *options]


# ----- bad parameters: refused before the run ------------------------------------------------------
@pytest.mark.parametrize("override, fmu, expected", BAD_PARAMETERS, ids=[c[0] for c in BAD_PARAMETERS])
def test_bad_parameter_is_refused_before_the_run(tmp_path, fmu_dir, capsys, override, fmu, expected):
    code = main(["run", str(PAPER), "--fmu-dir", str(fmu_dir), "--no-build", "--set", override,
                 "--out", str(tmp_path)])
    error = capsys.readouterr().err
    assert code == 2
    instance = override.split(".")[0]
    assert f"error: instance '{instance}', parameter {expected}" in error
    assert not any(tmp_path.iterdir())                 # nothing ran, nothing written


def test_string_in_the_scenario_file_is_refused(tmp_path, fmu_dir, capsys):
    text = PAPER.read_text()
    assert "k2 = 0.1" in text
    path = tmp_path / "bad.toml"
    path.write_text(text.replace("k2 = 0.1", 'k2 = "0.1"', 1))
    assert main(["run", str(path), "--fmu-dir", str(fmu_dir), "--no-build", "--out", str(tmp_path / "out")]) == 2
    assert "'k2' of FoNftsmController.fmu: '0.1' is not a number; allowed range (0, inf)" in capsys.readouterr().err


def test_model_description_declares_open_bounds_exactly(fmu_dir):
    # (1, 2) over doubles is [nextafter(1, 2), nextafter(2, 1)]: any FMI tool then refuses 1 and 2.
    from fmpy import read_model_description

    variables = {v.name: v for v in read_model_description(str(fmu_dir / CONTROLLER)).modelVariables}
    assert float(variables["l2"].min) == math.nextafter(1.0, 2.0)
    assert float(variables["l2"].max) == math.nextafter(2.0, 1.0)
    assert float(variables["k2"].min) == math.nextafter(0.0, 1.0) and variables["k2"].max is None
    assert (variables["variant"].min, variables["variant"].max) == ("1", "4")


def test_fmu_refusal_at_initialisation_stops_the_master_before_any_step(tmp_path, fmu_dir, capsys):
    # l1 = 1.2 and l2 = 4/3 are each in range, but eq. 10 needs l1 > l2: only the FMU can see that.
    # pythonfmu ignores exit_initialization_mode's return value, so the FMU logs an error and the
    # master stops right after exitInitializationMode, before the first step.
    code = main(["run", str(PAPER), "--fmu-dir", str(fmu_dir), "--no-build", "--set", "controller.l1=1.2",
                 "--figures", "none", "--out", str(tmp_path)])
    error = capsys.readouterr().err
    assert code == 2
    assert ("error: FMU 'controller' (FoNftsmController.fmu) failed in initialisation at t = 0 s: refusing to "
            "run: l1 = 1.2 must exceed l2 = 1.3333333333333333 (eq. 10: lambda1 > lambda2)") in error
    record = json.loads((tmp_path / "run.json").read_text())
    assert record["outcome"]["rows"] == 0 and record["outcome"]["failed_in"] == "initialisation"
    assert not (tmp_path / "result.csv").exists()


# ----- bad values during a run: stop, name it, keep the rows ------------------------------------
def _nan_torque_scenario(tmp_path: Path) -> Path:
    # A plant whose torque is a reference acceleration: with amplitude = frequency = 1e308 it is
    # -A w^2 sin(0) = -inf * 0 = NaN at t = 0, so NaN reaches the plant's tau[1] in the first step.
    path = tmp_path / "nan_torque.toml"
    path.write_text('''
[simulation]
stop_time = 0.01
step_size = 0.001
order = ["plant", "trajectory"]
[instances.trajectory]
fmu = "SineTrajectory.fmu"
[instances.trajectory.parameters]
"amplitude[1]" = 1e308
"angular_frequency[1]" = 1e308
[instances.plant]
fmu = "TwoLinkArm.fmu"
[connections]
"plant.tau[1]" = "trajectory.ddq_ref[1]"
''')
    return path


RUN_FAILURES = {
    # name: (options, failing FMU, time of the failing step, cause the FMU logged)
    "inf reference reaches the controller": (
        ["--set", "trajectory.amplitude[1]=1e308", "--stop", "0.05"], "'controller' (FoNftsmController.fmu)", 0.0,
        "input dq_ref = [inf, 1.8369701987210297e-16] is not finite"),
    # eta1 = 1e12 lets k1_hat explode after the first sample; the torque of the second sample is
    # still below the controller's limit but throws the plant far past its divergence limit (1e6)
    # within one step (to ~1e10 rad/s with one RK4 sub-step; with 4 the stages overflow to nan).
    "plant state diverges": (
        ["--set", "controller.eta1=1e12", "--stop", "0.05"], "'plant' (TwoLinkArm.fmu)", 0.001,
        "the state diverged to (q, dq) = ("),
    "control law diverges": (
        ["--set", "controller.k3_hat0=1e13", "--set", "plant.q0[1]=0.5", "--stop", "0.05"],
        "'controller' (FoNftsmController.fmu)", 0.0, "the control law diverged"),
}


@pytest.mark.parametrize("name", RUN_FAILURES)
def test_failure_during_a_run_keeps_the_rows_and_says_why(tmp_path, fmu_dir, capsys, name):
    options, fmu, failed_at, cause = RUN_FAILURES[name]
    out = tmp_path / "out"
    assert main(_run(fmu_dir, out, *options)[3:]) == 1
    message = f"error: FMU {fmu} failed in doStep at t = {failed_at:g} s: step at t = {failed_at!r}, h = 0.001 refused: {cause}"
    assert message in capsys.readouterr().err
    record = json.loads((out / "run.json").read_text())
    outcome = record["outcome"]
    assert outcome["status"] == "partial" and outcome["failed_at"] == failed_at and cause in outcome["error"]
    # result.csv ends at the last good communication point: the start of the refused step.
    result = read_csv(out / "result.csv")
    assert result.time[-1] == failed_at == outcome["last_time"] and result.rows == outcome["rows"]
    assert np.isfinite([result.column(f"plant.{v}[{i}]") for v in ("q", "dq") for i in (1, 2)]).all()


def test_nan_torque_reaching_the_plant_stops_the_run(tmp_path, fmu_dir, capsys):
    out = tmp_path / "out"
    assert main(["run", str(_nan_torque_scenario(tmp_path)), "--fmu-dir", str(fmu_dir), "--no-build",
                 "--figures", "none", "--out", str(out)]) == 1
    assert ("error: FMU 'plant' (TwoLinkArm.fmu) failed in doStep at t = 0 s: step at t = 0.0, h = 0.001 "
            "refused: torque input tau = [nan, 0.0] is not finite") in capsys.readouterr().err
    result = read_csv(out / "result.csv")
    assert result.rows == 1 and math.isnan(result.column("trajectory.ddq_ref[1]")[0])


def test_complete_run_records_scenario_values_and_versions(tmp_path, fmu_dir):
    out = tmp_path / "out"
    assert main(["run", str(PAPER), "--fmu-dir", str(fmu_dir), "--no-build", "--stop", "0.01",
                 "--set", "controller.variant=2", "--figures", "none", "--out", str(out)]) == 0
    record = json.loads((out / "run.json").read_text())
    assert record["outcome"] == {"status": "complete", "rows": 11, "last_time": 0.01, "stop_time": 0.01,
                                 "error": None, "failed_instance": None, "failed_at": None, "failed_in": None,
                                 "result_file": "result.csv", "step_loop": "C"}
    controller = record["scenario"]["instances"]["controller"]
    assert controller["parameters_set"]["variant"] == 2
    # Every parameter as the FMU reports it, defaults included, in full precision (4/3 exactly).
    assert controller["parameters_used"]["variant"] == 2 and controller["parameters_used"]["l2"] == 4.0 / 3.0
    assert controller["parameters_used"]["fo_memory_length"] == 0     # D^a over the whole history
    assert set(record["versions"]) == {"armcosim", "fmpy", "pythonfmu", "numpy", "python"}
    assert record["versions"]["fmpy"] == "0.3.32" and record["versions"]["pythonfmu"] == "0.7.0"


# ----- the FMUs themselves, set through FMI by "another tool" ----------------------------------
def _probe(fmu_dir: Path, fmu: str, case: dict) -> tuple[int, dict | None, str]:
    completed = subprocess.run([sys.executable, str(PROBE), str(fmu_dir / fmu), json.dumps(case)],
                               cwd=ROOT, capture_output=True, text=True, timeout=120)
    report = json.loads(completed.stdout) if completed.returncode == 0 else None
    return completed.returncode, report, completed.stderr


def _probe_cases() -> dict[str, tuple[str, dict, str]]:
    cases = {}
    for override, fmu, _ in BAD_PARAMETERS:
        if override in FMU_REFUSES:
            _, name, value = _override_value(override)
            cases[f"parameter {override}"] = (fmu, {"parameters": {name: value}, "steps": 2},
                                              f"refusing to run: {FMU_REFUSES[override]}")
    for name, (fmu, case, expected) in BAD_INPUTS.items():
        cases[name] = (fmu, {**case, "steps": 2}, expected)
    return cases


PROBE_CASES = _probe_cases()


def _assert_clean_refusal(code: int, report: dict | None, stderr: str, expected: str) -> None:
    assert code == 0, f"probe ended with {code} (negative: signal {-code}): {stderr[-2000:]}"
    # A refusal at initialisation is logged with status error (3) and returned by
    # exitInitializationMode as fmi2Error (3, armcosim's wrapper of the Python FMUs, as the native
    # glue); a refused step is logged with the status it returns, discard (2), and every step discards.
    initialisation = 3 if expected.startswith("refusing to run") else "ok"
    assert report["exit"] == initialisation and report["steps"] == [2, 2] and report["terminate"] == "ok"
    logged = [text for status, text in report["messages"] if status == refusal_status(expected)]
    assert any(expected in text for text in logged), report["messages"]


def refusal_status(expected: str) -> int:
    """The status a refusal is logged with: error (3) at initialisation, discard (2) in doStep."""
    return 3 if expected.startswith("refusing to run") else 2


@pytest.mark.repeated
@pytest.mark.parametrize("processes", FRESH_PROCESSES)
@pytest.mark.parametrize("case", PROBE_CASES)
def test_fmu_refuses_bad_values_set_through_fmi_in_fresh_processes(processes, fmu_dir, case):
    fmu, settings, expected = PROBE_CASES[case]
    with ThreadPoolExecutor(max_workers=2) as pool:          # two cores
        outcomes = list(pool.map(lambda _: _probe(fmu_dir, fmu, settings), range(processes)))
    for outcome in outcomes:
        _assert_clean_refusal(*outcome, expected)


@pytest.mark.repeated
@pytest.mark.parametrize("processes", FRESH_PROCESSES)
@pytest.mark.parametrize("name", RUN_FAILURES)
def test_failing_run_never_crashes_in_fresh_processes(processes, tmp_path, fmu_dir, name):
    options, fmu, failed_at, cause = RUN_FAILURES[name]

    def run(index: int) -> subprocess.CompletedProcess:
        return subprocess.run(_run(fmu_dir, tmp_path / str(index), *options), cwd=ROOT, capture_output=True,
                              text=True, timeout=120)

    with ThreadPoolExecutor(max_workers=2) as pool:
        runs = list(pool.map(run, range(processes)))
    for completed in runs:
        assert completed.returncode == 1, f"exit {completed.returncode} (negative: a signal): {completed.stderr}"
        assert f"failed in doStep at t = {failed_at:g} s" in completed.stderr and cause in completed.stderr


# ----- determinism and endurance ------------------------------------------------------------------
def test_same_scenario_gives_bit_identical_files_run_after_run(tmp_path, fmu_dir):
    # Two fresh processes, the installed entry point, a scenario with every FMU and both algorithms'
    # default (Gauss-Seidel): result.csv and run.json must be byte for byte the same.
    outputs = []
    for index in range(2):
        out = tmp_path / str(index)
        completed = subprocess.run(_run(fmu_dir, out, "--stop", "0.2", "--set", "plant.q0[2]=0.5"), cwd=ROOT,
                                   capture_output=True, text=True, timeout=300)
        assert completed.returncode == 0, completed.stderr
        outputs.append(((out / "result.csv").read_bytes(), (out / "run.json").read_bytes()))
    assert outputs[0] == outputs[1]
    assert outputs[0][0].count(b"\n") == 1 + 201


CYCLES = int(os.environ.get("ARMCOSIM_CYCLES", "20"))      # CI; the full count is 500
ENDURANCE = Path(__file__).with_name("endurance.py")
#: The controller with a 100,000-sample GL window (fo_memory_length > 0: the truncated approximation)
#: holds 2 x 100,000 doubles of history and 100,000 weights, 2344 KiB: an instance that is never
#: freed would grow memory by at least that much per cycle.
ENDURANCE_CASES = {CONTROLLER: {"fo_memory_length": 100_000}, PLANT: {}, "SineTrajectory.fmu": {}}


@pytest.mark.endurance
@pytest.mark.parametrize("fmu", ENDURANCE_CASES)
def test_many_instantiate_step_free_cycles_in_one_process(fmu_dir, fmu):
    completed = subprocess.run([sys.executable, str(ENDURANCE), str(fmu_dir / fmu), str(CYCLES),
                                json.dumps(ENDURANCE_CASES[fmu])], cwd=ROOT, capture_output=True, text=True,
                               timeout=1800)
    assert completed.returncode == 0, f"exit {completed.returncode} (negative: a signal): {completed.stderr}"
    report = json.loads(completed.stdout)
    print(report)                         # the memory growth, shown with pytest -s
    # Resident memory moves in pages and in fmpy's own allocations for each load (about 30 KiB a cycle over
    # 20 cycles here; armcosim's wrapper keeps 0.04 KiB, docs/fmi-notes.md); far below one controller
    # history (2344 KiB), so 1024 KiB separates "instances are freed" from "they leak".
    assert report["cycles"] == CYCLES and report["growth_per_cycle_kib"] < 1024
