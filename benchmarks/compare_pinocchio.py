"""robot_model's dynamics against Pinocchio's for every shipped robot.

    python benchmarks/compare_pinocchio.py [--states N]

Pinocchio (a rigid-body library written elsewhere, `pip install pin`) reads the same URDF file with
its own parser. At N random states per robot (default 1000; positions inside the joint limits,
speeds in [-2, 2], accelerations and torques from [-5, 5] rad/s2) the script prints the largest
difference of M (CRBA), C dq + G and G (RNEA), the inverse dynamics, and ddq (our Cholesky solve
against Pinocchio's ABA for the same torque), each relative to the largest entry of Pinocchio's
value at that state. About 20 s.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pinocchio

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from pinocchio_reference import configuration, full_mass_matrix, pinocchio_model  # noqa: E402

from armcosim.robot_model import dynamics  # noqa: E402
from armcosim.robot_model.urdf_reader import load_urdf  # noqa: E402
from armcosim.robots import SHIPPED, shipped_robot  # noqa: E402


def relative(ours, reference) -> float:
    reference = np.asarray(reference)
    return float(np.max(np.abs(np.asarray(ours) - reference)) / np.max(np.abs(reference)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--states", type=int, default=1000, help="random states per robot (default 1000)")
    states = parser.parse_args().states
    print(f"largest relative difference to Pinocchio {pinocchio.__version__} over {states} random states")
    print(f"{'robot':16s} {'n':>2s} {'M':>9s} {'C dq + G':>9s} {'G':>9s} {'tau(ddq)':>9s} {'ddq(tau)':>9s}")
    rng = np.random.default_rng(0)
    for name in SHIPPED:
        text = shipped_robot(name).read_text()
        robot = load_urdf(text)
        model = pinocchio_model(text, robot)
        data = model.createData()
        lower, upper = np.maximum(robot.lower, -np.pi), np.minimum(robot.upper, np.pi)
        worst = np.zeros(5)
        for _ in range(states):
            q = rng.uniform(lower, upper)
            dq, ddq, tau = rng.uniform(-2, 2, robot.n), rng.uniform(-5, 5, robot.n), rng.uniform(-5, 5, robot.n)
            qp = configuration(model, q)
            worst = np.maximum(worst, [
                relative(dynamics.inertia_matrix(robot, list(q)), full_mass_matrix(model, data, qp)),
                relative(dynamics.bias_forces(robot, list(q), list(dq)), pinocchio.nonLinearEffects(model, data, qp, dq)),
                relative(dynamics.gravity_forces(robot, list(q)), pinocchio.computeGeneralizedGravity(model, data, qp)),
                relative(dynamics.inverse_dynamics(robot, list(q), list(dq), list(ddq)),
                         pinocchio.rnea(model, data, qp, dq, ddq)),
                relative(dynamics.forward_dynamics(robot, list(q), list(dq), list(tau)),
                         pinocchio.aba(model, data, qp, dq, tau))])
        print(f"{name:16s} {robot.n:2d} " + " ".join(f"{x:9.1e}" for x in worst))


if __name__ == "__main__":
    main()
