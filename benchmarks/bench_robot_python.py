"""The Python (pythonfmu) FMUs of the 6-joint UR5e in the master, and where their time goes.

Plain script (`python benchmarks/bench_robot_python.py`, about a minute). It builds the UR5e's
three FMUs into a temporary directory, runs scenarios/ur5e.toml for --stop seconds (default 2) at
h = 1 ms through Master(...).run() and prints the step loop's cost per step and the real-time
factor (target: at least 0.5). Then the same math without FMI, per call, medians of --repeats:
one forward-dynamics evaluation of the true arm (RNEA + CRBA + Cholesky; RK4 makes 3 per step
besides its first stage, which the plant takes from its feedthrough), the feedthrough (ddq and d:
M0 and C0 dq + G0 once, two solves), and one sample of the controller (M0 and C0 dq + G0, the law
for 6 joints, the observer's solve), so that the floor of a step in plain Python is shown beside
the co-simulation's cost.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from armcosim.builder.robot_fmus import ensure_robot_built  # noqa: E402
from armcosim.controller_fmu.control_law import FoNftsmLaw  # noqa: E402
from armcosim.controller_fmu.gains import JointGains, LawSettings  # noqa: E402
from armcosim.controller_fmu.nominal_robot import RobotNominal  # noqa: E402
from armcosim.master.cosimulation import Master  # noqa: E402
from armcosim.application.scenario_files import load_scenario  # noqa: E402
from armcosim.plant_fmu.robot_parameters import robot_plant_from_values, robot_plant_parameters  # noqa: E402
from armcosim.robot_model.dynamics import forward_dynamics  # noqa: E402
from armcosim.robot_scenario import RobotBases  # noqa: E402

SCENARIO = ROOT / "scenarios" / "ur5e.toml"


def per_call(function, calls: int, repeats: int) -> float:
    """Median over repeats of the mean time of one call (seconds)."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(calls):
            function()
        times.append((time.perf_counter() - start) / calls)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stop", type=float, default=2.0, help="simulated seconds of the co-simulation (default 2)")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="armcosim-bench-robot-") as folder:
        bases = RobotBases()
        scenario = load_scenario(SCENARIO, fmu_dir=folder, generated=bases.generated).with_overrides(
            [f"simulation.stop_time={args.stop!r}"])
        [(robot, prefix)] = bases.robots
        ensure_robot_built(Path(folder), robot, prefix)
        loops = []
        for _ in range(max(1, args.repeats // 2)):
            master = Master(scenario)
            start = time.perf_counter()
            master.run()
            loops.append(time.perf_counter() - start)
        per_step = statistics.median(loops) / scenario.step_count
    print(f"UR5e (6 joints), pythonfmu FMUs in armcosim's master, h = 1 ms, {args.stop:g} s: "
          f"{per_step * 1e6:.0f} us per step, real-time factor {1e-3 / per_step:.2f} (target >= 0.5)")

    values = {spec.name: spec.default for spec in robot_plant_parameters(robot)}
    plant = robot_plant_from_values(robot, values)
    q, dq, tau = [0.1 * i for i in range(6)], [0.2] * 6, [1.0] * 6
    derivative = plant.held_torque_derivative(tau)
    state = (*q, *dq)
    fd = per_call(lambda: forward_dynamics(robot, q, dq, tau), 300, args.repeats)
    rhs = per_call(lambda: derivative(0.1, state), 300, args.repeats)
    feedthrough = per_call(lambda: plant.feedthrough(0.1, q, dq, tau), 300, args.repeats)
    law = FoNftsmLaw(LawSettings(), RobotNominal(robot), (JointGains(),) * robot.n)
    reference = ([0.1] * 6, [0.0] * 6, [0.0] * 6)
    sample = per_call(lambda: law.step(1e-3, q, dq, *reference), 300, args.repeats)
    floor = 3 * rhs + feedthrough + sample
    print(f"plain Python, per call: forward dynamics {fd * 1e6:.0f} us; the plant's right-hand side (friction, "
          f"disturbance, forward dynamics) {rhs * 1e6:.0f} us; its feedthrough (ddq and d) {feedthrough * 1e6:.0f} us; "
          f"one controller sample {sample * 1e6:.0f} us")
    print(f"floor of a step in plain Python: 3 RK4 evaluations (the first stage is the feedthrough's) + the "
          f"feedthrough + 1 sample = {floor * 1e6:.0f} us ({floor / per_step:.0%} of the co-simulation's step; "
          f"real-time factor at most {1e-3 / floor:.2f})")


if __name__ == "__main__":
    main()
