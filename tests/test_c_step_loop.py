"""The master's C step loop (armcosim.master.c_step_loop) against its Python loop: the same rows bit for
bit, the same failures, and the statuses it hands back to Python (warning, pending, discard with
terminate; FMI 3.0: events, terminate requests, early returns) handled as the Python loop handles
them, for FMI 2.0 and FMI 3.0 FMUs, native and Python, alone and mixed in one run."""
from __future__ import annotations

import logging
import sys
from pathlib import Path

import numpy as np
import pytest

from armcosim.master import c_step_loop, cosimulation
from armcosim.master.cosimulation import CoSimulationError, Master
from armcosim.application.scenario_files import load_scenario

from helpers import ROOT

sys.path.insert(0, str(Path(__file__).parent / "fmus_src"))
from build import build_test_fmu  # noqa: E402
from build_fmi3 import build_fmi3_test_fmu  # noqa: E402

#: scenario -> (the session fixture of its FMUs' folder, how deep that folder lies below the FMU directory)
SCENARIOS = {"paper-native": ("native_fmu_dir", 1), "paper-fmi3-native": ("native_fmi3_dir", 2),
             "paper-fmi3-mixed": ("python_fmi3_dir", 1)}    # mixed: a pythonfmu3 controller, FMI 2.0 pythonfmu others


def _run(scenario, python_loop: bool, monkeypatch):
    """(rows or the error's (message, time, rows), whether the C loop ran) of one run."""
    used = []
    real = c_step_loop.step_loop

    def spy(*arguments):
        loop = real(*arguments)
        used.append(loop is not None)
        return loop

    with monkeypatch.context() as patch:
        patch.setattr(cosimulation, "step_loop", spy)
        if python_loop:
            patch.setenv("ARMCOSIM_PYTHON_LOOP", "1")
        try:
            result = Master(scenario).run()
        except CoSimulationError as error:
            return (str(error), error.time, error.result.rows, error.result.values[:error.result.rows].tobytes()), used
        return (result.values.tobytes(), result.times.tobytes(), result.rows, result.ended_by), used


@pytest.mark.parametrize("name", sorted(SCENARIOS))
@pytest.mark.parametrize("overrides", [
    [],
    ["simulation.algorithm='jacobi'", "controller.variant=2"],
    ["simulation.record=['plant.q*', 'controller.tau[2]']", "controller.variant=4"],   # a gathered row
    ["plant.disturbance_offset[1]=1e5"],                  # the plant refuses its diverged state
])
def test_the_c_loop_gives_the_python_loops_rows_and_failures(name, overrides, request, monkeypatch):
    fixture, depth = SCENARIOS[name]
    folder = Path(request.getfixturevalue(fixture))
    for _ in range(depth):
        folder = folder.parent
    stop = "0.3" if "native" in name else "0.1"           # the Python FMUs step about 30 times slower
    scenario = load_scenario(ROOT / "scenarios" / f"{name}.toml", fmu_dir=folder) \
        .with_overrides([f"simulation.stop_time={stop}", *overrides])
    fast, used_fast = _run(scenario, False, monkeypatch)
    slow, used_slow = _run(scenario, True, monkeypatch)
    assert used_fast == [True] and used_slow == [False]
    assert fast == slow
    if "plant.disturbance_offset[1]=1e5" in overrides:
        assert "FMU 'plant' (TwoLinkArm.fmu) failed in doStep at t = " in fast[0]
        assert fast[2] > 1                                  # the rows up to the failure are kept


@pytest.fixture(scope="module")
def terminator(tmp_path_factory) -> Path:
    return build_test_fmu("terminator", tmp_path_factory.mktemp("terminator"))


def _clock(tmp_path: Path, fmu: Path, parameters: str):
    # Only x (Real) recorded: every exchanged value is Real, so the C loop runs it.
    path = tmp_path / "clock.toml"
    path.write_text(f'[simulation]\nstop_time = 0.4\nstep_size = 0.001\nrecord = ["clock.x"]\n'
                    f'[instances.clock]\nfmu = "{fmu}"\nparameters = {{ {parameters} }}\n')
    return load_scenario(path)


