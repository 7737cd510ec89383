"""How fast the native robot models run: `python benchmarks/bench_robot_native.py`.

Prints, as medians over repeats, wall and CPU time (CPU time is what the work costs when other jobs
share the cores; the load average is printed too):

1. the forward dynamics of the 7-joint arm (Franka Panda, robots/panda.urdf) in C: RNEA for the
   bias forces, CRBA for M, the Cholesky solve; native/tests/robot_dynamics_bench.c times
   robot_forward_dynamics over 1,000 random states in C, no Python in the loop (required <= 3 us);
2. the native trio of the 7-joint arm (plant, controller, reference built by
   `armcosim build --robot robots/panda.urdf --native`) stepped by armcosim's master at h = 1 ms
   over its default tracking scenario, 10 s (scenarios/panda-native.toml): the time of the step
   loop and its real-time factor (simulated time / time of the loop; required >= 30);
3. the same on the MuJoCo plant: the native trio with the plant stepped by MuJoCo's C library
   (`armcosim build --robot panda --plant mujoco --native`), scenarios/panda-mujoco.toml on the
   native FMUs, 10 s (required >= 20).
"""
from __future__ import annotations

import argparse
import ctypes
import os
import random
import statistics
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_native import loop  # noqa: E402  (the master with its step loop timed, wall and CPU)
from armcosim.builder.native import NATIVE  # noqa: E402
from armcosim.builder.robot_native import compile_robot_dynamics, ensure_robot_native_built, robot_struct  # noqa: E402
from armcosim.application.scenario_files import load_scenario  # noqa: E402
from armcosim.robot_model.urdf_reader import load_urdf  # noqa: E402
from armcosim.robot_scenario import RobotBases  # noqa: E402

PANDA = ROOT / "robots" / "panda.urdf"
PANDA_NATIVE = ROOT / "scenarios" / "panda-native.toml"


def forward_dynamics_times(library: Path, robot, repeats: int, rounds: int = 200, count: int = 1000
                           ) -> tuple[list[float], list[float]]:
    """Wall and CPU seconds per evaluation of robot_forward_dynamics, one pair per repeat."""
    lib = ctypes.CDLL(str(library))
    lib.robot_forward_dynamics_seconds.restype = ctypes.c_double
    rng = random.Random(10)
    n = robot.n
    states = []
    for _ in range(count):
        states += [rng.uniform(-2.0, 2.0) for _ in range(n)]          # q
        states += [rng.uniform(-2.0, 2.0) for _ in range(n)]          # dq
        states += [rng.uniform(-20.0, 20.0) for _ in range(n)]        # tau
    flat = (ctypes.c_double * len(states))(*states)
    struct = robot_struct(robot)
    walls, cpus = [], []
    for _ in range(repeats):
        cpu, checksum = ctypes.c_double(), ctypes.c_double()
        walls.append(lib.robot_forward_dynamics_seconds(ctypes.byref(struct), flat, count, rounds,
                                                        ctypes.byref(cpu), ctypes.byref(checksum)))
        cpus.append(cpu.value)
    return walls, cpus


def native_trio_loops(fmu_dir: Path, repeats: int) -> tuple[float, list[float], list[float]]:
    """(simulated seconds, wall times, CPU times) of the master's step loop on the Panda's native trio."""
    bases = RobotBases()
    scenario = load_scenario(PANDA_NATIVE, fmu_dir=fmu_dir, generated=bases.generated)
    for robot, prefix in bases.robots:
        ensure_robot_native_built(fmu_dir, robot, prefix)
    walls, cpus = [], []
    for _ in range(repeats):
        wall, cpu, _ = loop(scenario)
        walls.append(wall)
        cpus.append(cpu)
    return scenario.stop_time - scenario.start_time, walls, cpus


#: scenarios/panda-mujoco.toml on the native trio (the MuJoCo plant's C FMU).
MUJOCO_NATIVE = 'base = "panda-mujoco"\n' + "".join(
    f'[instances.{role}]\nfmu = "native/Panda{name}.fmu"\n'
    for role, name in (("plant", "MujocoArm"), ("controller", "Controller"), ("trajectory", "Trajectory")))


def mujoco_trio_loops(fmu_dir: Path, repeats: int) -> tuple[float, list[float], list[float]]:
    """(simulated seconds, wall times, CPU times) of the step loop on the Panda's native MuJoCo trio."""
    fmu_dir.mkdir(parents=True, exist_ok=True)
    file = fmu_dir / "panda-mujoco-native.toml"
    file.write_text(MUJOCO_NATIVE)
    bases = RobotBases()
    scenario = load_scenario(file, fmu_dir=fmu_dir, generated=bases.generated)
    for robot, prefix in bases.robots:
        plant, _ = bases.plants[prefix]
        ensure_robot_native_built(fmu_dir, robot, prefix, plant=plant, source=bases.source(prefix, fmu_dir))
    walls, cpus = [], []
    for _ in range(repeats):
        wall, cpu, _ = loop(scenario)
        walls.append(wall)
        cpus.append(cpu)
    return scenario.stop_time - scenario.start_time, walls, cpus


def report(label: str, required: int, simulated: float, walls: list[float], cpus: list[float]) -> None:
    wall, cpu = statistics.median(walls), statistics.median(cpus)
    print(f"{f'{label}: step loop in the armcosim master, {simulated:g} s at 1 ms (s)':70s} "
          f"{wall:9.3f} {cpu:9.3f}")
    print(f"{f'{label}: real-time factor of the step loop (>= {required})':70s} {simulated / wall:9.0f} "
          f"{simulated / cpu:9.0f}")
    print(f"{f'{label}: per communication step (us)':70s} {1e6 * wall / (1000 * simulated):9.1f} "
          f"{1e6 * cpu / (1000 * simulated):9.1f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs; medians of {args.repeats}")
    print(f"{'measurement':70s} {'wall':>9s} {'CPU':>9s}")
    robot = load_urdf(PANDA)
    with tempfile.TemporaryDirectory(prefix="armcosim-bench-robot-") as work:
        library = compile_robot_dynamics(Path(work) / "robot_dynamics_bench.so",
                                         [NATIVE / "tests" / "robot_dynamics_bench.c"])
        walls, cpus = forward_dynamics_times(library, robot, args.repeats)
        print(f"{f'forward dynamics of the {robot.n}-joint {robot.name} in C (us, <= 3)':70s} "
              f"{1e6 * statistics.median(walls):9.2f} {1e6 * statistics.median(cpus):9.2f}")
        report("native Panda trio", 30, *native_trio_loops(Path(work) / "fmus", args.repeats))
        report("native Panda trio, MuJoCo plant", 20, *mujoco_trio_loops(Path(work) / "mujoco", args.repeats))


if __name__ == "__main__":
    sys.exit(main())
