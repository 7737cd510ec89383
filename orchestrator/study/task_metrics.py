"""The metrics of a task (a robot on a motion, docs/tasks.md), fed block by block as the run goes.

Per tracked joint, over the whole run: the largest |e| and the RMSE of e = q_ref - q, the time the
controller's torque is at or beyond the plant's effort limit (the torque the plant clamps when its
limit_torque is set), the chattering as the total variation of tau per second (sum |tau_(k+1) - tau_k|
over the run's length, N.m/s), and the energy as the integral of |tau dq| (J; the rectangle rule at the
recorded rows, each row's tau and dq held over the interval to the next). For a motion of tool poses,
the tool link's largest position error (mm): |FK(q) - FK(q_ref)| at every recorded row.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np

from armcosim.study.metrics import TrackedJoint, significant


@dataclass(frozen=True)
class TaskJointMetrics:
    joint: int
    largest_error: float       # rad
    rmse: float                # rad
    time_at_limit: float       # s; nan without an effort limit or torque
    torque_variation: float    # N.m/s; nan without torque
    energy: float              # J; nan without torque or velocity


@dataclass(frozen=True)
class ToolMetrics:
    link: str
    largest_error_mm: float
    at_time: float


class TaskMetricsAccumulator:
    """A sink of the master: write(time, values) per block of rows (values: rows x names)."""

    def __init__(self, names: list[str], joints: tuple[TrackedJoint, ...], velocities: list[str | None],
                 effort: Callable[[], list[float | None]], robot=None, tool=None) -> None:
        """effort(): per joint the plant's effort limit (or None), asked at the first block, once the
        FMUs are initialised; robot, tool: the description and kinematics.ToolFrame of tool poses."""
        index = {name: i for i, name in enumerate(names)}

        def column(name: str | None) -> int | None:
            return index.get(name) if name is not None else None

        self._reference = [index[j.reference] for j in joints]
        self._measured = [index[j.measured] for j in joints]
        self._torque = [column(j.torque) for j in joints]
        self._velocity = [column(v) for v in velocities]
        self._effort_of, self._effort = effort, [None] * len(joints)
        self.robot, self.tool = robot, tool
        n = len(joints)
        self._largest, self._squares, self._at_limit = [0.0] * n, [0.0] * n, [0.0] * n
        self._variation, self._energy = [0.0] * n, [0.0] * n
        self._rows, self._first, self._last = 0, math.nan, math.nan
        self._previous: np.ndarray | None = None     # the last row of the block before
        self._previous_time = math.nan
        self._tool_error, self._tool_time = 0.0, math.nan

    def write(self, time: np.ndarray, values: np.ndarray) -> None:
        if not len(time):
            return
        if self._previous is None:
            self._first, self._effort = float(time[0]), self._effort_of()
        rows = np.concatenate([self._previous, values]) if self._previous is not None else values
        times = np.concatenate([[self._previous_time], time]) if self._previous is not None else time
        spans = np.diff(times)                       # row k held until row k + 1
        held = rows[:-1]
        for i, (r, m, tau, dq) in enumerate(zip(self._reference, self._measured, self._torque, self._velocity)):
            error = values[:, r] - values[:, m]
            self._largest[i] = max(self._largest[i], float(np.max(np.abs(error))))
            self._squares[i] += float(np.sum(error * error))
            if tau is not None:
                self._variation[i] += float(np.sum(np.abs(np.diff(rows[:, tau]))))
                limit = self._effort[i]
                if limit is not None:
                    self._at_limit[i] += float(np.sum(spans[np.abs(held[:, tau]) >= limit]))
                if dq is not None:
                    self._energy[i] += float(np.sum(np.abs(held[:, tau] * held[:, dq]) * spans))
        if self.tool is not None:
            self._tool_rows(time, values)
        self._rows += len(time)
        self._previous, self._previous_time, self._last = values[-1:].copy(), float(time[-1]), float(time[-1])

    def _tool_rows(self, time: np.ndarray, values: np.ndarray) -> None:
        from armcosim.robot_model.kinematics import tool_pose

        for t, row in zip(time, values):
            _, wanted = tool_pose(self.robot, self.tool, [float(row[r]) for r in self._reference])
            _, actual = tool_pose(self.robot, self.tool, [float(row[m]) for m in self._measured])
            error = float(np.linalg.norm(wanted - actual)) * 1e3
            if error > self._tool_error:
                self._tool_error, self._tool_time = error, float(t)

    def metrics(self) -> tuple[list[TaskJointMetrics], ToolMetrics | None]:
        length = self._last - self._first
        found = []
        for i in range(len(self._reference)):
            has_torque = self._torque[i] is not None
            found.append(TaskJointMetrics(
                joint=i + 1, largest_error=self._largest[i],
                rmse=math.sqrt(self._squares[i] / self._rows) if self._rows else math.nan,
                time_at_limit=self._at_limit[i] if has_torque and self._effort[i] is not None else math.nan,
                torque_variation=self._variation[i] / length if has_torque and length > 0 else math.nan,
                energy=self._energy[i] if has_torque and self._velocity[i] is not None else math.nan))
        tool = ToolMetrics(self.tool.link, self._tool_error, self._tool_time) if self.tool is not None else None
        return found, tool


def task_table(joints: list[TaskJointMetrics], tool: ToolMetrics | None) -> str:
    """The task metrics as a plain-text table, a row per joint, and the tool's line."""
    header = (f"{'joint':>5}  {'max |e| (rad)':>13}  {'RMSE (rad)':>10}  {'at effort limit (s)':>19}  "
              f"{'tau variation (N.m/s)':>21}  {'energy |tau dq| (J)':>19}")
    lines = ["task metrics over the whole run:", header, "-" * len(header)]
    for m in joints:
        lines.append(f"{m.joint:>5}  {significant(m.largest_error):>13}  {significant(m.rmse):>10}  "
                     f"{significant(m.time_at_limit):>19}  {significant(m.torque_variation):>21}  "
                     f"{significant(m.energy):>19}")
    if tool is not None:
        lines.append(f"tool {tool.link}: largest position error {significant(tool.largest_error_mm)} mm "
                     f"(at t = {tool.at_time:.6g} s)")
    return "\n".join(lines)


