"""Where a run took a robot's joints beyond their limits: per joint, how far past the position range
and past the velocity limit, from when, and when worst.

The limits are what the plant FMU declares: a robot plant's start parameters q0[i] and dq0[i] are
declared within the joint's position range and velocity limit (plant_fmu/robot_parameters.py), so
the tracked joint whose measured signal is INSTANCE.q[i] has the position limits of INSTANCE's
q0[i] and the velocity limit of its dq0[i], its velocity being INSTANCE.dq[i]. The joint's URDF
name and unit are those of q[i]'s description ("(joint i, NAME)") and unit. A joint whose FMU
declares no such range has no limits to leave (the paper's arm).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from armcosim.master.descriptions import model_description

_ELEMENT = re.compile(r"^(?P<base>\w+)\[(?P<index>\d+)\]$")
_JOINT_NAME = re.compile(r"\(joint \d+, (?P<name>[^)]*)\)")
_VELOCITY_UNITS = {"rad": "rad/s", "m": "m/s"}
#: An FMI 3.0 robot FMU's array lists its joints: "... (joints: j1, j2, j3)" (fmu_support/fmi3_description.py).
_ARRAY_NAMES = re.compile(r"\(joints: (?P<names>[^)]*)\)")


@dataclass(frozen=True)
class JointLimits:
    """One tracked joint's limits and where its position and velocity are recorded."""

    joint: int                   # its number, 1 at the root
    name: str                    # its URDF name ("" when the FMU does not say)
    unit: str                    # of its position: rad or m
    position: str                # the recorded signal of its position
    velocity: str | None         # ... of its velocity (None: not recorded)
    lower: float
    upper: float
    speed: float                 # the velocity limit (inf: none)

    @property
    def label(self) -> str:
        return f"{self.joint} ({self.name})" if self.name else str(self.joint)


def declared_joint_limits(scenario, joints, names: list[str]) -> tuple[JointLimits, ...]:
    """The JointLimits of the tracked joints (study.metrics.TrackedJoint) whose plant FMU declares
    some; names: the recorded signals."""
    found = []
    for number, joint in enumerate(joints, start=1):
        instance, _, variable = joint.measured.partition(".")
        element = _ELEMENT.match(variable)
        spec = scenario.instances.get(instance)
        if element is None or spec is None:
            continue
        base, index = element.group("base"), element.group("index")
        declared = {v.name: v for v in model_description(spec.fmu).modelVariables}
        start, start_speed = declared.get(f"{base}0[{index}]"), declared.get(f"d{base}0[{index}]")
        measured = declared.get(variable)
        lower, upper = _bound(start, "min", -math.inf), _bound(start, "max", math.inf)
        speed = _bound(start_speed, "max", math.inf)
        if measured is None or (math.isinf(lower) and math.isinf(upper) and math.isinf(speed)):
            continue
        name = _JOINT_NAME.search(measured.description or "")
        velocity = f"{instance}.d{base}[{index}]"
        found.append(JointLimits(number, name.group("name") if name else "", measured.unit or "",
                                 joint.measured, velocity if velocity in names else None, lower, upper, speed))
    return tuple(found)


def tracked_names(scenario, joints) -> list[tuple[str, str]] | None:
    """Per tracked joint (its URDF name, the unit of its position) where its measured signal's description
    names it (a robot FMU's); None when no joint is named (the paper's: tables and figures show numbers)."""
    found, named = [], False
    for joint in joints:
        instance, _, variable = joint.measured.partition(".")
        spec = scenario.instances.get(instance)
        variables = {v.name: v for v in model_description(spec.fmu).modelVariables} if spec is not None else {}
        declared, name = variables.get(variable), ""
        if declared is not None:
            label = _JOINT_NAME.search(declared.description or "")
            name = label.group("name") if label else ""
        elif (element := _ELEMENT.match(variable)) and element.group("base") in variables:    # an FMI 3.0 array
            declared = variables[element.group("base")]
            listed = _ARRAY_NAMES.search(declared.description or "")
            names = listed.group("names").split(", ") if listed else []
            index = int(element.group("index"))
            name = names[index - 1] if 0 < index <= len(names) else ""
        named = named or bool(name)
        found.append((name, (declared.unit if declared is not None else "") or ""))
    return found if named else None


