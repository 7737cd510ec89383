"""AFSMDO: the adaptive fixed-time sliding-mode disturbance observer of eq. 16-19, sampled.

Continuous form, per joint:
    z = dq - m_hat,  s_a = dz/dt                                         (eq. 16)
    dm_hat/dt = d_hat + M0^-1 (tau - C0 dq - G0)                        (eq. 17)
    dd_hat/dt = b1 sig^h1(s_a) + b2 sig^h2(s_a) + b3_hat sign(s_a)      (eq. 18)
    db3_hat/dt = v |s_a|                                                (eq. 19)

A real controller measures q and dq but no acceleration (PAPER-NOTES 7), so s_a is the backward
difference of z over the sample period, and m_hat, d_hat, b3_hat advance by explicit Euler with the
values of the previous sample. With z_k - z_(k-1) = dq_k - dq_(k-1) - h (d_hat_(k-1) + a_nom_(k-1)),
s_a is the mean of d - d_hat_(k-1) over the last interval, which is what eq. 21 says it should be.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

from controller_fmu.gains import ControllerGains, sig, sign
from plant_fmu.arm_dynamics import Vector2


@dataclass
class ObserverState:
    """Per-joint observer quantities, as lists of two floats."""

    velocity_estimate: list[float]          # m_hat
    auxiliary: list[float]                  # z = dq - m_hat
    sliding_variable: list[float]           # s_a
    disturbance_estimate: list[float]       # d_hat
    switching_gain: list[float]             # b3_hat
    nominal_acceleration: list[float]       # M0^-1 (tau - C0 dq - G0) of the last sample
    started: bool = False


class DisturbanceObserver:
    """The AFSMDO for two joints, updated once per controller sample."""

    def __init__(self, gains: ControllerGains) -> None:
        self.gains = gains
        self.state = ObserverState(
            velocity_estimate=[0.0, 0.0],
            auxiliary=[0.0, 0.0],
            sliding_variable=[0.0, 0.0],
            disturbance_estimate=[0.0, 0.0],
            switching_gain=[gains.b3_hat0, gains.b3_hat0],
            nominal_acceleration=[0.0, 0.0],
        )

    def update(self, dq: Vector2, step: float) -> list[float]:
        """Take the velocity measured at t_k and return d_hat at t_k."""
        g, st = self.gains, self.state
        if not st.started:
            # First sample: start the velocity estimate on the measurement (z = 0, s_a = 0).
            st.velocity_estimate = list(dq)
            st.started = True
            return list(st.disturbance_estimate)
        for i in range(2):
            st.velocity_estimate[i] += step * (st.disturbance_estimate[i] + st.nominal_acceleration[i])  # eq. 17
            auxiliary = dq[i] - st.velocity_estimate[i]
            s_a = (auxiliary - st.auxiliary[i]) / step                                    # eq. 16
            st.auxiliary[i] = auxiliary
            st.sliding_variable[i] = s_a
            st.disturbance_estimate[i] += step * (                                        # eq. 18
                g.b1 * sig(s_a, g.h1) + g.b2 * sig(s_a, g.h2) + st.switching_gain[i] * sign(s_a)
            )
            st.switching_gain[i] += step * g.v * abs(s_a)                                 # eq. 19
        return list(st.disturbance_estimate)

    def snapshot(self) -> dict:
        """The observer state as plain lists (for FMU state save and restore)."""
        return asdict(self.state)

    def restore(self, snapshot: dict) -> None:
        self.state = ObserverState(**{key: list(value) if isinstance(value, list) else value
                                      for key, value in snapshot.items()})

    def hold_torque(self, nominal_acceleration: Vector2) -> None:
        """Record M0^-1 (tau - C0 dq - G0) for the torque that will act until the next sample."""
        self.state.nominal_acceleration = list(nominal_acceleration)
