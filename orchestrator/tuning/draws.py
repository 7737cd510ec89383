"""The plants a tune is judged on: K Monte Carlo draws of the plant's uncertain parameters, the same for
every trial, and K' held-out draws the search never sees.

The [draws] table of the space file, in the sweep files' distribution syntax (sweeps.spec):

    seed = 2025
    "plant.model_error" = "uniform(0.0, 0.3)"                       the value itself
    "plant.disturbance_offset[*]" = { scaled = "uniform(0.0, 2.0)" }  [*]: every joint, each drawn on
                                                                     its own; scaled: the scenario's
                                                                     value times the draw
    "plant.q0[*]" = { shifted = "uniform(-0.1, 0.1)" }              shifted: the scenario's value plus it

or `sweep = "montecarlo.toml"`: the [random] table and seed of a sweep file. The scenario's value is
its own parameter where it sets one, else the FMU's default (its model description's start). A draw
is that of sweeps.spec.SweepSpec: sample s draws every key, in the file's order, from a generator
seeded with (seed, s) alone. The search uses samples 0 .. K-1, the held-out comparison samples
HELD_OUT_FIRST .. HELD_OUT_FIRST + K' - 1: never the same plants, whatever K.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

from armcosim.master.scenario import ScenarioError, shown
from armcosim.sweeps.base_keys import joint_elements
from armcosim.sweeps.spec import MODES, Distribution, SweepSpec, parse_distribution, relative_value
from armcosim.tuning.space import TuneError

#: The first sample index of the held-out draws.
HELD_OUT_FIRST = 1_000_000


@dataclass(frozen=True)
class DrawnKey:
    key: str                         # INSTANCE.PARAMETER
    distribution: Distribution
    mode: str = "value"              # "value", "scaled" (base * draw) or "shifted" (base + draw)
    base: float = 0.0                # the scenario's value of the parameter


@dataclass(frozen=True)
class Draws:
    seed: int
    keys: tuple[DrawnKey, ...]

    def sample(self, index: int) -> dict[str, float]:
        """The parameter values of sample `index` (depending on the seed and the index alone)."""
        spec = SweepSpec(source=Path("draws"), scenario=Path("draws"), fixed={}, grid={},
                         random={key.key: key.distribution for key in self.keys}, linked={}, seed=self.seed)
        drawn = spec.draws(index)
        values = {}
        for key in self.keys:
            value = drawn[key.key]
            values[key.key] = relative_value(key.mode, key.base, value)
        return values

    def search(self, count: int) -> list[dict[str, float]]:
        return [self.sample(index) for index in range(count)]

    def held_out(self, count: int) -> list[dict[str, float]]:
        return [self.sample(HELD_OUT_FIRST + index) for index in range(count)]

    def description(self) -> list[str]:
        """Each key as text, for the storage's fingerprint and the report."""
        return [f"{key.key} = {key.mode} {key.distribution}" + (f" (of {key.base!r})" if key.mode != "value" else "")
                for key in self.keys]


def load_draws(table: dict, where: str, parameter_values) -> Draws:
    """The [draws] table checked: parameter_values(instance, name) -> the scenario's value of a
    parameter (raising ScenarioError for an unknown one), and joint counting through it."""
    table = dict(table)
    sweep = table.pop("sweep", None)
    if sweep is not None:
        from armcosim.locations import resolve_scenario
        from armcosim.sweeps.spec import load_sweep

        if table.keys() - {"seed"}:
            raise TuneError(f"{where}: sweep = {shown(sweep)} takes the draws of that sweep file; give no other keys")
        if not isinstance(sweep, str):
            raise TuneError(f"{where}.sweep = {shown(sweep)} must be a sweep file's name or path")
        beside = Path(where.split(":")[0]).parent / sweep
        spec = load_sweep(beside if beside.is_file() else resolve_scenario(sweep, "sweep"))
        if not spec.random:
            raise TuneError(f"{where}.sweep = {sweep!r}: that sweep file has no [random] table")
        keys = []
        for key, distribution in spec.random.items():      # NAME[*] and relative draws as in the sweep (base_keys)
            where = f"{spec.source}: random.{key!r}"
            for element in joint_elements(key, parameter_values, where):
                if element != key and element in spec.random:
                    continue
                instance, _, name = element.partition(".")
                base = parameter_values(instance, name, where)
                keys.append(DrawnKey(element, dataclasses.replace(distribution, mode="value"), distribution.mode,
                                     float(base) if distribution.mode != "value" else 0.0))
        return Draws(spec.seed if "seed" not in table else _seed(table["seed"], where), tuple(keys))
    seed = _seed(table.pop("seed", None), where)
    keys = []
    for key, value in table.items():
        item = f"{where}.{key!r}"
        mode, text = "value", value
        if isinstance(value, dict):
            if len(value) != 1 or next(iter(value)) not in MODES[1:]:
                raise TuneError(f"{item} = {shown(value)}: give {{ scaled = \"uniform(a, b)\" }} or "
                                "{ shifted = \"uniform(a, b)\" }")
            mode, text = next(iter(value.items()))
        distribution = parse_distribution(text, item)
        instance, dot, name = key.partition(".")
        if not dot or not name:
            raise TuneError(f"{item} is not of the form INSTANCE.PARAMETER")
        try:
            names = [element.partition(".")[2] for element in joint_elements(key, parameter_values, item)]
        except ScenarioError as error:
            raise TuneError(str(error)) from None
        for one in names:
            base = parameter_values(instance, one, item)
            if mode != "value" and (isinstance(base, bool) or not isinstance(base, (int, float))):
                raise TuneError(f"{item}: {mode} needs a number; {instance}.{one} is {shown(base)}")
            keys.append(DrawnKey(f"{instance}.{one}", distribution, mode, float(base) if mode != "value" else 0.0))
    return Draws(seed, tuple(keys))


def _seed(seed: object, where: str) -> int:
    if seed is None:
        return 0
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise TuneError(f"{where}.seed = {shown(seed)} must be an integer >= 0")
    return seed
