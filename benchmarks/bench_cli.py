"""Whole processes, armcosim's CLI against Ecos's on the same FMUs: `python benchmarks/bench_cli.py`.

`armcosim run SCENARIO --figures none --no-build` (10 s of the paper at h = 1 ms: interpreter,
imports, FMUs, 10,000 steps, a 5 MB result.csv, run.json, index.html) against `ecos simulate` of the
SSP package that `armcosim export-ssp` writes for the same scenario (Ecos's command line, from
`pip install ecospy tbb`; it steps Jacobi and writes its own CSV), for the native FMUs (paper-native)
and the pythonfmu FMUs (paper; the ecos binary then needs libpython preloaded, PYTHONHOME and
PYTHONPATH, docs/other-tools.md). Each repeat runs the four commands in an order rotated from one
repeat to the next; the table gives median wall times and the ratios, each the median of one
repeat's ratios, of wall time and of CPU time (the process and its children: what the load disturbs
less). Targets: paper-native at most 1.5 times Ecos's process, paper at most 1.0.
It also times, in this process, the result.csv of the paper-native run written again by ResultWriter
with its rows formatted in C (master/csv_rows.c) and in Python ("%.17g"), CPU time, and checks that the
two files are the same bytes. `--other PATH` times another installation's `armcosim` script beside (e.g. the tree before a change,
installed in its own environment) on the same FMUs.
"""
from __future__ import annotations

import argparse
import importlib.util
import os
import resource
import statistics
import subprocess
import sys
import sysconfig
import tempfile
import time
from pathlib import Path

import numpy

ROOT = Path(__file__).resolve().parents[1]


def load() -> str:
    return " ".join(f"{value:.2f}" for value in os.getloadavg())


def ecos_binary() -> Path | None:
    spec = importlib.util.find_spec("ecospy")            # not imported: it needs TBB on LD_LIBRARY_PATH
    if spec is None:
        return None
    binary = Path(spec.origin).parent / "binaries" / "ecos"
    binary.chmod(binary.stat().st_mode | 0o111)
    return binary


def timed(command: list[str], cwd: Path, env: dict[str, str]) -> tuple[float, float]:
    """(wall time, CPU time of the process and its children) of one command."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    started = time.perf_counter()
    subprocess.run(command, cwd=cwd, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - started
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--fmu-dir", type=Path, help="built FMUs (default: built into a temporary directory)")
    parser.add_argument("--other", type=Path, metavar="PATH", help="another armcosim script to time beside")
    args = parser.parse_args()
    ecos = ecos_binary()
    if ecos is None:
        print("ecospy is not installed (pip install ecospy tbb): nothing to compare with")
        return 1
    from armcosim.builder.native import ensure_native_built

    work = Path(tempfile.mkdtemp(prefix="bench_cli_"))
    fmu_dir = (args.fmu_dir or work / "fmus").resolve()
    ensure_native_built(fmu_dir)
    armcosim = str(Path(sys.executable).with_name("armcosim"))
    lib = Path(sys.prefix) / "lib"
    python_env = {"LD_PRELOAD": f"{sysconfig.get_config_var('LIBDIR')}/{sysconfig.get_config_var('INSTSONAME')}",
                  "PYTHONHOME": sys.base_prefix, "PYTHONPATH": os.path.dirname(os.path.dirname(numpy.__file__))}
    commands = {}
    for name in ("paper-native", "paper"):
        ssp = work / f"{name}.ssp"
        subprocess.run([armcosim, "export-ssp", name, "--fmu-dir", str(fmu_dir), "--no-build", "-o", str(ssp)],
                       check=True, capture_output=True)
        (work / name).mkdir()
        for label, script in (("armcosim", armcosim), ("other", args.other)):
            if script is not None:
                commands[f"{label} run {name}"] = (
                    [str(script), "run", name, "--figures", "none", "--fmu-dir", str(fmu_dir), "--no-build", "-q",
                     "--out", str(work / name / label)], work, dict(os.environ))
        ecos_env = {"PATH": os.environ.get("PATH", ""), "LD_LIBRARY_PATH": str(lib),
                    **(python_env if name == "paper" else {})}
        commands[f"ecos simulate ({name} FMUs)"] = (
            [str(ecos), "simulate", "--path", str(ssp), "--stopTime", "10", "--stepSize", "0.001", "-l", "warn"],
            work / name, ecos_env)
    print(f"armcosim CLI against Ecos's CLI, whole processes, 10 s at h = 1 ms: medians of {args.repeats}")
    print(f"machine: {os.cpu_count()} CPUs, Python {sys.version.split()[0]}; load average at the start {load()}")
    labels = list(commands)
    for label in labels:                                   # warm-up: caches, the C step loop compiled
        timed(*commands[label])
    samples = []
    for repeat in range(args.repeats):
        order = labels[repeat % len(labels):] + labels[:repeat % len(labels)]
        samples.append({label: timed(*commands[label]) for label in order})
    width = max(map(len, labels)) + 2
    print(f"{'':<{width}}{'wall':>8}  {'CPU':>8}")
    for label in labels:
        wall, cpu = (statistics.median(s[label][which] for s in samples) for which in (0, 1))
        print(f"{label:<{width}}{wall:8.3f}  {cpu:8.3f} s")

    def ratio(script: str, name: str, which: int) -> float:
        return statistics.median(s[f"{script} run {name}"][which] / s[f"ecos simulate ({name} FMUs)"][which]
                                 for s in samples)

    print("ratios (medians of each repeat's ratio), wall and CPU time:")
    for script in ("armcosim", "other") if args.other is not None else ("armcosim",):
        for name, target in (("paper-native", "target <= 1.5"), ("paper", "target <= 1.0")):
            label = f"{script} run {name} / ecos simulate"
            print(f"  {label:<44}{ratio(script, name, 0):6.2f}  {ratio(script, name, 1):6.2f}  "
                  + (target if script == "armcosim" else str(args.other)))
    writer_cpu(work / "paper-native" / "armcosim" / "result.csv", args.repeats)
    print(f"load average at the end {load()}")
    return 0


def writer_cpu(result_csv: Path, repeats: int) -> None:
    """result_csv's rows written again through ResultWriter in 1024-row blocks, C rows against Python's."""
    from armcosim.master.result import ResultWriter

    header = result_csv.read_text().split("\n", 1)[0].split(",")
    table = numpy.loadtxt(result_csv, delimiter=",", skiprows=1)
    spent: dict[bool, list[float]] = {True: [], False: []}
    written: dict[bool, bytes] = {}
    for _ in range(repeats):
        for fast in (True, False):
            before = time.process_time()
            writer = ResultWriter(result_csv.with_name(f"again-{fast}.csv"), header[1:], fast_rows=fast)
            for start in range(0, len(table), 1024):
                writer.write(table[start:start + 1024, 0], table[start:start + 1024, 1:])
            path = writer.close()
            spent[fast].append(time.process_time() - before)
            written[fast] = path.read_bytes()
    c_rows, python_rows = (statistics.median(spent[fast]) for fast in (True, False))
    print(f"result.csv of paper-native ({table.size} values) written by ResultWriter, CPU: C rows {c_rows:.3f} s, "
          f"Python rows {python_rows:.3f} s ({python_rows / c_rows:.1f}x); the same bytes: "
          f"{written[True] == written[False] == result_csv.read_bytes()}")


if __name__ == "__main__":
    sys.exit(main())
