"""The sampled control law of controllers 1 to 4 (eq. 10-15, 29, 36, 37 with paper notes 1-5).

At each sample t_k, from q, dq and the reference:
    e = q_d - q, de = dq_d - dq                                                      (eq. 8, paper note 2)
    s = D^a e + m1 sig^l1(e) + m2 sig^l2(de)   (FO-NFTSM, eq. 10 as corrected in paper note 1)
    s = de + m1 sig^l1(e)                      (NTSM of controller 3, paper note 4)
    R = k1_hat |s|^1/2 sign(s) + int k2 sign(s) dt + k3_hat s + k4 sign(s)           (eq. 12)
    tau = M0 (ddq_d + R + E - d_hat) + C0 dq + G0                                   (eq. 29)
with the equivalent term E of eq. 29 (printed form or derived form, paper note 3), of eq. 37 for
controller 3, and d_hat left out for controller 4. The integral, the adaptive gains (eq. 13-14)
and the observer advance by explicit Euler to the next sample with this sample's values, so the
torque at t_k depends only on what is known at t_k.

The law runs for any number of joints n: the nominal model (nominal.py) gives M0 and C0 dq + G0
(the paper's closed-form two-link arm, or a robot description), and each joint may have its own
gains (joint_gains), the per-joint operations being the same whatever n.

Actuator limits (torque_limit, a robot controller's clip_torque): the torque of eq. 29 is the demand;
the law clips it to +-torque_limit[i], holds the clipped torque and gives the observer its model
(eq. 17). While joint i is clipped, its integrals stop (conditional integration, the usual
anti-windup): the switching integral and k1_hat, k3_hat (eq. 12-14) are not advanced after a clipped
sample, and d_hat, b3_hat (eq. 18-19) are not advanced over an interval whose torque was clipped
(the velocity estimate m_hat still is, so z stays consistent). Without torque_limit (the paper) none
of this runs.
"""
from __future__ import annotations

from dataclasses import dataclass
from collections.abc import Sequence

from ..robot_model.closed_form import ArmParameters
from .fractional import FullHistoryGrunwaldLetnikov, TruncatedGrunwaldLetnikov
from .gains import JointGains, LawSettings, joint_gain_problems, sig, sign
from .nominal import ClosedFormArm, NominalModel
from .observer import DisturbanceObserver

Vector = tuple[float, ...]


@dataclass(slots=True)        # not frozen: a frozen dataclass costs 2 us more to build, every sample
class ControlOutput:
    """What one sample of the law produces, per joint (not modified once built)."""

    torque: Vector
    tracking_error: Vector
    sliding_variable: Vector
    disturbance_estimate: Vector
    k1_hat: Vector
    k3_hat: Vector
    b3_hat: Vector                       # observer's adaptive switching gain at t_k (eq. 19)
    observer_sliding_variable: Vector    # observer's s_a at t_k (eq. 16)


def initial_output(joints: Sequence[JointGains]) -> ControlOutput:
    """The controller's outputs before its first sample: no torque, d_hat(0), k_hat(0), b3_hat(0),
    for each joint of `joints` (each joint's gains)."""
    zero = (0.0,) * len(joints)
    return ControlOutput(torque=zero, tracking_error=zero, sliding_variable=zero,
                         disturbance_estimate=tuple(g.d_hat0 for g in joints),
                         k1_hat=tuple(g.k1_hat0 for g in joints), k3_hat=tuple(g.k3_hat0 for g in joints),
                         b3_hat=tuple(g.b3_hat0 for g in joints), observer_sliding_variable=zero)


def fractional_derivative(settings: LawSettings, step: float, channels: int
                          ) -> FullHistoryGrunwaldLetnikov | TruncatedGrunwaldLetnikov:
    """D^a of `channels` joints' errors at sample period `step`: from t = 0 (fo_memory_length = 0, the
    paper's D^a), or over the last fo_memory_length samples only (an approximation)."""
    if settings.fo_memory_length == 0:
        return FullHistoryGrunwaldLetnikov(settings.a, channels=channels, step=step)
    return TruncatedGrunwaldLetnikov(settings.a, channels=channels, step=step,
                                     memory_length=settings.fo_memory_length)


