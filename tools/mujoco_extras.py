"""What the controller does not model, on the Panda: the shipped panda-mujoco scenario with each of
the MuJoCo plant's extras switched on alone (docs/robots.md), its tracking error per case as a table
(RMS of e over t > 2 s and max |e| after 5 s, worst joint) and one figure (docs/robots-mujoco-extras.png).

    python tools/mujoco_extras.py [--out DIR] [--figure docs/robots-mujoco-extras.png]

Runs `armcosim run panda-mujoco --set ...` once per case (about 20 s each on one core).
"""
from __future__ import annotations

import argparse
import csv
import subprocess
import sys
from pathlib import Path

import numpy as np

JOINTS = 7
#: case -> the plant parameters it sets (SI units).
CASES = {
    "none (the shipped scenario)": [],
    "rotor inertia: armature 0.1 kg.m2 on every joint": [f"plant.armature[{i}]=0.1" for i in range(1, JOINTS + 1)],
    "dry friction: frictionloss 1 N.m on every joint": [f"plant.frictionloss[{i}]=1.0" for i in range(1, JOINTS + 1)],
    "joint limits on (the description's)": ["plant.joint_limits=1"],
    "torque limit: 40 N.m on joint 2 (forcerange; the loop asks 45)": ["plant.limit_torque=1", "plant.effort[2]=40.0"],
    "torque limit: 30 N.m on joint 2 (forcerange)": ["plant.limit_torque=1", "plant.effort[2]=30.0"],
    "payload: 3 kg, centre 0.2 m along the last joint's z, picked up at 5 s": [
        "plant.payload_mass=3.0", "plant.payload_com_z=0.2", "plant.payload_ixx=0.005", "plant.payload_iyy=0.005",
        "plant.payload_izz=0.005", "plant.payload_time=5.0"],
}


def run(case: str, sets: list[str], out: Path) -> tuple[np.ndarray, np.ndarray]:
    folder = out / f"case{list(CASES).index(case)}"
    command = [sys.executable, "-m", "armcosim.cli.main", "run", "panda-mujoco", "--figures", "none", "--out",
               str(folder), *[word for assignment in sets for word in ("--set", assignment)]]
    subprocess.run(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)   # a failed run keeps its rows
    with open(folder / "result.csv") as file:
        rows = csv.reader(file)
        header = next(rows)
        columns = [header.index(f"controller.e[{i}]") for i in range(1, JOINTS + 1)]
        data = np.array([[float(x) for x in row] for row in rows])
    return data[:, 0], data[:, columns]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results/mujoco-extras"))
    parser.add_argument("--figure", type=Path, default=Path("docs/robots-mujoco-extras.png"))
    args = parser.parse_args()
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axis = plt.subplots(figsize=(9, 4.5))
    print("| case | RMS e, t > 2 s (rad, worst joint) | max abs e, t > 5 s (rad, worst joint) |")
    print("| --- | --- | --- |")
    for case, sets in CASES.items():
        time, error = run(case, sets, args.out)
        if time[-1] < 10.0:
            print(f"| {case} | the loop diverged at t = {time[-1]:.3g} s | |")
            axis.semilogy(time, np.max(np.abs(error), axis=1) + 1e-12, label=case + " (diverged)", linewidth=0.8)
            continue
        late = time > 2.0
        rms = np.sqrt(np.mean(error[late] ** 2, axis=0))
        after = np.max(np.abs(error[time > 5.0]), axis=0)
        print(f"| {case} | {rms.max():.3g} (joint {rms.argmax() + 1}) | {after.max():.3g} (joint {after.argmax() + 1}) |")
        axis.semilogy(time, np.max(np.abs(error), axis=1) + 1e-12, label=case, linewidth=0.8)
    axis.set_xlabel("t (s)")
    axis.set_ylabel("max over joints |e| (rad)")
    axis.set_title("Panda on the MuJoCo plant, controller 1: each unmodelled effect alone")
    axis.legend(fontsize=7)
    figure.tight_layout()
    args.figure.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(args.figure, dpi=110)
    print(f"figure: {args.figure}")


if __name__ == "__main__":
    main()
