"""The scenario as an SSP 1.0 package: its content, the SSP 1.0 schema, and a run in libcosim.

libcosim (the Open Simulation Platform's C++ master, through libcosimpy) steps every FMU from the
outputs of t_k: set the inputs transferred after the last step, doStep(t_k, h), read the outputs,
transfer them (a Jacobi scheme). Before the first step it sets inputs and reads outputs in
Initialization Mode, exits it, reads the outputs again and transfers them. armcosim's "jacobi"
reads the outputs after exitInitializationMode, sets the inputs and reads again; for these FMUs,
whose initialisation uses no input, both start the first step from the same inputs. So the
comparison runs our master with algorithm = "jacobi".

libcosim keeps time as integer nanoseconds and hands an FMU t_k = (k h_ns) / 1e9 and
h_k = t_(k+1) - t_k, while our master hands it t_0 + k h and h. At h = 1 ms these differ in the last
bit at about one communication point in eight, and the sliding-mode loop amplifies such a 1e-16
difference by ~1e13 within a second (when s reaches 0 near t = 0.97 s, the non-Lipschitz sig(s)^0.5
term separates neighbouring trajectories; our own master shows the same growth for a 1e-15
perturbation of the reference). The test therefore uses h = 2^-9 s = 1953125 ns: every t_k and h_k
is then exactly representable in both masters, so any difference left is the masters' stepping.
"""
from __future__ import annotations

import os
import re
import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest

from armcosim.cli.main import main
from armcosim.master.cosimulation import Master
from armcosim.application.scenario_files import load_scenario
from armcosim.interop.ssp import NAMESPACES, SSD_NAME

from helpers import PAPER, ROOT

OTHER_TOOLS = ROOT / "docs" / "other-tools.md"

EXACT_STEP = 2.0 ** -9            # s; 1953125 ns, a binary fraction with a whole number of nanoseconds
OVERRIDES = ["plant.q0[2]=0.3", "controller.k1_hat0=7.5", "trajectory.offset[1]=0.05"]
NS = {prefix: uri for prefix, uri in NAMESPACES.items() if prefix in ("ssd", "ssc", "ssv")}


def _export(fmu_dir, tmp_path, *options: str):
    path = tmp_path / "paper.ssp"
    args = ["export-ssp", str(PAPER), "--fmu-dir", str(fmu_dir), "--no-build", "-o", str(path), *options]
    for override in OVERRIDES:
        args += ["--set", override]
    assert main(args) == 0
    return path


@pytest.fixture(scope="module")
def exported(fmu_dir, tmp_path_factory):
    """The paper scenario with a few overrides, 1 s at h = 2^-9 s, as SSP."""
    return _export(fmu_dir, tmp_path_factory.mktemp("ssp"), "--stop", "1", "--step", repr(EXACT_STEP))


def _scenario(fmu_dir):
    return load_scenario(PAPER, fmu_dir=fmu_dir).with_overrides(
        OVERRIDES + ["simulation.stop_time=1.0", f"simulation.step_size={EXACT_STEP!r}"])


def test_package_holds_components_connections_and_every_parameter(exported, fmu_dir):
    scenario = _scenario(fmu_dir)
    with zipfile.ZipFile(exported) as archive:
        names = set(archive.namelist())
        root = ET.fromstring(archive.read(SSD_NAME))
        for spec in scenario.instances.values():
            assert archive.read(f"resources/{spec.fmu.name}") == spec.fmu.read_bytes()
    assert names == {SSD_NAME, *(f"resources/{s.fmu.name}" for s in scenario.instances.values())}
    components = {c.get("name"): c for c in root.iterfind("ssd:System/ssd:Elements/ssd:Component", NS)}
    assert {name: c.get("source") for name, c in components.items()} == \
        {name: f"resources/{spec.fmu.name}" for name, spec in scenario.instances.items()}
    for name, spec in scenario.instances.items():
        written = {}
        for parameter in components[name].iterfind(".//ssv:Parameter", NS):
            (typed,) = list(parameter)
            kind = typed.tag.split("}")[1]
            text = typed.get("value")
            written[parameter.get("name")] = int(text) if kind == "Integer" else float(text)
        # Every scenario value, overrides included, read back as the same number (repr round-trips).
        assert written == spec.parameters
    assert components["plant"].find(".//ssv:Parameter[@name='q0[2]']/ssv:Real", NS).get("value") == "0.3"
    connections = {(f"{c.get('endElement')}.{c.get('endConnector')}", f"{c.get('startElement')}.{c.get('startConnector')}")
                   for c in root.iterfind("ssd:System/ssd:Connections/ssd:Connection", NS)}
    assert connections == set(scenario.connections.items())
    assert root.find("ssd:System/ssd:Connectors", NS) is None      # libcosim and Ecos reject them
    experiment = root.find("ssd:DefaultExperiment", NS)
    assert (float(experiment.get("startTime")), float(experiment.get("stopTime"))) == (0.0, 1.0)


