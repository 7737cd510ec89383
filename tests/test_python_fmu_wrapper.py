"""armcosim's own FMI 2.0 wrapper for the Python FMUs (native/python_wrapper, builder/python_wrapper.py)
in hosts with no Python, under a memory checker, and the fallback to pythonfmu's binary where no C
compiler is found. tests/test_conformance.py puts the wrapped FMUs through the standard's forbidden
call sequences."""
from __future__ import annotations

import re
import shutil
import subprocess
import zipfile
from pathlib import Path

import pytest
from fmpy import read_model_description, simulate_fmu

from armcosim.builder import python_wrapper
from armcosim.builder.pythonfmu_build import build_fmu, is_stale
from armcosim.builder.recipes import RECIPES

from helpers import ROOT, SingleFmu
from test_native_fmus import CONTROLLER_OUTPUTS, _controller_signals, _fmpy_logger_restored  # noqa: F401 - autouse

C_HOST = ROOT / "native" / "tests" / "c_host.c"
H = 1e-3
#: glibc's dynamic loader's own false reports under valgrind (its word-wise strncmp of library paths)
LD_SO_SUPPRESSIONS = ROOT / "native" / "tests" / "ld_so.supp"
STEPS = 300


def _unpacked(fmu: Path, into: Path) -> tuple[Path, str]:
    """The FMU unpacked into `into`: its binary (the C host finds resources/ beside it) and GUID."""
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(into)
    identifier = read_model_description(str(fmu)).coSimulation.modelIdentifier
    return into / "binaries" / "linux64" / f"{identifier}.so", read_model_description(str(fmu)).guid


def memory_errors(report: str) -> list[str]:
    """valgrind's error reports (each with its stack) from its output."""
    paragraphs = "\n".join(re.sub(r"^==\d+== ?", "", line) for line in report.splitlines()).split("\n\n")
    return [p.strip() for p in paragraphs if re.match(r"\s*(Invalid|Conditional|Use of|Mismatched|Syscall)", p)]


@pytest.fixture(scope="module")
def c_host(tmp_path_factory) -> Path:
    import fmpy

    program = tmp_path_factory.mktemp("c_host") / "c_host"
    subprocess.run([shutil.which("cc") or "gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-O2",
                    f"-I{Path(fmpy.__file__).parent / 'c-code'}", str(C_HOST), "-o", str(program), "-ldl"],
                   check=True, capture_output=True, text=True)
    return program


