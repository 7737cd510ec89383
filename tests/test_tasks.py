"""A lab's task as the reference (armcosim.tasks, docs/tasks.md): motions from joint waypoints, a
recording and tool poses, their tables in the trajectory FMUs (Python and C, bit for bit), the task
metrics, and the refusals of bad input before anything runs."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from helpers import ROOT, SingleFmu
from armcosim.cli.main import main
from armcosim.robot_model.urdf_reader import load_urdf
from armcosim.robot_model.kinematics import solve_ik, tool_frame, tool_jacobian, tool_pose
from armcosim.robots import shipped_robot
from armcosim.tasks.motion import load_motion
from armcosim.tasks.motion_file import MotionError
from armcosim.trajectory_fmu.table import TableReference

TASKS = ROOT / "scenarios" / "tasks"
PANDA, UR5E = shipped_robot("panda"), shipped_robot("ur5e")


@pytest.fixture(scope="module")
def panda():
    return load_urdf(PANDA)


@pytest.fixture(scope="module")
def ur5e():
    return load_urdf(UR5E)


def write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


WAYPOINTS = """# acceleration = 3.0
# jerk = 30.0
q1,q2,q3,q4,q5,q6,q7
0,0,0,-1.5,0,1.8,0.8
0.6,0.3,-0.2,-1.2,0.1,1.5,0.8
0.6,0.5,-0.2,-1.0,0.1,1.5,0.2
-0.4,0.2,0.3,-1.8,-0.3,2.0,0.5
"""


def derivative_errors(table: TableReference) -> tuple[float, float]:
    """The largest |dq - (q(t+d) - q(t-d)) / 2d| and the same for ddq, d = 1e-5 s, at the middle of
    every interval (inside one quintic: a central difference across a knot would see the jump of
    the jerk there)."""
    worst_velocity = worst_acceleration = 0.0
    for left, right in zip(table.knots, table.knots[1:]):
        t, delta = 0.5 * (left + right), min(1e-5, 0.25 * (right - left))
        q_plus, dq_plus, _ = table.evaluate(t + delta)
        q_minus, dq_minus, _ = table.evaluate(t - delta)
        _, dq, ddq = table.evaluate(t)
        worst_velocity = max(worst_velocity, *(abs(v - (a - b) / (2 * delta)) for v, a, b in zip(dq, q_plus, q_minus)))
        worst_acceleration = max(worst_acceleration, *(abs(v - (a - b) / (2 * delta))
                                                       for v, a, b in zip(ddq, dq_plus, dq_minus)))
    return worst_velocity, worst_acceleration


def test_waypoints_are_passed_at_rest_within_the_limits_and_derivatives_agree(tmp_path, panda):
    motion = load_motion(write(tmp_path / "w.csv", WAYPOINTS), panda, PANDA)
    table = motion.table
    # The plan is reproduced to rounding: the knots are ruckig's phase boundaries, where the plan
    # is a cubic per joint, and the quintic matching its value, slope and curvature is that cubic.
    assert motion.fit_error < 1e-12
    assert table.first == (0.0, 0.0, 0.0, -1.5, 0.0, 1.8, 0.8)
    rows = [tuple(map(float, line.split(","))) for line in WAYPOINTS.strip().splitlines()[3:]]
    # Each waypoint is reached, at rest: find the knot where the table equals it.
    for row in rows[1:]:
        hits = [t for t in table.knots if max(abs(a - b) for a, b in zip(table.evaluate(t)[0], row)) < 1e-12
                or (t == table.end_time and table.last == row)]
        assert hits, row
        _, dq, ddq = table.evaluate(hits[0] - 1e-12 if hits[0] == table.end_time else hits[0])
        assert max(map(abs, dq)) < 1e-9 and max(map(abs, ddq)) < 1e-6
    times = np.linspace(table.start_time, table.end_time, 3001)[1:-1]
    samples = np.array([np.concatenate(table.evaluate(t)) for t in times])
    n = panda.n
    velocity, acceleration = samples[:, n:2 * n], samples[:, 2 * n:]
    # Within the limits up to rounding (ruckig's plan touches the acceleration limit exactly).
    assert np.all(np.abs(velocity) <= np.array(panda.velocity) * (1 + 1e-9))
    assert np.all(np.abs(acceleration) <= 3.0 * (1 + 1e-9))
    jerk = np.diff(acceleration, axis=0) / np.diff(times)[:, None]
    assert np.max(np.abs(jerk)) <= 30.0 * 1.01          # finite differences over 0.8 ms of a piecewise-constant jerk
    assert np.all((samples[:, :n] >= np.array(panda.lower)) & (samples[:, :n] <= np.array(panda.upper)))
    # dq and ddq are the derivatives of q and dq: central differences agree to their own error
    # (d^2 |d3q| / 6 ~ 1e-9 for dq, none for ddq of a cubic, and the rounding 1e-16 / d ~ 1e-11).
    dv, da = derivative_errors(table)
    assert dv < 1e-8 and da < 1e-8


def test_a_time_column_is_kept_and_a_time_too_soon_is_refused_with_its_line(tmp_path, panda):
    text = WAYPOINTS.replace("q1,", "time,q1,").splitlines()
    rows = ["0.5," + text[3], "3.0," + text[4], "5.0," + text[5], "8.5," + text[6]]
    motion = load_motion(write(tmp_path / "t.csv", "\n".join(text[:3] + rows)), panda, PANDA)
    assert motion.table.start_time == 0.5 and motion.end_time == pytest.approx(8.5, abs=1e-9)
    assert motion.table.evaluate(3.0)[0] == pytest.approx(tuple(map(float, text[4].split(","))), abs=1e-12)
    rows[2] = "3.2," + text[5]
    with pytest.raises(MotionError, match=r"t\.csv, line 6: time = 3\.2 comes too soon: the limits need"):
        load_motion(write(tmp_path / "t.csv", "\n".join(text[:3] + rows)), panda, PANDA)


def test_pass_through_keeps_moving_at_inner_waypoints(tmp_path, panda):
    line = "# acceleration = 3.0\n# jerk = 30.0\nq1,q2,q3,q4,q5,q6,q7\n" + "\n".join(
        ",".join(f"{v:.3f}" for v in (0.2 * k, 0.1 * k, 0.0, -1.5 + 0.1 * k, 0.0, 1.8, 0.8)) for k in range(4))
    stop = load_motion(write(tmp_path / "s.csv", line), panda, PANDA)
    through = load_motion(write(tmp_path / "p.csv", "# pass_through = true\n" + line), panda, PANDA)
    assert through.end_time < 0.8 * stop.end_time and through.fit_error < 1e-12
    # At the second waypoint (q1 = 0.2) joint 1 moves on at the via velocity, 2 x min(0.2, 0.2) rad/s.
    knot = next(t for t in through.table.knots if abs(through.table.evaluate(t)[0][0] - 0.2) < 1e-12)
    assert through.table.evaluate(knot)[1][0] == pytest.approx(0.4, abs=1e-12)


def test_a_recorded_motion_is_its_cubic_spline(tmp_path, panda):
    from scipy.interpolate import CubicSpline

    times = np.linspace(0.0, 2.0, 41)
    middle = [(lower + upper) / 2 for lower, upper in zip(panda.lower, panda.upper)]
    q = np.array([[middle[j] + 0.3 * math.sin(1.5 * t + j) for j in range(7)] for t in times])
    text = "# motion = \"recorded\"\ntime," + ",".join(panda.joint_names) + "\n" + "\n".join(
        ",".join(repr(float(v)) for v in (t, *row)) for t, row in zip(times, q))
    motion = load_motion(write(tmp_path / "r.csv", text), panda, PANDA)
    spline = CubicSpline(times, q, axis=0)
    for t in np.linspace(0.0, 1.999, 97):
        got = motion.table.evaluate(t)
        # The quintic through the spline's value, slope and curvature at both knots is that cubic:
        # equal up to the rounding of the coefficients (1e-12 relative).
        for order in range(3):
            assert np.allclose(got[order], spline(t, order), atol=1e-9, rtol=0), (t, order)
    assert motion.table.evaluate(0.0)[0] == tuple(q[0])


def test_a_recording_faster_than_the_velocity_limits_is_refused_with_its_line(tmp_path, panda):
    rows = "\n".join(f"{0.01 * k:.2f},{0.05 * k:.2f},0,0,-1.5,0,1.8,0.8" for k in range(6))   # 5 rad/s on joint 1
    text = f"# motion = \"recorded\"\ntime,q1,q2,q3,q4,q5,q6,q7\n{rows}\n"
    with pytest.raises(MotionError, match=r"r\.csv, line 3: the recording moves panda_joint1 at 5 rad/s, over its "
                                          r"velocity limit 2\.175"):
        load_motion(write(tmp_path / "r.csv", text), panda, PANDA)


def test_forward_kinematics_and_jacobian_agree_with_pinocchio(panda, ur5e):
    import pinocchio

    rng = np.random.default_rng(7)
    for urdf, robot, link in ((PANDA, panda, None), (UR5E, ur5e, None), (UR5E, ur5e, "forearm_link")):
        tool = tool_frame(urdf, robot, link)
        model = pinocchio.buildModelFromUrdf(str(urdf))
        data, frame = model.createData(), model.getFrameId(tool.link)
        joints = [model.joints[model.getJointId(name)] for name in robot.joint_names]
        for _ in range(10):
            q = rng.uniform(np.maximum(robot.lower, -3), np.minimum(robot.upper, 3))
            q_pin = pinocchio.neutral(model)
            for joint, value in zip(joints, q):
                q_pin[joint.idx_q] = value
            pinocchio.framesForwardKinematics(model, data, q_pin)
            rotation, origin = tool_pose(robot, tool, q)
            # The same products of the same rotations: equal to rounding.
            assert np.allclose(origin, data.oMf[frame].translation, atol=1e-12)
            assert np.allclose(rotation, data.oMf[frame].rotation, atol=1e-12)
            expected = pinocchio.computeFrameJacobian(model, data, q_pin, frame, pinocchio.LOCAL_WORLD_ALIGNED)
            assert np.allclose(tool_jacobian(robot, tool, q), expected[:, [j.idx_v for j in joints]], atol=1e-12)


def test_inverse_kinematics_finds_a_reachable_pose(ur5e):
    tool = tool_frame(UR5E, ur5e)
    target = (0.3, -0.2, 0.5, -0.7, 0.9, 0.1)
    rotation, origin = tool_pose(ur5e, tool, target)
    solution = solve_ik(ur5e, tool, origin, rotation, (0.0, -1.2, 1.2, -0.5, 1.0, 0.0))
    assert solution.converged
    got_rotation, got_origin = tool_pose(ur5e, tool, solution.q)
    assert np.linalg.norm(got_origin - origin) < 1e-9 and np.allclose(got_rotation, rotation, atol=1e-9)


def test_the_shipped_tool_circle_puts_the_tool_on_every_pose(ur5e):
    motion = load_motion(TASKS / "ur5e-tool-circle.csv", ur5e, UR5E)
    assert motion.tool.link == "tool0"
    poses = [tuple(map(float, line.split(","))) for line in (TASKS / "ur5e-tool-circle.csv").read_text().splitlines()
             if line and not line.startswith(("#", "x"))]
    # The plan stops or passes at each waypoint at a knot: the tool is on the pose there (IK to 1e-9 m).
    positions = {tuple(np.round(tool_pose(ur5e, motion.tool, motion.table.evaluate(t)[0])[1], 7))
                 for t in motion.table.knots[:-1]} | {tuple(np.round(tool_pose(ur5e, motion.tool, motion.table.last)[1], 7))}
    for x, y, z, *_ in poses:
        assert (round(x, 7), round(y, 7), round(z, 7)) in positions


@pytest.mark.parametrize("case, text, expected", [
    ("outside the limits", WAYPOINTS.replace("-1.0,0.1", "-0.01,0.1"),
     r"w\.csv, line 6: panda_joint4 = -0\.01 is outside the joint's limits \[-3\.0718, -0\.0698\]"),
    ("time not increasing", "# acceleration = 3\n# jerk = 30\ntime,q1,q2,q3,q4,q5,q6,q7\n0,0,0,0,-1.5,0,1.8,0.8\n"
     "1,0,0,0,-1.5,0,1.8,0.8\n1,0,0,0,-1.5,0,1.8,0.8\n",
     r"w\.csv, line 6: time = 1\.0 does not increase"),
    ("a missing joint", WAYPOINTS.replace(",q7", "").replace(",0.8\n", "\n").replace(",0.2\n", "\n").replace(",0.5\n", "\n"),
     r"w\.csv: no column for joint\(s\) q7"),
    ("NaN", WAYPOINTS.replace("0.6,0.5", "nan,0.5"), r"w\.csv, line 6: q1 = 'nan' is not a finite number"),
    ("a limit of zero", WAYPOINTS.replace("jerk = 30.0", "jerk = 0"), r"jerk = 0 must be a finite number > 0"),
    ("no acceleration limit", WAYPOINTS.replace("# acceleration = 3.0\n", ""), r"w\.csv: no acceleration limit"),
    ("an unknown option", "# accel = 3\n" + WAYPOINTS, r"w\.csv, line 1: unknown option 'accel'"),
    ("a tool for waypoints", "# tool = \"panda_link8\"\n" + WAYPOINTS, r"w\.csv: a tool link .* goes with tool poses"),
])
def test_bad_motion_files_exit_2_naming_the_row_or_key_before_anything_runs(tmp_path, capsys, case, text, expected):
    out = tmp_path / "out"
    code = main(["run", "--robot", "panda", "--reference", str(write(tmp_path / "w.csv", text)),
                 "--fmu-dir", str(tmp_path / "fmus"), "--out", str(out), "--figures", "none"])
    assert code == 2
    assert __import__("re").search(expected, capsys.readouterr().err), case
    assert not out.exists() and not (tmp_path / "fmus").exists()      # nothing built, nothing written


def test_an_unreachable_pose_and_a_bad_limit_option_exit_2(tmp_path, capsys):
    poses = write(tmp_path / "p.csv", "# acceleration = 4\n# jerk = 40\nx,y,z,roll,pitch,yaw\n-0.45,-0.13,0.35,3.14159,0,1.5708\n"
                  "2.0,0.0,0.35,3.14159,0,1.5708\n")
    assert main(["build", "--robot", "ur5e", "--reference", str(poses), "--fmu-dir", str(tmp_path / "f")]) == 2
    assert "p.csv, line 5: the pose of tool0 is unreachable" in capsys.readouterr().err
    assert main(["build", "--robot", "ur5e", "--reference", str(poses), "--limits", "jerk=-1",
                 "--fmu-dir", str(tmp_path / "f")]) == 2
    assert "--limits: jerk = -1.0 must be a finite number > 0" in capsys.readouterr().err
    assert main(["build", "--robot", "ur5e", "--reference", str(poses), "--tool", "no_link",
                 "--fmu-dir", str(tmp_path / "f")]) == 2
    assert "--tool 'no_link':" in capsys.readouterr().err and not (tmp_path / "f").exists()


def test_the_python_and_native_trajectory_fmus_give_the_table_bit_for_bit(tmp_path, panda):
    from armcosim.builder.native import NativeBuildError, require_tools
    from armcosim.builder.robot_fmus import ensure_motion_built
    from armcosim.builder.robot_native import motion_native_built

    try:
        require_tools()
    except NativeBuildError as missing:
        pytest.skip(str(missing))
    motion = load_motion(TASKS / "panda-pick-and-place.csv", panda, PANDA)
    python, _ = ensure_motion_built(tmp_path, panda, "Panda", motion)
    native, _ = motion_native_built(motion, python, tmp_path / "native")
    names = [f"{kind}[{i}]" for kind in ("q_ref", "dq_ref", "ddq_ref") for i in range(1, 8)]
    h, steps = 0.001, int(motion.end_time / 0.001) + 200            # past the end: held at rest
    with SingleFmu(python) as py, SingleFmu(native) as c:
        for k in range(steps):
            expected = py.get(*names)
            assert c.get(*names) == expected, k
            now = (k - 1) * h + h if k else 0.0           # after doStep(t, h): the reference at t + h
            position, velocity, acceleration = motion.table.evaluate(now)
            assert expected == [*position, *velocity, *acceleration], k
            py.step(k * h, h)
            c.step(k * h, h)
    with SingleFmu(python, {"delay": 0.25}) as py, SingleFmu(native, {"delay": 0.25}) as c:
        for k in range(400):
            now = (k - 1) * h + h if k else 0.0
            assert c.get(*names) == py.get(*names) == list(np.concatenate(motion.table.evaluate(now - 0.25))), k
            py.step(k * h, h)
            c.step(k * h, h)


def test_the_shipped_pick_and_place_stops_at_the_motions_end_and_reports_task_metrics(tmp_path, capsys):
    from armcosim.application.run_options import RunOptions

    scenario = RunOptions(scenario=ROOT / "scenarios" / "panda-pick-and-place.toml", fmu_dir=tmp_path / "fmus").check().scenario
    motion = load_motion(TASKS / "panda-pick-and-place.csv", load_urdf(PANDA), PANDA)
    assert scenario.stop_time == pytest.approx(math.ceil(motion.end_time * 1000) / 1000)   # 7.065 s
    assert scenario.instances["plant"].parameters["q0[4]"] == -2.356     # the plant starts on the first waypoint
    out = tmp_path / "run"                       # the first 1.5 s: two moves, to the part and down to it
    assert main(["run", str(ROOT / "scenarios" / "panda-pick-and-place.toml"), "--fmu-dir", str(tmp_path / "fmus"),
                 "--out", str(out), "--figures", "none", "--stop", "1.5"]) == 0
    assert "task metrics over the whole run:" in capsys.readouterr().out
    record = json.loads((out / "run.json").read_text())
    joints = record["task"]["joints"]
    assert len(joints) == 7 and record["task"]["tool"] is None
    # Controller 1 tracks the jerk-limited motion to well under a milliradian (0.6 mrad at most,
    # in the first 0.2 s while the observer converges: docs/tasks.md's figure).
    assert all(0 < j["largest_error"] < 1e-3 and 0 < j["rmse"] <= j["largest_error"] for j in joints)
    assert all(j["energy"] > 0 and j["torque_variation"] > 0 and j["time_at_limit"] == 0.0 for j in joints)


def test_task_metrics_by_hand_and_in_any_blocks():
    from armcosim.study.metrics import TrackedJoint
    from armcosim.study.task_metrics import TaskMetricsAccumulator

    names = ["r", "m", "tau", "dq"]
    time = np.arange(6) * 0.5
    rows = np.array([[0.0, 0.0, 1.0, 2.0], [1.0, 0.5, -3.0, 1.0], [1.0, 1.5, 4.0, -1.0],
                     [0.0, 0.0, 4.0, 0.5], [2.0, 1.0, 0.0, 3.0], [0.0, 0.0, -5.0, 0.0]])
    joint = (TrackedJoint("r", "m", "tau"),)

    def metrics(blocks):
        sink = TaskMetricsAccumulator(names, joint, ["dq"], lambda: [4.0])
        for block in blocks:
            sink.write(time[block], rows[block])
        return sink.metrics()

    found, tool = metrics([slice(0, 6)])
    (m,) = found
    assert tool is None
    assert m.largest_error == 1.0                                   # rows 4: 2 - 1
    assert m.rmse == pytest.approx(math.sqrt((0.25 + 0.25 + 1.0) / 6))
    assert m.time_at_limit == 1.0                                   # rows 2 and 3 (|tau| = 4) held 0.5 s each
    assert m.torque_variation == pytest.approx((4 + 7 + 0 + 4 + 5) / 2.5)   # sum |d tau| over 2.5 s
    assert m.energy == pytest.approx(0.5 * (2 + 3 + 4 + 2 + 0))      # |tau dq| of rows 0-4, each held 0.5 s
    assert metrics([slice(0, 2), slice(2, 3), slice(3, 6)]) == (found, None)    # the blocks do not matter
