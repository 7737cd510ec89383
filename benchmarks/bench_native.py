"""How fast the native (C) FMUs run (docs/native-fmus.md): a plain script, `python benchmarks/bench_native.py`.

It builds the pythonfmu and the native FMUs into a temporary directory and prints, as medians over
repeats:

1. the native trio's step loop in armcosim's master (the paper scenario, 10 s at h = 1 ms): wall
   time of the loop alone and its real-time factor (simulated time / wall time; required >= 100),
   beside the same loop on the pythonfmu trio;
2. the wall time of a whole `armcosim run` (a fresh process: start-up, FMU loading, the run,
   result.csv, run.json, figures) of 60 s on the native FMUs against 10 s on the Python ones
   (required: native 60 s takes no longer);
3. the native trio's step loop with no Python at all: native/tests/c_cosim.c, compiled here,
   steps the three shared libraries Gauss-Seidel in the scenario's order through their FMI
   functions; its last outputs must equal the master's last row bit for bit;
4. the bit-for-bit check of the two loops of 1 (every output, every step).
"""
from __future__ import annotations

import argparse
import os
import resource
import zipfile
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from armcosim.builder.native import ensure_native_built  # noqa: E402
from armcosim.application.scenario_files import load_scenario  # noqa: E402
from armcosim.master.cosimulation import Master  # noqa: E402

PAPER, PAPER_NATIVE = ROOT / "scenarios" / "paper.toml", ROOT / "scenarios" / "paper-native.toml"
C_COSIM = ROOT / "native" / "tests" / "c_cosim.c"


class CpuTimedMaster(Master):
    """The master unchanged, plus wall and CPU time of its step loop: from the end of the last
    instantiation (the initial exchange and every step) to the start of release."""

    def _instantiate(self, *args, **kwargs) -> None:
        super()._instantiate(*args, **kwargs)
        self.loop_start, self.cpu_start = time.perf_counter(), time.process_time()

    def _release(self) -> None:
        self.loop_time = time.perf_counter() - self.loop_start
        self.cpu_end = time.process_time()
        super()._release()


def loop(scenario) -> tuple[float, float, object]:
    master = CpuTimedMaster(scenario)
    result = master.run()
    return master.loop_time, master.cpu_end - master.cpu_start, result


def whole_run(scenario: Path, fmu_dir: Path, out: Path, stop: float, *options: str) -> tuple[float, float]:
    """(wall time, CPU time) of one `armcosim run` in a fresh process (with the given extra options)."""
    command = [sys.executable, "-m", "armcosim.cli.main", "run", str(scenario), "--fmu-dir", str(fmu_dir),
               "--no-build", "--no-progress", "--stop", repr(stop), "--out", str(out), *options]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True, cwd=ROOT)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def c_trio(scenario, work: Path, steps: int) -> tuple[float, float, list[list[float]]]:
    """(wall and CPU time of the C step loop, last outputs per FMU in scenario order): native/tests/c_cosim.c."""
    import fmpy

    program = work / "c_cosim"
    subprocess.run([os.environ.get("CC", "cc"), "-std=c99", "-Wall", "-Wextra", "-Werror", "-O2",
                    f"-I{Path(fmpy.__file__).parent / 'c-code'}", str(C_COSIM), "-o", str(program), "-ldl"],
                   check=True)

    def library(name: str, fmu: Path, identifier: str) -> str:
        with zipfile.ZipFile(fmu) as archive:
            return archive.extract(f"binaries/linux64/{identifier}.so", work / name)

    return run_c_cosim(program, c_cosim_wiring(scenario, work / "wiring.txt", library), steps, scenario.step_size)


def c_cosim_wiring(scenario, path: Path, library) -> Path:
    """c_cosim's WIRING file of the scenario's FMUs and connections, in its stepping order;
    library(instance, fmu, modelIdentifier) gives the text c_cosim opens for each FMU."""
    from fmpy import read_model_description

    lines, outputs = [], {}
    for name in scenario.order:
        spec = scenario.instances[name]
        description = read_model_description(str(spec.fmu))
        identifier = description.coSimulation.modelIdentifier
        names = [v.name for v in description.modelVariables if v.causality == "output"]
        outputs[name] = (names, {v.name: v.valueReference for v in description.modelVariables})
        vrs = [outputs[name][1][n] for n in names]
        lines.append(f"{library(name, spec.fmu, identifier)} {description.guid} {len(vrs)} " + " ".join(map(str, vrs)))
    order = list(scenario.order)
    wires = []
    for target, source in scenario.connections.items():
        t_instance, t_name = target.split(".", 1)
        s_instance, s_name = source.split(".", 1)
        wires.append(f"{order.index(t_instance)} {outputs[t_instance][1][t_name]} {order.index(s_instance)} "
                     f"{outputs[s_instance][0].index(s_name)}")
    path.write_text("\n".join(lines + [str(len(wires))] + wires) + "\n")
    return path