def test_a_c_host_with_an_empty_environment_runs_the_python_controller(fmu_dir, c_host, tmp_path):
    # env -i: no PYTHONHOME, PYTHONPATH or LD_PRELOAD; the wrapper loads the libpython recorded in the
    # FMU and finds numpy in the site-packages of the Python that built it. Its torques must be the
    # same doubles as the same FMU's in fmpy (a Python host): one slave, one law, two hosts.
    library, guid = _unpacked(fmu_dir / "FoNftsmController.fmu", tmp_path / "unpacked")
    description = read_model_description(str(fmu_dir / "FoNftsmController.fmu"))
    vr = {v.name: v.valueReference for v in description.modelVariables}
    signals = _controller_signals()
    inputs = list(signals)
    table = [guid, "1", str(vr["variant"]), "4", str(len(inputs)), *(str(vr[n]) for n in inputs),
             str(len(CONTROLLER_OUTPUTS)), *(str(vr[n]) for n in CONTROLLER_OUTPUTS), H.hex(), str(STEPS)]
    table += [" ".join(float(signals[n][k]).hex() for n in inputs) for k in range(STEPS)]
    (tmp_path / "table.txt").write_text("\n".join(table) + "\n")
    completed = subprocess.run(["env", "-i", str(c_host), str(library), "run", str(tmp_path / "table.txt")],
                               capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert completed.returncode == 0, completed.stderr
    printed = [[float.fromhex(x) for x in line.split()] for line in completed.stdout.splitlines()]
    with SingleFmu(fmu_dir / "FoNftsmController.fmu", {"variant": 4}) as python:
        expected = [python.get(*CONTROLLER_OUTPUTS)]
        for k in range(STEPS):
            python.set_values({n: float(signals[n][k]) for n in inputs})
            python.step(k * H, H)
            expected.append(python.get(*CONTROLLER_OUTPUTS))
    assert len(printed) == STEPS + 1 and printed == expected
    assert max(abs(row[0]) for row in printed) > 10.0          # the law did act: torques of tens of N.m


THREADS_HOST = Path(__file__).with_name("python_fmus_in_threads.c")
#: each FMU's output read after 100 steps alone, its inputs at 0: the plant's first joint angle (it
#: falls under gravity and the disturbance), the controller's first torque, the reference's angle
THREAD_OUTPUTS = {"TwoLinkArm": "q[1]", "FoNftsmController": "tau[1]", "SineTrajectory": "q_ref[1]"}


def test_three_python_fmus_started_at_once_in_threads_of_a_c_host(fmu_dir, tmp_path):
    # Every FMU carries its own copy of the wrapper: the first instances of all three, from three
    # threads of a host with no Python, start one interpreter between them, and each FMU gives the
    # doubles it gives alone in fmpy.
    import fmpy

    program = tmp_path / "threads"
    subprocess.run([shutil.which("cc") or "gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-O2", "-pthread",
                    f"-I{Path(fmpy.__file__).parent / 'c-code'}", str(THREADS_HOST), "-o", str(program), "-ldl"],
                   check=True, capture_output=True, text=True)
    arguments, expected = [], []
    for name, output in THREAD_OUTPUTS.items():
        library, guid = _unpacked(fmu_dir / f"{name}.fmu", tmp_path / name)
        vr = {v.name: v.valueReference for v in read_model_description(str(fmu_dir / f"{name}.fmu")).modelVariables}
        arguments += [str(library), guid, (tmp_path / name / "resources").as_uri(), str(vr[output])]
        with SingleFmu(fmu_dir / f"{name}.fmu") as alone:
            for k in range(100):
                alone.step(k * H, H)
            expected.append((100, alone.get(output)[0]))
    completed = subprocess.run(["env", "-i", str(program), *arguments], capture_output=True, text=True, timeout=120)
    assert completed.returncode == 0, completed.stderr
    printed = [(int(steps), float.fromhex(value)) for steps, value in map(str.split, completed.stdout.splitlines())]
    assert printed == expected and len({value for _, value in printed}) == 3


FMI3_HOST = Path(__file__).with_name("fmi3_c_host.c")


def test_a_c_host_with_an_empty_environment_runs_the_fmi3_python_plant_from_its_start_time(python_fmi3_dir,
                                                                                          tmp_path):
    # The FMI 3.0 plant from t = 1 s (pythonfmu3's own binary started every run at 0 and refused
    # this first step as a time jump) under env -i, 200 steps: q equal to the bit to the same FMU's
    # in fmpy, and moved from its start (gravity and the disturbance act on it).
    import fmpy
    from fmpy.fmi3 import FMU3Slave

    program = tmp_path / "fmi3_host"
    subprocess.run([shutil.which("cc") or "gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-O2",
                    f"-I{Path(fmpy.__file__).parent / 'c-code'}", str(FMI3_HOST), "-o", str(program), "-ldl"],
                   check=True, capture_output=True, text=True)
    fmu = python_fmi3_dir / "TwoLinkArm.fmu"
    description = read_model_description(str(fmu))
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(tmp_path / "unpacked")
    q = next(v for v in description.modelVariables if v.name == "q")
    library = tmp_path / "unpacked" / "binaries" / "x86_64-linux" / "TwoLinkArm.so"
    completed = subprocess.run(["env", "-i", str(program), str(library), description.instantiationToken,
                                f"{tmp_path / 'unpacked' / 'resources'}/", "1.0", H.hex(), "200", str(q.valueReference),
                                "2"], capture_output=True, text=True, timeout=120)
    assert completed.returncode == 0, completed.stderr
    printed = [float.fromhex(line) for line in completed.stdout.split()]
    alone = FMU3Slave(guid=description.instantiationToken, unzipDirectory=str(tmp_path / "unpacked"),
                      modelIdentifier="TwoLinkArm", instanceName="alone")
    alone.instantiate()
    alone.enterInitializationMode(startTime=1.0)
    alone.exitInitializationMode()
    for k in range(200):
        alone.doStep(1.0 + k * H, H)
    expected = alone.getFloat64([q.valueReference], 2)
    alone.terminate()
    alone.freeInstance()
    assert printed == list(expected) and printed != [0.0, 0.0]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["TwoLinkArm", "FoNftsmController", "SineTrajectory"])
