"""The Python (pythonfmu) FMUs of the UR5e and the Panda in the master: stepping time and real-time factor.

Plain script (`python benchmarks/bench_robot_python.py`, 2 to 4 minutes). For each robot it builds
the three FMUs into a temporary directory and runs its shipped scenario (scenarios/ur5e.toml,
scenarios/panda.toml) for --stop seconds (default 10) at h = 1 ms through Master(...).run(), timing
the stepping: from the end of the first 1 % of the steps (the FMUs are instantiated and have
written out their dynamics by then) to the last step, wall and CPU time, scaled to the whole run.
It prints the median of --repeats runs (and the best CPU time) and the real-time factor (simulated
over stepping time; target for the UR5e: at least 3), and the median CPU time of the whole run
(Master.run: the FMUs unpacked, loaded and initialised, the steps, the FMUs freed and their folders
removed; what bench_robot_build.py's last line times) with its real-time factor. CPU time is what
the stepping costs when other jobs share the cores; wall time is what a user waits for on a quiet
machine.

--before REV (a git revision, e.g. the commit before a change) also builds the FMUs from that
revision's model packages (`git archive` into a temporary folder: nothing in the repository
changes) and runs them interleaved with today's in every repeat (the order alternating), in the
same master, so the ratio is measured in one run under the same load. Then the math without FMI, per call, medians:
dynamics.py's forward dynamics against its straight-line form (robot_model.compiled_dynamics).
"""
from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from functools import partial
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from armcosim.builder.pythonfmu_build import build_fmu  # noqa: E402
from armcosim.builder.robot_fmus import robot_recipes  # noqa: E402
from armcosim.master.cosimulation import Master  # noqa: E402
from armcosim.application.scenario_files import load_scenario  # noqa: E402
from armcosim.robot_model import dynamics  # noqa: E402
from armcosim.robot_model.compiled_dynamics import CompiledDynamics  # noqa: E402
from armcosim.robot_scenario import RobotBases  # noqa: E402

ROBOTS = {"ur5e": ROOT / "scenarios" / "ur5e.toml", "panda": ROOT / "scenarios" / "panda.toml"}
MODEL_PACKAGES = ("plant_fmu", "controller_fmu", "trajectory_fmu", "robot_model", "arm_model", "fmu_support",
                  "parameter_table")


def sources_of(revision: str, into: Path) -> dict[str, Path]:
    """The model packages' folders of a git revision (those of MODEL_PACKAGES it has), extracted into
    `into` (git archive); the FMUs built from them carry them all, as that revision's FMUs did."""
    into.mkdir(parents=True, exist_ok=True)
    archive = into / "before.tar"
    listed = subprocess.run(["git", "-C", str(ROOT), "ls-tree", "--name-only", revision], check=True,
                            capture_output=True, text=True).stdout.split()
    present = [name for name in MODEL_PACKAGES if name in listed]
    subprocess.run(["git", "-C", str(ROOT), "archive", "--format=tar", "-o", str(archive), revision, *present],
                   check=True)
    with tarfile.open(archive) as tar:
        tar.extractall(into, filter="data")
    return {name: into / name for name in present}


