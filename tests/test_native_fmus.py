"""The native (C99) FMUs against the pythonfmu ones, through FMI calls on both.

Every comparison of values is exact (==): the C models perform the Python modules' floating-point
operations in the same order, with the same libm functions, compiled without contraction of
a * b + c (-ffp-contract=off), so the same inputs must give the same doubles. A last-bit difference
anywhere would be amplified by the sliding-mode loop into visible differences within a second
(tests/test_ssp_libcosim.py), so the closed-loop comparisons over 10 s are sharp.
"""
from __future__ import annotations

import dataclasses
import re
import subprocess
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from fmu_probe import main as probe
from armcosim.master.cosimulation import CoSimulationError, Master
from armcosim.application.scenario_files import load_scenario

from helpers import PAPER, ROOT, fmu_arguments, use_fmpy_printer
from test_robustness import PROBE_CASES, _probe, refusal_status
from test_standalone_fmus import H, STEPS, TIMES, _inputs

FILES = ("TwoLinkArm.fmu", "FoNftsmController.fmu", "SineTrajectory.fmu")

#: fmpy's logger proxy keeps the logger of the last addLoggerProxy call in a C static, which also
#: serves fmpy's default callbacks. A test that installs its own logger (fmu_probe.main does, here in
#: process for the native FMUs) leaves that static pointing at a freed callback once it returns, and
#: the next FMU logging through the default callbacks crashes. So each test here ends by pointing the
#: proxy back at fmpy's printer (helpers.use_fmpy_printer).
@pytest.fixture(autouse=True)
def _fmpy_logger_restored():
    yield
    use_fmpy_printer()
#: Weak hooks every shared object built by GCC on glibc refers to (resolved by the loader, or absent).
WEAK_HOOKS = {"_ITM_deregisterTMCloneTable", "_ITM_registerTMCloneTable", "__gmon_start__"}


def _paper(fmu_dir, native_dir, native: tuple[str, ...], *overrides: str):
    scenario = load_scenario(PAPER, fmu_dir=fmu_dir).with_overrides(list(overrides))
    for name in native:
        spec = scenario.instances[name]
        scenario.instances[name] = dataclasses.replace(spec, fmu=native_dir / spec.fmu.name)
    return scenario


def _assert_same_result(expected, got) -> None:
    assert got.names == expected.names and got.rows == expected.rows == len(expected.time)
    for name in expected.names:
        a, b = expected.column(name), got.column(name)
        if not np.array_equal(a, b):
            first = int(np.nonzero(a != b)[0][0])
            pytest.fail(f"{name} differs first at row {first}: {a[first]!r} (Python) != {b[first]!r} (native)")


# ----- what the FMUs declare -------------------------------------------------------------------------
@pytest.mark.parametrize("file", FILES)
def test_native_description_matches_the_python_one(fmu_dir, native_fmu_dir, file):
    python, native = (read_model_description(str(d / file)) for d in (fmu_dir, native_fmu_dir))
    assert native.guid != python.guid
    assert not native.coSimulation.needsExecutionTool
    assert native.coSimulation.canGetAndSetFMUstate and native.coSimulation.canSerializeFMUstate
    assert not native.coSimulation.canBeInstantiatedOnlyOncePerProcess
    # Start values too: the Python slaves write them with repr (exact), and the native FMU copies them.
    keys = ("name", "valueReference", "type", "causality", "variability", "initial", "unit", "min", "max",
            "description", "start")
    for p, n in zip(python.modelVariables, native.modelVariables, strict=True):
        assert [getattr(n, k) for k in keys] == [getattr(p, k) for k in keys]
    if file == "FoNftsmController.fmu":           # 4/3 in full, not pythonfmu's 16-digit 1.333333333333333
        assert {v.name: v.start for v in native.modelVariables}["l2"] == repr(4.0 / 3.0)
    assert [u.name for u in native.unitDefinitions] == [u.name for u in python.unitDefinitions]
    assert validate_fmu(str(native_fmu_dir / file)) == []


