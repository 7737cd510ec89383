"""What one evaluation of robot_model's plain-Python dynamics costs, per shipped robot.

Plain script (`python benchmarks/bench_robot_dynamics.py`, about 20 s): for each shipped robot, the
microseconds of one inverse_dynamics (RNEA), bias_forces (RNEA, ddq = 0), inertia_matrix (CRBA),
forward_dynamics (RNEA + CRBA + Cholesky solve) and, for scale, Pinocchio's C++ RNEA and ABA on the
same description (if installed). Each is the fastest of 7 repeats of 2000 calls at one random state,
in CPU time of this process (time.process_time: other load on the machine only ever slows a repeat
down, and time spent waiting for a core is not counted). The scale to expect: a plain-Python
Newton-Euler pass of 6 joints costs about 120 us; a plant step at h = 1 ms with RK4 needs four
forward dynamics per substep, the controller one inertia matrix and one bias.
"""
from __future__ import annotations

import time

import numpy as np

from armcosim.robot_model import dynamics
from armcosim.robot_model.urdf_reader import load_urdf
from armcosim.robots import SHIPPED, shipped_robot

CALLS = 2000
REPEATS = 7


def best_microseconds(call) -> float:
    best = float("inf")
    for _ in range(REPEATS):
        start = time.process_time()
        for _ in range(CALLS):
            call()
        best = min(best, time.process_time() - start)
    return best / CALLS * 1e6


def main() -> None:
    try:
        import pinocchio
    except ImportError:
        pinocchio = None
    print(f"{'robot':16s} {'n':>2s} {'RNEA':>8s} {'bias':>8s} {'CRBA':>8s} {'forward':>8s}   "
          f"{'pin RNEA':>8s} {'pin ABA':>8s}  (us per call)")
    rng = np.random.default_rng(10)
    for name in SHIPPED:
        robot = load_urdf(shipped_robot(name))
        q, dq, ddq = (list(rng.uniform(-1.0, 1.0, robot.n)) for _ in range(3))
        tau = dynamics.inverse_dynamics(robot, q, dq, ddq)
        row = [best_microseconds(lambda robot=robot, q=q, dq=dq, ddq=ddq: dynamics.inverse_dynamics(robot, q, dq, ddq)),
               best_microseconds(lambda robot=robot, q=q, dq=dq: dynamics.bias_forces(robot, q, dq)),
               best_microseconds(lambda robot=robot, q=q: dynamics.inertia_matrix(robot, q)),
               best_microseconds(lambda robot=robot, q=q, dq=dq, tau=tau: dynamics.forward_dynamics(robot, q, dq, tau))]
        text = f"{name:16s} {robot.n:2d} " + " ".join(f"{x:8.1f}" for x in row)
        if pinocchio is not None:
            model = pinocchio.buildModelFromUrdf(str(shipped_robot(name)))
            data = model.createData()
            qp = np.array([v for j in range(1, model.njoints) for v in (
                (np.cos(q[j - 1]), np.sin(q[j - 1])) if model.joints[j].nq == 2 else (q[j - 1],))])
            v, a, t = np.array(dq), np.array(ddq), np.array(tau)
            text += "   " + " ".join(f"{x:8.2f}" for x in (
                best_microseconds(lambda model=model, data=data, qp=qp, v=v, a=a:
                                  pinocchio.rnea(model, data, qp, v, a)),
                best_microseconds(lambda model=model, data=data, qp=qp, v=v, t=t:
                                  pinocchio.aba(model, data, qp, v, t))))
        print(text)


if __name__ == "__main__":
    main()
