"""The native FMUs' state, several instances, a plain C host with an empty environment, and a
memory checker. Values are compared exactly (see tests/test_native_fmus.py for why they can be)."""
from __future__ import annotations

import base64
import os
import shutil
import subprocess
import zipfile
from pathlib import Path

import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException

from closed_loop_driver import H, ClosedLoop, continue_from_serialized
from helpers import ROOT, SingleFmu, recording_callbacks
from test_native_fmus import CONTROLLER_OUTPUTS, _controller_signals, _fmpy_logger_restored  # noqa: F401 - autouse

K, N = 120, 300          # save at step K, compare the steps K .. N-1
C_HOST = ROOT / "native" / "tests" / "c_host.c"
#: 10,000 cycles (the full memory check) take about a minute under valgrind here; the test runs 1,000
#: and native/tests/memcheck.sh runs the full count for all three FMUs.
MEMCHECK_CYCLES = int(os.environ.get("ARMCOSIM_MEMCHECK_CYCLES", "1000"))


@pytest.fixture()
def native_loop(native_fmu_dir):
    closed_loop = ClosedLoop(native_fmu_dir)
    yield closed_loop
    closed_loop.close()


def test_native_closed_loop_equals_the_python_one(fmu_dir, native_fmu_dir, native_loop):
    python = ClosedLoop(fmu_dir)
    try:
        assert native_loop.run(0, N) == python.run(0, N)
    finally:
        python.close()


def test_native_rollback_and_replay_is_bit_identical(native_loop):
    native_loop.run(0, K)
    at_k = {name: list(values) for name, values in native_loop.current.items()}
    states = native_loop.get_states()
    first = native_loop.run(K, N)
    native_loop.set_states(states)
    assert native_loop.current == at_k
    assert native_loop.run(K, N) == first
    native_loop.set_states(states)                    # a state can be set more than once
    assert native_loop.run(K, N) == first
    native_loop.free_states(states)
    assert first[0] != first[-1]


def test_native_serialized_state_continues_identically_in_fresh_instances(native_fmu_dir, native_loop):
    native_loop.run(0, K)
    states = native_loop.get_states()
    serialized = native_loop.serialize(states)
    native_loop.free_states(states)
    expected = native_loop.run(K, N)
    # Fresh instances with default parameters: the state carries parameters, history and gains.
    assert continue_from_serialized(native_fmu_dir, serialized, K, N) == expected


def _corrupt(data: bytes, offset: int, value: int) -> bytes:
    changed = bytearray(data)
    changed[offset] ^= value
    return bytes(changed)


def test_native_refuses_a_malformed_serialized_state(native_loop):
    native_loop.run(0, K)
    controller = native_loop.fmus["controller"].fmu
    states = native_loop.get_states()
    good = controller.serializeFMUstate(states["controller"])
    expected = native_loop.run(K, K + 20)
    for bad in (good[:10], good[:-8], good + b"\0", _corrupt(good, 0, 0xFF), _corrupt(good, 8, 0x01),
                base64.b64decode(base64.b64encode(b"x" * len(good)))):
        with pytest.raises(FMICallException) as refused:
            controller.deSerializeFMUstate(bad)
        assert refused.value.status == 3                     # fmi2Error
    # A header that checks out around a corrupt body: deserialized, then refused when set.
    body = bytearray(good)
    body[-700:] = b"\xff" * 700                              # the derivative's state: NaN bytes
    state = controller.deSerializeFMUstate(bytes(body))
    with pytest.raises(FMICallException) as refused:
        controller.setFMUstate(state)
    assert refused.value.status == 3
    controller.freeFMUstate(state)
    # The refusals changed nothing: the good bytes (and the others' saved states) replay exactly.
    native_loop.free_states({"controller": states.pop("controller")})
    states["controller"] = controller.deSerializeFMUstate(good)
    native_loop.set_states(states)
    native_loop.free_states(states)
    assert native_loop.run(K, K + 20) == expected


