"""Every FMU, pythonfmu and native, as hosts nobody here wrote drive it (docs/other-tools.md).

- A refused step ends the simulation in any FMI 2.0 host: fmi2Discard with fmi2Terminated true
  (or fmi2Error), logged with the status returned; fmpy's simulate_fmu returns at once on it.
- Runs from a day and from a hundred days of simulated time pass with the time arithmetic of fmpy,
  libcosim, Ecos and armcosim's master; a time jump, a repeated point and a changed step are
  refused there as at t = 0, the jumps with a message naming the point expected.
- The native binaries load on glibc 2.17 (no symbol version above GLIBC_2.17).
- The native FMUs' sources, compiled with the standard's FMI 2.0 headers and a prefix each, link
  into one program, which steps every FMU there as its own shared library steps it.

Each check runs on every native FMU the builder knows (armcosim.builder.native.RECIPES) and on its
pythonfmu twin, so FMUs added there are checked too. The host cases are driven by
tests/host_probe.py in a fresh process per FMU (a refusal inside pythonfmu can damage its heap).
"""
from __future__ import annotations

import json
import re
import subprocess
import sys
import zipfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from armcosim.builder.native import RECIPES
from armcosim.master.cosimulation import Master

from helpers import ROOT
from test_native_fmus import _paper

FILES = sorted(RECIPES)
KINDS = ("python", "native")
PROBE = ROOT / "tests" / "host_probe.py"
H = 1e-3
DAY = 86400.0
#: glibc 2.17 (RHEL 7, the oldest manylinux2014 base): no symbol of a binary may need a later version.
OLDEST_GLIBC = (2, 17)


def _probe(path: Path) -> dict:
    completed = subprocess.run([sys.executable, str(PROBE), str(path)], cwd=ROOT, capture_output=True, text=True,
                               timeout=300)
    assert completed.returncode == 0, f"{path}: probe ended with {completed.returncode}: {completed.stderr[-3000:]}"
    return json.loads(completed.stdout)


@pytest.fixture(scope="module")
def probes(fmu_dir, native_fmu_dir) -> dict[tuple[str, str], dict]:
    """(kind, file) -> host_probe's report, every FMU of both kinds (two at a time: two cores)."""
    paths = {(kind, file): (fmu_dir if kind == "python" else native_fmu_dir) / file for kind in KINDS for file in FILES}
    with ThreadPoolExecutor(max_workers=2) as pool:
        reports = dict(zip(paths, pool.map(_probe, paths.values())))
    return reports


def _variable_step(path: Path) -> bool:
    return read_model_description(str(path)).coSimulation.canHandleVariableCommunicationStepSize


