"""Scenario files: one TOML file says everything about a run, checked before anything runs.

    [simulation]                      start_time, stop_time, step_size, algorithm, order, record,
                                      output_interval
    [instances.NAME]                  fmu = "File.fmu" (bare name: the FMU directory; a folder of it
                                      the caller names, FmuDirectory) or a path; step = 0.01
                                      (optional: its own communication step, a whole multiple of
                                      simulation.step_size; docs/master.md, multi-rate)
    [instances.NAME.parameters]       "q0[2]" = 0.5, variant = 1, ...
    [connections]                     "controller.q[1]" = "plant.q[1]"   (input = output)
    [tracking]                        joints = [{ reference = "...", measured = "...", torque = ... }]
    base = "paper"                    (optional) the scenario this one builds on: only differences follow

A scenario with a base is the base's tables with this file's values laid over them, key by key
(tables merge, every other value, a list too, replaces the base's); a base may have a base in turn.
`base` names a file beside this one (with or without .toml, or a path relative to it), else a
scenario of the caller's ShippedScenarios (armcosim's application: the scenarios shipped with
armcosim), else one of the generated bases the caller supplies (a robot's default scenario:
armcosim.robot_scenario). An FMU path of a base that is not in the FMU directory
stays relative to the base's own file.

The FMU directory is the caller's: an FmuDirectory (its path and the folders inside it that a relative
`fmu` path may name; armcosim's application hands its own, armcosim.builder.fmu_folders), or a plain
path, where bare names only are looked up.

This module checks what can be checked without opening an FMU; the master checks the names, types
and ranges against each FMU's model description before it instantiates anything.
"""
from __future__ import annotations

import copy
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from collections.abc import Callable, Iterable, Mapping

from armcosim.master.names import did_you_mean, matching

ALGORITHMS = ("gauss-seidel", "jacobi")
ParameterValue = float | int | bool | str


class ScenarioError(ValueError):
    """A scenario that cannot run; the message names the file, the key and what is wrong."""


@dataclass(frozen=True)
class Override:
    """A value set over a scenario's: key (simulation.KEY or INSTANCE.PARAMETER), the value itself, and
    `text`, the KEY=VALUE the user wrote or its TOML form, which messages and run names show."""

    key: str
    value: Any
    text: str

    @classmethod
    def parse(cls, assignment: str) -> Override:
        """A --set KEY=VALUE assignment, its VALUE read as TOML (parse_value): the one place an
        override is text."""
        key, sep, text = assignment.partition("=")
        if not sep:
            raise ScenarioError(f"--set {shown(assignment)}: expected INSTANCE.PARAMETER=VALUE or "
                                "simulation.KEY=VALUE")
        return cls(key.strip(), parse_value(text.strip()), assignment)


@dataclass(frozen=True)
class FmuDirectory:
    """Where a scenario's FMUs named without a path are: `path`, and its `folders` ("." the directory
    itself): a relative `fmu` path whose folder is one of them is that file of the directory, any other
    relative path is beside its scenario file."""

    path: Path
    folders: tuple[Path, ...] = (Path("."),)

    def holds(self, fmu: Path) -> bool:
        """Whether `fmu`, as a scenario file writes it, names a file of this directory."""
        return not fmu.is_absolute() and fmu.parent in self.folders


def fmu_directory(given: FmuDirectory | Path | str) -> FmuDirectory:
    """`given` as an FmuDirectory: a plain path is a directory of bare names only."""
    return given if isinstance(given, FmuDirectory) else FmuDirectory(Path(given))


@dataclass(frozen=True)
class ShippedScenarios:
    """Scenario files a base may name by their name alone (base = "paper"): the .toml files of
    `folder`, shipped with `by` (a message says so)."""

    folder: Path
    by: str

    def file(self, name: str) -> Path | None:
        """The shipped file of a base name (no folder in it, with or without .toml), None if none."""
        found = self.folder / f"{Path(name).stem}.toml"
        return found if Path(name).parent == Path(".") and found.is_file() else None

    def names(self) -> list[str]:
        return sorted(file.stem for file in self.folder.glob("*.toml"))


@dataclass
class InstanceSpec:
    name: str
    fmu: Path
    parameters: dict[str, ParameterValue] = field(default_factory=dict)
    step: float | None = None            # its own communication step (multi-rate); None: simulation.step_size