def test_several_native_instances_in_one_process_are_independent(native_fmu_dir):
    other = {"controller": {"variant": 3, "k4": 0.3}, "plant": {"q0[1]": 0.4}, "trajectory": {}}
    alone_a = ClosedLoop(native_fmu_dir)
    a_rows = alone_a.run(0, 200)
    alone_a.close()
    alone_b = ClosedLoop(native_fmu_dir, parameters=other)
    b_rows = alone_b.run(0, 200)
    alone_b.close()
    a, b = ClosedLoop(native_fmu_dir), ClosedLoop(native_fmu_dir, parameters=other)
    try:
        interleaved = [(a.step(k), b.step(k)) for k in range(200)]
    finally:
        a.close()
        b.close()
    assert [x for x, _ in interleaved] == a_rows and [y for _, y in interleaved] == b_rows
    assert a_rows != b_rows


# ----- a plain C host -----------------------------------------------------------------------------------
def _compiler() -> str:
    compiler = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")
    if compiler is None:
        pytest.skip("no C compiler (cc or gcc) on PATH")
    return compiler


@pytest.fixture(scope="module")
def c_host(tmp_path_factory) -> Path:
    import fmpy
    program = tmp_path_factory.mktemp("c_host") / "c_host"
    subprocess.run([_compiler(), "-std=c99", "-Wall", "-Wextra", "-Werror", "-O2",
                    f"-I{Path(fmpy.__file__).parent / 'c-code'}", str(C_HOST), "-o", str(program), "-ldl"],
                   check=True, capture_output=True, text=True)
    return program


def _library(native_fmu_dir: Path, file: str, directory: Path) -> tuple[Path, str]:
    with zipfile.ZipFile(native_fmu_dir / file) as archive:
        path = archive.extract(f"binaries/linux64/{file[:-4]}.so", directory)
    return Path(path), read_model_description(str(native_fmu_dir / file)).guid


STEPS = 300


