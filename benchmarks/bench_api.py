"""The Python API's cost per call beyond the step loop: `python benchmarks/bench_api.py [--calls 30]`.

`armcosim.run(SCENARIO)` (default paper-native: the paper's 10 s on the native FMUs, where the loop
itself is smallest; the API's defaults otherwise, FMUs built if stale) called again and again,
interleaved call by call with the same run's step loop alone (a Master of the same checked scenario,
kept loaded in this process: the FMUs reset, the steps, the rows in memory). It prints the first
call, then from the second call on the medians of the whole call, of the loop alone and of their
difference (each call's own difference, so both sides see the same load), target <= 5 ms; and the
CPU time per call of this process and of the API's child process (/proc/PID/schedstat, nanoseconds)
against the loop's, which a loaded machine disturbs less than wall time; and whether every call's
result equals the loop's, bit for bit. Then the same with one parameter set to another value at
every call (--vary, default plant.q0[2]: an optimiser's loop), the loop alone given each value too.
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def load() -> str:
    return " ".join(f"{value:.1f}" for value in os.getloadavg())


def cpu_of(pid: int) -> float:
    """Seconds a process (its main thread: the child has no other) has run on a CPU."""
    with open(f"/proc/{pid}/schedstat") as stat:
        return int(stat.read().split()[0]) * 1e-9


def measure(scenario: str, calls: int, fmu_dir: Path | None, build: bool, vary: str | None = None) -> dict:
    """vary: a parameter (INSTANCE.NAME) set to another value at every call (as an optimiser does),
    the loop alone then given the same value (Master.reuse_for with it) before each run."""
    import armcosim
    from armcosim.application import child_run
    from armcosim.application.overrides import override
    from armcosim.application.run_options import RunOptions
    from armcosim.builder.fmu_files import release_held
    from armcosim.master.cosimulation import Master

    arguments = {"fmu_dir": fmu_dir, "build": build}

    def values(call: int) -> dict:
        return {"set": {vary: 0.1 + call * 1e-4}} if vary else {}

    start = time.perf_counter()
    first = armcosim.run(scenario, **arguments, **values(0))
    first_call = time.perf_counter() - start
    checked = RunOptions(scenario=scenario, fmu_dir=fmu_dir, build=False).check().scenario
    release_held()
    master = Master(checked, keep_loaded=True)      # the loop alone: FMUs loaded once, reset every run
    master.run()
    whole, loop, beyond, same = [], [], [], True
    cpu = {"caller": 0.0, "child": 0.0, "loop": 0.0}
    for call in range(1, calls + 1):
        child = child_run._CHILD[0].process.pid
        start, own, theirs = time.perf_counter(), time.process_time(), cpu_of(child)
        result = armcosim.run(scenario, **arguments, **values(call))
        whole.append(time.perf_counter() - start)
        cpu["caller"] += time.process_time() - own
        cpu["child"] += cpu_of(child) - theirs
        start, own = time.perf_counter(), time.process_time()
        if vary:
            instance, name = vary.split(".", 1)
            master.reuse_for(checked.with_values([override(vary, values(call)["set"][vary])]), {instance: [name]})
        alone = master.run()
        loop.append(time.perf_counter() - start)
        cpu["loop"] += time.process_time() - own
        beyond.append(whole[-1] - loop[-1])
        same &= bool(np.array_equal(result.time, alone.times)
                     and np.array_equal(result.result.values[: len(result)], alone.values[: alone.rows]))
    master.close()
    return {"first": first_call, "whole": statistics.median(whole), "loop": statistics.median(loop),
            "beyond": statistics.median(beyond), "same": same and len(first) == len(result),
            "rows": len(result), "signals": len(result.names),
            **{key: value / calls for key, value in cpu.items()}}


def report(scenario: str, calls: int, fmu_dir: Path | None = None, build: bool = True, vary: str | None = None) -> None:
    """Measure and print the rows (benchmarks/bench_studies.py --only api prints them too)."""
    varied = f", set={{{vary!r}: another value each call}}" if vary else ""
    print(f"armcosim.run({scenario!r}{varied}{'' if build else ', build=False'}) x {calls + 1}, interleaved with its "
          f"step loop alone (a kept Master here; load {load()})")
    got = measure(scenario, calls, fmu_dir, build, vary)
    print(f"  first call {got['first'] * 1e3:.0f} ms; from the second ({calls} calls, {got['rows']} rows x "
          f"{got['signals']} signals, results identical to the loop's: {got['same']}):")
    print(f"  median wall per call: whole call {got['whole'] * 1e3:.2f} ms, loop alone {got['loop'] * 1e3:.2f} ms, "
          f"difference {got['beyond'] * 1e3:.2f} ms (target <= 5); whole / loop {got['whole'] / got['loop']:.3f}")
    caller, child, loop = (got[key] * 1e3 for key in ("caller", "child", "loop"))
    print(f"  CPU per call: caller {caller:.2f} ms + child {child:.2f} ms against the loop's {loop:.2f} ms: "
          f"{caller + child - loop:.2f} ms beyond the loop; (caller + child) / loop {(caller + child) / loop:.3f}")
    print(f"  (load {load()})")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="paper-native")
    parser.add_argument("--calls", type=int, default=30)
    parser.add_argument("--fmu-dir", type=Path, help="the FMU directory (default: the API's)")
    parser.add_argument("--no-build", action="store_true", help="build=False: the FMUs as they are")
    parser.add_argument("--vary", default="plant.q0[2]", metavar="INSTANCE.PARAMETER",
                        help="the parameter of the second measurement, another value each call ('' : none)")
    args = parser.parse_args()
    print(f"machine: {os.cpu_count()} CPUs, Python {sys.version.split()[0]}; load average {load()}")
    report(args.scenario, args.calls, args.fmu_dir, not args.no_build)
    if args.vary:
        report(args.scenario, args.calls, args.fmu_dir, not args.no_build, args.vary)
    return 0


if __name__ == "__main__":
    sys.exit(main())