def test_the_wrapper_frees_every_block_it_allocates_under_valgrind(fmu_dir, c_host, tmp_path, name):
    # c_host's cycles: instantiate, initialise, step, save and restore the state, terminate, free.
    # The embedded interpreter is never finalised (numpy cannot start twice), so its own blocks stay
    # reachable (valgrind calls them "possibly lost": CPython points inside its objects); what the
    # wrapper owns must not be lost: nothing definitely or indirectly lost, no invalid read, write
    # or free anywhere, and no use of an uninitialised value in the FMU's library (CPython's own,
    # in maybe_small_long of a fresh int, valgrind-python.supp's known false alarms, are let be). PYTHONMALLOC=malloc: every Python object is a
    # block valgrind sees. That nothing grows per cycle is measured by resident memory over 10,000
    # cycles in benchmarks/bench_python_fmu_cycles.py (valgrind's count of blocks in use still moves
    # while the interpreter's caches fill).
    library, guid = _unpacked(fmu_dir / f"{name}.fmu", tmp_path / "unpacked")
    cycles = 20
    completed = subprocess.run(["env", "-i", "PYTHONMALLOC=malloc", shutil.which("valgrind"), f"--suppressions={LD_SO_SUPPRESSIONS}",
                                "--leak-check=full",
                                str(c_host), str(library), "cycles", str(cycles), guid],
                               capture_output=True, text=True, timeout=900)
    report = completed.stderr
    assert completed.returncode == 0 and f"{cycles} cycles" in completed.stdout, report[-3000:]
    assert re.search(r"definitely lost: 0 bytes in 0 blocks", report), report[-3000:]
    assert re.search(r"indirectly lost: 0 bytes in 0 blocks", report), report[-3000:]
    errors = memory_errors(report)
    assert not [e for e in errors if not e.startswith(("Conditional", "Use of")) or library.name in e.splitlines()[1]], \
        errors


@pytest.mark.slow
def test_the_fmi3_wrapper_loses_nothing_and_makes_no_memory_error_under_valgrind(python_fmi3_dir, tmp_path):
    # The FMI 3.0 controller in tests/fmi3_c_host.c (instantiate, initialise, 50 steps, get the
    # torques, terminate, free), judged as the FMI 2.0 cycles above.
    import fmpy

    program = tmp_path / "fmi3_host"
    subprocess.run([shutil.which("cc") or "gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-O2",
                    f"-I{Path(fmpy.__file__).parent / 'c-code'}", str(FMI3_HOST), "-o", str(program), "-ldl"],
                   check=True, capture_output=True, text=True)
    fmu = python_fmi3_dir / "FoNftsmController.fmu"
    description = read_model_description(str(fmu))
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(tmp_path / "unpacked")
    tau = next(v for v in description.modelVariables if v.name == "tau")
    library = tmp_path / "unpacked" / "binaries" / "x86_64-linux" / "FoNftsmController.so"
    completed = subprocess.run(["env", "-i", "PYTHONMALLOC=malloc", shutil.which("valgrind"), f"--suppressions={LD_SO_SUPPRESSIONS}",
                                "--leak-check=full",
                                str(program), str(library), description.instantiationToken,
                                f"{tmp_path / 'unpacked' / 'resources'}/", "0.0", H.hex(), "50",
                                str(tau.valueReference), "2"], capture_output=True, text=True, timeout=900)
    report = completed.stderr
    assert completed.returncode == 0 and len(completed.stdout.split()) == 2, report[-3000:]
    assert re.search(r"definitely lost: 0 bytes in 0 blocks", report), report[-3000:]
    assert re.search(r"indirectly lost: 0 bytes in 0 blocks", report), report[-3000:]
    errors = memory_errors(report)
    assert not [e for e in errors if not e.startswith(("Conditional", "Use of")) or library.name in e.splitlines()[1]], \
        errors


