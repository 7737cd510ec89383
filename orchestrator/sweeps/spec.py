"""Sweep files: which values a robustness study varies, checked before anything runs, and its runs.

    [sweep]   scenario = "paper.toml"    the base scenario, relative to the sweep file
              samples = 3                Monte Carlo samples per grid point (default 1)
              seed = 2024                seeds the draws of [random] (required with [random])
              band = 0.02                settling band of the metrics, rad (default 0.02)
              error_bound = 0.01         the summary gives the probability that the RMSE after
                                         the transient exceeds it (rad; optional)
    [set]     "simulation.stop_time" = 5.0                 fixed overrides, as `--set`
    [grid]    "controller.variant" = [1, 2, 3, 4]          every combination of these lists
    [random]  "plant.q0[2]" = "uniform(-0.5, 0.5)"         one draw per sample: uniform(low, high),
                                                           normal(mean, std)
    [linked]  "plant.disturbance_amplitude[2]" = "plant.disturbance_amplitude[1]"
                                                           takes the value of a grid or random key
    [robot]   tables set, grid, random, linked (and samples, seed) that replace the file's own when the
              sweep runs on a robot (`armcosim sweep SWEEP --robot FILE`); [robot.mujoco] (or
              [robot.newton-euler]) the same on that plant only, over [robot]'s

A key NAME[*] in [set], [random] or [linked] stands for every joint's NAME[1] ... NAME[n] of the
base scenario that the file does not give by itself (a [random] one drawn per joint, in place of
the [*] in the file's order; "X[*]" = "Y[*]" links joint by joint). A [random] value
{ scaled = "uniform(0, 2)" } draws the base scenario's value times the draw, { shifted = ... } its
value plus the draw (sweeps.base_keys resolves both on the base scenario).

Runs are the grid's combinations (the first key varies slowest) times the samples. Sample s draws
its [random] values, in the file's order, from a generator seeded with (seed, s) alone: every grid
point sees the same draws (common random numbers, so controllers are compared on the same initial
states), and adding samples does not change the earlier ones.
"""
from __future__ import annotations

import dataclasses
import itertools
import math
import re
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from armcosim.master.scenario import ParameterValue, ScenarioError, shown, finite_number, read_toml

SECTIONS = ("sweep", "set", "grid", "random", "linked", "robot")
#: The tables a [robot] or [robot.PLANT] section replaces, and its other key.
VARIED_TABLES = ("set", "grid", "random", "linked")
ROBOT_KEYS = (*VARIED_TABLES, "samples", "seed")
#: A [random] value relative to the base scenario's: the value itself, base * draw, base + draw.
MODES = ("value", "scaled", "shifted")
#: A key's joint index that stands for every joint (sweeps.base_keys).
EVERY_JOINT = "[*]"
#: The most runs one sweep may have.
MAX_RUNS = 100_000
SWEEP_KEYS = ("scenario", "samples", "seed", "band", "error_bound")
#: name -> (parameter names, check of the parameters returning a problem or "")
DISTRIBUTIONS = {
    "uniform": (("low", "high"), lambda low, high: "" if low < high else "needs low < high"),
    "normal": (("mean", "std"), lambda mean, std: "" if std > 0 else "needs std > 0"),
}
_CALL = re.compile(r"^\s*([A-Za-z_]\w*)\s*\((.*)\)\s*$")


class SweepError(ScenarioError):
    """A sweep file that cannot run; the message names the file, the key and what is wrong."""


def relative_value(mode: str, base: float, drawn: float) -> float:
    """A draw as a value of the mode (MODES): the draw, base * draw or base + draw."""
    return base * drawn if mode == "scaled" else base + drawn if mode == "shifted" else drawn


@dataclass(frozen=True)
class Distribution:
    name: str
    arguments: tuple[float, ...]
    mode: str = "value"                   # MODES: relative to the base scenario's value, base
    base: float | None = None             # known once the sweep is resolved on its base (sweeps.base_keys)

    def draw(self, rng) -> float:
        """One draw from a numpy.random.Generator, relative to the base value where the mode says so."""
        drawn = float(getattr(rng, self.name)(*self.arguments))
        if self.mode == "value":
            return drawn
        if self.base is None:
            raise SweepError(f"{self}: the base scenario's value is not known (sweeps.base_keys.resolved)")
        return relative_value(self.mode, self.base, drawn)

    def __str__(self) -> str:
        law = f"{self.name}({', '.join(repr(a) for a in self.arguments)})"
        if self.mode == "value":
            return law
        return f"{self.mode} {law}" + (f" of {self.base!r}" if self.base is not None else "")


