"""The master's step loop per step, FMI 2.0 against FMI 3.0: `python benchmarks/bench_step_loop.py`.

The paper scenario's 10 s (10,000 steps of 1 ms) on the native FMUs as FMI 2.0 (paper-native), as
FMI 3.0 (paper-fmi3-native, the same C models with arrays), and the Python FMUs (paper: all three
pythonfmu FMI 2.0; paper-fmi3-mixed: the pythonfmu3 FMI 3.0 controller on the FMI 2.0 plant and
trajectory), each in a Master kept loaded (keep_loaded: the FMUs instantiated once, as a
sweep worker does), results in memory. Each repeat runs every case once, in an order rotated from
one repeat to the next; the table gives medians of the CPU time per step (time.process_time over
run(), which the machine's load disturbs less than wall time) and the ratios, each the median of
one repeat's ratios. The FMI 3.0 runs are also timed in the Python loop (ARMCOSIM_PYTHON_LOOP=1),
the loop FMI 3.0 took before the C loop stepped it. Target: paper-fmi3-native / paper-native <= 1.1.
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: (label, scenario, Python loop) of each timed case
CASES = [("paper-native, FMI 2.0, C loop", "paper-native", False),
         ("paper-fmi3-native, FMI 3.0, C loop", "paper-fmi3-native", False),
         ("paper-fmi3-native, FMI 3.0, Python loop", "paper-fmi3-native", True),
         ("paper, FMI 2.0 (Python), C loop", "paper", False),
         ("paper-fmi3-mixed, FMI 3.0 + 2.0 (Python), C loop", "paper-fmi3-mixed", False)]


def load() -> str:
    return " ".join(f"{value:.2f}" for value in os.getloadavg())


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--fmu-dir", type=Path, help="built FMUs (default: built into a temporary directory)")
    args = parser.parse_args()
    from armcosim.builder.native import ensure_native_built
    from armcosim.builder.native_fmi3 import ensure_native_fmi3_built
    from armcosim.builder.pythonfmu_build import ensure_built
    from armcosim.master.cosimulation import Master
    from armcosim.application.scenario_files import load_scenario

    fmu_dir = (args.fmu_dir or Path(tempfile.mkdtemp(prefix="bench_step_loop_")) / "fmus").resolve()
    ensure_native_built(fmu_dir)
    ensure_native_fmi3_built(fmu_dir)
    ensure_built(fmu_dir, fmi3=True)
    print(f"armcosim step loop benchmark: CPU time per step of a 10 s run (10,000 steps), medians of {args.repeats}")
    print(f"machine: {os.cpu_count()} CPUs, Python {sys.version.split()[0]}; load average at the start {load()}")
    started = time.perf_counter()
    masters = {name: Master(load_scenario(ROOT / "scenarios" / f"{name}.toml", fmu_dir=fmu_dir), keep_loaded=True)
               for name in dict.fromkeys(name for _, name, _ in CASES)}
    steps = {name: master.scenario.step_count for name, master in masters.items()}
    loops: dict[str, set] = {label: set() for label, _, _ in CASES}
    samples: list[dict[str, float]] = []

    def timed(label: str, name: str, python_loop: bool) -> float:
        if python_loop:
            os.environ["ARMCOSIM_PYTHON_LOOP"] = "1"
        try:
            before = time.process_time()
            result = masters[name].run()
            spent = time.process_time() - before
        finally:
            os.environ.pop("ARMCOSIM_PYTHON_LOOP", None)
        loops[label].add(result.step_loop)
        return spent / steps[name] * 1e6

    for case in CASES:                                     # a warm-up run each: FMUs loaded, the C loop compiled
        timed(*case)
    for repeat in range(args.repeats):
        order = CASES[repeat % len(CASES):] + CASES[:repeat % len(CASES)]
        samples.append({label: timed(label, name, python) for label, name, python in order})
    for master in masters.values():
        master.close()

    def median(label: str) -> float:
        return statistics.median(sample[label] for sample in samples)

    def ratio(top: str, bottom: str) -> float:
        return statistics.median(sample[top] / sample[bottom] for sample in samples)

    width = max(len(label) for label, _, _ in CASES) + 2
    print(f"{'case':<{width}}{'us/step':>9}  loop")
    for label, _, _ in CASES:
        print(f"{label:<{width}}{median(label):9.2f}  {', '.join(sorted(loops[label]))}")
    native2, native3, python3 = (label for label, _, _ in CASES[:3])
    print("ratios (medians of each repeat's ratio):")
    print(f"  paper-fmi3-native / paper-native, C loops        {ratio(native3, native2):6.2f}  target <= 1.1")
    print(f"  paper-fmi3-native, Python loop / C loop          {ratio(python3, native3):6.2f}")
    print(f"  paper-fmi3-mixed / paper, C loops                {ratio(CASES[4][0], CASES[3][0]):6.2f}")
    print(f"load average at the end {load()}; benchmark took {time.perf_counter() - started:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