def table_labels(names: list[tuple[str, str]] | None) -> list[str] | None:
    """The tracking table's joint cells of tracked_names: 'i NAME', PRISMATIC_MARK after a joint in m."""
    from armcosim.study.metrics import PRISMATIC_MARK

    if names is None:
        return None
    return [f"{number} {name}".rstrip() + (PRISMATIC_MARK if unit == "m" else "")
            for number, (name, unit) in enumerate(names, start=1)]


def _bound(variable, attribute: str, default: float) -> float:
    value = getattr(variable, attribute, None) if variable is not None else None
    return float(value) if value is not None else default


class _Excursion:
    """The worst distance beyond a limit, when first beyond and when worst."""

    def __init__(self) -> None:
        self.beyond, self.first, self.worst_time, self.worst_value = 0.0, math.nan, math.nan, math.nan

    def write(self, time: np.ndarray, values: np.ndarray, distance: np.ndarray) -> None:
        outside = distance > 0.0
        if not outside.any():
            return
        if math.isnan(self.first):
            self.first = float(time[outside][0])
        worst = int(np.argmax(distance))
        if distance[worst] > self.beyond:
            self.beyond, self.worst_time, self.worst_value = (float(distance[worst]), float(time[worst]),
                                                              float(values[worst]))

    def report(self) -> dict | None:
        if not self.beyond > 0.0:
            return None
        return {"beyond": self.beyond, "first_time": self.first, "worst_time": self.worst_time,
                "worst_value": self.worst_value}


class JointLimitMonitor:
    """A sink of the master (write(time, values) per block of rows): each joint's excursions beyond
    its position range and velocity limit, kept in constant memory."""

    def __init__(self, names: list[str], limits: tuple[JointLimits, ...]) -> None:
        self.limits = limits
        self._columns = [(names.index(j.position), names.index(j.velocity) if j.velocity else None) for j in limits]
        self._position = [_Excursion() for _ in limits]
        self._velocity = [_Excursion() for _ in limits]

    def write(self, time: np.ndarray, values: np.ndarray) -> None:
        for j, (position, velocity), over_range, over_speed in zip(self.limits, self._columns, self._position,
                                                                    self._velocity):
            q = values[:, position]
            over_range.write(time, q, np.maximum(q - j.upper, j.lower - q))
            if velocity is not None and math.isfinite(j.speed):
                dq = values[:, velocity]
                over_speed.write(time, dq, np.abs(dq) - j.speed)

    def report(self) -> list[dict]:
        """Per joint with limits: its number, name, limits and, where it left them, the excursion
        (how far beyond, first and worst time, the value then); None where it stayed inside."""
        out = []
        for j, over_range, over_speed in zip(self.limits, self._position, self._velocity):
            out.append({"joint": j.joint, "name": j.name, "unit": j.unit,
                        "lower": _json_number(j.lower), "upper": _json_number(j.upper),
                        "velocity_limit": _json_number(j.speed),
                        "position_excursion": over_range.report(), "velocity_excursion": over_speed.report()})
        return out

    def lines(self) -> list[str]:
        """One line per joint that left a limit (none when every joint stayed inside)."""
        lines = []
        for j, over_range, over_speed in zip(self.limits, self._position, self._velocity):
            for excursion, kind, limit, unit in (
                    (over_range.report(), "position", f"[{j.lower:.6g}, {j.upper:.6g}]", j.unit),
                    (over_speed.report(), "velocity", f"+-{j.speed:.6g}", _VELOCITY_UNITS.get(j.unit, ""))):
                if excursion is not None:
                    lines.append(f"joint {j.label}: {kind} left its limits {limit} {unit} by up to "
                                 f"{excursion['beyond']:.3g} {unit} (first at t = {excursion['first_time']:.6g} s, "
                                 f"worst {excursion['worst_value']:.6g} at t = {excursion['worst_time']:.6g} s)")
        return lines


def _json_number(value: float) -> float | None:
    """A limit for run.json (strict JSON): None for an absent (infinite) one."""
    return value if math.isfinite(value) else None