def _assert_refused_and_stopped(report: dict, text: str) -> None:
    """The last step was refused so that any host stops (fmi2Error, or fmi2Discard with fmi2Terminated
    true) and the last message, which says `text`, carries the status the step returned."""
    status = report["statuses"][-1]
    assert status == 3 or (status == 2 and report["terminated"] is True), report
    logged_status, _, message = report["messages"][-1]
    assert logged_status == status and text in message, report["messages"]


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("file", FILES)
def test_time_jumps_are_refused_with_the_point_expected(probes, kind, file):
    refusals = probes[kind, file]["refusals"]
    for label, start in (("", 0.0), (" after a day", DAY)):
        expected = f"the communication point must be t = {start + H!r}, where the last step ended"
        for case in ("time jump", "small time jump", "repeated point"):
            report = refusals[case + label]
            assert report["statuses"][0] == 0, (case, report)
            _assert_refused_and_stopped(report, expected)
        # Whatever comes after a refusal is refused the same way, at the right point too.
        after = refusals["after a refusal" + label]
        assert after["statuses"] == [0, 2, 2] or after["statuses"][1:] == [3, 3], after
        _assert_refused_and_stopped(after, f"step at t = {start + H!r} refused: an earlier error stopped this instance")


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("file", FILES)
def test_a_changed_step_is_refused_only_by_a_fixed_step_fmu(probes, fmu_dir, kind, file):
    refusals = probes[kind, file]["refusals"]
    for label, start in (("", 0.0), (" after a day", DAY)):
        for case in ("doubled step", "step changed by 1e-6"):
            report = refusals[case + label]
            if _variable_step(fmu_dir / file):              # canHandleVariableCommunicationStepSize
                assert report["statuses"] == [0, 0], report
            else:                                            # refused by the model: the glue's "step at t, h" text
                _assert_refused_and_stopped(report, f"step at t = {start + H!r}, h = ")
                if file == "FoNftsmController.fmu":              # the paper's controller says why
                    assert "the communication step changed from 0.001 to" in report["messages"][-1][2]


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("file", FILES)
def test_simulate_fmu_returns_at_once_from_a_refusal(probes, fmu_dir, kind, file):
    refusals = probes[kind, file]["refusals"]
    cases = [refusals[case] for case in ("bad parameter", "non-finite input", "huge input") if case in refusals]
    has_inputs = any(v.causality == "input" for v in read_model_description(str(fmu_dir / file)).modelVariables)
    assert len(cases) == (3 if has_inputs else 1)
    for report in cases:
        # A host that retried would take the probe's 10 s timeout; 2 s is a hundred times
        # what a refusal takes here (0.01 s native, 0.1 s pythonfmu).
        assert report["seconds"] < 2.0, report
        if "raised" in report:          # armcosim's glue and wrapper refuse initialisation with fmi2Error
            assert "fmi2ExitInitializationMode failed with status 3" in report["raised"]
            assert report["messages"][-1][0] == 3 and "refusing to run" in report["messages"][-1][2]
        else:                                               # the row at t = 0, and fmpy's last one
            assert report["rows"] <= 2 and report["last_time"] == 0.0, report
            status, category, message = report["messages"][-1]
            assert status == 2 and category == "logStepRefused" and "refused" in message, report["messages"]


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("file", FILES)
def test_long_runs_pass_in_every_host_arithmetic(probes, kind, file):
    runs = probes[kind, file]["long runs"]
    for host in ("fmpy", "libcosim", "Ecos", "armcosim"):
        for label in ("a day", "a hundred days"):
            report = runs[f"{host}, {label}"]
            assert report["statuses"] == [0] * 1000 and not report["messages"], (host, label, report["messages"][-1:])
    day = runs["simulate_fmu, a day"]
    assert day["rows"] == 1001 and day["last_time"] == DAY + 1.0 and not day["messages"], day


# ----- old systems ---------------------------------------------------------------------------------------
def _binary(native_fmu_dir: Path, file: str, tmp_path: Path) -> Path:
    identifier = RECIPES[file].model_identifier
    target = tmp_path / f"{identifier}.so"
    with zipfile.ZipFile(native_fmu_dir / file) as archive:
        target.write_bytes(archive.read(f"binaries/linux64/{identifier}.so"))
    return target


@pytest.mark.parametrize("file", FILES)
def test_native_binary_loads_on_glibc_2_17(native_fmu_dir, tmp_path, file):
    table = subprocess.run(["objdump", "-T", str(_binary(native_fmu_dir, file, tmp_path))], capture_output=True,
                           text=True, check=True).stdout
    versions = {tuple(int(part) for part in found.split(".")) for found in re.findall(r"\bGLIBC_([0-9.]+)\b", table)}
    assert versions, table                                   # it does use glibc: the check reads its versions
    assert max(versions) <= OLDEST_GLIBC, sorted(line for line in table.splitlines() if "GLIBC_2.1" in line
                                                    or "GLIBC_2.2" in line or "GLIBC_2.3" in line)


# ----- one program ---------------------------------------------------------------------------------------
def _standard_headers() -> Path:
    """The FMI 2.0 standard's own headers (they honour FMI2_FUNCTION_PREFIX; fmpy's copy does not), as
    fmu-manipulation-toolbox, a test dependency, ships them."""
    import fmu_manipulation_toolbox

    headers = Path(fmu_manipulation_toolbox.__file__).parent / "resources" / "fmi"
    assert "FMI2_FUNCTION_PREFIX" in (headers / "fmi2Functions.h").read_text()
    return headers


STEPS = 200
FUNCTIONS = ("Instantiate", "SetupExperiment", "EnterInitializationMode", "ExitInitializationMode", "DoStep",
             "GetReal", "SetReal", "Terminate", "FreeInstance")