@dataclass(frozen=True)
class SweepRun:
    """One co-simulation of the sweep: its index, its Monte Carlo sample and the values it sets."""

    index: int
    sample: int
    values: dict[str, ParameterValue]    # varied key -> value, linked keys included


@dataclass(frozen=True)
class SweepSpec:
    source: Path
    scenario: Path                         # the base scenario file
    fixed: dict[str, ParameterValue]       # [set]
    grid: dict[str, list[ParameterValue]]
    random: dict[str, Distribution]
    linked: dict[str, str]                 # key -> the grid or random key whose value it takes
    samples: int = 1
    seed: int | None = None
    band: float = 0.02
    error_bound: float | None = None       # rad: the exceedance probability of the summary (sweeps.montecarlo)
    tables: str = ""                       # on a robot: which [robot] tables replaced the file's ("" none)

    @property
    def name(self) -> str:
        return self.source.stem

    def with_samples(self, samples: int, where: str = "--samples") -> SweepSpec:
        """The same sweep with `samples` Monte Carlo samples per grid point (checked as sweep.samples)."""
        return dataclasses.replace(self, samples=_checked_samples(samples, where, bool(self.random), self.grid))

    @property
    def varied_keys(self) -> list[str]:
        return [*self.grid, *self.random, *self.linked]

    def fixed_overrides(self) -> list:
        """[set] as the overrides of every run."""
        from armcosim.application.overrides import override

        return [override(key, value) for key, value in self.fixed.items()]

    def draws(self, sample: int) -> dict[str, float]:
        """The [random] values of one sample; they depend on the seed and the sample index only."""
        if not self.random:
            return {}
        import numpy as np

        rng = np.random.default_rng([self.seed, sample])
        return {key: distribution.draw(rng) for key, distribution in self.random.items()}

    def runs(self) -> list[SweepRun]:
        return list(self.each_run())

    @property
    def run_count(self) -> int:
        return math.prod(len(values) for values in self.grid.values()) * self.samples

    def each_run(self) -> Iterator[SweepRun]:
        """The runs in order, each made as it is taken: a sweep submits its first runs without waiting
        for the draws of all the others (10,000 runs: about 0.1 s of CPU before the first row)."""
        draws: list[dict[str, float]] = []       # per sample, made once for every grid point
        index = 0
        for combination in itertools.product(*self.grid.values()):
            for sample in range(self.samples):
                if sample == len(draws):
                    draws.append(self.draws(sample))
                values = {**dict(zip(self.grid, combination)), **draws[sample]}
                values.update({key: values[source] for key, source in self.linked.items()})
                yield SweepRun(index, sample, values)
                index += 1


@dataclass(frozen=True)
class LazyRuns:
    """A sweep's runs() as a collection whose runs are made as it is iterated (SweepSpec.each_run); its
    len() makes none."""

    spec: SweepSpec

    def __len__(self) -> int:
        return self.spec.run_count

    def __iter__(self) -> Iterator[SweepRun]:
        return self.spec.each_run()


def parse_distribution(text: object, where: str) -> Distribution:
    """'uniform(-0.5, 0.5)' -> Distribution('uniform', (-0.5, 0.5)), or a SweepError saying why not."""
    known = ", ".join(f"{name}({', '.join(args)})" for name, (args, _) in DISTRIBUTIONS.items())
    match = _CALL.match(text) if isinstance(text, str) else None
    if not match or match.group(1) not in DISTRIBUTIONS:
        raise SweepError(f"{where} = {text!r} is not a known distribution (known: {known})")
    name, argument_text = match.groups()
    names, check = DISTRIBUTIONS[name]
    try:
        arguments = tuple(float(part) for part in argument_text.split(",")) if argument_text.strip() else ()
    except ValueError:
        raise SweepError(f"{where} = {text!r}: the arguments of {name} must be numbers") from None
    if len(arguments) != len(names):
        raise SweepError(f"{where} = {text!r}: {name} takes {len(names)} numbers ({', '.join(names)})")
    if not all(math.isfinite(a) for a in arguments):
        raise SweepError(f"{where} = {text!r}: the arguments must be finite")
    problem = check(*arguments)
    if problem:
        raise SweepError(f"{where} = {text!r}: {name} {problem}")
    return Distribution(name, arguments)


