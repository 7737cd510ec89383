"""Controller settings: Section V's gains, the choices docs/paper-notes.md leaves to us, and their ranges.

LawSettings are the whole law's (which controller, the fractional order, ...); JointGains one joint's
(the paper's two-link FMU gives both joints the same, a robot's controller FMU each joint its own)."""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from collections.abc import Mapping, Sequence

from ..parameter_table.parameter_spec import ParameterSpec, check_values

POSITIVE = dict(minimum=0.0, minimum_open=True)

#: Every controller parameter with its default and allowed range (the FMU declares the same ones).
CONTROLLER_PARAMETERS: tuple[ParameterSpec, ...] = (
    ParameterSpec("variant", 1, "Paper's controller: 1 adaptive FO-NFTSM + AFSMDO (eq. 29), "
                  "2 FO-NFTSM with fixed gains + AFSMDO (eq. 36), 3 adaptive NTSM + AFSMDO (eq. 37), "
                  "4 controller 1 without observer compensation", minimum=1, maximum=4, integer=True),
    ParameterSpec("m1", 0.5, "Surface gain m1 of eq. 10", **POSITIVE),
    ParameterSpec("m2", 0.5, "Surface gain m2 of eq. 10", **POSITIVE),
    ParameterSpec("a", 0.001, "Fractional order alpha of D^alpha e in eq. 10",
                  minimum=0.0, maximum=1.0, minimum_open=True, maximum_open=True),
    ParameterSpec("l1", 2.0, "Exponent lambda1 of eq. 10 (must exceed l2)", minimum=1.0, minimum_open=True),
    ParameterSpec("l2", 4.0 / 3.0, "Exponent lambda2 of eq. 10", minimum=1.0, maximum=2.0,
                  minimum_open=True, maximum_open=True),
    ParameterSpec("k1_hat0", 8.0, "Initial adaptive gain k1_hat(0) of eq. 13; controller 2's fixed k1 "
                  "(not given by the paper, paper note 8)", **POSITIVE),
    ParameterSpec("k2", 0.1, "Super-twisting integral gain k2 of eq. 12", **POSITIVE),
    ParameterSpec("k3_hat0", 8.0, "Initial adaptive gain k3_hat(0) of eq. 14; controller 2's fixed k3 "
                  "(not given by the paper, paper note 8)", **POSITIVE),
    ParameterSpec("k4", 0.1, "Switching gain k4 of eq. 12", **POSITIVE),
    ParameterSpec("eta1", 50.0, "Adaptation rate eta1 of eq. 13", **POSITIVE),
    ParameterSpec("eta2", 50.0, "Adaptation rate eta2 of eq. 14", **POSITIVE),
    ParameterSpec("b1", 80.0, "Observer gain b1 of eq. 18", **POSITIVE),
    ParameterSpec("b2", 80.0, "Observer gain b2 of eq. 18", **POSITIVE),
    ParameterSpec("v", 0.1, "Observer adaptation rate v of eq. 19", **POSITIVE),
    ParameterSpec("h1", 1.2, "Observer exponent h1 > 1 of eq. 18", minimum=1.0, minimum_open=True),
    ParameterSpec("h2", 0.8, "Observer exponent 0 < h2 < 1 of eq. 18", minimum=0.0, maximum=1.0,
                  minimum_open=True, maximum_open=True),
    ParameterSpec("b3_hat0", 0.0, "Initial adaptive observer gain b3_hat(0) of eq. 19", minimum=0.0),
    ParameterSpec("d_hat0", 0.0, "Initial disturbance estimate d_hat(0) of eq. 18, both joints (not given by "
                  "the paper; sets the observer's initial error d_hat(0) - d(0))", unit="rad/s2"),
    ParameterSpec("equivalent_form", 1, "Equivalent-control bracket of eq. 29: 1 as printed "
                  "(D^a e + m1 l1 |e|^(l1-1)), 2 derived from eq. 11 (D^(a+1) e / de + ...), "
                  "paper note 3", minimum=1, maximum=2, integer=True),
    ParameterSpec("de_floor", 1e-3, "Floor on |de| in the derived equivalent form (rad/s)",
                  unit="rad/s", **POSITIVE),
    ParameterSpec("fo_memory_length", 0, "Grunwald-Letnikov memory of D^a e: 0 (default) the whole history "
                  "from t = 0, as the paper's D^a; N > 0 only the last N samples (the short-memory "
                  "approximation, cost per step O(N))", minimum=0, maximum=1_000_000, integer=True),
)

_DEFAULTS = {spec.name: spec.default for spec in CONTROLLER_PARAMETERS}

