"""How long a robot's native FMUs take to build, and how fast its Python FMUs run:
`python benchmarks/bench_robot_build.py` (2 to 5 minutes, depending on the load).

Prints medians over --repeats, wall and CPU time (this process and its compilers: CPU time is what
the work costs when other jobs share the cores; the load average is printed too), the builds
interleaved in each repeat:

1. the Panda's three native FMUs (robots/panda.urdf: plant, controller, trajectory), built anew
   (force) by armcosim.builder.robot_native.robot_native_built from its pythonfmu FMUs, with an empty
   object cache (a first build) and with the cache of the build before (a rebuild, or another
   robot's build sharing its objects); target: within 4 s on 2 cores;
2. the same three FMUs compiled the way the build did before armcosim.builder.c_objects: fmpy's CMake
   build of each FMU in turn (a configure and a build per FMU, the same flags), the reference of
   the ratios;
3. the UR5e's pythonfmu FMUs in armcosim's master over scenarios/ur5e.toml (h = 1 ms, --stop s):
   the real-time factor, on wall and on CPU time (target: at least 3).
"""
from __future__ import annotations

import argparse
import contextlib
import os
import resource
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

from armcosim.builder import c_objects, native, robot_native  # noqa: E402
from armcosim.builder.robot_fmus import ensure_robot_built, robot_prefix  # noqa: E402
from armcosim.master.cosimulation import Master  # noqa: E402
from armcosim.application.scenario_files import load_scenario  # noqa: E402
from armcosim.robot_model.urdf_reader import load_urdf  # noqa: E402
from armcosim.robot_scenario import RobotBases  # noqa: E402

PANDA = ROOT / "robots" / "panda.urdf"
UR5E = ROOT / "scenarios" / "ur5e.toml"


def cpu_now() -> float:
    """CPU seconds of this process and of its waited-for children (the compilers)."""
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def timed(call) -> tuple[float, float]:
    wall, cpu = time.perf_counter(), cpu_now()
    call()
    return time.perf_counter() - wall, cpu_now() - cpu


def cmake_compile(compiler: str, build: c_objects.LibraryBuild, identifier: str) -> None:
    """The FMU's binary as the build made it before: fmpy's CMake build of the source FMU (Release,
    all warnings, the native build's flags), its output kept in a log."""
    from fmpy.build import build_platform_binary

    unzip = build.folder.parent
    flags = [flag for flag in build.compile_flags if not flag.startswith("-I") and flag not in c_objects.RELEASE_FLAGS]
    options = {"CMAKE_C_FLAGS:STRING": " ".join(flags).replace(f"-include {native.LIBM_VERSIONS}",
                                                               f"-include {build.folder / native.LIBM_VERSIONS}"),
               "CMAKE_C_EXTENSIONS:BOOL": "OFF", "CMAKE_C_STANDARD_LIBRARIES:STRING": " ".join(build.libraries),
               "CMAKE_SHARED_LINKER_FLAGS:STRING": "-Wl,--no-undefined"}
    work = Path(tempfile.mkdtemp(prefix="cmake-", dir=unzip.parent))
    sys.stdout.flush()
    with open(work / "build.log", "wb") as log:
        saved = os.dup(1), os.dup(2)
        os.dup2(log.fileno(), 1)
        os.dup2(log.fileno(), 2)
        try:
            build_platform_binary(unzip, work, all_warnings=True, cmake_options=options)
        finally:
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])
    shutil.rmtree(work, ignore_errors=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--stop", type=float, default=2.0, help="simulated seconds of the UR5e run (default 2)")
    args = parser.parse_args()
    print(f"machine: {os.cpu_count()} CPUs, Python {sys.version.split()[0]}; load average at the start "
          f"{os.getloadavg()[0]:.2f}", flush=True)
    with tempfile.TemporaryDirectory(prefix="armcosim-bench-build-") as folder:
        folder = Path(folder)
        os.environ["XDG_CACHE_HOME"] = str(folder / "cache")
        robot = load_urdf(PANDA)
        prefix = robot_prefix(robot.name)
        python = [path for path, _ in ensure_robot_built(folder / "panda", robot, prefix)]
        out = folder / "panda" / "native"

        def ours(cold: bool):
            def build():
                if cold:
                    shutil.rmtree(c_objects.cache_folder(), ignore_errors=True)
                robot_native.robot_native_built(robot, python, out, force=True)
            return build

        def cmake():
            with _patched(native, "compile_sources", cmake_compile), _patched(
                    robot_native, "in_parallel", lambda calls: [call() for call in calls]):
                robot_native.robot_native_built(robot, python, out, force=True)

        rows: dict[str, list[tuple[float, float]]] = {"cmake": [], "cold": [], "warm": []}
        for repeat in range(args.repeats):
            order = [("cmake", cmake), ("cold", ours(True)), ("warm", ours(False))]
            for name, call in order[repeat % 3:] + order[:repeat % 3]:
                if name == "warm" and not c_objects.cache_folder().is_dir():
                    ours(True)()             # the cache the rebuild reads
                rows[name].append(timed(call))
                print(f"  repeat {repeat + 1} {name}: {rows[name][-1][0]:.2f} s wall, {rows[name][-1][1]:.2f} s CPU",
                      flush=True)

        bases = RobotBases()
        scenario = load_scenario(UR5E, fmu_dir=folder / "fmus", generated=bases.generated).with_overrides(
            [f"simulation.stop_time={args.stop!r}"])
        [(ur5e, ur5e_prefix)] = bases.robots
        ensure_robot_built(folder / "fmus", ur5e, ur5e_prefix)
        runs = []
        for _ in range(args.repeats):
            master = Master(scenario)
            runs.append(timed(master.run))
    median = {name: (statistics.median(w for w, _ in values), statistics.median(c for _, c in values))
              for name, values in rows.items()}
    run_wall, run_cpu = statistics.median(w for w, _ in runs), statistics.median(c for _, c in runs)
    print(f"load average at the end {os.getloadavg()[0]:.2f}; medians of {args.repeats}")
    print(f"{'':58s} {'wall (s)':>9s} {'CPU (s)':>9s}")
    print(f"{'Panda, 3 native FMUs: CMake per FMU, in turn (before)':58s} {median['cmake'][0]:9.2f} {median['cmake'][1]:9.2f}")
    print(f"{'Panda, 3 native FMUs: parallel, empty object cache':58s} {median['cold'][0]:9.2f} {median['cold'][1]:9.2f}")
    print(f"{'Panda, 3 native FMUs: parallel, objects cached':58s} {median['warm'][0]:9.2f} {median['warm'][1]:9.2f}")
    print(f"ratios: CMake / empty cache {median['cmake'][0] / median['cold'][0]:.2f} wall, "
          f"{median['cmake'][1] / median['cold'][1]:.2f} CPU; CMake / cached {median['cmake'][0] / median['warm'][0]:.2f}"
          f" wall, {median['cmake'][1] / median['warm'][1]:.2f} CPU (target: the build within 4 s on 2 cores)")
    print(f"UR5e, pythonfmu FMUs, {args.stop:g} s at h = 1 ms: {run_wall:.2f} s wall, {run_cpu:.2f} s CPU; real-time "
          f"factor {args.stop / run_wall:.2f} on wall, {args.stop / run_cpu:.2f} on CPU time (target: at least 3)")


@contextlib.contextmanager
def _patched(module, name: str, value):
    saved = getattr(module, name)
    setattr(module, name, value)
    try:
        yield
    finally:
        setattr(module, name, saved)


if __name__ == "__main__":
    main()