def task_record(joints: list[TaskJointMetrics], tool: ToolMetrics | None) -> dict:
    """The task metrics for run.json (nan as null)."""
    def clean(values: dict) -> dict:
        return {key: (None if isinstance(v, float) and math.isnan(v) else v) for key, v in values.items()}

    return {"joints": [clean(asdict(m)) for m in joints], "tool": clean(asdict(tool)) if tool else None}


def measured_velocities(joints: tuple[TrackedJoint, ...], names: list[str]) -> list[str | None]:
    """Per tracked joint the recorded velocity beside its measured position (plant.q[i]: plant.dq[i])."""
    found = [joint.measured.replace(".q[", ".dq[", 1) if ".q[" in joint.measured else None for joint in joints]
    return [name if name in names else None for name in found]


def effort_limits(scenario, joints: tuple[TrackedJoint, ...], parameters: dict) -> list[float | None]:
    """Per tracked joint the effort limit of the plant its torque drives (that plant's effort[i]
    parameter as initialised: parameters is Master.parameters_used(); None when it has none)."""
    effort = []
    driven = {source: target for target, source in scenario.connections.items()}
    for joint in joints:
        target = driven.get(joint.torque) if joint.torque else None
        limit = None
        if target is not None and ".tau[" in target:
            instance, _, index = target.partition(".tau")
            value = parameters.get(instance, {}).get(f"effort{index}")
            limit = float(value) if isinstance(value, (int, float)) else None
        effort.append(limit)
    return effort