@pytest.mark.parametrize("file", FILES)
def test_native_binary_needs_no_python(native_fmu_dir, tmp_path, file):
    with zipfile.ZipFile(native_fmu_dir / file) as archive:
        names = archive.namelist()
        library = archive.extract(f"binaries/linux64/{file[:-4]}.so", tmp_path)
    assert "sources/buildDescription.xml" in names and "sources/fmi2_glue.c" in names
    assert not any(n.startswith("resources/") and n.endswith(".py") for n in names)
    with zipfile.ZipFile(native_fmu_dir / file) as archive:     # the model's page, saying how it runs
        page = archive.read("documentation/index.html").decode()
    assert "native C99 code (no Python" in page and "needs Python" not in page
    undefined = subprocess.run(["nm", "-D", "--undefined-only", library], capture_output=True, text=True,
                               check=True).stdout
    symbols = {line.split()[-1] for line in undefined.splitlines() if line.strip()}
    assert "sin@GLIBC_2.2.5" in symbols                                # the check reads real nm output
    assert not [s for s in symbols if "Py" in s]
    # Everything else comes from glibc (libc or libm), versioned as such.
    assert {s for s in symbols if "@GLIBC_" not in s} <= WEAK_HOOKS, symbols
    needed = subprocess.run(["readelf", "-d", library], capture_output=True, text=True, check=True).stdout
    assert set(re.findall(r"Shared library: \[([^]]+)\]", needed)) <= {"libm.so.6", "libc.so.6"}


# ----- the same numbers -------------------------------------------------------------------------------
@pytest.mark.parametrize("variant", [1, 2, 3, 4])
def test_paper_scenario_is_bit_identical_on_the_native_trio(fmu_dir, native_fmu_dir, variant):
    overrides = (f"controller.variant={variant}",)
    expected = Master(_paper(fmu_dir, native_fmu_dir, (), *overrides)).run()
    got = Master(_paper(fmu_dir, native_fmu_dir, ("controller", "plant", "trajectory"), *overrides)).run()
    _assert_same_result(expected, got)
    # Not trivially satisfied: the loop tracks (error well below the 1 rad reference) with real torques.
    assert np.max(np.abs(got.column("controller.tau[1]"))) > 10.0
    assert np.max(np.abs(got.column("controller.e[1]")[-2000:])) < 0.1     # rad, of a 1 rad reference


def test_native_controller_on_the_python_plant_is_bit_identical(fmu_dir, native_fmu_dir):
    expected = Master(_paper(fmu_dir, native_fmu_dir, (), "simulation.stop_time=3.0")).run()
    got = Master(_paper(fmu_dir, native_fmu_dir, ("controller",), "simulation.stop_time=3.0")).run()
    _assert_same_result(expected, got)


def _simulate_both(fmu_dir, native_dir, file, start, inputs, names):
    results = [simulate_fmu(str(d / file), start_time=0.0, stop_time=STEPS * H, output_interval=H,
                            start_values=start, input=inputs, output=names) for d in (fmu_dir, native_dir)]
    got = [np.column_stack([r[n] for n in names]) for r in results]
    assert got[0].shape == (STEPS + 1, len(names))
    np.testing.assert_array_equal(got[1], got[0])          # exact
    return got[1]


def test_standalone_plant_table(fmu_dir, native_fmu_dir):
    tau = np.column_stack([25.0 * np.sin(2.0 * TIMES) + 15.0, 6.0 * np.cos(5.0 * TIMES)])
    start = {"q0[1]": 0.2, "q0[2]": -0.4, "dq0[1]": 0.5, "model_error": 0.2, "disturbance_amplitude[2]": 2.0,
             "substeps": 3}
    names = ["q[1]", "q[2]", "dq[1]", "dq[2]", "ddq[1]", "ddq[2]", "d[1]", "d[2]"]
    got = _simulate_both(fmu_dir, native_fmu_dir, "TwoLinkArm.fmu", start,
                         _inputs({"tau[1]": tau[:, 0], "tau[2]": tau[:, 1]}), names)
    assert abs(got[-1, 1] - got[0, 1]) > 0.01


