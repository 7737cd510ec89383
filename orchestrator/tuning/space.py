"""The tune's space file: which controller gains are searched and over what ranges, the objective's
settings and the plant draws (docs/tuning.md).

    [gains]       k4 = { low = 0.01, high = 1.0, log = true }          shared by every joint
                  "b1" = { low = 8.0, high = 800.0, per_joint = true } one value per joint, b1[1] ...
    [objective]   quantile = 0.9, transient = "auto" (or s), chattering_weight = 1e-5, torque_weight = 1.0,
                  error_bound = 0.01
    [draws]       seed = 2025 and the plant's uncertain parameters (armcosim.tuning.draws)

A range is checked against the range the controller FMU declares for that parameter (its model
description's min and max): one reaching outside it is refused before anything runs.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

from armcosim.master.names import did_you_mean
from armcosim.master.scenario import ScenarioError, read_toml, shown

SECTIONS = ("gains", "objective", "draws")
GAIN_KEYS = ("low", "high", "log", "per_joint")
#: The controller parameters a tune may search: the per-joint gains and the fractional order.
TUNABLE = ("m1", "m2", "l1", "l2", "k1_hat0", "k2", "k3_hat0", "k4", "eta1", "eta2", "b1", "b2", "v", "h1",
           "h2", "b3_hat0", "d_hat0", "a")
CONTROLLER = "controller"            # the scenario instance whose gains are tuned
AUTO = "auto"                        # objective.transient: from the scenario (resolved_transient)
DEFAULT_TRANSIENT = 2.0              # s: "auto" on the default reference


class TuneError(ScenarioError):
    """A tune that cannot start; the message names the file or option, the value and what is allowed."""


@dataclass(frozen=True)
class GainRange:
    name: str                        # the gain, e.g. "k4"
    low: float
    high: float
    log: bool = False                # searched on a log scale (both ends > 0)
    per_joint: bool = False          # one value per joint (k4[1], k4[2], ...) or one shared by all


@dataclass(frozen=True)
class Objective:
    """What a trial's value is: the `quantile` over the draws of each draw's cost, where a draw's cost is
    the largest joint's RMSE after `transient` (rad) + chattering_weight * the largest joint's total
    variation of tau after the transient per second and per unit of its effort limit (1/s) +
    torque_weight * the largest joint's peak |tau| beyond its effort limit, as a share of the limit."""

    quantile: float = 0.9
    transient: float | None = None   # s; None ("auto"): resolved by the scenario (resolved_transient)
    chattering_weight: float = 1e-5  # rad.s
    torque_weight: float = 1.0       # rad
    error_bound: float = 0.01        # rad: the report's exceedance probability of the largest joint's RMSE


@dataclass(frozen=True)
class TuneSpace:
    source: Path
    gains: tuple[GainRange, ...]
    objective: Objective
    draws: dict                      # the [draws] table as read (armcosim.tuning.draws checks it)

    def trial_names(self, joints: int) -> list[str]:
        """The names optuna searches: k4 for a shared gain, b1[1] .. b1[n] for a per-joint one."""
        names = []
        for gain in self.gains:
            names += [f"{gain.name}[{i}]" for i in range(1, joints + 1)] if gain.per_joint else [gain.name]
        return names

    def ranges(self, joints: int) -> dict[str, GainRange]:
        """trial name -> its range."""
        found = {}
        for gain in self.gains:
            for name in ([f"{gain.name}[{i}]" for i in range(1, joints + 1)] if gain.per_joint else [gain.name]):
                found[name] = gain
        return found