def run_c_cosim(program: Path, wiring: Path, steps: int, h: float) -> tuple[float, float, list[list[float]]]:
    """Run a compiled c_cosim under an empty environment: (wall, CPU time of the loop, last outputs per FMU)."""
    done = subprocess.run([str(program), str(wiring), str(steps), repr(h)], check=True, capture_output=True,
                          text=True, env={})
    first, *rows = done.stdout.splitlines()
    words = first.split()
    return float(words[3]), float(words[6]), [[float.fromhex(x) for x in row.split()] for row in rows]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="armcosim-bench-native-") as work:
        fmu_dir = Path(work) / "fmus"
        ensure_native_built(fmu_dir)
        python_scenario = load_scenario(PAPER, fmu_dir=fmu_dir)
        native_scenario = load_scenario(PAPER_NATIVE, fmu_dir=fmu_dir)
        simulated = native_scenario.stop_time - native_scenario.start_time
        loops = {"python": [], "native": []}
        for _ in range(args.repeats):
            for name, scenario in (("python", python_scenario), ("native", native_scenario)):
                wall, cpu, result = loop(scenario)
                loops[name].append((wall, cpu, result))
        first, second = loops["python"][-1][2], loops["native"][-1][2]
        identical = first.names == second.names and first.rows == second.rows and np.array_equal(
            first.values[:first.rows], second.values[:second.rows])
        trio = [c_trio(native_scenario, Path(tempfile.mkdtemp(dir=work)), native_scenario.step_count)
                for _ in range(args.repeats)]
        last = {name: [second.column(n)[-1] for n in second.names if n.startswith(name + ".")]
                for name in native_scenario.order}
        c_identical = all(trio[-1][2][i] == [float(v) for v in last[name]]
                          for i, name in enumerate(native_scenario.order))
        # The last two rows say where a native run's time goes: result.csv (60,001 rows of 31 values
        # at 17 digits) against a MAT file, and the figure process.
        variants = {"native 60 s": (PAPER_NATIVE, 60.0, ()), "pythonfmu 10 s": (PAPER, 10.0, ()),
                    "native 60 s, --format mat": (PAPER_NATIVE, 60.0, ("--format", "mat")),
                    "native 60 s, --figures none": (PAPER_NATIVE, 60.0, ("--figures", "none"))}
        runs = {name: [] for name in variants}
        for k in range(args.repeats):
            for number, (name, (scenario, stop, options)) in enumerate(variants.items()):
                runs[name].append(whole_run(scenario, fmu_dir, Path(work) / f"run{k}-{number}", stop, *options))

    def median(values, index):
        return statistics.median(v[index] for v in values)

    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs (wall times grow with it)")
    print(f"paper scenario, {simulated:g} s at h = {native_scenario.step_size:g} s, median of {args.repeats}; "
          "wall time, and CPU time of the process (what the run costs when other load shares the cores)")
    print(f"{'measurement':60s} {'wall':>9s} {'CPU':>9s}")
    for name, label in (("native", "native trio"), ("python", "pythonfmu trio")):
        wall, cpu = median(loops[name], 0), median(loops[name], 1)
        print(f"{label + ': step loop in the armcosim master (s)':60s} {wall:9.3f} {cpu:9.3f}")
        print(f"{label + ': real-time factor of the step loop':60s} {simulated / wall:9.0f} {simulated / cpu:9.0f}")
    c_loop, c_cpu = median(trio, 0), median(trio, 1)
    print(f"{'native trio: step loop in C, no Python (s)':60s} {c_loop:9.4f} {c_cpu:9.4f}")
    print(f"{'native trio: real-time factor of the C step loop (>= 100)':60s} {simulated / c_loop:9.0f} "
          f"{simulated / c_cpu:9.0f}")
    print(f"{'C loop last outputs == master last row, bit for bit':60s} {str(c_identical):>9s}")
    print(f"{'step loop, pythonfmu / native':60s} "
          f"{median(loops['python'], 0) / median(loops['native'], 0):9.1f} "
          f"{median(loops['python'], 1) / median(loops['native'], 1):9.1f}")
    for name, values in runs.items():
        print(f"{'whole armcosim run, ' + name + ' (s)':60s} {median(values, 0):9.2f} {median(values, 1):9.2f}")
    print(f"{'whole run, native 60 s / pythonfmu 10 s (must be <= 1)':60s} "
          f"{median(runs['native 60 s'], 0) / median(runs['pythonfmu 10 s'], 0):9.2f} "
          f"{median(runs['native 60 s'], 1) / median(runs['pythonfmu 10 s'], 1):9.2f}")
    print(f"{'native and pythonfmu outputs bit-identical, every step':60s} {str(identical):>9s}")


if __name__ == "__main__":
    main()