def _controller_signals():
    from armcosim.trajectory_fmu.sine import SECTION_V_REFERENCE as reference
    q_ref, dq_ref, ddq_ref = (np.array(v) for v in zip(*(reference.evaluate(t) for t in TIMES)))
    q = np.column_stack([0.9 * q_ref[:, 0] + 0.01 * np.sin(40 * TIMES), 0.8 * q_ref[:, 1]])
    dq = np.column_stack([0.9 * dq_ref[:, 0] + 0.4 * np.cos(40 * TIMES), 0.8 * dq_ref[:, 1]])
    signals = {}
    for name, values in (("q", q), ("dq", dq), ("q_ref", q_ref), ("dq_ref", dq_ref), ("ddq_ref", ddq_ref)):
        signals[f"{name}[1]"], signals[f"{name}[2]"] = values[:, 0], values[:, 1]
    return signals


CONTROLLER_OUTPUTS = [f"{base}[{i}]" for base in ("tau", "e", "s", "d_hat", "k1_hat", "k3_hat", "b3_hat", "s_a")
                      for i in (1, 2)]


@pytest.mark.parametrize("start", [{"k1_hat0": 6.0, "eta1": 40.0}, {"variant": 2, "equivalent_form": 2, "a": 0.4},
                                   {"variant": 3}, {"variant": 4, "equivalent_form": 2},
                                   {"fo_memory_length": 50, "a": 0.3, "d_hat0": 1.5}],
                         ids=["table-of-test_standalone", "variant2-form2", "variant3", "variant4-form2",
                              "truncated-window-d_hat0"])
def test_standalone_controller_table(fmu_dir, native_fmu_dir, start):
    got = _simulate_both(fmu_dir, native_fmu_dir, "FoNftsmController.fmu", start, _inputs(_controller_signals()),
                         CONTROLLER_OUTPUTS)
    assert np.max(np.abs(got[:, 0])) > 10.0


def test_standalone_trajectory_table(fmu_dir, native_fmu_dir):
    start = {"amplitude[1]": 0.5, "angular_frequency[2]": 2.0, "phase[1]": 0.3, "offset[2]": -0.2}
    names = ["q_ref[1]", "q_ref[2]", "dq_ref[1]", "dq_ref[2]", "ddq_ref[1]", "ddq_ref[2]"]
    got = _simulate_both(fmu_dir, native_fmu_dir, "SineTrajectory.fmu", start, None, names)
    assert got[1, 0] != got[0, 0]


# ----- the same refusals --------------------------------------------------------------------------------
def _probe_both(fmu_dir, native_dir, fmu: str, settings: dict) -> tuple[dict, dict]:
    """The probe's report on the pythonfmu FMU (in a fresh process: a refusal inside pythonfmu can
    leave its heap damaged, docs/fmi-notes.md) and on the native FMU (here)."""
    code, python, stderr = _probe(fmu_dir, fmu, settings)
    assert code == 0, stderr[-2000:]
    return python, probe(str(native_dir / fmu), settings)


@pytest.mark.parametrize("case", PROBE_CASES)
def test_native_refuses_like_the_python_fmu(fmu_dir, native_fmu_dir, case):
    fmu, settings, expected = PROBE_CASES[case]
    python, native = _probe_both(fmu_dir, native_fmu_dir, fmu, settings)
    assert native["messages"] == python["messages"]          # same statuses, same texts, same order
    assert any(status == refusal_status(expected) and expected in text for status, text in native["messages"]), \
        native["messages"]
    assert native["steps"] == python["steps"] == [2, 2]      # every step discards
    # A parameter the model refuses: exitInitializationMode returns fmi2Error (3) as FMI 2.0 asks, from
    # the native glue and from armcosim's wrapper of the Python FMU alike (pythonfmu's own wrapper
    # returned OK and only logged the error)
    assert native["exit"] == python["exit"] == (3 if "parameter" in case else "ok")


MORE_REFUSALS = {
    "l1 not above l2": ("FoNftsmController.fmu", {"parameters": {"l1": 1.2}, "steps": 1},
                        "l1 = 1.2 must exceed l2 = 1.3333333333333333"),
    "inertia not positive definite": ("TwoLinkArm.fmu", {"parameters": {"p3": 2.0}, "steps": 1},
                                      "p1 p2 = 2.2039999999999997 must exceed p3^2 = 4.0"),
    "controller diverges": ("FoNftsmController.fmu", {"parameters": {"b1": 1e200}, "inputs": {"dq[1]": 1e150},
                                                      "steps": 3}, "the control law diverged"),
    "plant diverges": ("TwoLinkArm.fmu", {"inputs": {"tau[1]": 1e300}, "steps": 2}, "the state diverged to"),
}