def test_without_a_c_compiler_the_fmu_keeps_pythonfmus_binary_and_says_so(fmu_dir, tmp_path, monkeypatch, capsys):
    import pythonfmu

    recipe = RECIPES["TwoLinkArm.fmu"]
    monkeypatch.setenv("CC", str(tmp_path / "no-such-compiler"))
    monkeypatch.setenv("PATH", str(tmp_path))                 # no cc, gcc or clang anywhere
    python_wrapper._notice_fallback.cache_clear()
    fmu = build_fmu(recipe, tmp_path / "fmus")
    assert python_wrapper.FALLBACK_NOTICE in capsys.readouterr().err
    shipped = Path(pythonfmu.__file__).parent / "resources" / "binaries" / "linux64" / "libpythonfmu-export.so"
    with zipfile.ZipFile(fmu) as archive:
        assert archive.read(f"binaries/linux64/{recipe.model_identifier}.so") == shipped.read_bytes()
        assert python_wrapper.SETTINGS_ENTRY not in archive.namelist()
    # it still runs in a Python host (with the old limits, fmi-notes.md): the same slave, so the same
    # doubles as the FMU with armcosim's wrapper, from q0 = (0.2, 0.1) under gravity and the disturbance
    def run(path: Path):
        return simulate_fmu(str(path), stop_time=0.05, step_size=H, output=["q[1]", "q[2]"],
                            start_values={"q0[1]": 0.2, "q0[2]": 0.1})

    fallback, wrapped = run(fmu), run(fmu_dir / recipe.file_name)
    assert fallback["q[1]"][0] == 0.2 and fallback["q[2]"][0] == 0.1 and fallback["q[1]"][-1] != 0.2
    assert fallback.tobytes() == wrapped.tobytes()
    # the FMI 3.0 FMU keeps pythonfmu3's binary the same way
    import pythonfmu3

    fmu3 = build_fmu(recipe, tmp_path / "fmus3", fmi3=True)
    shipped3 = Path(pythonfmu3.__file__).parent / "resources" / "binaries" / "x86_64-linux" / "libpythonfmu-export.so"
    with zipfile.ZipFile(fmu3) as archive:
        assert archive.read(f"binaries/x86_64-linux/{recipe.model_identifier}.so") == shipped3.read_bytes()
        assert python_wrapper.SETTINGS_ENTRY not in archive.namelist()
    # a compiler found later makes the FMUs stale: the next build puts armcosim's wrapper in
    monkeypatch.undo()
    assert is_stale(fmu, recipe) and is_stale(fmu3, recipe, fmi3=True)


def test_the_built_fmus_carry_the_wrapper_and_the_settings_it_reads(fmu_dir):
    for name in ("TwoLinkArm", "FoNftsmController", "SineTrajectory"):
        with zipfile.ZipFile(fmu_dir / f"{name}.fmu") as archive:
            settings = dict(line.split(" ", 1) for line in archive.read(python_wrapper.SETTINGS_ENTRY).decode()
                            .splitlines() if not line.startswith("sitedir "))
            module = archive.read("resources/slavemodule.txt").decode().strip()
        assert settings["guid"] == read_model_description(str(fmu_dir / f"{name}.fmu")).guid
        assert settings["module"] == module and settings["class"] == name
        assert Path(settings["libpython"]).is_file()