class FoNftsmLaw:
    """One controller instance: settings, gains, nominal model, and the state carried between samples.

    settings: the whole law's (variant, a, equivalent_form, de_floor, fo_memory_length). nominal: the
    paper's arm (ArmParameters, closed form) or any NominalModel of n joints. joint_gains: each of the
    n joints' gains. torque_limit: each joint's actuator limit (> 0) to clip the torque to, with
    anti-windup; None: no clipping.
    """

    def __init__(self, settings: LawSettings, nominal: ArmParameters | NominalModel,
                 joint_gains: Sequence[JointGains], torque_limit: Sequence[float] | None = None) -> None:
        self.nominal = ClosedFormArm(nominal) if isinstance(nominal, ArmParameters) else nominal
        n = self.joints = self.nominal.n
        joints = tuple(joint_gains)
        problems = settings.problems() + joint_gain_problems(joints, n)
        if problems:
            raise ValueError("; ".join(problems))
        self.settings = settings
        self.joint_gains = joints
        self.fractional: FullHistoryGrunwaldLetnikov | TruncatedGrunwaldLetnikov | None = None   # at the first sample
        self.observer = DisturbanceObserver(joints)
        self.k1_hat = [g.k1_hat0 for g in joints]
        self.k3_hat = [g.k3_hat0 for g in joints]
        self.switching_integral = [0.0] * n        # int_0^t k2 sign(s) dt of eq. 12
        self.previous_fractional = [0.0] * n       # D^a e of the previous sample (derived form)
        self.samples = 0
        self.torque_limit = None if torque_limit is None else tuple(torque_limit)
        self.clipped = [False] * n                 # per joint: the torque held now is clipped
        # Per joint, the gains a sample reads and the sums and products of gains it uses, formed once
        # (the same doubles as formed inline): m1, m2, l1, l2, k4, 2 - l2, 1 - l2, l1 - 1, 1 / (l2 m2), m1 l1
        self._surface_gains = tuple((g.m1, g.m2, g.l1, g.l2, g.k4, 2.0 - g.l2, 1.0 - g.l2, g.l1 - 1.0,
                                     1.0 / (g.l2 * g.m2), g.m1 * g.l1) for g in joints)
        # and those of the adaptation (eq. 12-14): m2 l2, l2 - 1, and k2, eta1, eta2 times the sample period
        self._adaptation_gains = tuple((g.m2 * g.l2, g.l2 - 1.0) for g in joints)
        self._stepped_gains: tuple[float, tuple] | None = None      # (step, ((step k2, step eta1, step eta2), ...))
        # The settings' choices, read every sample.
        self._fractional_surface, self._compensates = settings.fractional_surface, settings.compensates_disturbance
        self._adaptive, self._derived_equivalent = settings.adaptive, settings.equivalent_form != 1

    def step(self, step: float, q: Sequence[float], dq: Sequence[float], q_ref: Sequence[float],
             dq_ref: Sequence[float], ddq_ref: Sequence[float]) -> ControlOutput:
        """Sample the measurements and reference at t_k; return the torque to hold until t_k + h."""
        n = self.joints
        error = tuple([q_ref[i] - q[i] for i in range(n)])               # eq. 8
        error_rate = tuple([dq_ref[i] - dq[i] for i in range(n)])
        if self.fractional is None:
            self.fractional = fractional_derivative(self.settings, step, n)
        fractional = self.fractional.update(error)                       # D^a e
        limit = self.torque_limit
        d_hat = self.observer.update(dq, step, self.clipped if limit is not None else None)   # eq. 16-19

        fractional_surface, compensates = self._fractional_surface, self._compensates
        k1_hat, k3_hat, integral = self.k1_hat, self.k3_hat, self.switching_integral
        surface = [0.0] * n
        commanded = [0.0] * n         # the bracket of eq. 29: ddq_d + R + E - d_hat
        derived = self._derived_equivalent
        for i, gains in enumerate(self._surface_gains):
            m1, m2, l1, l2, k4, two_less_l2, _, l1_less_1, scale, m1_l1 = gains      # scale = 1 / (l2 m2)
            e, de = error[i], error_rate[i]
            if fractional_surface:
                s = fractional[i] + m1 * sig(e, l1) + m2 * sig(de, l2)                   # eq. 10
                if derived:
                    equivalent = self._derived_fo_equivalent(e, de, fractional[i], step, i, gains)
                else:                                                                    # eq. 29 as printed
                    equivalent = scale * sig(de, two_less_l2) * (fractional[i] + m1_l1 * abs(e) ** l1_less_1)
            else:
                s = de + m1 * sig(e, l1)                                                 # NTSM
                equivalent = m1_l1 * de * abs(e) ** l1_less_1                            # eq. 37
            reaching = k1_hat[i] * sig(s, 0.5) + integral[i] + k3_hat[i] * s + k4 * sign(s)   # eq. 12
            compensation = d_hat[i] if compensates else 0.0
            commanded[i] = ddq_ref[i] + reaching + equivalent - compensation
            surface[i] = s

        nominal = self.nominal
        m0, bias = nominal.inertia_and_bias(q, dq, dq_ref, step)
        m0_commanded = nominal.multiply(m0, commanded)
        torque = demand = tuple([m0_commanded[i] + bias[i] for i in range(n)])           # eq. 29
        if limit is not None:
            self.clipped = [abs(demand[i]) > limit[i] for i in range(n)]
            torque = tuple([min(max(demand[i], -limit[i]), limit[i]) for i in range(n)])
        observer = self.observer
        output = ControlOutput(torque, error, tuple(surface), tuple(d_hat), tuple(k1_hat), tuple(k3_hat),
                               observer.switching_gain(), observer.sliding_variable())
        self._advance(step, surface, error_rate)
        self.previous_fractional = fractional
        # The observer's model of the coming interval: M0^-1 (tau - C0 dq - G0)  (eq. 17).
        observer.hold_torque(nominal.solve(m0, [torque[i] - bias[i] for i in range(n)]))
        self.samples += 1
        return output

    def state(self) -> dict:
        """Everything carried between samples, as plain lists (for FMU state save and restore)."""
        return {"fractional": None if self.fractional is None else self.fractional.state(),
                "observer": self.observer.snapshot(),
                "k1_hat": list(self.k1_hat), "k3_hat": list(self.k3_hat),
                "switching_integral": list(self.switching_integral),
                "previous_fractional": list(self.previous_fractional), "samples": self.samples,
                "clipped": list(self.clipped)}

    def restore(self, state: dict) -> None:
        saved = state["fractional"]           # None: saved before the first sample fixed the step
        self.fractional = None
        if saved is not None:
            self.fractional = fractional_derivative(self.settings, saved["step"], self.nominal.n)
            self.fractional.restore(saved)
        self.observer.restore(state["observer"])
        self.k1_hat = list(state["k1_hat"])
        self.k3_hat = list(state["k3_hat"])
        self.switching_integral = list(state["switching_integral"])
        self.previous_fractional = list(state["previous_fractional"])
        self.samples = int(state["samples"])
        self.clipped = [bool(c) for c in state["clipped"]]

    def _derived_fo_equivalent(self, e: float, de: float, fractional: float, step: float, joint: int,
                               gains: tuple) -> float:
        """Equivalent term of eq. 29 derived from eq. 11 (form 2, paper note 3); gains: the joint's
        _surface_gains."""
        _, _, _, _, _, _, one_less_l2, l1_less_1, scale, m1_l1 = gains               # scale = 1 / (l2 m2)
        # D^(a+1) e as the backward difference of D^a e (zero at the first sample, which avoids
        # the impulse a Grunwald-Letnikov D^(a+1) gives to the initial error).
        fractional_rate = 0.0 if self.samples == 0 else (fractional - self.previous_fractional[joint]) / step
        floored = max(abs(de), self.settings.de_floor)
        return scale * floored ** one_less_l2 * (fractional_rate + m1_l1 * abs(e) ** l1_less_1 * de)

    def _advance(self, step: float, surface: list[float], error_rate: Sequence[float]) -> None:
        """Explicit Euler for the integral term of eq. 12 and the adaptive laws eq. 13-14."""
        adaptive, integral, k1_hat, k3_hat = self._adaptive, self.switching_integral, self.k1_hat, self.k3_hat
        clipped = self.clipped
        stepped = self._stepped_gains
        if stepped is None or stepped[0] != step:         # the products with the sample period, once
            stepped = self._stepped_gains = (step, tuple((step * g.k2, step * g.eta1, step * g.eta2)
                                                         for g in self.joint_gains))
        for i, (step_k2, step_eta1, step_eta2) in enumerate(stepped[1]):
            if clipped[i]:                 # anti-windup: no integration while the joint is clipped
                continue
            s = surface[i]
            integral[i] += step_k2 * sign(s)
            if adaptive:
                m2_l2, exponent = self._adaptation_gains[i]
                common = m2_l2 * abs(error_rate[i]) ** exponent
                k1_hat[i] += step_eta1 * common * abs(s) ** 1.5                              # eq. 13
                k3_hat[i] += step_eta2 * common * s * s                                      # eq. 14