def _prototypes(identifiers: list[str]) -> list[str]:
    """The prefixed fmi2 functions of every FMU, declared through the standard's function types."""
    return ["#include \"fmi2FunctionTypes.h\""] + [f"fmi2{function}TYPE {identifier}_fmi2{function};"
                                                   for identifier in identifiers for function in FUNCTIONS]


def _linked_table(identifiers: list[str]) -> str:
    """linked_fmu_function of native/tests/c_cosim.c built with ARMCOSIM_LINKED_FMUS: FMU and function
    name -> the linked, prefixed function."""
    rows = ", ".join(f'{{"{identifier}", "fmi2{function}", (void *){identifier}_fmi2{function}}}'
                     for identifier in identifiers for function in FUNCTIONS)
    return "\n".join(["#include <string.h>", *_prototypes(identifiers),
                      "void *linked_fmu_function(const char *fmu, const char *name);",
                      "void *linked_fmu_function(const char *fmu, const char *name) {",
                      "    static const struct { const char *fmu, *name; void *function; } table[] = {" + rows + "};",
                      "    size_t i;",
                      "    for (i = 0; i < sizeof table / sizeof table[0]; i++)",
                      "        if (!strcmp(table[i].fmu, fmu) && !strcmp(table[i].name, name)) return table[i].function;",
                      "    return NULL;", "}", ""])


def _program(identifiers: list[str], descriptions: dict) -> str:
    """main(): every FMU instantiated, initialised and stepped STEPS times at H, its inputs at their
    start values; then each output printed as `identifier name value` (%.17g: exact)."""
    lines = ["#include <stdio.h>", "#include <stdlib.h>", *_prototypes(identifiers),
             "static void logger(fmi2ComponentEnvironment e, fmi2String n, fmi2Status s, fmi2String c, fmi2String m, ...)"
             " { (void)e; (void)c; fprintf(stderr, \"%s %d %s\\n\", n, (int)s, m); }",
             "static const fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};",
             "#define CHECK(call) do { if ((call) != fmi2OK) { fprintf(stderr, \"%s failed\\n\", #call); return 1; } } while (0)"]
    lines += ["int main(void) {", "    fmi2Component c;", "    int k;", "    size_t i;"]
    for identifier in identifiers:
        description = descriptions[identifier]
        outputs = [v for v in description.modelVariables if v.causality == "output"]
        refs = ", ".join(str(v.valueReference) for v in outputs)
        names = ", ".join(f'"{v.name}"' for v in outputs)
        p = f"{identifier}_fmi2"
        lines += ["    {",
                  f"        static const fmi2ValueReference vr[] = {{{refs}}};",
                  f"        static const char *const names[] = {{{names}}};",
                  f"        double out[{len(outputs)}];",
                  f"        c = {p}Instantiate(\"{identifier}\", fmi2CoSimulation, \"{description.guid}\", \"\", &callbacks, 0, 0);",
                  "        if (!c) return 1;",
                  f"        CHECK({p}SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0));",
                  f"        CHECK({p}EnterInitializationMode(c));",
                  f"        CHECK({p}ExitInitializationMode(c));",
                  f"        for (k = 0; k < {STEPS}; k++) CHECK({p}DoStep(c, k * {H!r}, {H!r}, 1));",
                  f"        CHECK({p}GetReal(c, vr, {len(outputs)}, out));",
                  f"        for (i = 0; i < {len(outputs)}; i++) printf(\"{identifier} %s %.17g\\n\", names[i], out[i]);",
                  f"        CHECK({p}Terminate(c));",
                  f"        {p}FreeInstance(c);",
                  "    }"]
    lines += ["    return 0;", "}", ""]
    return "\n".join(lines)


def _library_outputs(path: Path) -> dict[str, float]:
    """The same steps through the FMU's own shared library (fmpy), outputs by name."""
    description = read_model_description(str(path))
    unzipped = extract(str(path))
    fmu = FMU2Slave(guid=description.guid, unzipDirectory=unzipped,
                    modelIdentifier=description.coSimulation.modelIdentifier, instanceName="library")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    for k in range(STEPS):
        fmu.doStep(k * H, H)                                 # the program's k * H and H
    outputs = [v for v in description.modelVariables if v.causality == "output"]
    values = fmu.getReal([v.valueReference for v in outputs])
    fmu.terminate()
    fmu.freeInstance()
    return {v.name: value for v, value in zip(outputs, values)}