def stepping_time(master: Master, steps: int) -> tuple[float, float, int, float]:
    """(wall, CPU) seconds from the progress report after the first 1 % of the steps to the end of the
    run, the steps they cover, and the CPU seconds of the whole run (the FMUs unpacked, loaded and
    initialised, the steps, the FMUs freed and their folders removed)."""
    marks: list[tuple[float, float]] = []
    chunk = max(1, steps // 100)

    def progress(_done: int) -> None:
        if not marks:
            marks.append((time.perf_counter(), time.process_time()))

    started = time.process_time()
    master.run(progress=progress)
    wall, cpu = time.perf_counter(), time.process_time()
    return wall - marks[0][0], cpu - marks[0][1], steps - chunk, cpu - started


def per_call(function, calls: int, repeats: int) -> float:
    """Median over repeats of the mean CPU time of one call (seconds)."""
    times = []
    for _ in range(repeats):
        start = time.process_time()
        for _ in range(calls):
            function()
        times.append((time.process_time() - start) / calls)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stop", type=float, default=10.0, help="simulated seconds per run (default 10)")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--before", metavar="REV", help="also run the FMUs of this git revision, interleaved")
    parser.add_argument("--robots", nargs="+", default=list(ROBOTS), choices=list(ROBOTS))
    args = parser.parse_args()
    print(f"machine: {os.cpu_count()} CPUs, Python {sys.version.split()[0]}; "
          f"load average at the start {os.getloadavg()[0]:.2f}")
    with tempfile.TemporaryDirectory(prefix="armcosim-bench-robot-") as temporary:
        temporary = Path(temporary)
        variants = {"now": None}
        if args.before:
            variants = {"before": sources_of(args.before, temporary / "before-sources"), "now": None}
        print(f"{'robot, FMUs':<24}{'wall (s)':>10}{'CPU (s)':>10}{'RTF wall':>10}{'RTF CPU':>10}"
              f"   (stepping of {args.stop:g} s simulated, medians of {args.repeats})")
        for robot_name in args.robots:
            measured: dict[str, list[tuple[float, float, float, float]]] = {name: [] for name in variants}
            scenarios = {}
            for name, folders in variants.items():
                fmu_dir = temporary / f"{robot_name}-{name}"
                bases = RobotBases()
                scenarios[name] = load_scenario(ROBOTS[robot_name], fmu_dir=str(fmu_dir), generated=bases.generated
                                                ).with_overrides([f"simulation.stop_time={args.stop!r}"])
                [(robot, prefix)] = bases.robots
                for recipe in robot_recipes(robot, prefix):
                    build_fmu(recipe, fmu_dir, folders=folders or {p: ROOT / p for p in recipe.packages})
            for repeat in range(args.repeats):             # the order alternates: neither always runs first
                for name, scenario in (list(scenarios.items())[::-1] if repeat % 2 else scenarios.items()):
                    wall, cpu, steps, whole = stepping_time(Master(scenario), scenario.step_count)
                    simulated = steps * scenario.step_size
                    measured[name].append((wall, cpu, simulated, whole))
            medians = {}
            for name, runs in measured.items():
                wall = statistics.median(r[0] / r[2] for r in runs) * args.stop       # seconds per stop_time
                cpu = statistics.median(r[1] / r[2] for r in runs) * args.stop
                best = min(r[1] / r[2] for r in runs) * args.stop
                whole = statistics.median(r[3] for r in runs)
                medians[name] = (wall, cpu, whole)
                print(f"{robot_name + ', ' + name:<24}{wall:>10.3f}{cpu:>10.3f}{args.stop / wall:>10.2f}"
                      f"{args.stop / cpu:>10.2f}   (best CPU {best:.3f} s: {args.stop / best:.2f}; the whole run "
                      f"{whole:.3f} s of CPU: {args.stop / whole:.2f})")
            if "before" in medians:
                (bw, bc, bt), (nw, nc, nt) = medians["before"], medians["now"]
                print(f"{robot_name}: before / now {bw / nw:.2f} wall, {bc / nc:.2f} CPU; the whole run "
                      f"{bt / nt:.2f} CPU")
        print(f"load average at the end {os.getloadavg()[0]:.2f}")

        print("\nper call, CPU, medians of 5 (forward dynamics: RNEA + CRBA + Cholesky)")
        for robot_name in args.robots:
            bases = RobotBases()
            load_scenario(ROBOTS[robot_name], fmu_dir=str(temporary / "calls"), generated=bases.generated)
            [(robot, _)] = bases.robots
            compiled = CompiledDynamics(robot)
            q, dq, tau = [0.1 * i for i in range(robot.n)], [0.2] * robot.n, [1.0] * robot.n
            started = time.process_time()
            compiled.forward_dynamics(q, dq, tau)
            written = time.process_time() - started
            reference = per_call(partial(dynamics.forward_dynamics, robot, q, dq, tau), 500, 5)
            straight = per_call(partial(compiled.forward_dynamics, q, dq, tau), 500, 5)
            print(f"{robot_name}: dynamics.py {reference * 1e6:.1f} us, straight-line {straight * 1e6:.1f} us "
                  f"({reference / straight:.2f} times faster; written once in {written * 1e3:.0f} ms)")


if __name__ == "__main__":
    main()