def _number(table: dict, key: str, where: str, default: float | None = None) -> float:
    value = table.get(key, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise TuneError(f"{where}.{key} = {shown(value)} must be a finite number")
    return float(value)


def _gain(name: str, table: object, where: str) -> GainRange:
    if name not in TUNABLE:
        raise TuneError(f"{where}: unknown gain {name!r} (tunable: {', '.join(TUNABLE)}){did_you_mean(name, TUNABLE)}")
    if not isinstance(table, dict):
        raise TuneError(f"{where}.{name} = {shown(table)} must be a table {{ low = L, high = H }}")
    unknown = sorted(set(table) - set(GAIN_KEYS))
    if unknown:
        raise TuneError(f"{where}.{name}: unknown key(s) {', '.join(unknown)} (known: {', '.join(GAIN_KEYS)})")
    low, high = _number(table, "low", f"{where}.{name}"), _number(table, "high", f"{where}.{name}")
    if not low < high:
        raise TuneError(f"{where}.{name}: low = {low!r} must be below high = {high!r}")
    flags = {}
    for key in ("log", "per_joint"):
        flags[key] = table.get(key, False)
        if not isinstance(flags[key], bool):
            raise TuneError(f"{where}.{name}.{key} = {shown(flags[key])} must be true or false")
    if flags["log"] and not low > 0:
        raise TuneError(f"{where}.{name}: log = true needs low > 0 (low = {low!r})")
    return GainRange(name, low, high, **flags)


def resolved_transient(objective: Objective, on_motion: bool) -> Objective:
    """The objective with transient = "auto" made a number: 0 s on a motion (the plant starts on its first
    position at rest: nothing to wait out, and the run ends with the motion), else the default reference's
    DEFAULT_TRANSIENT (the tracking table's "RMSE t>2s")."""
    if objective.transient is not None:
        return objective
    return dataclasses.replace(objective, transient=0.0 if on_motion else DEFAULT_TRANSIENT)


def _objective(table: object, where: str) -> Objective:
    if not isinstance(table, dict):
        raise TuneError(f"{where} must be a table [objective]")
    defaults = Objective()
    known = list(vars(defaults))
    unknown = sorted(set(table) - set(known))
    if unknown:
        raise TuneError(f"{where}: unknown key(s) {', '.join(unknown)} (known: {', '.join(known)})")
    automatic = table.get("transient", AUTO) == AUTO
    if isinstance(table.get("transient"), str) and not automatic:
        raise TuneError(f"{where}.transient = {shown(table['transient'])} must be a number of seconds >= 0 or "
                        f"{AUTO!r}")
    values = {key: _number(table, key, where, getattr(defaults, key)) for key in known
              if not (key == "transient" and automatic)}
    values.setdefault("transient", None)
    if not 0 < values["quantile"] <= 1:
        raise TuneError(f"{where}.quantile = {values['quantile']!r} must be in (0, 1] (0.9: the 90th percentile)")
    for key in ("chattering_weight", "torque_weight", "transient"):
        if values[key] is not None and values[key] < 0:
            raise TuneError(f"{where}.{key} = {values[key]!r} must be >= 0")
    if not values["error_bound"] > 0:
        raise TuneError(f"{where}.error_bound = {values['error_bound']!r} must be > 0 (rad)")
    return Objective(**values)


def load_space(path: Path | str) -> TuneSpace:
    """Read and check a space file (its gains against the FMU: check_against)."""
    path = Path(path)
    data = read_toml(path, "tune space file", TuneError)
    unknown = sorted(set(data) - set(SECTIONS))
    if unknown:
        raise TuneError(f"{path}: unknown section(s) {', '.join(unknown)} (known: {', '.join(SECTIONS)})")
    gains_table = data.get("gains")
    if not isinstance(gains_table, dict) or not gains_table:
        raise TuneError(f"{path}: [gains] must name at least one gain, e.g. k4 = {{ low = 0.01, high = 1.0 }}")
    gains = tuple(_gain(name, table, f"{path}: gains") for name, table in gains_table.items())
    draws = data.get("draws", {})
    if not isinstance(draws, dict):
        raise TuneError(f"{path}: draws must be a table [draws]")
    return TuneSpace(path, gains, _objective(data.get("objective", {}), f"{path}: objective"), dict(draws))


def controller_parameters(description) -> dict[str, object]:
    """The controller FMU's parameters by name (fmpy ModelVariable)."""
    return {v.name: v for v in description.modelVariables if v.causality == "parameter"}


def check_against(space: TuneSpace, parameters: dict[str, object], fmu: Path, joints: int) -> None:
    """Refuse a gain the controller FMU does not have (per joint or as one value) and a range reaching
    outside the range the FMU declares for it (min/max of its model description)."""
    for gain in space.gains:
        where = f"{space.source}: gains.{gain.name}"
        vector = [f"{gain.name}[{i}]" for i in range(1, joints + 1)]
        if all(name in parameters for name in vector):
            targets = vector
        elif gain.name in parameters:
            if gain.per_joint:
                raise TuneError(f"{where}: per_joint = true, but {fmu.name} has one {gain.name} for every joint")
            targets = [gain.name]
        else:
            raise TuneError(f"{where}: {fmu.name} has no parameter {gain.name} (nor {vector[0]} .. {vector[-1]})")
        for name in targets:
            variable = parameters[name]
            if variable.type != "Real":
                raise TuneError(f"{where}: {name} of {fmu.name} is {variable.type}, not a Real gain")
            declared_low = float(variable.min) if variable.min is not None else -math.inf
            declared_high = float(variable.max) if variable.max is not None else math.inf
            if gain.low < declared_low or gain.high > declared_high:
                raise TuneError(f"{where}: the range [{gain.low!r}, {gain.high!r}] reaches outside the range "
                                f"{fmu.name} declares for {name}: [{declared_low!r}, {declared_high!r}]")


def gain_targets(space: TuneSpace, parameters: dict[str, object], joints: int) -> dict[str, list[str]]:
    """trial name -> the controller parameters it sets (a shared gain sets every joint's)."""
    targets: dict[str, list[str]] = {}
    for gain in space.gains:
        vector = [f"{gain.name}[{i}]" for i in range(1, joints + 1)]
        if gain.per_joint:
            targets.update({name: [name] for name in vector})
        elif all(name in parameters for name in vector):
            targets[gain.name] = vector
        else:
            targets[gain.name] = [gain.name]
    return targets