@dataclass
class Scenario:
    name: str
    start_time: float
    stop_time: float
    step_size: float
    algorithm: str
    order: list[str]
    instances: dict[str, InstanceSpec]
    connections: dict[str, str]          # "instance.input" -> "instance.output"
    record: list[str] | None = None      # None: every output of every instance; names or * ? patterns
    source: Path | None = None
    tracking: list[dict[str, str]] = field(default_factory=list)   # [tracking] joints: signals the table follows
    output_interval: float | None = None  # None: a row per communication step; else a whole number of steps
    task: object | None = None           # a robot on a motion: (description, tasks.motion.Motion), for its metrics
    default_motion: dict | None = None   # a robot's default sine: its scale and torque check, for run.json
    #: The log categories in which the scenario's FMUs say a doStep was refused: a discard with the
    #: terminate request logged in one of them fails the run instead of ending it (docs/master.md);
    #: the caller names them (armcosim's application: its own FMUs' category, fmu_support.log_categories).
    refused_step_categories: frozenset[str] = frozenset()

    @property
    def output_every(self) -> int:
        """Communication steps per recorded row (1 unless output_interval says otherwise)."""
        return 1 if self.output_interval is None else round(self.output_interval / self.step_size)

    @property
    def step_count(self) -> int:
        return round((self.stop_time - self.start_time) / self.step_size)

    def step_multiples(self) -> dict[str, int]:
        """Per instance its communication step in base steps: 1, or its `step` / step_size (check() has
        made sure that is a whole number dividing the run)."""
        return {name: 1 if spec.step is None else round(spec.step / self.step_size)
                for name, spec in self.instances.items()}

    def time_at(self, k: int) -> float:
        """t_k = start + k h, computed by multiplication so that no rounding accumulates."""
        return self.start_time + k * self.step_size

    def check(self) -> None:
        """Raise ScenarioError for anything wrong that needs no FMU to see."""
        where = self.source or self.name
        for key in ("start_time", "stop_time", "step_size"):
            setattr(self, key, finite_number(getattr(self, key), f"{where}: simulation.{key}"))
        if not isinstance(self.algorithm, str):
            raise ScenarioError(f"{where}: simulation.algorithm = {shown(self.algorithm)} must be one of "
                                f"{', '.join(ALGORITHMS)}")
        _check_names(self.order, f"{where}: simulation.order", "instance names")
        if self.record is not None:
            _check_names(self.record, f"{where}: simulation.record", '"INSTANCE.VARIABLE" names')
        for name, spec in self.instances.items():
            for parameter, value in spec.parameters.items():
                check_parameter_value(value, f"{where}: instance {name!r}, parameter {parameter!r}")
        for target, source in self.connections.items():
            if not isinstance(target, str) or not isinstance(source, str):
                raise ScenarioError(f"{where}: connection {shown(target)} = {shown(source)}: both sides must be "
                                    '"INSTANCE.VARIABLE" strings')
        if self.step_size <= 0:
            raise ScenarioError(f"{where}: simulation.step_size = {self.step_size!r} must be > 0")
        if self.stop_time <= self.start_time:
            raise ScenarioError(f"{where}: simulation.stop_time = {self.stop_time!r} must be after "
                                f"start_time = {self.start_time!r}")
        steps = (self.stop_time - self.start_time) / self.step_size
        if not steps <= MAX_STEPS:
            raise ScenarioError(f"{where}: (stop_time - start_time) / step_size = {steps:.3g} steps: a run is limited "
                                f"to 2^53 steps, where k h stops being exact for every step k (and at 10 us per "
                                f"step {MAX_STEPS:.3g} steps would take {MAX_STEPS * 1e-5 / 3.15e7:.3g} years)")
        if abs(steps - round(steps)) > 1e-6:
            raise ScenarioError(f"{where}: stop_time - start_time = {self.stop_time - self.start_time!r} is "
                                f"not a whole number of steps of {self.step_size!r} ({steps:.6g} steps)")
        if self.algorithm not in ALGORITHMS:
            raise ScenarioError(f"{where}: simulation.algorithm = {self.algorithm!r} must be one of "
                                f"{', '.join(ALGORITHMS)}{did_you_mean(str(self.algorithm), ALGORITHMS)}")
        if self.output_interval is not None:
            self._check_output_interval(where)
        for name, spec in self.instances.items():
            if spec.step is not None:
                self._check_instance_step(name, spec.step, where)
        if not self.instances:
            raise ScenarioError(f"{where}: no [instances.NAME] table")
        if sorted(self.order) != sorted(self.instances):
            raise ScenarioError(f"{where}: simulation.order = {self.order!r} must name every instance "
                                f"({', '.join(self.instances)}) exactly once")
        for target, source in self.connections.items():
            for ref in (target, source):
                instance, _ = split_reference(ref, where)
                if instance not in self.instances:
                    raise ScenarioError(f"{where}: connection {target!r} = {source!r} names unknown "
                                        f"instance {instance!r} (known: {', '.join(self.instances)})")
        if self.record is not None and (not isinstance(self.record, list)
                                        or not all(isinstance(ref, str) for ref in self.record)):
            raise ScenarioError(f"{where}: simulation.record = {self.record!r} must be a list of "
                                "\"INSTANCE.VARIABLE\" names or patterns")
        for ref in self.record or []:
            instance, _ = split_reference(ref, where)
            if not matching(instance, self.instances):
                raise ScenarioError(f"{where}: record entry {ref!r} names no instance (known: "
                                    f"{', '.join(self.instances)}){did_you_mean(instance, self.instances)}")

    def _check_instance_step(self, name: str, step: object, where: object) -> None:
        """instances.NAME.step: a whole multiple of the base step that divides the run."""
        h = self.step_size
        if isinstance(step, bool) or not isinstance(step, (int, float)) or not math.isfinite(step) or step <= 0:
            raise ScenarioError(f"{where}: instances.{name}.step = {shown(step)} must be a finite number > 0 s")
        ratio = step / h
        if ratio < 1 - 1e-9 or abs(ratio - round(ratio)) > 1e-9 * ratio:
            raise ScenarioError(f"{where}: instances.{name}.step = {step!r} must be a whole multiple of "
                                f"simulation.step_size = {h!r} s (it is {ratio:.9g} steps)")
        if self.step_count % round(ratio):
            raise ScenarioError(f"{where}: instances.{name}.step = {step!r} must divide the run of "
                                f"{self.stop_time - self.start_time!r} s into whole steps ({self.step_count} base "
                                f"steps, {round(ratio)} per step of {name!r}): change stop_time")

    def _check_output_interval(self, where: object) -> None:
        interval, h = self.output_interval, self.step_size
        if isinstance(interval, bool) or not isinstance(interval, (int, float)) or not math.isfinite(interval) \
                or interval <= 0:
            raise ScenarioError(f"{where}: simulation.output_interval = {interval!r} must be a finite number > 0 s")
        ratio = interval / h
        if ratio < 1 - 1e-9 or abs(ratio - round(ratio)) > 1e-6:
            raise ScenarioError(f"{where}: simulation.output_interval = {interval!r} must be a whole number of "
                                f"communication steps of {h!r} s (it is {ratio:.6g} steps)")
        intervals = self.step_count / round(ratio)
        if intervals < 1 or intervals != int(intervals):
            raise ScenarioError(f"{where}: simulation.output_interval = {interval!r} must divide the run of "
                                f"{self.stop_time - self.start_time!r} s into whole intervals "
                                f"({self.step_count} steps, {round(ratio)} per interval)")

    def signal(self, ref: str) -> str:
        """The output that carries `ref`: a connected input's source, anything else as it is."""
        return self.connections.get(ref, ref)

    def with_overrides(self, assignments: list[str]) -> Scenario:
        """A copy with KEY=VALUE assignments (TOML values, as --set takes them) applied."""
        return self.with_values([Override.parse(assignment) for assignment in assignments])

    def with_values(self, overrides: Iterable[Override]) -> Scenario:
        """A copy with each override's value set: simulation.KEY or INSTANCE.PARAMETER."""
        scenario = copy.deepcopy(self)
        for override in overrides:
            where = f"--set {shown(override.text)}"
            if "." not in override.key:
                raise ScenarioError(f"{where}: expected INSTANCE.PARAMETER=VALUE or simulation.KEY=VALUE")
            head, name = override.key.split(".", 1)
            value = copy.deepcopy(override.value)
            if isinstance(value, dict):
                raise ScenarioError(f"{where}: a table is not a value; expected a number, true/false, "
                                    "a string or (for simulation.order and record) a list of strings")
            if head == "simulation":
                scenario._set_simulation(name, value, where)
            elif head in scenario.instances:
                scenario.instances[head].parameters[name] = value
            else:
                raise ScenarioError(f"{where}: unknown instance {head!r} (known: simulation, "
                                    f"{', '.join(scenario.instances)})"
                                    f"{did_you_mean(head, ['simulation', *scenario.instances])}")
        return scenario

    def _set_simulation(self, key: str, value: Any, where: str) -> None:
        if key not in _SIMULATION_KEYS:
            raise ScenarioError(f"{where}: unknown simulation key {key!r} (known: {', '.join(_SIMULATION_KEYS)})"
                                f"{did_you_mean(key, _SIMULATION_KEYS)}")
        if key in ("start_time", "stop_time", "step_size", "output_interval"):
            value = finite_number(value, f"{where}: simulation.{key}")
        setattr(self, key, value)