def test_c_host_runs_the_native_controller_with_an_empty_environment(fmu_dir, native_fmu_dir, c_host, tmp_path):
    library, guid = _library(native_fmu_dir, "FoNftsmController.fmu", tmp_path)
    description = read_model_description(str(native_fmu_dir / "FoNftsmController.fmu"))
    vr = {v.name: v.valueReference for v in description.modelVariables}
    signals = _controller_signals()
    inputs = list(signals)
    table = [guid, "1", str(vr["variant"]), "4",
             str(len(inputs)), *(str(vr[n]) for n in inputs),
             str(len(CONTROLLER_OUTPUTS)), *(str(vr[n]) for n in CONTROLLER_OUTPUTS), H.hex(), str(STEPS)]
    for k in range(STEPS):
        table.append(" ".join(float(signals[n][k]).hex() for n in inputs))
    (tmp_path / "table.txt").write_text("\n".join(table) + "\n")
    completed = subprocess.run(["env", "-i", str(c_host), str(library), "run", str(tmp_path / "table.txt")],
                               capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert completed.returncode == 0, completed.stderr
    printed = [[float.fromhex(x) for x in line.split()] for line in completed.stdout.splitlines()]
    # The pythonfmu controller, stepped the same way (doStep(k h, h)) through fmpy.
    with SingleFmu(fmu_dir / "FoNftsmController.fmu", {"variant": 4}) as python:
        expected = [python.get(*CONTROLLER_OUTPUTS)]
        for k in range(STEPS):
            python.set_values({n: float(signals[n][k]) for n in inputs})
            python.step(k * H, H)
            expected.append(python.get(*CONTROLLER_OUTPUTS))
    assert len(printed) == STEPS + 1 and printed == expected
    assert max(abs(row[0]) for row in printed) > 10.0


@pytest.mark.parametrize("window", [0, 200], ids=["full-history", "200-sample-window"])
def test_native_fmus_leak_nothing_over_many_instantiate_free_cycles(native_fmu_dir, c_host, tmp_path, window):
    valgrind = shutil.which("valgrind")
    if valgrind is None:
        pytest.skip("valgrind is not installed (native/tests/memcheck.sh needs it too)")
    library, guid = _library(native_fmu_dir, "FoNftsmController.fmu", tmp_path)
    vr = {v.name: v.valueReference for v in read_model_description(str(native_fmu_dir / "FoNftsmController.fmu"))
          .modelVariables}["fo_memory_length"]
    # The truncated window's memory comes from the importer's callbacks and is in the saved state.
    completed = subprocess.run([valgrind, "--leak-check=full", "--show-leak-kinds=all", "--errors-for-leak-kinds=all",
                                "--error-exitcode=9", str(c_host), str(library), "cycles", str(MEMCHECK_CYCLES), guid,
                                str(vr), str(window)],
                               capture_output=True, text=True, timeout=600)
    assert completed.returncode == 0, completed.stderr[-3000:]
    assert f"{MEMCHECK_CYCLES} cycles" in completed.stdout
    assert "All heap blocks were freed -- no leaks are possible" in completed.stderr
    assert "ERROR SUMMARY: 0 errors" in completed.stderr


def test_native_fmu_checks_the_call_sequence_and_null_pointers(native_fmu_dir):
    # FMI 2.0's state machine and null arguments: refused with fmi2Error and a message through the
    # logger, never a crash; after an error the instance refuses to step (the standard lets an
    # instance that returned fmi2Error go no further), and fmi2Reset makes it usable again.

    from fmpy import extract
    from fmpy.fmi2 import (FMU2Slave, fmi2Terminated)

    path = native_fmu_dir / "FoNftsmController.fmu"
    description = read_model_description(str(path))
    messages = []
    callbacks = recording_callbacks(lambda status, _category, text: messages.append((status, text)))
    unzip = extract(str(path))
    fmu = FMU2Slave(guid=description.guid, unzipDirectory=unzip, modelIdentifier="FoNftsmController",
                    instanceName="sequence")
    try:
        fmu.instantiate(callbacks=callbacks, loggingOn=True)
        vr = {v.name: v.valueReference for v in description.modelVariables}

        def refused(call, *args) -> str:
            messages.clear()
            with pytest.raises(FMICallException) as error:
                call(*args)
            assert error.value.status == 3 and messages and messages[-1][0] == 3
            return messages[-1][1]

        assert "must not be called in state instantiated" in refused(fmu.doStep, 0.0, 1e-3)
        assert "must not be called in state instantiated" in refused(fmu.getReal, [vr["tau[1]"]])
        assert "must not be called in state instantiated" in refused(fmu.exitInitializationMode)
        assert "is not the value reference of a Real" in refused(fmu.setReal, [vr["tau[1]"]], [1.0])  # an output
        assert "is not the value reference" in refused(fmu.setReal, [12345], [1.0])
        assert "vr or value is NULL" in refused(fmu.fmi2SetReal, fmu.component, None, 2, None)
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        assert "must not be called in state initialization mode" in refused(fmu.doStep, 0.0, 1e-3)
        fmu.exitInitializationMode()
        assert "communicationStepSize = -0.001" in refused(fmu.doStep, 0.0, -1e-3)
        with pytest.raises(FMICallException) as discarded:              # refused after those errors
            fmu.doStep(0.0, 1e-3)
        assert discarded.value.status == 2
        assert fmu.getBooleanStatus(fmi2Terminated) is True            # and the host is told to end
        fmu.reset()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.doStep(0.0, 1e-3)                                   # usable again after fmi2Reset
        assert fmu.getReal([vr["k1_hat[1]"]]) == [8.0]
        assert fmu.getBooleanStatus(fmi2Terminated) is False          # no refusal yet: a host goes on
        assert "FMUstate is NULL" in refused(fmu.fmi2GetFMUstate, fmu.component, None)
        for getter in ("fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus", "fmi2GetBooleanStatus",
                       "fmi2GetStringStatus"):
            assert f"{getter}: value is NULL" in refused(getattr(fmu, getter), fmu.component, 0, None)
        fmu.terminate()
        assert "must not be called in state terminated" in refused(fmu.doStep, 1e-3, 1e-3)
    finally:
        fmu.freeInstance()
        shutil.rmtree(unzip, ignore_errors=True)