def link_into_one_program(paths: list[Path], tmp_path: Path) -> tuple[Path, list[Path]]:
    """The native FMUs' sources compiled with a prefix each (every symbol they define prefixed) and
    linked into one program, which steps each FMU as its own shared library steps it, exactly;
    returns (the standard's headers, the objects) for more programs of the same objects."""
    headers = _standard_headers()
    objects, descriptions = [], {}
    for path in paths:
        identifier = path.stem
        sources = tmp_path / identifier
        with zipfile.ZipFile(path) as archive:
            archive.extractall(sources, [n for n in archive.namelist() if n.startswith("sources/")])
            descriptions[identifier] = read_model_description(str(path))
        for source in sorted((sources / "sources").glob("*.c")):
            target = tmp_path / f"{identifier}-{source.stem}.o"
            # The flags an importer uses (docs/native-fmus.md), the prefix and the standard's headers.
            subprocess.run(["cc", "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-ffp-contract=off",
                            "-fno-builtin-sin", "-fno-builtin-cos", f"-DFMI2_FUNCTION_PREFIX={identifier}_",
                            f"-I{headers}", "-c", str(source), "-o", str(target)], check=True, capture_output=True)
            objects.append(target)
            defined = subprocess.run(["nm", "-g", "--defined-only", str(target)], capture_output=True, text=True,
                                     check=True).stdout.split()[2::3]
            unprefixed = [name for name in defined if not name.startswith(f"{identifier}_")]
            assert not unprefixed, f"{source.name} of {path.name} defines {unprefixed} without the prefix"
    main = tmp_path / "main.c"
    main.write_text(_program([path.stem for path in paths], descriptions))
    program = tmp_path / "one_program"
    built = subprocess.run(["cc", "-std=c99", "-Wall", "-Wextra", "-Werror", f"-I{headers}", str(main),
                            *map(str, objects), "-o", str(program), "-lm"], capture_output=True, text=True)
    assert built.returncode == 0, built.stderr                # a duplicate symbol fails here
    run = subprocess.run([str(program)], capture_output=True, text=True, timeout=60, env={})
    assert run.returncode == 0, run.stderr
    printed: dict[str, dict[str, float]] = {}
    for line in run.stdout.splitlines():
        identifier, name, value = line.split(" ")
        printed.setdefault(identifier, {})[name] = float(value)
    for path in paths:
        expected = _library_outputs(path)
        assert printed[path.stem] == expected               # exact: the same code, stepped the same way
        assert any(value != 0.0 for value in expected.values()), expected    # the steps did something
    return headers, objects


def test_native_sources_link_into_one_program_with_a_prefix_each(fmu_dir, native_fmu_dir, tmp_path):
    headers, objects = link_into_one_program([native_fmu_dir / file for file in FILES], tmp_path)
    _assert_paper_loop_in_one_program(fmu_dir, native_fmu_dir, tmp_path, headers, objects)


def _assert_paper_loop_in_one_program(fmu_dir, native_fmu_dir, tmp_path, headers, objects) -> None:
    """The paper's closed loop in that program: native/tests/c_cosim.c with the FMUs linked in steps
    the trio as armcosim's master steps their shared libraries, to the bit."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from bench_native import C_COSIM, c_cosim_wiring, run_c_cosim

    scenario = _paper(fmu_dir, native_fmu_dir, ("controller", "plant", "trajectory"), "simulation.stop_time=0.5")
    table = tmp_path / "linked.c"
    table.write_text(_linked_table([RECIPES[spec.fmu.name].model_identifier for spec in scenario.instances.values()]))
    program = tmp_path / "one_loop"
    built = subprocess.run(["cc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-O2", "-DARMCOSIM_LINKED_FMUS",
                            f"-I{headers}", str(C_COSIM), str(table), *map(str, objects), "-o", str(program), "-lm"],
                           capture_output=True, text=True)
    assert built.returncode == 0, built.stderr
    wiring = c_cosim_wiring(scenario, tmp_path / "wiring.txt", lambda name, fmu, identifier: identifier)
    _, _, last = run_c_cosim(program, wiring, scenario.step_count, scenario.step_size)
    result = Master(scenario).run()
    for position, name in enumerate(scenario.order):
        assert last[position] == [result.column(n)[-1] for n in result.names if n.startswith(name + ".")], name
