"""FMU state: fmi2GetFMUstate/SetFMUstate and serialization keep everything, bit for bit.

The closed loop (tests/closed_loop_driver.py) runs with D^a over the whole history (the default) and
a = 0.3, so by step K the fractional history weighs in (and between K and N more of its exponential
modes turn explicit; a 50-sample window, which wraps by K, is tested too), the adaptive gains, the
switching integral and the observer have moved, and the plant is away from its initial state. Any
internal quantity left out of the state would change the replay; bit-identical is the only claim,
since the same operations on the same doubles give the same doubles.
"""
from __future__ import annotations

import json
import subprocess
import sys

import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException

from closed_loop_driver import FMUS, H, PARAMETERS, ClosedLoop, continue_from_serialized
from helpers import ROOT, SingleFmu, use_fmpy_printer

K, N = 120, 200          # save at step K, compare the steps K .. N-1


@pytest.fixture()
def loop(fmu_dir):
    closed_loop = ClosedLoop(fmu_dir)
    yield closed_loop
    closed_loop.close()


@pytest.mark.parametrize("file", FMUS.values())
def test_model_description_declares_state_capabilities(fmu_dir, file):
    co_simulation = read_model_description(str(fmu_dir / file)).coSimulation
    assert co_simulation.canGetAndSetFMUstate and co_simulation.canSerializeFMUstate


@pytest.fixture(params=["full history", "50-sample window"])
def either_memory(request, fmu_dir):
    window = {"fo_memory_length": 50} if request.param == "50-sample window" else {}
    closed_loop = ClosedLoop(fmu_dir, {**PARAMETERS, "controller": {**PARAMETERS["controller"], **window}})
    yield closed_loop
    closed_loop.close()


def test_rollback_and_replay_is_bit_identical(either_memory):
    loop = either_memory
    loop.run(0, K)
    at_k = {name: list(values) for name, values in loop.current.items()}
    states = loop.get_states()
    first = loop.run(K, N)
    loop.set_states(states)
    assert loop.current == at_k                     # outputs held in the state, read back after the restore
    second = loop.run(K, N)
    assert second == first
    loop.set_states(states)                         # a state can be set more than once
    assert loop.run(K, N) == first
    loop.free_states(states)


def test_state_restored_in_another_process_continues_identically(loop, fmu_dir, tmp_path):
    loop.run(0, K)
    states = loop.get_states()
    serialized = loop.serialize(states)
    loop.free_states(states)
    expected = loop.run(K, N)
    path = tmp_path / "states.json"
    path.write_text(json.dumps(serialized))
    # The other process builds its FMUs with default parameters: the state carries the parameters too.
    completed = subprocess.run([sys.executable, str(ROOT / "tests" / "closed_loop_driver.py"), str(fmu_dir),
                                str(path), str(K), str(N)], cwd=ROOT / "tests", capture_output=True, text=True,
                               timeout=120)
    assert completed.returncode == 0, completed.stderr
    assert json.loads(completed.stdout) == expected


def test_deserialized_state_in_the_same_process_continues_identically(loop, fmu_dir):
    loop.run(0, K)
    states = loop.get_states()
    serialized = loop.serialize(states)
    loop.free_states(states)
    assert continue_from_serialized(fmu_dir, serialized, K, N) == loop.run(K, N)


def test_internal_state_matters_so_the_replay_claims_can_fail(loop, fmu_dir):
    # FMUs started at t_K with the plant at the state of step K (everything a variable shows) but
    # fresh internal state (GL history, gains, integral, observer) do not continue like the loop.
    loop.run(0, K)
    plant = dict(zip(("q0[1]", "q0[2]", "dq0[1]", "dq0[2]"), loop.current["plant"][:4]))
    expected = loop.run(K, N)
    fresh = ClosedLoop(fmu_dir, {**PARAMETERS, "plant": plant}, start_time=K * H)
    try:
        rows = fresh.run(K, N)
        assert rows[0][:12] != expected[0][:12]      # the controller's outputs at the first step differ
    finally:
        fresh.close()


def test_unreadable_or_foreign_state_is_refused_without_a_crash(fmu_dir, capfd, caplog):
    use_fmpy_printer()                   # the FMUs' messages to stdout, whichever logger came last
    with SingleFmu(fmu_dir / FMUS["controller"]) as controller, SingleFmu(fmu_dir / FMUS["plant"]) as plant:
        foreign = plant.fmu.getFMUstate()
        serialized_plant = plant.fmu.serializeFMUstate(foreign)
        # fmi2SetFMUstate refuses it with fmi2Error (armcosim's wrapper: the slave's logged error is the
        # call's status), and the instance stops: its next step is refused too
        with pytest.raises(FMICallException):
            controller.fmu.setFMUstate(controller.fmu.deSerializeFMUstate(serialized_plant))
        with pytest.raises(FMICallException):
            controller.step(0.0, 1e-3)
        garbage = plant.fmu.deSerializeFMUstate(b"not a state")
        with pytest.raises(FMICallException):
            plant.fmu.setFMUstate(garbage)
        with pytest.raises(FMICallException):
            plant.step(0.0, 1e-3)
        plant.fmu.freeFMUstate(foreign)
    logged = capfd.readouterr().out + caplog.text
    assert "could not restore the FMU state: the state belongs to 'TwoLinkArm', not to 'FoNftsmController'" in logged
    assert "could not restore the FMU state: the serialized state is not readable" in logged