#: The gains a controller of n joints takes per joint (FMU parameters m1[i], ...); the others
#: (variant, a, equivalent_form, de_floor, fo_memory_length) are settings of the whole law.
PER_JOINT_GAINS: tuple[str, ...] = ("m1", "m2", "l1", "l2", "k1_hat0", "k2", "k3_hat0", "k4", "eta1", "eta2",
                                    "b1", "b2", "v", "h1", "h2", "b3_hat0", "d_hat0")
LAW_SETTING_PARAMETERS = tuple(spec for spec in CONTROLLER_PARAMETERS if spec.name not in PER_JOINT_GAINS)
JOINT_GAIN_PARAMETERS = tuple(spec for spec in CONTROLLER_PARAMETERS if spec.name in PER_JOINT_GAINS)


@dataclass(frozen=True)
class LawSettings:
    """The settings of the whole law (one value for every joint): which controller, the fractional
    order and its memory, the equivalent-control form."""

    variant: int = _DEFAULTS["variant"]
    a: float = _DEFAULTS["a"]
    equivalent_form: int = _DEFAULTS["equivalent_form"]
    de_floor: float = _DEFAULTS["de_floor"]
    fo_memory_length: int = _DEFAULTS["fo_memory_length"]

    @classmethod
    def from_values(cls, values: Mapping[str, float]) -> LawSettings:
        """The settings of FMU parameter values (each converted to its field's type)."""
        return cls(**{f.name: type(f.default)(values[f.name]) for f in fields(cls)})

    def problems(self) -> list[str]:
        """Every value outside its range."""
        return check_values(LAW_SETTING_PARAMETERS, asdict(self))

    @property
    def adaptive(self) -> bool:
        """Controllers 1, 3 and 4 adapt k1 and k3 (eq. 13-14); controller 2 keeps them fixed."""
        return self.variant != 2

    @property
    def fractional_surface(self) -> bool:
        """Controllers 1, 2 and 4 use the FO-NFTSM surface; controller 3 the integer NTSM one."""
        return self.variant != 3

    @property
    def compensates_disturbance(self) -> bool:
        """Controller 4 is controller 1 without the observer's estimate in the law (paper note 5)."""
        return self.variant != 4


@dataclass(frozen=True)
class JointGains:
    """One joint's gains of the surface, the reaching law, the adaptation and the observer (Section V's
    values by default), named as the FMU parameters."""

    m1: float = _DEFAULTS["m1"]
    m2: float = _DEFAULTS["m2"]
    l1: float = _DEFAULTS["l1"]
    l2: float = _DEFAULTS["l2"]
    k1_hat0: float = _DEFAULTS["k1_hat0"]
    k2: float = _DEFAULTS["k2"]
    k3_hat0: float = _DEFAULTS["k3_hat0"]
    k4: float = _DEFAULTS["k4"]
    eta1: float = _DEFAULTS["eta1"]
    eta2: float = _DEFAULTS["eta2"]
    b1: float = _DEFAULTS["b1"]
    b2: float = _DEFAULTS["b2"]
    v: float = _DEFAULTS["v"]
    h1: float = _DEFAULTS["h1"]
    h2: float = _DEFAULTS["h2"]
    b3_hat0: float = _DEFAULTS["b3_hat0"]
    d_hat0: float = _DEFAULTS["d_hat0"]

    @classmethod
    def from_values(cls, values: Mapping[str, float], suffix: str = "") -> JointGains:
        """The gains of FMU parameter values: m1, ... (the paper's FMU) or m1[i], ... (suffix "[i]")."""
        return cls(**{f.name: float(values[f.name + suffix]) for f in fields(cls)})

    def problems(self) -> list[str]:
        """Every value outside its range, plus the paper's cross-condition lambda1 > lambda2."""
        found = check_values(JOINT_GAIN_PARAMETERS, asdict(self))
        if not found and not self.l1 > self.l2:
            found.append(f"l1 = {self.l1!r} must exceed l2 = {self.l2!r} (eq. 10: lambda1 > lambda2)")
        return found


def sig(x: float, power: float) -> float:
    """sig^p(x) = |x|^p sign(x), with sign(0) = 0."""
    if x == 0.0:
        return 0.0
    return math.copysign(abs(x) ** power, x)


def sign(x: float) -> float:
    """sign(x) with sign(0) = 0."""
    return (x > 0.0) - (x < 0.0)


def joint_gain_problems(joints: Sequence[JointGains], n: int) -> list[str]:
    """Every per-joint gain out of range, named with its joint (numbered from 1), for n joints."""
    if len(joints) != n:
        return [f"{len(joints)} joints' gains for a nominal model of {n} joints"]
    return [f"joint {i}: {problem}" for i, joint in enumerate(joints, start=1) for problem in joint.problems()]