def parse_random_value(value: object, where: str) -> Distribution:
    """A [random] value: "uniform(a, b)", or { scaled = "..." } / { shifted = "..." } (MODES)."""
    if isinstance(value, dict):
        if len(value) != 1 or next(iter(value)) not in MODES[1:]:
            raise SweepError(f"{where} = {shown(value)}: give a distribution, {{ scaled = \"uniform(a, b)\" }} "
                             "(the base scenario's value times the draw) or { shifted = \"uniform(a, b)\" } (plus it)")
        mode, text = next(iter(value.items()))
        return dataclasses.replace(parse_distribution(text, where), mode=mode)
    return parse_distribution(value, where)


def _is_scalar(value: object) -> bool:
    return isinstance(value, (bool, int, float, str))


def load_sweep(path: Path | str, robot: bool = False, plant: str = "newton-euler") -> SweepSpec:
    """Read and check a sweep file; nothing about the FMUs is checked here (see check_against).
    robot: the sweep runs on a robot's scenario (--robot) on `plant`: its [robot] and [robot.PLANT]
    tables replace the file's own (every variant is checked, whichever is asked for)."""
    from armcosim.builder.plants import PLANTS

    path = Path(path)
    data = read_toml(path, "sweep file", SweepError)
    unknown = sorted(set(data) - set(SECTIONS))
    if unknown:
        raise SweepError(f"{path}: unknown section(s) {', '.join(unknown)} (known: {', '.join(SECTIONS)})")
    for section in SECTIONS:
        if not isinstance(data.get(section, {}), dict):
            raise SweepError(f"{path}: {section} must be a table [{section}]")
    on_robot = data.pop("robot", {})
    variants = {}
    for name, table in (("robot", on_robot), *((f"robot.{p}", on_robot.get(p)) for p in PLANTS)):
        if table is None:
            continue
        if not isinstance(table, dict):
            raise SweepError(f"{path}: {name} must be a table [{name}]")
        unknown = sorted(set(table) - set(ROBOT_KEYS) - (set(PLANTS) if name == "robot" else set()))
        if unknown:
            raise SweepError(f"{path}: [{name}]: unknown key(s) {', '.join(unknown)} (known: {', '.join(ROBOT_KEYS)}"
                             + (f", and a table per plant: {', '.join(PLANTS)})" if name == "robot" else ")"))
        variants[name] = {key: value for key, value in table.items() if key in ROBOT_KEYS}
    own = _parsed(data, path)
    chosen = own
    for given in PLANTS:
        merged, taken = dict(data), []
        for name in ("robot", f"robot.{given}"):
            for key, value in variants.get(name, {}).items():
                if key in ("samples", "seed"):
                    merged["sweep"] = {**merged.get("sweep", {}), key: value}
                else:
                    merged[key] = value
                taken = [*(t for t in taken if t.rpartition(" ")[2] != key), f"[{name}] {key}"]
        if not taken:
            continue
        try:
            variant = dataclasses.replace(_parsed(merged, path), tables=", ".join(taken))
        except SweepError as error:
            raise SweepError(f"{path}: on a robot's {given} plant ({', '.join(taken)}): "
                             f"{str(error).removeprefix(f'{path}: ')}") from None
        if robot and given == plant:
            chosen = variant
    return chosen