_SIMULATION_KEYS = ("start_time", "stop_time", "step_size", "algorithm", "order", "record", "output_interval")
#: The most steps a run may have: beyond 2^53, k h no longer takes every step k exactly.
MAX_STEPS = 2.0 ** 53


def finite_number(value: object, where: str) -> float:
    """value as a float, or a ScenarioError naming `where` if it is not a finite number (ints of any size too)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(f"{where} = {shown(value)} must be a finite number")
    try:
        number = float(value)
    except OverflowError:
        raise ScenarioError(f"{where} = {shown(value)} is too large for a double (at most 1.8e308)") from None
    if not math.isfinite(number):
        raise ScenarioError(f"{where} = {shown(value)} must be a finite number")
    return number


def check_parameter_value(value: object, where: str) -> None:
    """A parameter value must be a number, true/false or a string; an integer must fit a double."""
    if isinstance(value, bool) or isinstance(value, (float, str)):
        return
    if isinstance(value, int):
        try:
            float(value)
        except OverflowError:
            raise ScenarioError(f"{where} = {shown(value)} is too large for any FMI number") from None
        return
    raise ScenarioError(f"{where} = {shown(value)} must be a number, true/false or a string, not a "
                        f"{'table' if isinstance(value, dict) else type(value).__name__}")


def _check_names(value: object, where: str, what: str) -> None:
    if not isinstance(value, list) or not all(isinstance(item, str) for item in value):
        raise ScenarioError(f"{where} = {shown(value)} must be a list of {what}")


def shown(value: object) -> str:
    """repr of a value, shortened: a 400-digit integer or a long list is named, not printed."""
    text = repr(value)
    return text if len(text) <= 60 else f"{text[:40]}... ({len(text)} characters)"


def _table(value: object, where: str, example: str) -> dict:
    if not isinstance(value, dict):
        raise ScenarioError(f"{where} = {shown(value)} must be a table, e.g. {example}")
    return value


def parse_value(text: str) -> ParameterValue:
    """A TOML value (3, 0.5, true, "x", nan); anything that is not valid TOML is a plain string. A value
    beyond the limits of armcosim.master.toml_input (size, keys, nesting) is refused."""
    from armcosim.master.toml_input import MAX_BYTES, check_shape

    where = f"--set value {shown(text)}"
    if len(text) > MAX_BYTES:
        raise ScenarioError(f"{where}: more than the {MAX_BYTES} characters armcosim reads")
    check_shape(f"value = {text}", where, ScenarioError)
    try:
        return tomllib.loads(f"value = {text}")["value"]
    except tomllib.TOMLDecodeError:
        return text
    except (RecursionError, MemoryError):
        raise ScenarioError(f"{where}: too deeply nested to read; refused") from None
    except ValueError as error:          # an integer of more than sys.get_int_max_str_digits() digits
        raise ScenarioError(f"{where}: {error.args[0].split(':')[0].lower()}; refused") from None


TRACKING_KEYS = ("reference", "measured", "torque", "estimate", "disturbance", "surface", "sampled_error")


def _tracking(table: dict, path: Path) -> list[dict[str, str]]:
    """[tracking] joints = [{reference, measured[, torque, estimate, disturbance, surface, sampled_error]}, ...]."""
    unknown = set(table) - {"joints"}
    if unknown:
        raise ScenarioError(f"{path}: tracking: unknown key(s) {', '.join(sorted(unknown))} (known: joints)")
    joints = table.get("joints", [])
    if not isinstance(joints, list):
        raise ScenarioError(f"{path}: tracking.joints must be a list of tables")
    for number, joint in enumerate(joints, start=1):
        where = f"{path}: tracking.joints[{number}]"
        if not isinstance(joint, dict) or not {"reference", "measured"} <= set(joint):
            raise ScenarioError(f"{where} needs reference = \"INSTANCE.OUTPUT\" and measured = \"INSTANCE.OUTPUT\"")
        unknown = set(joint) - set(TRACKING_KEYS)
        if unknown:
            raise ScenarioError(f"{where}: unknown key(s) {', '.join(sorted(unknown))} (known: {', '.join(TRACKING_KEYS)})")
        for key, ref in joint.items():
            if not isinstance(ref, str):
                raise ScenarioError(f"{where}.{key} = {shown(ref)} must be an \"INSTANCE.OUTPUT\" string")
            split_reference(ref, f"{where}.{key}")
    return [dict(joint) for joint in joints]


def split_reference(ref: str, where: object = "scenario") -> tuple[str, str]:
    """'plant.q[1]' -> ('plant', 'q[1]')."""
    instance, sep, variable = str(ref).partition(".")
    if not sep or not instance or not variable:
        raise ScenarioError(f"{where}: {ref!r} is not of the form INSTANCE.VARIABLE")
    return instance, variable


def read_toml(path: Path, what: str = "scenario file", error: type[ScenarioError] = ScenarioError) -> dict:
    """The parsed TOML file, or `error` saying the file is missing, too big, too deep, not UTF-8 or not
    valid TOML (armcosim.master.toml_input: bounded time and memory for any file)."""
    from armcosim.master.toml_input import read_file

    return read_file(Path(path), what, error)


#: A generated base: (the data of the scenario that names it, its path) -> (the base's data, the
#: scenario's data with the keys only the generator reads taken out).
GeneratedBase = Callable[[dict, Path], tuple[dict, dict]]


def merged(base: dict, over: dict) -> dict:
    """base with over laid on it: tables merge key by key, any other value of over replaces base's."""
    result = copy.deepcopy(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(result.get(key), dict):
            result[key] = merged(result[key], value)
        else:
            result[key] = copy.deepcopy(value)
    return result


def _base_file(name: str, path: Path, shipped: ShippedScenarios | None) -> Path | None:
    """The file a base name refers to: beside `path`, else a shipped one; None if neither."""
    for candidate in (path.parent / name, path.parent / f"{name}.toml"):
        if candidate.is_file():
            return candidate
    return shipped.file(name) if shipped is not None else None


def _anchored_fmu_paths(data: dict, path: Path, fmu_dir: FmuDirectory) -> dict:
    """data with each instance's FMU path that is relative to its file made absolute: the scenario that
    names this base may be in another folder, or named by a path of its own (sub/top.toml)."""
    for table in (data.get("instances") or {}).values():
        fmu = table.get("fmu") if isinstance(table, dict) else None
        if isinstance(fmu, str) and not Path(fmu).is_absolute() and not fmu_dir.holds(Path(fmu)):
            table["fmu"] = str(path.parent.absolute() / fmu)
    return data


def scenario_data(data: dict, path: Path, generated: Mapping[str, GeneratedBase] | None = None,
                  seen: tuple[Path, ...] = (), fmu_dir: FmuDirectory = FmuDirectory(Path("fmus")),
                  shipped: ShippedScenarios | None = None) -> dict:
    """The whole scenario of `data` (read from `path`) with its bases laid under it, `base` removed."""
    data = dict(data)
    base = data.pop("base", None)
    if base is None:
        return data
    if not isinstance(base, str):
        raise ScenarioError(f"{path}: base = {shown(base)} must be the name or path of a scenario, e.g. base = \"paper\"")
    generated = generated or {}
    if base in generated:
        base_data, data = generated[base](data, path)
        return merged(scenario_data(base_data, path, generated, seen, fmu_dir, shipped), data)
    file = _base_file(base, path, shipped)
    if file is None:
        known = sorted(set(generated) | set(shipped.names() if shipped is not None else ()))
        where = f" or shipped with {shipped.by}" if shipped is not None else ""
        offered = f" (shipped: {', '.join(known)})" if known else ""
        raise ScenarioError(f"{path}: base = {base!r}: no such scenario beside this file{where}{offered}"
                            f"{did_you_mean(base, known)}")
    if file.resolve() in seen or file.resolve() == path.resolve():
        raise ScenarioError(f"{path}: base = {base!r} leads back to {file}: scenarios may not build on themselves")
    below = scenario_data(_anchored_fmu_paths(read_toml(file), file, fmu_dir), file, generated,
                          seen + (path.resolve(),), fmu_dir, shipped)
    return merged(below, data)


def load_scenario(path: Path | str, fmu_dir: FmuDirectory | Path | str = "fmus",
                  generated: Mapping[str, GeneratedBase] | None = None, check: bool = True,
                  shipped: ShippedScenarios | None = None) -> Scenario:
    """Read and check a scenario file. FMU paths the FMU directory holds (fmu_dir: bare file names, and
    its folders of an FmuDirectory) resolve there, other paths beside the file.

    generated: bases the caller makes (by name) besides scenario files; shipped: the scenario files a
    base may name beside those next to the file; check=False: the caller checks the scenario once its
    own values are set over it (Scenario.check)."""
    path = Path(path)
    return scenario_from_data(read_toml(path), path, fmu_dir, generated, check, shipped)


def scenario_from_data(data: dict, path: Path, fmu_dir: FmuDirectory | Path | str = "fmus",
                       generated: Mapping[str, GeneratedBase] | None = None, check: bool = True,
                       shipped: ShippedScenarios | None = None) -> Scenario:
    """The Scenario of a scenario file's data read from `path` (which names it and anchors its paths),
    checked unless check=False."""
    fmu_dir = fmu_directory(fmu_dir)
    data = scenario_data(data, path, generated, fmu_dir=fmu_dir, shipped=shipped)
    unknown = set(data) - {"simulation", "instances", "connections", "tracking"}
    if unknown:
        raise ScenarioError(f"{path}: unknown top-level key(s) {', '.join(sorted(unknown))} "
                            "(known: base, simulation, instances, connections, tracking)"
                            f"{did_you_mean(sorted(unknown)[0], ('base', 'simulation', 'instances', 'connections', 'tracking'))}")
    simulation = _table(data.get("simulation", {}), f"{path}: simulation", "[simulation] stop_time = 10.0")
    unknown = set(simulation) - set(_SIMULATION_KEYS)
    if unknown:
        raise ScenarioError(f"{path}: unknown simulation key(s) {', '.join(sorted(unknown))} "
                            f"(known: {', '.join(_SIMULATION_KEYS)}){did_you_mean(sorted(unknown)[0], _SIMULATION_KEYS)}")
    instances = {}
    tables = _table(data.get("instances", {}), f"{path}: instances", '[instances.plant] fmu = "TwoLinkArm.fmu"')
    connections = _table(data.get("connections", {}), f"{path}: connections",
                         '[connections] "plant.tau[1]" = "controller.tau[1]"')
    for name, table in tables.items():
        if not isinstance(table, dict) or not isinstance(table.get("fmu"), str):
            raise ScenarioError(f"{path}: instances.{name} needs fmu = \"File.fmu\"")
        unknown = set(table) - {"fmu", "parameters", "step"}
        if unknown:
            raise ScenarioError(f"{path}: instances.{name}: unknown key(s) {', '.join(sorted(unknown))} "
                                "(known: fmu, parameters, step)")
        fmu = Path(table["fmu"])
        if not fmu.is_absolute():        # in the FMU directory (a bare name, or one of its folders), else beside the file
            fmu = fmu_dir.path / fmu if fmu_dir.holds(fmu) else path.parent / fmu
        parameters = _table(table.get("parameters", {}), f"{path}: instances.{name}.parameters",
                            f"[instances.{name}.parameters] name = 1.0")
        instances[name] = InstanceSpec(name, fmu, dict(parameters), table.get("step"))
    scenario = Scenario(
        name=path.stem,
        start_time=simulation.get("start_time", 0.0),
        stop_time=simulation.get("stop_time", 10.0),
        step_size=simulation.get("step_size", 1e-3),
        algorithm=simulation.get("algorithm", "gauss-seidel"),
        order=simulation.get("order", list(instances)),
        instances=instances,
        connections=dict(connections),
        record=simulation.get("record"),
        source=path,
        tracking=_tracking(_table(data.get("tracking", {}), f"{path}: tracking",
                                  '[[tracking.joints]] reference = "trajectory.q_ref[1]"'), path),
        output_interval=simulation.get("output_interval"),
    )
    if check:
        scenario.check()
    return scenario
