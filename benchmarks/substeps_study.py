"""Convergence study of the plant's RK4 sub-steps: what the default `substeps` costs in accuracy.

Plain script (`python benchmarks/substeps_study.py`, about a minute on the 2-core reference machine).
It builds the FMUs into a temporary directory, runs the paper scenario (controller 1) once with 16
sub-steps, and takes the torques the controller held over each 1 ms step. Then:

1. open loop, the plant alone with exactly those held torques: a DOP853 solution (solve_ivp,
   rtol 1e-13, atol 1e-14, restarted at every step because the torque jumps there) against RK4 with
   1, 2, 4 and 8 sub-steps per step, (a) over one step from the reference state (the local error)
   and (b) over the whole 10 s from the same initial state (the open loop has no feedback, so
   errors grow with the arm's unstable motion);
2. closed loop, controllers 1 to 4 through the FMUs with 1 and 4 sub-steps against 16: the largest
   difference in q and whether the printed metrics table is the same.
"""
from __future__ import annotations

import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from armcosim.builder.pythonfmu_build import ensure_built  # noqa: E402
from armcosim.master.cosimulation import Master  # noqa: E402
from armcosim.application.scenario_files import load_scenario  # noqa: E402
from armcosim.plant_fmu.integrator import integrate_two_joints  # noqa: E402
from armcosim.plant_fmu.parameters import PLANT_PARAMETERS, manipulator_from_values  # noqa: E402
from armcosim.study.metrics import joint_metrics, metrics_table  # noqa: E402

PAPER = ROOT / "scenarios" / "paper.toml"
SUBSTEPS = (1, 2, 4, 8)


def main() -> int:
    fmu_dir = Path(tempfile.mkdtemp(prefix="armcosim_substeps_"))
    try:
        ensure_built(fmu_dir)
        paper = load_scenario(PAPER, fmu_dir=fmu_dir)
        open_loop(paper)
        closed_loop(paper)
    finally:
        shutil.rmtree(fmu_dir, ignore_errors=True)
    from armcosim.application.process_exit import exit_process
    exit_process(0)


def open_loop(paper) -> None:
    result = Master(paper.with_overrides(["plant.substeps=16"])).run()
    values = {spec.name: spec.default for spec in PLANT_PARAMETERS}
    values.update(paper.instances["plant"].parameters)
    model = manipulator_from_values(values)
    # Row k + 1 holds the torque the controller computed at t_k: it acts over [t_k, t_k + h].
    torques = list(zip(result.column("controller.tau[1]")[1:], result.column("controller.tau[2]")[1:]))
    h, t0, steps = paper.step_size, paper.start_time, paper.step_count
    start = (values["q0[1]"], values["q0[2]"], values["dq0[1]"], values["dq0[2]"])

    reference = np.empty((steps + 1, 4))
    reference[0] = start
    for k, tau in enumerate(torques):
        acceleration = model.held_torque_acceleration(tau)
        solution = solve_ivp(lambda t, x, acceleration=acceleration: (x[2], x[3], *acceleration(t, *x)),
                             (t0 + k * h, t0 + (k + 1) * h),
                             reference[k], method="DOP853", rtol=1e-13, atol=1e-14)
        reference[k + 1] = solution.y[:, -1]

    print(f"open loop, the plant with controller 1's held torques of the paper scenario ({steps} steps of "
          f"{h:g} s), RK4 against DOP853 (rtol 1e-13):")
    print(f"{'substeps':>8}  {'max |q| error, one step':>24}  {'max |q| error over 10 s':>24}  "
          f"{'max |dq| error over 10 s':>25}")
    for substeps in SUBSTEPS:
        local, state, path = 0.0, start, np.empty((steps + 1, 4))
        path[0] = start
        for k, tau in enumerate(torques):
            acceleration = model.held_torque_acceleration(tau)
            one = integrate_two_joints(acceleration, t0 + k * h, tuple(reference[k]), h, substeps)
            local = max(local, abs(one[0] - reference[k + 1, 0]), abs(one[1] - reference[k + 1, 1]))
            state = integrate_two_joints(acceleration, t0 + k * h, state, h, substeps)
            path[k + 1] = state
        error = np.abs(path - reference).max(axis=0)
        print(f"{substeps:>8}  {local:>24.1e}  {error[:2].max():>24.1e}  {error[2:].max():>25.1e}")


def closed_loop(paper) -> None:
    print("\nclosed loop through the FMUs, against 16 sub-steps:")
    print(f"{'controller':>10}  {'substeps':>8}  {'max |q - q_16|':>14}  metrics table as with 16")
    for variant in (1, 2, 3, 4):
        runs = {n: Master(paper.with_overrides([f"controller.variant={variant}", f"plant.substeps={n}"])).run()
                for n in (16, 4, 1)}
        table = {n: metrics_table(joint_metrics(r), paper.stop_time, 0.02) for n, r in runs.items()}
        for n in (4, 1):
            difference = max(float(np.max(np.abs(runs[n].column(f"plant.q[{j}]") - runs[16].column(f"plant.q[{j}]"))))
                             for j in (1, 2))
            print(f"{variant:>10}  {n:>8}  {difference:>14.1e}  {'same' if table[n] == table[16] else 'differs'}")


if __name__ == "__main__":
    sys.exit(main())