@pytest.mark.parametrize("case", MORE_REFUSALS)
def test_native_refuses_cross_checks_and_divergence_like_the_python_fmu(fmu_dir, native_fmu_dir, case):
    fmu, settings, expected = MORE_REFUSALS[case]
    python, native = _probe_both(fmu_dir, native_fmu_dir, fmu, settings)
    assert native["messages"] == python["messages"]
    assert native["steps"] == python["steps"]
    status = 2 if "diverges" in case else 3          # a refused step, or a refusal at initialisation
    assert any(s == status and expected in text for s, text in native["messages"]), native["messages"]


def test_native_warns_like_the_python_fmu_about_a_long_step(fmu_dir, native_fmu_dir, tmp_path):
    # At h = 20 ms eq. 18 is safe only for |d - d_hat| < ~2.7 rad/s2: both FMUs warn at the first step.
    settings = {"steps": 1}
    python, native = _probe_both(fmu_dir, native_fmu_dir, "FoNftsmController.fmu", settings)
    assert python["messages"] == [] == native["messages"]                 # h = 1 ms: no warning
    warnings = []                                        # the probe steps at 1 ms; the master at 20 ms here
    for directory in (fmu_dir, native_fmu_dir):
        scenario = _paper(directory, directory, (), "simulation.step_size=0.02", "simulation.stop_time=0.04")
        master = Master(scenario)
        try:
            master.run()
        except CoSimulationError:
            pass
        warnings.append([text for status, text in master.instances["controller"].messages if status == "warning"])
    assert warnings[0] == warnings[1] and len(warnings[0]) == 1 and "is long for the sampled AFSMDO" in warnings[0][0]


def test_native_refusal_at_initialisation_stops_a_run_as_bad_input(native_fmu_dir, tmp_path, capsys):
    # The native FMU returns fmi2Error from exitInitializationMode; the master reports it as the
    # pythonfmu FMU's logged refusal: at initialisation, exit status 2 (bad input), with the message.
    from armcosim.cli.main import main
    code = main(["run", str(ROOT / "scenarios" / "paper-native.toml"), *fmu_arguments(native_fmu_dir.parent), "--set", "controller.l1=1.2",
                 "--figures", "none", "--out", str(tmp_path)])
    assert code == 2
    assert ("failed in initialisation at t = 0 s: refusing to run: l1 = 1.2 must exceed l2 = 1.3333333333333333"
            in capsys.readouterr().err)


def test_build_stops_on_a_variable_the_c_model_does_not_know(fmu_dir):
    # A new output of the Python controller (as b3_hat and s_a once were): until the C model
    # defines them, the native build must stop and name them, not build an FMU that lacks them.
    import xml.etree.ElementTree as ET
    from armcosim.builder.native import NATIVE, NativeBuildError, native_model_description, variables_header

    with zipfile.ZipFile(fmu_dir / "FoNftsmController.fmu") as archive:
        root, guid = native_model_description(archive.read("modelDescription.xml"), "digest")
    header = NATIVE / "models" / "fo_nftsm_controller" / "model.h"
    assert "X(" in variables_header(root, guid, header)                  # as built: every variable known
    variables = root.find("ModelVariables")
    extra = ET.SubElement(variables, "ScalarVariable", name="jerk_estimate[1]", valueReference="999", causality="output",
                          variability="continuous", initial="calculated")
    ET.SubElement(extra, "Real")
    with pytest.raises(NativeBuildError, match=r"declares jerk_estimate\[1\], which the C model .* does not know"):
        variables_header(root, guid, header)


def test_build_names_the_missing_tools(monkeypatch, tmp_path, capsys):
    import shutil as shutil_module

    from armcosim.cli.main import main
    monkeypatch.setattr(shutil_module, "which", lambda name: None)     # no compiler on PATH
    assert main(["build", "--native", "--fmu-dir", str(tmp_path)]) == 2
    error = capsys.readouterr().err
    assert "needs a C99 compiler (cc, gcc or clang; or set CC) on PATH" in error
    assert not list(tmp_path.iterdir())                               # nothing built
