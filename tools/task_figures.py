"""The figures of docs/tasks.md, from runs of the shipped task scenarios (python tools/task_figures.py).

Each figure shows what a feature of docs/tasks.md changes: the Panda's pick-and-place (its reference
through the waypoints and the tracking error), the UR5e's tool circle (the tool's path and its
position error), a multi-rate run (the paper's controller at 1, 2 and 5 ms on a 1 ms plant), and
the UR5e's controller on joint sensors of four settings.
Written into docs/tasks/ as PNG.
"""
from __future__ import annotations

import copy
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from armcosim.master.cosimulation import Master  # noqa: E402
from armcosim.robot_model.kinematics import tool_pose  # noqa: E402
from armcosim.application.run_options import RunOptions  # noqa: E402
from armcosim.tasks.motion_file import read_motion_file  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "tasks"


def run(name: str, **changes):
    scenario = RunOptions(scenario=name, fmu_dir=FMU_DIR).check().scenario
    for key, value in changes.items():
        setattr(scenario, key, value)
    return scenario, Master(scenario).run()


def pick_and_place() -> Path:
    scenario, result = run("panda-pick-and-place")
    _, motion = scenario.task
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for j in range(1, 8):
        line, = top.plot(result.time, result.column(f"trajectory.q_ref[{j}]"), label=f"joint {j}")
        bottom.plot(result.time, 1e3 * (result.column(f"trajectory.q_ref[{j}]") - result.column(f"plant.q[{j}]")),
                    color=line.get_color())
    stops = [t for t in motion.table.knots if max(map(abs, motion.table.evaluate(t)[1])) == 0.0]
    for t in stops + [motion.end_time]:
        top.axvline(t, color="0.8", lw=0.8, zorder=0)
    top.set_ylabel("q_ref (rad)")
    top.set_title("Panda pick-and-place: jerk-limited motion through the waypoints (grey: at rest)")
    top.legend(ncol=4, fontsize=8)
    bottom.set_ylabel("e = q_ref - q (mrad)")
    bottom.set_xlabel("t (s)")
    return save(figure, "panda_pick_and_place.png")


def tool_circle() -> Path:
    scenario, result = run("ur5e-tool-circle")
    robot, motion = scenario.task
    n = robot.n
    wanted = np.array([tool_pose(robot, motion.tool, [result.column(f"trajectory.q_ref[{j}]")[k] for j in range(1, n + 1)])[1]
                       for k in range(len(result.time))])
    actual = np.array([tool_pose(robot, motion.tool, [result.column(f"plant.q[{j}]")[k] for j in range(1, n + 1)])[1]
                       for k in range(len(result.time))])
    poses = read_motion_file(motion.source)
    x, y = (np.array([row[poses.columns.index(axis)] for row in poses.rows]) for axis in ("x", "y"))
    figure, (left, right) = plt.subplots(1, 2, figsize=(10, 4.5))
    left.plot(1e3 * wanted[:, 0], 1e3 * wanted[:, 1], label="reference (FK of q_ref)")
    left.plot(1e3 * actual[:, 0], 1e3 * actual[:, 1], "--", label="tool (FK of q)")
    left.plot(1e3 * x, 1e3 * y, "o", label="poses of the file")
    left.set_aspect("equal")
    left.set_xlabel("x (mm)")
    left.set_ylabel("y (mm)")
    left.set_title("UR5e tool0 in the root frame, z = 350 mm")
    left.legend(fontsize=8)
    right.plot(result.time, 1e3 * np.linalg.norm(wanted - actual, axis=1))
    right.set_xlabel("t (s)")
    right.set_ylabel("|tool position error| (mm)")
    right.set_title("the tool's position error")
    return save(figure, "ur5e_tool_circle.png")


def multi_rate() -> Path:
    figure, (left, right) = plt.subplots(1, 2, figsize=(10, 4))
    base = RunOptions(scenario="paper", fmu_dir=FMU_DIR, stop=2.0).check().scenario
    for step in (0.001, 0.002, 0.005):
        scenario = copy.deepcopy(base)
        scenario.instances["controller"].step = step
        result = Master(scenario).run()
        label = f"controller every {step * 1e3:g} ms"
        left.semilogy(result.time, np.abs(result.column("trajectory.q_ref[2]") - result.column("plant.q[2]")),
                      label=label, lw=0.8)
        zoom = (result.time >= 1.5) & (result.time <= 1.53)
        right.step(result.time[zoom], result.column("controller.tau[2]")[zoom], where="post", label=label)
    left.set_xlabel("t (s)")
    left.set_ylabel("|e_2| (rad)")
    left.set_title("paper's arm at 1 ms, the controller at its own step")
    left.legend(fontsize=8)
    right.set_xlabel("t (s)")
    right.set_ylabel("tau_2 (N.m)")
    right.set_title("the torque, held over the controller's step")
    return save(figure, "multi_rate.png")


def sensors() -> Path:
    figure, (left, right) = plt.subplots(1, 2, figsize=(10, 4))
    for label, settings in (("exact q, dq (no sensor)", None),
                            ("counts=1048576, velocity_filter=2 ms", (("counts", 2 ** 20), ("velocity_filter", 0.002))),
                            ("counts=65536, noise=1e-5", (("counts", 65536), ("noise", 1e-5), ("seed", 3))),
                            ("counts=4096", (("counts", 4096), ("seed", 3)))):
        scenario = RunOptions(robot="ur5e", sensor=settings, stop=2.0, fmu_dir=FMU_DIR).check().scenario
        result = Master(scenario).run()
        left.semilogy(result.time, np.abs(result.column("trajectory.q_ref[2]") - result.column("plant.q[2]")),
                      label=label, lw=0.8)
        zoom = (result.time >= 1.0) & (result.time <= 1.05)
        right.plot(result.time[zoom], result.column("controller.tau[2]")[zoom], label=label, lw=0.8)
    left.set_xlabel("t (s)")
    left.set_ylabel("|e_2| = |q_ref,2 - q_2| (rad, the true angle)")
    left.set_title("UR5e's default sine, the controller on its sensors")
    left.legend(fontsize=7)
    right.set_xlabel("t (s)")
    right.set_ylabel("tau_2 (N.m)")
    right.set_title("the shoulder's torque")
    return save(figure, "sensors.png")


def save(figure, name: str) -> Path:
    OUT.mkdir(parents=True, exist_ok=True)
    figure.tight_layout()
    figure.savefig(OUT / name, dpi=90)
    plt.close(figure)
    return OUT / name


if __name__ == "__main__":
    FMU_DIR = Path(sys.argv[1]) if len(sys.argv) > 1 else None
    for make in (pick_and_place, tool_circle, multi_rate, sensors):
        print(make())
