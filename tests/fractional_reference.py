"""Direct full-history Grunwald-Letnikov sums and test signals for tests/test_fractional*.py (numpy is fine here: not the per-step code)."""
from __future__ import annotations

import math

import numpy as np

from armcosim.controller_fmu.fractional import grunwald_letnikov_weights

SIGNALS = {
    "sin": lambda t: np.sin(2.0 * np.pi * t),
    "offset_sin": lambda t: 1.0 + 0.5 * np.sin(2.0 * np.pi * t),
    "exp": lambda t: np.exp(-3.0 * t),
    "step": lambda t: np.ones_like(t),
    "tracking_error": lambda t: np.exp(-0.14 * t) * (1.0 + 0.05 * np.sin(7.0 * t)),  # 1 -> ~1e-6 at 100 s
}


def direct_gl(order: float, step: float, x: np.ndarray, ks: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """Exact D^a x_k = h^-a fsum_j w_j x_{k-j} at the sample indices ks, and h^-a fsum_j |w_j x_{k-j}|."""
    w = np.array(grunwald_letnikov_weights(order, int(max(ks)) + 1))
    scale = math.pow(step, -order)
    exact, magnitude = [], []
    for k in ks:
        terms = w[: k + 1] * x[k::-1]
        exact.append(scale * math.fsum(terms))
        magnitude.append(scale * math.fsum(np.abs(terms)))
    return np.array(exact), np.array(magnitude)
