"""AFSMDO: the adaptive fixed-time sliding-mode disturbance observer of eq. 16-19, sampled.

Continuous form, per joint:
    z = dq - m_hat,  s_a = dz/dt                                         (eq. 16)
    dm_hat/dt = d_hat + M0^-1 (tau - C0 dq - G0)                        (eq. 17)
    dd_hat/dt = b1 sig^h1(s_a) + b2 sig^h2(s_a) + b3_hat sign(s_a)      (eq. 18)
    db3_hat/dt = v |s_a|                                                (eq. 19)

A real controller measures q and dq but no acceleration (paper note 7), so s_a is the backward
difference of z over the sample period, and m_hat, d_hat, b3_hat advance by explicit Euler with the
values of the previous sample. With z_k - z_(k-1) = dq_k - dq_(k-1) - h (d_hat_(k-1) + a_nom_(k-1)),
s_a is the mean of d - d_hat_(k-1) over the last interval, which is what eq. 21 says it should be.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from collections.abc import Sequence

from .gains import JointGains, sig, sign


@dataclass
class ObserverState:
    """Per-joint observer quantities, as lists of one float per joint."""

    velocity_estimate: list[float]          # m_hat
    auxiliary: list[float]                  # z = dq - m_hat
    sliding_variable: list[float]           # s_a
    disturbance_estimate: list[float]       # d_hat
    switching_gain: list[float]             # b3_hat
    nominal_acceleration: list[float]       # M0^-1 (tau - C0 dq - G0) of the last sample
    started: bool = False


def stable_error_bound(gains: JointGains, step: float) -> float:
    """Largest |d - d_hat| (rad/s2) for which the sampled eq. 18 still contracts at this step.

    Per sample the error e = d - d_hat moves by -h (b1 sig^h1(e) + ...); the b1 term's slope
    h b1 h1 |e|^(h1-1) grows with |e|, and the update overshoots without bound once it exceeds 2
    (paper note 7). So the observer is only safe while |e| < (2 / (h b1 h1))^(1/(h1-1)): about 4e6
    rad/s2 at h = 1 ms, 39 at 10 ms and 5.2 at 15 ms with Section V's gains; the paper scenario's
    initial |d| of ~5.4 rad/s2 makes it diverge from h = 15 ms.
    """
    ratio, exponent = 2.0 / (step * gains.b1 * gains.h1), 1.0 / (gains.h1 - 1.0)
    # For h1 close to 1 the power overflows a double (h1 = 1.000001 at 1 ms): no bound at all then.
    if ratio > 1.0 and exponent * math.log(ratio) > 700.0:
        return math.inf
    return ratio ** exponent


class DisturbanceObserver:
    """The AFSMDO for n joints, updated once per controller sample.

    joint_gains: each joint's gains, one per joint."""

    def __init__(self, joint_gains: Sequence[JointGains]) -> None:
        self.joint_gains = tuple(joint_gains)
        self._gains = tuple((g.b1, g.b2, g.h1, g.h2, g.v) for g in self.joint_gains)    # read every update
        n = len(self.joint_gains)
        self.state = ObserverState(
            velocity_estimate=[0.0] * n,
            auxiliary=[0.0] * n,
            sliding_variable=[0.0] * n,
            disturbance_estimate=[g.d_hat0 for g in self.joint_gains],
            switching_gain=[g.b3_hat0 for g in self.joint_gains],
            nominal_acceleration=[0.0] * n,
        )

    def update(self, dq: Sequence[float], step: float, frozen: Sequence[bool] | None = None) -> list[float]:
        """Take the velocity measured at t_k and return d_hat at t_k. frozen[i]: joint i's torque was
        clipped over the last interval, so its d_hat and b3_hat stay (anti-windup; m_hat, z, s_a move)."""
        st = self.state
        if not st.started:
            # First sample: start the velocity estimate on the measurement (z = 0, s_a = 0).
            st.velocity_estimate = list(dq)
            st.started = True
            return list(st.disturbance_estimate)
        m_hat, z, s_a_of, d_hat, b3_hat, nominal = (st.velocity_estimate, st.auxiliary, st.sliding_variable,
                                                    st.disturbance_estimate, st.switching_gain,
                                                    st.nominal_acceleration)
        for i, (b1, b2, h1, h2, v) in enumerate(self._gains):
            step_v = step * v
            m_hat[i] += step * (d_hat[i] + nominal[i])                                    # eq. 17
            auxiliary = dq[i] - m_hat[i]
            s_a = (auxiliary - z[i]) / step                                              # eq. 16
            z[i] = auxiliary
            s_a_of[i] = s_a
            if frozen is not None and frozen[i]:
                continue
            d_hat[i] += step * (b1 * sig(s_a, h1) + b2 * sig(s_a, h2) + b3_hat[i] * sign(s_a))  # eq. 18
            b3_hat[i] += step_v * abs(s_a)                                               # eq. 19
        return list(d_hat)

    def switching_gain(self) -> tuple[float, ...]:
        """b3_hat of every joint after the last update (eq. 19)."""
        return tuple(self.state.switching_gain)

    def sliding_variable(self) -> tuple[float, ...]:
        """s_a of every joint at the last update (eq. 16; zero at the first sample)."""
        return tuple(self.state.sliding_variable)

    def snapshot(self) -> dict:
        """The observer state as plain lists (for FMU state save and restore)."""
        return asdict(self.state)

    def restore(self, snapshot: dict) -> None:
        self.state = ObserverState(**{key: list(value) if isinstance(value, list) else value
                                      for key, value in snapshot.items()})

    def hold_torque(self, nominal_acceleration: Sequence[float]) -> None:
        """Record M0^-1 (tau - C0 dq - G0) for the torque that will act until the next sample."""
        self.state.nominal_acceleration = list(nominal_acceleration)
