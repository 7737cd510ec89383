"""A tune's objective, from recorded FMU outputs: each draw's cost and the trial's value over the draws.

Per draw and joint i, over the recorded rows with t > transient (RMSE and chattering) and over the
whole run (the torque limit):
    rmse_i       = RMS of reference_i - measured_i                                          (rad)
    chattering_i = sum_k |tau_i(t_(k+1)) - tau_i(t_k)| / (t_end - transient) / scale_i       (1/s)
                   the total variation of tau per second, per unit of the joint's effort limit
                   (scale_i; where the plant declares none, its peak |tau| after the transient)
    excess_i     = max(0, max_t |tau_i| / effort_i - 1)                                     (share)
    cost         = max_i rmse_i + chattering_weight max_i chattering_i + torque_weight max_i excess_i
and the trial's value is the objective's quantile of the draws' costs (numpy "inverted_cdf": the
smallest cost with at least that share of the draws at or below it, as the sweeps' percentiles).
A draw whose run failed or whose cost is not finite makes the trial's value NaN: the trial fails.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from armcosim.tuning.space import Objective

#: An effort limit at or above this is none (the robot plants' default where a URDF gives none is 1e9).
NO_LIMIT = 1e9


@dataclass(frozen=True)
class DrawScore:
    rmse: tuple[float, ...]          # per joint, after the transient (rad)
    chattering: tuple[float, ...]    # per joint (1/s)
    peak_torque: tuple[float, ...]   # per joint, whole run (N.m)
    excess: tuple[float, ...]        # per joint, share beyond the effort limit
    cost: float

    @property
    def worst_rmse(self) -> float:
        return max(self.rmse)


def draw_score(times: np.ndarray, errors: list[np.ndarray], torques: list[np.ndarray], efforts: list[float],
               objective: Objective) -> DrawScore:
    """The cost of one draw from its recorded time, tracking errors and torques per joint."""
    after = times > objective.transient
    span = float(times[-1]) - objective.transient
    rmse, chattering, peaks, excess = [], [], [], []
    for error, torque, effort in zip(errors, torques, efforts):
        rmse.append(float(np.sqrt(np.mean(np.square(error[after])))) if after.any() else math.nan)
        peak = float(np.max(np.abs(torque))) if len(torque) else math.nan
        peaks.append(peak)
        limited = effort < NO_LIMIT
        steady = torque[after]
        scale = effort if limited else (float(np.max(np.abs(steady))) if len(steady) else math.nan)
        variation = float(np.sum(np.abs(np.diff(steady)))) if len(steady) > 1 else 0.0
        chattering.append(variation / span / scale if variation > 0 else 0.0)    # no change: none, whatever the scale
        excess.append(max(0.0, peak / effort - 1.0) if limited else 0.0)
    cost = float(np.max(rmse) + objective.chattering_weight * np.max(chattering)     # np.max: a NaN stays NaN
                 + objective.torque_weight * np.max(excess))
    return DrawScore(tuple(rmse), tuple(chattering), tuple(peaks), tuple(excess), cost)


def quantile(values: list[float], q: float) -> float:
    """The empirical q-quantile (inverted_cdf); NaN if any value is not finite or there is none."""
    array = np.asarray(values, dtype=float)
    if not len(array) or not np.all(np.isfinite(array)):
        return math.nan
    return float(np.quantile(array, q, method="inverted_cdf"))