@pytest.mark.parametrize("parameters", ["stop_at = 0.35", "stop_at = 0.3505", "stop_at = 0.01, pending_polls = 3"])
def test_statuses_handed_back_by_the_c_loop_are_handled_as_in_python(terminator, tmp_path, parameters, monkeypatch,
                                                                    caplog):
    # The Terminator FMU warns at its first step, can answer every step with fmi2Pending, and ends the
    # run with fmi2Discard + fmi2Terminated at stop_at (inside a step: a last row at its own time).
    scenario = _clock(tmp_path, terminator, parameters)
    with caplog.at_level(logging.WARNING, logger="armcosim.fmu"):
        fast, used = _run(scenario, False, monkeypatch)
    assert used == [True] and "fmi2DoStep returned fmi2Warning" in caplog.text
    slow, _ = _run(scenario, True, monkeypatch)
    assert fast == slow
    stop_at = float(parameters.split(",")[0].split("=")[1])
    assert fast[3] == f"terminated by FMU 'clock' at t = {stop_at:.9g} s"
    assert np.frombuffer(fast[1])[-1] == pytest.approx(stop_at, abs=1e-12)


@pytest.fixture(scope="module")
def events3(tmp_path_factory) -> Path:
    return build_fmi3_test_fmu("events", tmp_path_factory.mktemp("events3"))


@pytest.mark.parametrize("parameters", [
    "",                                       # event mode: every time event handed back and handled in Python
    "stop_at = 0.0305",                       # terminateSimulation inside a step: a last row at its own time
    "stop_after = 3",                         # a terminate request in the event update
    "warn_from = 0.02",                       # fmi3Warning from every later step: logged, counted, run goes on
    "early_at = 0.0205",                      # an early return the master does not allow: the run fails
])
def test_fmi3_step_flags_and_statuses_handed_back_by_the_c_loop_are_handled_as_in_python(
        events3, tmp_path, parameters, monkeypatch, caplog):
    # Only the Float64 outputs recorded (count and updates are Int32): the C loop runs it.
    path = tmp_path / "events.toml"
    path.write_text(f'[simulation]\nstop_time = 0.05\nstep_size = 0.001\nrecord = ["e.x", "e.level"]\n'
                    f'[instances.e]\nfmu = "{events3}"\nparameters = {{ {parameters} }}\n')
    scenario = load_scenario(path)
    with caplog.at_level(logging.WARNING, logger="armcosim.fmu"):
        fast, used = _run(scenario, False, monkeypatch)
    slow, _ = _run(scenario, True, monkeypatch)
    assert used == [True] and fast == slow
    if parameters.startswith("early_at"):
        assert fast[0].startswith("FMU 'e' (Events3.fmu) failed in doStep at t = 0.02 s: fmi3DoStep returned early")
        assert fast[2] == 21                                # rows t = 0 .. 0.02 kept
        return
    times, level = np.frombuffer(fast[1])[:fast[2]], np.frombuffer(fast[0]).reshape(-1, 2)[:fast[2], 1]
    if parameters.startswith("stop_at"):
        assert fast[3] == "terminated by FMU 'e' at t = 0.0305 s" and times[-1] == pytest.approx(0.0305, abs=1e-12)
    elif parameters.startswith("stop_after"):
        # the third event (t = 0.0375) is counted at the end of the step that holds it, and ends the run there
        assert fast[3] == "terminated by FMU 'e' at t = 0.038 s" and level[-1] == 1.5
    else:
        # level = count / 2, an event every 12.5 ms counted in event mode at the end of the step that holds it
        assert fast[3] is None and (level[12], level[13], level[-1]) == (0.0, 0.5, 2.0)
    if parameters.startswith("warn_from"):
        assert "fmi3DoStep returned fmi3Warning" in caplog.text
