"""Streaming Grunwald-Letnikov fractional derivative with bounded memory.

D^a x_k = h^-a sum_{j=0}^{N-1} w_j x_{k-j},  w_0 = 1,  w_j = w_{j-1} (1 - (a + 1) / j)

(docs/paper-notes.md, numerical facts). Samples before the first one count as zero, i.e. the derivative is
the Riemann-Liouville one from the start time (not Caputo: docs/paper-notes.md warns that subtracting e(0)
moves the sliding surface's equilibrium). The sum is truncated to the last N = memory_length samples
(the short-memory principle), so each update costs O(N) and the memory is O(N), whatever the run
length.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np


def grunwald_letnikov_weights(order: float, count: int) -> np.ndarray:
    """The first `count` Grunwald-Letnikov binomial weights (-1)^j binom(order, j)."""
    weights = np.empty(count)
    weights[0] = 1.0
    for j in range(1, count):
        weights[j] = weights[j - 1] * (1.0 - (order + 1.0) / j)
    return weights


class GrunwaldLetnikovDerivative:
    """D^order of `channels` signals sampled at a fixed step, fed one sample at a time."""

    def __init__(self, order: float, memory_length: int, channels: int) -> None:
        if memory_length < 1:
            raise ValueError(f"memory_length = {memory_length!r} must be >= 1")
        self.order = order
        self.memory_length = memory_length
        # Weights oldest-first, to pair with the history window read oldest-first.
        self._weights_oldest_first = grunwald_letnikov_weights(order, memory_length)[::-1].copy()
        # Each sample is written twice, N apart, so the last N samples are always one contiguous
        # slice: history[:, k+1 : k+1+N] (k = write position), and no copy is needed per update.
        self._history = np.zeros((channels, 2 * memory_length))
        self._position = memory_length - 1

    def update(self, sample: Sequence[float], step: float) -> list[float]:
        """Append the sample at t_k and return D^order at t_k for each channel."""
        n = self.memory_length
        position = self._position = (self._position + 1) % n
        history = self._history
        for channel, value in enumerate(sample):      # element stores: cheaper than array copies for 2
            history[channel, position] = history[channel, position + n] = value
        window = history[:, position + 1 : position + 1 + n]
        # The sum stays one matrix-vector product (its rounding is that of the BLAS kernel); the
        # scaling by h^-a is the same double multiplication on Python floats, without an array.
        scale = step ** (-self.order)
        return [weighted * scale for weighted in (window @ self._weights_oldest_first).tolist()]

    def state(self) -> dict:
        """Everything needed to continue identically (for FMU state save and restore)."""
        return {"history": self._history.tolist(), "position": self._position}

    def restore(self, state: dict) -> None:
        self._history = np.array(state["history"], dtype=float)
        self._position = int(state["position"])