def _parsed(data: dict, path: Path) -> SweepSpec:
    """The SweepSpec of a sweep file's sections (load_sweep)."""
    header = data.get("sweep", {})
    unknown = sorted(set(header) - set(SWEEP_KEYS))
    if unknown:
        raise SweepError(f"{path}: unknown key(s) sweep.{', sweep.'.join(unknown)} (known: {', '.join(SWEEP_KEYS)})")
    if not isinstance(header.get("scenario"), str):
        raise SweepError(f'{path}: sweep.scenario = "FILE.toml" (the base scenario) is missing')
    seed = header.get("seed")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
        raise SweepError(f"{path}: sweep.seed = {seed!r} must be an integer >= 0")
    band = header.get("band", 0.02)
    try:
        band = finite_number(band, f"{path}: sweep.band")
    except ScenarioError:
        band = math.nan
    if not band > 0:
        raise SweepError(f"{path}: sweep.band = {shown(header['band'])} must be a finite number > 0 (rad)")
    error_bound = header.get("error_bound")
    if error_bound is not None:
        try:
            error_bound = finite_number(error_bound, f"{path}: sweep.error_bound")
        except ScenarioError:
            error_bound = math.nan
        if not error_bound > 0:
            raise SweepError(f"{path}: sweep.error_bound = {shown(header['error_bound'])} must be a finite "
                             "number > 0 (rad)")

    fixed, grid, linked = data.get("set", {}), data.get("grid", {}), data.get("linked", {})
    for section in VARIED_TABLES:
        if not isinstance(data.get(section, {}), dict):
            raise SweepError(f"{path}: {section} must be a table [{section}]")
    random = {key: parse_random_value(text, f"{path}: random.{key!r}")
              for key, text in data.get("random", {}).items()}
    seen: dict[str, str] = {}
    for section, keys in (("set", fixed), ("grid", grid), ("random", random), ("linked", linked)):
        for key in keys:
            instance, _, name = key.partition(".")
            if not instance or not name:
                raise SweepError(f"{path}: {section}.{key!r} is not of the form INSTANCE.NAME")
            if key in seen:
                raise SweepError(f"{path}: {key!r} is in both [{seen[key]}] and [{section}]")
            seen[key] = section
    for key, value in fixed.items():
        if not (_is_scalar(value) or isinstance(value, list)):
            raise SweepError(f"{path}: set.{key!r} = {value!r} must be a value, as in --set")
    for key, values in grid.items():
        if not isinstance(values, list) or not values or not all(_is_scalar(v) for v in values):
            raise SweepError(f"{path}: grid.{key!r} = {values!r} must be a non-empty list of values")
    for key in grid:
        if key.endswith(EVERY_JOINT):
            raise SweepError(f"{path}: grid.{key!r}: {EVERY_JOINT} (every joint) is for [set], [random] and [linked]; "
                             f"give the grid one joint and link the others: [linked] "
                             f"\"{key}\" = \"{key.removesuffix(EVERY_JOINT)}[1]\"")
    for key, source in linked.items():
        if not isinstance(source, str) or (source not in grid and source not in random):
            raise SweepError(f"{path}: linked.{key!r} = {source!r} must name a key of [grid] or [random]")
        if source.endswith(EVERY_JOINT) and not key.endswith(EVERY_JOINT):
            raise SweepError(f"{path}: linked.{key!r} = {source!r}: a {EVERY_JOINT} source links joint by joint, "
                             f"so the key must end in {EVERY_JOINT} too")
    if random and seed is None:
        raise SweepError(f"{path}: [random] needs sweep.seed = N so that the draws are reproducible")
    if not grid and not random:
        raise SweepError(f"{path}: nothing is varied: give a [grid] or a [random] table")
    samples = _checked_samples(header.get("samples", 1), f"{path}: sweep.samples", bool(random), grid)
    return SweepSpec(source=path, scenario=path.parent / header["scenario"], fixed=dict(fixed), grid=dict(grid),
                     random=random, linked=dict(linked), samples=samples, seed=seed, band=float(band),
                     error_bound=error_bound)


def _checked_samples(samples: object, where: str, random: bool, grid: dict[str, list]) -> int:
    """sweep.samples (or --samples): an integer >= 1, > 1 only with [random], within MAX_RUNS runs."""
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise SweepError(f"{where} = {samples!r} must be an integer >= 1")
    if samples > 1 and not random:
        raise SweepError(f"{where} = {samples} repeats identical runs: it needs a [random] table")
    count = math.prod(len(values) for values in grid.values()) * samples
    if count > MAX_RUNS:
        sizes = " x ".join([*(str(len(values)) for values in grid.values()), f"{samples} samples"])
        raise SweepError(f"{where}: {sizes} = {count} runs; a sweep is limited to {MAX_RUNS} runs (each is a Dask "
                         "task the scheduler holds and a row of runs.csv, and at 1 s a run that many would take "
                         f"{count / 86400 / 2:.3g} days on 2 cores): split it into several sweeps")
    return samples