def test_system_structure_validates_against_the_ssp_1_0_schema(exported, tmp_path):
    ssd = pytest.importorskip("pyssp_standard.ssd", reason="pyssp-standard (test extra) checks the SSP schema")
    with zipfile.ZipFile(exported) as archive:
        text = archive.read(SSD_NAME)
    (tmp_path / SSD_NAME).write_bytes(text)
    with ssd.SSD(tmp_path / SSD_NAME) as checked:
        checked.__check_compliance__()           # raises on any schema violation
    # The check can fail: a Connection without its endConnector is refused.
    broken = tmp_path / "broken.ssd"
    broken.write_bytes(text.replace(b'endConnector="tau[1]"', b""))
    with pytest.raises(Exception, match="endConnector"):
        with ssd.SSD(broken) as checked:
            checked.__check_compliance__()


def run_in_libcosim(ssp_path, names: list[str], stop_time: float) -> dict[str, np.ndarray]:
    """Run an SSP in libcosim; return each instance.variable at every communication point."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)            # libcosim logs every call at debug level otherwise
    execution = CosimExecution.from_ssp_file(str(ssp_path))     # step size from the SSP's OSP annotation
    observer = CosimObserver.create_time_series()
    execution.add_observer(observer)
    where = {}
    for name in names:
        instance, variable = name.split(".", 1)
        index = execution.slave_index_from_instance_name(instance)
        references = {v.name.decode(): v.reference for v in execution.slave_variables(index)}
        where[name] = (index, references[variable])
        observer.start_time_series(index, references[variable], CosimVariableType.REAL)
    assert execution.simulate_until(round(stop_time * 1e9))     # libcosim time is in nanoseconds
    steps = execution.status().current_time // round(EXACT_STEP * 1e9)
    series = {}
    for name, (index, reference) in where.items():
        # libcosimpy 0.0.6 trims the returned arrays by the number of zero step numbers, taking the
        # real sample of step 0 for an empty slot: asked from step 0, it drops the last sample. So:
        # step 0 alone (2 slots: step 0 and step 1, trimmed to 1), then steps 1..N.
        _, first_steps, first = observer.time_series_real_samples(index, reference, 0, 2)
        _, later_steps, later = observer.time_series_real_samples(index, reference, 1, steps)
        assert first_steps == [0] and later_steps == list(range(1, steps + 1))
        series[name] = np.array(first + later)
    return series


def test_libcosim_run_of_the_ssp_matches_our_jacobi_master(exported, fmu_dir):
    pytest.importorskip("libcosimpy", reason="libcosimpy (test extra) is the third-party FMI master")
    scenario = _scenario(fmu_dir).with_overrides(['simulation.algorithm="jacobi"'])
    ours = Master(scenario).run()
    names = [n for n in ours.names if n.startswith(("plant.", "controller."))]
    theirs = run_in_libcosim(exported, names, scenario.stop_time)
    assert len(names) == 24      # plant: q, dq, ddq, d; controller: tau, e, s, d_hat, k1_hat, k3_hat, b3_hat, s_a
    worst = {}
    for name in names:
        assert len(theirs[name]) == scenario.step_count + 1 == 513
        worst[name] = float(np.max(np.abs(theirs[name] - ours.column(name))))
    print("\nmax |libcosim - armcosim jacobi| per signal:\n" +
          "\n".join(f"  {name:22s} {value:.3g}" for name, value in worst.items()))
    # The overrides reached libcosim: q2 starts at 0.3 and k1_hat at 7.5.
    assert theirs["plant.q[2]"][0] == 0.3 and theirs["controller.k1_hat[1]"][0] == 7.5
    # The run is not trivial: the controller works hard and the arm moves.
    assert np.max(np.abs(theirs["controller.tau[1]"])) > 50 and np.ptp(theirs["plant.q[1]"]) > 0.3
    # Same FMUs, same inputs at the same times, same step sizes: only a different stepping
    # could leave a difference, and 1e-9 is far below any signal's scale here (1e-2 to 1e2).
    assert max(worst.values()) <= 1e-9, worst


def _other_tools_snippets() -> list[tuple[str, str]]:
    """(language, code) of each top-level block of docs/other-tools.md, in order, up to the section
    "Ecos and FMI 3.0": its blocks reproduce a failure of Ecos (an exit 1 and a silent garbage run),
    not a use of our FMUs that must succeed."""
    section = OTHER_TOOLS.read_text().split("\n## Ecos and FMI 3.0\n")[0]
    return re.findall(r"^```(sh|python)\n(.*?)^```", section, flags=re.S | re.M)


# Slow (five fresh processes, libcosim's and fmpy's runs of 1 s): the libcosim run of the exported SSP is
# checked in the default run by test_libcosim_run_of_the_ssp_matches_our_jacobi_master, the export and
# armcosim's run of it by test_ssp_import.py.
@pytest.mark.slow
def test_other_tools_snippets_run(fmu_dir, tmp_path):
    pytest.importorskip("libcosimpy", reason="libcosimpy (test extra) runs the libcosim snippets of docs/other-tools.md")
    (tmp_path / "fmus").mkdir()
    for fmu in fmu_dir.glob("*.fmu"):
        (tmp_path / "fmus" / fmu.name).symlink_to(fmu)
    (tmp_path / "scenarios").symlink_to(ROOT / "scenarios")
    bin_dir = Path(sys.executable).parent                 # armcosim and fmpy live beside this Python
    env = dict(os.environ, PATH=f"{bin_dir}{os.pathsep}{os.environ.get('PATH', '')}",
               XDG_CACHE_HOME=str(tmp_path / "cache"))       # a snippet that builds must not touch ~/.cache
    snippets = _other_tools_snippets()
    assert [language for language, _ in snippets] == ["sh", "sh", "python", "python", "sh"]
    out = []
    for language, code in snippets:
        command = ["bash", "-euo", "pipefail", "-c", code] if language == "sh" else [sys.executable, "-c", code]
        done = subprocess.run(command, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
        assert done.returncode == 0, f"docs/other-tools.md {language} snippet failed:\n{code}\n{done.stderr}"
        out.append(done.stdout)
    assert "tau[1]" in out[0] and "N.m" in out[0] and (tmp_path / "fmus" / "paper.ssp").is_file()
    assert out[1].startswith("paper: 1000 steps of 0.001 s, gauss-seidel")      # the SSP run by armcosim
    assert re.search(r"q1\(0\) = 0\.0, q1\(1 s\) = -?\d+\.\d+ rad, 1001 samples", out[2]), out[2]
    assert out[3].startswith("q(1 s) =")
    # --fmu-dir fmus: no FMU built elsewhere (the cache holds only the master's C step loop, step-loop/)
    assert not (tmp_path / "cache" / "armcosim" / "fmus").exists()
    with open(tmp_path / "controller_output.csv") as table:
        header, *rows = table.read().splitlines()
    assert header.split(",")[:3] == ['"time"', '"tau[1]"', '"tau[2]"'] and len(rows) == 1001
    # Joint 1 is held 0.1 rad below its reference: the controller pushes it up, so tau1 > 0.
    assert float(rows[-1].split(",")[1]) > 0
    # The numbers the text quotes at 1 s, rounded to the unit as printed there (0.5).
    tau1, d_hat1 = float(rows[-1].split(",")[1]), float(rows[-1].split(",")[5])
    assert abs(tau1 - 3253) <= 0.5 and abs(d_hat1 + 592) <= 0.5
    assert tau1 > 1.5 * float(rows[500].split(",")[1])            # and it keeps growing (about linearly)


def test_other_tools_native_host_environment_resolves():
    # The indented block of docs/other-tools.md (tagged placeholder: PY is the reader's): with PY set to
    # this Python, the three paths must exist.
    import sysconfig

    if not sysconfig.get_config_var("Py_ENABLE_SHARED"):
        pytest.skip("this Python has no shared libpython, which a native host needs (docs/other-tools.md)")
    section = OTHER_TOOLS.read_text()
    (block,) = re.findall(r"^  ```sh[^\n]*\n(.*?)^  ```", section, flags=re.S | re.M)
    script = re.sub(r"^\s*PY=.*$", f"PY={sys.executable}", block, count=1, flags=re.M)
    script += '\nprintf "%s\\n%s\\n%s\\n" "$LD_PRELOAD" "$PYTHONHOME" "$PYTHONPATH"\n'
    done = subprocess.run(["bash", "-euo", "pipefail", "-c", script], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    preload, home, path = done.stdout.split("\n")[:3]
    assert Path(preload).is_file() and "libpython3" in Path(preload).name
    assert (Path(home) / "lib").is_dir() and (Path(path) / "numpy" / "__init__.py").is_file()
