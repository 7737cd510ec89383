"""The master with FMUs of another origin: small C FMUs written for these tests (tests/fmus_src/),
compiled with gcc against fmpy's FMI 2.0 headers. Each case runs through the command line or the
Master and checks values the FMU's equations give; single FMUs are compared with fmpy.simulate_fmu.
"""
from __future__ import annotations

import json
import logging
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu

from armcosim.cli.main import main
from armcosim.master.cosimulation import Master
from armcosim.master.result import read_csv
from armcosim.master.scenario import ScenarioError, load_scenario

sys.path.insert(0, str(Path(__file__).parent / "fmus_src"))
from build import build_test_fmu  # noqa: E402


@pytest.fixture(scope="session")
def test_fmus(tmp_path_factory) -> Path:
    directory = tmp_path_factory.mktemp("test_fmus")
    for model in ("terminator", "gain", "labels"):
        build_test_fmu(model, directory)
    build_test_fmu("gain", directory, undeclared=True)
    return directory


def scenario_file(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "scenario.toml"
    path.write_text(text)
    return path


def clock_scenario(folder: Path, test_fmus: Path, stop_time: float, parameters: str = "") -> Path:
    """A scenario file of the Terminator FMU alone ("clock") at h = 1 ms; parameters: a TOML inline table's body."""
    table = f"parameters = {{ {parameters} }}\n" if parameters else ""
    return scenario_file(folder, f"""
[simulation]
stop_time = {stop_time!r}
step_size = 0.001
[instances.clock]
fmu = "{test_fmus / 'Terminator.fmu'}"
""" + table)


def labels_scenario(folder: Path, test_fmus: Path, order: str = "") -> Path:
    """Two Labels FMUs for 5 ms, the second's text and mode inputs fed by the first's label and mode."""
    return scenario_file(folder, f"""
[simulation]
stop_time = 0.005
step_size = 0.001
{order}
[instances.first]
fmu = "{test_fmus / 'Labels.fmu'}"
[instances.second]
fmu = "{test_fmus / 'Labels.fmu'}"
[connections]
"second.text_in" = "first.label"
"second.mode_in" = "first.mode"
""")


def test_terminate_request_ends_the_run_cleanly(test_fmus, tmp_path, caplog):
    path = clock_scenario(tmp_path, test_fmus, 1.0)
    with caplog.at_level(logging.WARNING, logger="armcosim.fmu"):
        assert main(["run", str(path), "--figures", "none", "--out", str(tmp_path / "out")]) == 0
    outcome = json.loads((tmp_path / "out" / "run.json").read_text())["outcome"]
    assert outcome["status"] == "terminated by FMU 'clock' at t = 0.35 s"
    result = read_csv(tmp_path / "out" / "result.csv")
    # stop_at = 0.35: the step from t = 0.35 is refused, so the rows are t = 0 .. 0.35 (351 rows).
    assert result.rows == 351 and result.times[-1] == pytest.approx(0.35, abs=1e-12)
    # x = t^2 of the FMU's clock t_k + h, which can differ from t_(k+1) = (k + 1) h by an ulp: 4 eps relative.
    assert np.allclose(result.column("clock.x"), result.times ** 2, rtol=4 * np.finfo(float).eps, atol=0)
    assert np.array_equal(result.column("clock.steps"), np.arange(351))
    logged = caplog.text
    assert "first step: a warning for the master to log" in logged and "fmi2DoStep returned fmi2Warning" in logged

    reference = simulate_fmu(str(test_fmus / "Terminator.fmu"), stop_time=1.0, output_interval=0.001,
                             step_size=0.001, output=["x", "steps"])
    # fmpy ends on the same grid, then adds one forced sample at fmi2LastSuccessfulTime (t = 0.35
    # again, accumulated in the FMU): the first 351 rows are the same communication points.
    assert len(reference) == 352 and reference["time"][-1] == pytest.approx(0.35, abs=1e-12)
    assert np.array_equal(reference["time"][:351], result.times)
    # The step sizes differ in the last bit as in test_single_fmus_match_fmpy: measured 4.2e-17 = 3 ulp
    # of x(0.35) = 0.1225 (its ulp is 1.4e-17); 4 ulp allowed.
    assert np.max(np.abs(reference["x"][:351] - result.column("clock.x"))) <= 4 * np.spacing(0.1225)


def test_terminate_inside_a_step_adds_the_last_successful_time(test_fmus, tmp_path):
    path = clock_scenario(tmp_path, test_fmus, 1.0, "stop_at = 0.3505")
    result = Master(load_scenario(path)).run()
    # Rows t = 0 .. 0.35, then the FMU's own last time 0.3505 with x read there, as fmpy records it.
    assert result.ended_by == "terminated by FMU 'clock' at t = 0.3505 s"
    assert result.rows == 352 and result.times[-1] == 0.3505 and result.column("clock.steps")[-1] == 351
    reference = simulate_fmu(str(test_fmus / "Terminator.fmu"), stop_time=1.0, output_interval=0.001,
                             step_size=0.001, start_values={"stop_at": 0.3505}, output=["x"])
    assert reference["time"][-1] == 0.3505 and reference["x"][-1] == result.column("clock.x")[-1]


def test_pending_step_is_waited_for(test_fmus):
    scenario = load_scenario(clock_scenario(Path(test_fmus), test_fmus, 0.01, "pending_polls = 3"))
    result = Master(scenario).run()
    assert result.complete and result.column("clock.steps")[-1] == 10


def test_a_step_pending_too_long_is_cancelled_and_fails_naming_its_time(test_fmus, monkeypatch):
    from armcosim.master import cosimulation, fmi2_adapter

    monkeypatch.setattr(fmi2_adapter, "PENDING_TIMEOUT", 0.05)      # s; the FMU stays pending for 1e9 polls
    scenario = load_scenario(clock_scenario(Path(test_fmus), test_fmus, 0.01, "pending_polls = 1000000000"))
    with pytest.raises(cosimulation.CoSimulationError) as caught:
        Master(scenario).run()
    assert str(caught.value) == ("FMU 'clock' (Terminator.fmu) failed in doStep at t = 0 s: doStep(t = 0 s) still "
                                 "pending after 0.05 s; step cancelled")
    assert (caught.value.stage, caught.value.result.rows) == ("doStep", 1)


class _Rows:
    def __init__(self) -> None:
        self.times, self.values = [], []

    def write(self, time, values) -> None:
        self.times += list(time)
        self.values += [list(row) for row in values]


@pytest.mark.parametrize("stop_at, rows, end", [(0.005, 6, 0.005), (0.0055, 7, 0.0055), (0.0095, 11, 0.0095)])
def test_a_terminated_streamed_run_counts_the_rows_its_sinks_got(test_fmus, stop_at, rows, end, caplog):
    # 10 steps of 1 ms. stop_at on the grid (t = 5 ms): rows t = 0 .. 5 ms. Inside a step, the
    # FMU's own last time adds a row there (as fmpy does), also inside the last step (9.5 ms).
    scenario = load_scenario(clock_scenario(Path(test_fmus), test_fmus, 0.01, f"stop_at = {stop_at}"))
    sink = _Rows()
    with caplog.at_level(logging.WARNING, logger="armcosim.fmu"):
        summary = Master(scenario).run(sinks=[sink])
    t = round(stop_at * 1000 - 0.4999) * 1e-3            # the step that was refused started there
    assert (f"terminated by FMU 'clock' at t = {end:.9g} s (Terminator.fmu asked to end the simulation in "
            f"doStep(t = {t:.9g} s, h = 0.001 s)); results up to t = {end:.9g} s kept") in caplog.messages
    grid = [k * 1e-3 for k in range(round(stop_at * 1000 - 0.4999) + 1)]      # the steps completed
    assert sink.times == pytest.approx(grid + ([end] if end not in grid else []), abs=1e-15) and len(sink.times) == rows
    assert (summary.rows, summary.last_time, summary.terminated) == (rows, end, True)
    assert summary.ended_by == f"terminated by FMU 'clock' at t = {end:.9g} s"
    result = Master(scenario).run()                       # the same rows in memory
    assert (result.rows, result.last_time, result.ended_by) == (rows, end, summary.ended_by)


def test_strings_cross_a_step_ordered_against_the_data_flow(test_fmus, tmp_path):
    # order = second, first: second steps with first's old label, so Gauss-Seidel re-reads second's
    # feedthrough outputs echo and mode_echo (a String and an Enumeration, not its other outputs)
    # after first has stepped: every row holds echo = label and mode_echo = mode of the same row.
    path = labels_scenario(tmp_path, test_fmus, 'order = ["second", "first"]')
    result = Master(load_scenario(path)).run()
    labels = [f'step {k}, "ms"' for k in range(6)]
    assert list(result.column("first.label")) == labels
    assert list(result.column("second.echo")) == labels
    assert list(result.column("second.mode_echo")) == [1, 2, 1, 2, 1, 2]


CHAIN = """
[simulation]
stop_time = 0.01
step_size = 0.001
algorithm = "{algorithm}"
order = ["c", "b", "a"]          # against the data flow a -> b -> c
[instances.a]
fmu = "{fmu}"
parameters = {{ k = 1.0, rate = 1.0 }}
[instances.b]
fmu = "{fmu}"
parameters = {{ k = 2.0 }}
[instances.c]
fmu = "{fmu}"
parameters = {{ k = 3.0 }}
[connections]
"b.u" = "a.y"
"c.u" = "b.y"
"""


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_feedthrough_chain_initial_row_is_consistent(test_fmus, tmp_path, algorithm):
    scenario = load_scenario(scenario_file(tmp_path, CHAIN.format(algorithm=algorithm, fmu=test_fmus / "Gain.fmu")))
    result = Master(scenario).run()
    a, b, c = (result.column(f"{name}.y") for name in "abc")
    # a.y = 1 + t (u = 1 unconnected), b.y = 2 a.y, c.y = 3 b.y: at t = 0 in dependency order.
    assert (a[0], b[0], c[0]) == (1.0, 2.0, 6.0)
    if algorithm == "gauss-seidel":     # every row consistent: stale feedthrough outputs are re-read
        assert np.array_equal(b, 2 * a) and np.array_equal(c, 3 * b)
    else:                               # Jacobi: each link one step late after row 0
        assert np.array_equal(b[1:], 2 * a[:-1]) and np.array_equal(c[2:], 3 * b[1:-1])


def test_feedthrough_loop_is_refused_with_its_instances(test_fmus, tmp_path):
    text = CHAIN.format(algorithm="gauss-seidel", fmu=test_fmus / "Gain.fmu").replace(
        '"b.u" = "a.y"', '"b.u" = "c.y"')
    with pytest.raises(ScenarioError, match=r"direct-feedthrough loop through instances c, b: "
                                            r"c\.y -> b\.u -> b\.y -> c\.u -> c\.y"):
        Master(load_scenario(scenario_file(tmp_path, text)))


def test_undeclared_loop_runs_with_a_warning(test_fmus, tmp_path, caplog):
    text = CHAIN.format(algorithm="gauss-seidel", fmu=test_fmus / "GainUndeclared.fmu").replace(
        '"b.u" = "a.y"', '"b.u" = "c.y"')
    with caplog.at_level(logging.WARNING, logger="armcosim.fmu"):
        result = Master(load_scenario(scenario_file(tmp_path, text))).run()
    assert "possible feedthrough loop" in caplog.text and "declare no output dependencies" in caplog.text
    assert result.complete


def test_strings_enumerations_booleans_are_exchanged_and_recorded(test_fmus, tmp_path):
    path = labels_scenario(tmp_path, test_fmus)
    assert main(["run", str(path), "--figures", "none", "--out", str(tmp_path / "out")]) == 0
    result = read_csv(tmp_path / "out" / "result.csv")
    labels = [f'step {k}, "ms"' for k in range(6)]
    assert list(result.column("first.label")) == labels             # quotes and commas survive the CSV
    assert list(result.column("second.echo")) == labels             # String through a connection
    assert list(result.column("second.mode_echo")) == [1, 2, 1, 2, 1, 2]    # Enumeration Mode: Low, High
    assert list(result.column("first.high")) == [0, 1, 0, 1, 0, 1]
    line = (tmp_path / "out" / "result.csv").read_text().splitlines()[2]
    assert line.startswith('0.001,"step 1, ""ms""",""')


def test_string_output_cannot_feed_a_real_input(test_fmus, tmp_path):
    path = scenario_file(tmp_path, f"""
[instances.labels]
fmu = "{test_fmus / 'Labels.fmu'}"
[instances.gain]
fmu = "{test_fmus / 'Gain.fmu'}"
[connections]
"gain.u" = "labels.label"
""")
    with pytest.raises(ScenarioError, match="cannot connect a String output to a Real input"):
        Master(load_scenario(path))


def test_single_fmus_match_fmpy(test_fmus, tmp_path):
    """Gain alone (no state support, y = k u + rate t) against fmpy.simulate_fmu."""
    path = scenario_file(tmp_path, f"""
[simulation]
stop_time = 1.0
step_size = 0.001
[instances.gain]
fmu = "{test_fmus / 'Gain.fmu'}"
parameters = {{ k = 0.5, rate = 3.0 }}
""")
    result = Master(load_scenario(path)).run()
    reference = simulate_fmu(str(test_fmus / "Gain.fmu"), stop_time=1.0, step_size=0.001, output_interval=0.001,
                             start_values={"k": 0.5, "rate": 3.0}, output=["y"])
    assert np.array_equal(reference["time"], result.times)
    # fmpy passes h_k = t_(k+1) - t_k, which differs from h in the last bit at some steps, so the
    # FMU's own clock t + h drifts by rounding: measured 4.4e-16 = 1 ulp of y(1) = 3.5; 4 ulp allowed.
    assert np.max(np.abs(reference["y"] - result.column("gain.y"))) <= 4 * np.spacing(3.5)


def test_summary_table_follows_the_tracking_section(test_fmus, tmp_path, capsys):
    text = CHAIN.format(algorithm="gauss-seidel", fmu=test_fmus / "Gain.fmu")
    assert main(["run", str(scenario_file(tmp_path, text)), "--figures", "none", "--out", str(tmp_path / "none")]) == 0
    assert "no tracking table: the scenario names no tracked signals" in capsys.readouterr().out
    text += '\n[tracking]\njoints = [{ reference = "a.y", measured = "b.y" }]\n'
    assert main(["run", str(scenario_file(tmp_path, text)), "--figures", "none", "--out", str(tmp_path / "tracked")]) == 0
    printed = capsys.readouterr().out.splitlines()
    row = next(line for line in printed if line.split()[:1] == ["1"]).split()
    # e = a.y - b.y = -(1 + t) on t = 0, 0.001, ..., 0.01: RMSE = sqrt(mean((1 + t)^2)) = 1.0050, printed
    # with 3 significant digits as every measure of the table: 1.01.
    expected = np.sqrt(np.mean((1 + np.arange(11) * 0.001) ** 2))
    assert f"{expected:.4f}" == "1.0050"
    assert row[:2] == ["1", "1.01"] and row[-4:] == ["n/a"] * 4   # no torque, observer or surface named
    why = "the scenario's [tracking] names none, or the run did not record it"
    assert f"n/a: peak |tau|: no torque signal: {why}" in printed
    assert f"n/a: |s|<0.001 from: no surface signal: {why}" in printed


def test_table_follows_the_reference_the_controller_gets(fmu_dir, tmp_path, capsys):
    """The case that matters: joint 1's reference taken from another FMU than `trajectory`."""
    from helpers import PAPER

    text = PAPER.read_text().replace('"controller.q_ref[1]" = "trajectory.q_ref[1]"',
                                     '"controller.q_ref[1]" = "other.q_ref[1]"')
    text = text.replace('"controller.dq_ref[1]" = "trajectory.dq_ref[1]"', '"controller.dq_ref[1]" = "other.dq_ref[1]"')
    text = text.replace('"controller.ddq_ref[1]" = "trajectory.ddq_ref[1]"', '"controller.ddq_ref[1]" = "other.ddq_ref[1]"')
    text = text.replace("[instances.controller]", '[instances.other]\nfmu = "SineTrajectory.fmu"\n'
                        '[instances.other.parameters]\n"amplitude[1]" = 0.5\n\n[instances.controller]')
    text = text.replace('order = ["controller", "plant", "trajectory"]', 'order = ["controller", "plant", "trajectory", "other"]')
    path = scenario_file(tmp_path, text)
    assert main(["run", str(path), "--fmu-dir", str(fmu_dir), "--stop", "1", "--figures", "none",
                 "--out", str(tmp_path / "out")]) == 0
    lines = capsys.readouterr().out.splitlines()
    joint1 = next(line.split() for line in lines if line.split()[:1] == ["1"])
    result = read_csv(tmp_path / "out" / "result.csv")
    used = np.sqrt(np.mean((result.column("other.q_ref[1]") - result.column("plant.q[1]")) ** 2))
    unused = np.sqrt(np.mean((result.column("trajectory.q_ref[1]") - result.column("plant.q[1]")) ** 2))
    assert joint1[1] == f"{used:.4f}" and abs(used - unused) > 0.1        # the unused reference is far off
