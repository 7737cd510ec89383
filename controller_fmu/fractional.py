"""Streaming Grunwald-Letnikov fractional derivative over the FULL history, at bounded cost per step.

    D^a x_k = h^-a * sum_{j=0}^{k} w_j x_{k-j},   w_0 = 1,  w_j = w_{j-1} (1 - (a + 1) / j)

Samples before the first one count as zero (Riemann-Liouville from t = 0, not Caputo).

Method (FullHistoryGrunwaldLetnikov)
------------------------------------
The sum is split at lag N0 ("direct_lags"):

    sum_{j<N0} w_j x_{k-j}      exact, weights from the recurrence above,
    sum_{j>=N0} w_j x_{k-j}     with w_j replaced by a sum of exponentials (SOE).

For j >= 1 the GL weights have the exact Laplace-type representation (Euler's Beta integral,
B(j - a, a + 1) = int_0^inf e^{-x(j-a)} (1 - e^{-x})^a dx, and the reflection formula for Gamma(-a)):

    w_j = Gamma(j - a) / (Gamma(-a) Gamma(j + 1))
        = -(sin(pi a) / pi) * int_0^inf exp(-x j) (e^x - 1)^a dx.

With x = e^u the integrand is analytic in the strip |Im u| < pi/2 and decays exponentially as
u -> -inf (like e^{(1+a)u}) and double-exponentially as u -> +inf, so the trapezoidal rule on the
uniform grid u_i = i * du converges exponentially in 1/du (error ~ exp(-pi^2 / du)):

    w_j ~= sum_i c_i exp(-x_i j),   x_i = exp(i du),   c_i = -(sin(pi a)/pi) du x_i (e^{x_i} - 1)^a.

The grid is cut below at x_min = (eps (1 + a) 0.88)^(1/(1+a)) / max_lag (the neglected part of the
integral near x = 0 is < eps relative for every lag <= max_lag; 0.88 < Gamma(1 + a) on [0, 1]) and
above where the mode's weight at lag N0 is < 1e-3 eps |w_N0|. One fixed mode set (126..176 modes
for a in [0.001, 0.95]) serves any run up to max_lag = 1e9 samples.

Each mode is a first-order recursion on the sample v = x_{k-N0} leaving the direct window, kept
pre-multiplied:

    z_i(k) = r_i z_i(k-1) + C_i x_{k-N0},   r_i = exp(-x_i),  C_i = c_i exp(-x_i N0).

Most modes are far too slow to matter early in a run, so they start "lumped": while x_i * m <= delta
(delta = 0.01) for every lag m seen so far, e^{-x_i m} is replaced by its Taylor polynomial of degree
4, and all lumped modes together need only the 5 moments T_n = sum_m m^n v_{k-m} (n = 0..4) per
channel. When the run gets long enough, the fastest lumped mode is activated from the moments,
z_i = C_i sum_n (-x_i)^n / n! T_n, and is updated explicitly from then on. So the number of explicit
modes grows like log n (52 / 59 / 67 at n = 1e4 / 1e5 / 1e6), the state has a fixed size, and

    D^a x_k = h^-a * ( sum_n L_n T_n + sum_{explicit i} z_i(k) + sum_{j<N0} w_j x_{k-j} ).

This is the sum-of-exponentials fast-convolution idea of
  - G. Beylkin and L. Monzon, "Approximation by exponential sums revisited", Appl. Comput. Harmon.
    Anal. 28 (2010) 131-149 (trapezoidal discretisation of an integral representation of a power
    function in logarithmic variables);
  - S. Jiang, J. Zhang, Q. Zhang and Z. Zhang, "Fast evaluation of the Caputo fractional derivative
    and its applications to fractional diffusion equations", Commun. Comput. Phys. 21 (2017) 650-678
    (SOE approximation of the fractional kernel of a history sum, one recursion per exponential);
  - C. Lubich and A. Schaedle, "Fast convolution for nonreflecting boundary conditions", SIAM J. Sci.
    Comput. 24 (2002) 161-182 (the fast-convolution family this belongs to).
Here it is applied directly to the discrete GL weights, so no error is added beyond that of the
effective weights: measured (check_kernel.py, exact arithmetic) <= 3.0e-12 relative to w_j for all
lags N0 <= j <= 1e9 and a in {0.001, 0.3, 0.5, 0.7, 0.95}.

Determinism (the C99 twin in gl_fractional.c is bit-identical)
-------------------------------------------------------------
The per-step code uses only IEEE double +, -, *, accumulated left to right: per channel the
moments in Python floats, and for all channels at once the modes and the sum in numpy, whose
elementwise multiply and add are one IEEE operation per element (z_i <- (r_i z_i) + (C_i v), as
the C does) and whose add.accumulate adds the terms of a row one after the other, left to right (no
BLAS, no numpy.sum, which adds pairwise, no built-in sum(), which Python 3.12 compensates, no fsum).
numpy does in a few calls what was ~20 Python operations per mode and channel (a 6-joint controller
with ~50 modes spent as long on D^a as on its dynamics). The coefficients use only math.exp, math.log, math.sin, math.pow, math.floor,
math.pi and + - * / (all of which map to the C library), never math.gamma / lgamma.
"""
from __future__ import annotations

import math
from array import array
from collections.abc import Sequence

import numpy as np

DEFAULT_DIRECT_LAGS = 8          # N0: lags summed exactly
DEFAULT_SPACING = 0.3            # du: trapezoidal step in u = log x
DEFAULT_MAX_LAG = 10 ** 9        # SOE weights valid (< ~2e-12 relative) for N0 <= j <= max_lag
DEFAULT_TOLERANCE = 1e-13        # eps: target of the lower range truncation (the du error dominates)
DEFAULT_LUMP = 0.01              # delta: mode i stays lumped while x_i * (oldest lag) <= delta
WINDOW_ROOM = 256                # samples written before the direct window is moved back (update)
MOMENTS = 5                      # T_0 .. T_4: Taylor order of the lumped modes
# (-1)^n / n!: Taylor coefficients of e^{-x m} = sum_n (-1)^n / n! x^n m^n
TAYLOR = (1.0, -1.0, 0.5, -1.0 / 6.0, 1.0 / 24.0)


def grunwald_letnikov_weights(order: float, count: int) -> list[float]:
    """The first `count` GL weights w_j = (-1)^j binom(order, j) from the recurrence."""
    weights = [1.0]
    w = 1.0
    for j in range(1, count):
        w = w * (1.0 - (order + 1.0) / j)       # w_j = w_{j-1} (1 - (a + 1) / j)
        weights.append(w)
    return weights[:count]


def _expm1(x: float) -> float:
    """e^x - 1 for x > 0 without cancellation, using only + - * / and exp (C-reproducible)."""
    if x < 0.5:
        s = 1.0
        for n in range(18, 1, -1):               # Horner form of 1 + x/2 + x^2/6 + ... (to x^17/18!)
            s = 1.0 + x / n * s
        return x * s
    return math.exp(x) - 1.0


def soe_modes(order: float, direct_lags: int, spacing: float, max_lag: float,
              tolerance: float) -> tuple[list[float], list[float], list[float]]:
    """The SOE of the weights beyond the direct window: w_{N0+m} ~= sum_i C_i r_i^m (m >= 0).

    Returns x_i (ascending), r_i = exp(-x_i) and C_i = c_i exp(-x_i N0).
    """
    a = order
    prefactor = -(math.sin(math.pi * a) / math.pi) * spacing
    w_n0 = grunwald_letnikov_weights(a, direct_lags + 1)[direct_lags]
    x_min = math.pow(tolerance * 0.88 * (1.0 + a), 1.0 / (1.0 + a)) / max_lag
    i = int(math.floor(math.log(x_min) / spacing))
    nodes: list[float] = []
    decays: list[float] = []
    weights: list[float] = []
    while True:
        x = math.exp(i * spacing)
        c = prefactor * x * math.pow(_expm1(x), a) * math.exp(-x * direct_lags)   # C_i = c_i e^{-x_i N0}
        if x > 1.0 and abs(c) < 1e-3 * tolerance * abs(w_n0):
            break
        nodes.append(x)
        decays.append(math.exp(-x))
        weights.append(c)
        i += 1
    return nodes, decays, weights


def lumped_tables(nodes: list[float], weights: list[float]) -> list[list[float]]:
    """table[s][n] = (-1)^n / n! * sum_{i<s} C_i x_i^n: the lumped kernel when modes 0..s-1 are lumped.

    For lags m with x_i m <= delta:  sum_{i<s} C_i e^{-x_i m} ~= sum_n table[s][n] m^n.
    """
    sums = [0.0] * MOMENTS
    table = [[0.0] * MOMENTS]
    for x, c in zip(nodes, weights):
        t = c
        for n in range(MOMENTS):
            sums[n] = sums[n] + t                # sum_i C_i x_i^n, left to right
            t = t * x
        table.append([s * f for s, f in zip(sums, TAYLOR)])
    return table


def _check_order_step(order: float, step: float) -> None:
    if not (0.0 < order < 1.0):
        raise ValueError(f"order = {order!r} must be in (0, 1)")
    if not (step > 0.0 and math.isfinite(step)):
        raise ValueError(f"step = {step!r} must be a positive finite number")


def _float_matrix(value: object, rows: int, cols: int, name: str) -> list[list[float]]:
    """Validate a rows x cols list of lists of real numbers and return it as floats."""
    if not isinstance(value, list) or len(value) != rows:
        raise ValueError(f"state[{name!r}] must be a list of {rows} lists")
    out = []
    for r, row in enumerate(value):
        if not isinstance(row, list) or len(row) != cols:
            raise ValueError(f"state[{name!r}][{r}] must be a list of {cols} numbers")
        for v in row:
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"state[{name!r}][{r}] holds {v!r}, not a finite number")
        out.append([float(v) for v in row])
    return out


def _check_keys(state: object, expected: dict, kind: str) -> None:
    if not isinstance(state, dict):
        raise ValueError(f"state must be a dict, got {type(state).__name__}")
    if state.get("kind") != kind:
        raise ValueError(f"state['kind'] = {state.get('kind')!r}, expected {kind!r}")
    for key, value in expected.items():
        if key not in state:
            raise ValueError(f"state lacks {key!r}")
        if state[key] != value or type(state[key]) is not type(value):
            raise ValueError(f"state[{key!r}] = {state[key]!r} does not match this instance ({value!r})")


class FullHistoryGrunwaldLetnikov:
    """D^order from t = 0 of `channels` signals sampled at a fixed `step`, fed one sample at a time.

    Modes are sorted slow to fast. The slowest s modes are "lumped": as long as x_i * (oldest lag)
    <= delta, e^{-x_i m} is replaced by its Taylor polynomial, so they need only the 5 moments
    T_n = sum_{m>=0} m^n v_{c-1-m} of the samples v that left the direct window. When the run gets
    long enough that mode s-1 leaves that regime it is activated, z = C_i sum_n (-x_i)^n/n! T_n, and
    updated explicitly from then on. So the per-step cost grows like log(n) (about 7.7 explicit modes
    per decade of n), and the state has a fixed size. Per channel the state is the last N0 samples
    (newest first), the z_i of the explicit modes and T_0..T_4.
    """

    KIND = "gl-full-soe-v2"

    def __init__(self, order: float, channels: int, step: float, *,
                 direct_lags: int = DEFAULT_DIRECT_LAGS, spacing: float = DEFAULT_SPACING,
                 max_lag: float = DEFAULT_MAX_LAG, tolerance: float = DEFAULT_TOLERANCE,
                 lump: float = DEFAULT_LUMP) -> None:
        _check_order_step(order, step)
        if channels < 1 or direct_lags < 1:
            raise ValueError(f"channels = {channels!r} and direct_lags = {direct_lags!r} must be >= 1")
        if not (spacing > 0.0 and max_lag >= 1.0 and tolerance > 0.0 and lump > 0.0):
            raise ValueError("spacing, tolerance and lump must be > 0 and max_lag >= 1")
        self.order, self.channels, self.step = float(order), int(channels), float(step)
        self.direct_lags = int(direct_lags)
        self._direct_weights = np.array(grunwald_letnikov_weights(self.order, self.direct_lags))
        self._nodes, self._decays, self._weights = soe_modes(
            self.order, self.direct_lags, float(spacing), float(max_lag), float(tolerance))
        self._decay_array, self._weight_array = np.array(self._decays), np.array(self._weights)
        self._thresholds = [float(lump) / x for x in self._nodes]   # lumped while count - 1 <= this
        self._tables = lumped_tables(self._nodes, self._weights)
        self._scale = math.pow(self.step, -self.order)                     # h^-a
        self._reset()

    def _reset(self) -> None:
        self._count = 0                                   # samples that left the direct window (incl. zeros)
        # The last N0 samples per channel, newest first, are _samples[:, _newest:_newest + N0]: each sample is
        # written one column to the left of the last, and the window moves back to the right end only
        # once every WINDOW_ROOM samples (no shift of the whole window per sample).
        self._samples = np.zeros((self.channels, self.direct_lags + WINDOW_ROOM))
        self._newest = WINDOW_ROOM
        self._moments = [[0.0] * MOMENTS for _ in range(self.channels)]
        self._set_lumped(self.mode_count, np.zeros((self.channels, 0)))

    @property
    def _history(self) -> np.ndarray:
        """The last N0 samples per channel, newest first (a view)."""
        return self._samples[:, self._newest:self._newest + self.direct_lags]

    def _set_history(self, history: np.ndarray) -> None:
        self._newest = WINDOW_ROOM
        self._samples[:, WINDOW_ROOM:] = history

    def _set_lumped(self, lumped: int, active_modes: np.ndarray) -> None:
        """Modes lumped..end explicit, their z per channel the rows of active_modes."""
        self._lumped_count = lumped
        self._active_decays = self._decay_array[lumped:]
        self._active_weights = self._weight_array[lumped:]
        self._lumped = self._tables[lumped]
        self._next_threshold = self._thresholds[lumped - 1] if lumped > 0 else math.inf
        # per channel the terms of the sum, in its order: the lumped modes, z_i, w_j x_{k-j}; the z_i are
        # kept in place there (_modes is that part), updated in place
        active = active_modes.shape[1]
        self._terms = np.empty((self.channels, 1 + active + self.direct_lags))
        self._terms[:, 1:1 + active] = active_modes
        self._modes = self._terms[:, 1:1 + active]
        self._direct_terms = self._terms[:, 1 + active:]
        self._inflow = np.empty((self.channels, active))          # C_i x_{k-N0}
        self._sums = np.empty_like(self._terms)                    # the running sums of the terms

    @property
    def mode_count(self) -> int:
        """Number of exponential modes in the SOE (explicit + lumped)."""
        return len(self._decays)

    @property
    def active_mode_count(self) -> int:
        """Number of explicitly updated modes now (grows like log of the samples seen)."""
        return self.mode_count - self._lumped_count

    def _lumped_for(self, count: int) -> int:
        """How many modes are still lumped after `count` samples left the direct window."""
        s = self.mode_count
        while s > 0 and count - 1 > self._thresholds[s - 1]:
            s -= 1
        return s

    def _activate(self) -> None:
        """Turn lumped modes whose Taylor regime ends now into explicit modes, from the moments."""
        s = self._lumped_count
        modes = self._modes
        while s > 0 and self._count > self._thresholds[s - 1]:
            s -= 1
            x, c = self._nodes[s], self._weights[s]
            activated = []
            for channel in range(self.channels):
                t0, t1, t2, t3, t4 = self._moments[channel]
                # sum_m e^{-x m} v_m ~= T0 - x T1 + x^2/2 T2 - x^3/6 T3 + x^4/24 T4  (Horner)
                y = t4 * TAYLOR[4]
                y = y * x + t3 * TAYLOR[3]
                y = y * x + t2 * TAYLOR[2]
                y = y * x + t1 * TAYLOR[1]
                y = y * x + t0
                activated.append([c * y])
            modes = np.concatenate((np.array(activated), modes), axis=1)     # the new slowest explicit mode
        self._set_lumped(s, modes)

    def update(self, sample: Sequence[float]) -> list[float]:
        """Append x_k (one value per channel) and return D^order x_k per channel."""
        if self._count > self._next_threshold:
            self._activate()
        l0, l1, l2, l3, l4 = self._lumped
        samples, newest, lags, terms = self._samples, self._newest, self.direct_lags, self._terms
        if newest == 0:                                   # the window back to the right end
            samples[:, WINDOW_ROOM:] = samples[:, :lags]
            newest = WINDOW_ROOM
        oldest = newest + lags - 1
        leaving_column = samples[:, oldest:oldest + 1]                       # v = x_{k-N0} per channel
        leaving = leaving_column[:, 0].tolist()
        moments, lumped = self._moments, []
        for channel in range(self.channels):
            v = leaving[channel]
            t0, t1, t2, t3, t4 = moments[channel]
            # T_n <- sum_p binom(n, p) T_p (+ v for n = 0): every lag m becomes m + 1
            t0, t1, t2, t3, t4 = (t0 + v, t1 + t0, t2 + 2.0 * t1 + t0, t3 + 3.0 * t2 + 3.0 * t1 + t0,
                                  t4 + 4.0 * t3 + 6.0 * t2 + 4.0 * t1 + t0)
            moments[channel] = [t0, t1, t2, t3, t4]
            lumped.append(l0 * t0 + l1 * t1 + l2 * t2 + l3 * t3 + l4 * t4)
        # z_i(k) = r_i z_i(k-1) + C_i x_{k-N0}, every channel at once, in place
        modes, inflow = self._modes, self._inflow
        np.multiply(self._active_decays, modes, out=modes)
        np.multiply(self._active_weights, leaving_column, out=inflow)
        np.add(modes, inflow, out=modes)
        newest -= 1
        samples[:, newest] = sample
        self._newest = newest
        # left to right: lumped modes, explicit modes (slow to fast), then w_j x_{k-j}, j < N0
        terms[:, 0] = lumped
        np.multiply(self._direct_weights, samples[:, newest:newest + lags], out=self._direct_terms)
        self._count += 1
        return (self._scale * np.add.accumulate(terms, axis=1, out=self._sums)[:, -1]).tolist()

    def state(self) -> dict:
        """The whole state as JSON-serialisable data (restore() continues bit-identically)."""
        return {"kind": self.KIND, "order": self.order, "step": self.step,
                "direct_lags": self.direct_lags, "mode_count": self.mode_count,
                "count": self._count, "lumped": self._lumped_count,
                "history": self._history.tolist(), "modes": self._modes.tolist(),
                "moments": [list(m) for m in self._moments]}

    def restore(self, state: dict) -> None:
        """Continue from a state() of an instance with the same order, step and parameters."""
        _check_keys(state, {"order": self.order, "step": self.step, "direct_lags": self.direct_lags,
                            "mode_count": self.mode_count}, self.KIND)
        count, lumped = state.get("count"), state.get("lumped")
        if type(count) is not int or count < 0 or count >= 2 ** 53:
            raise ValueError(f"state['count'] = {count!r} must be an int in [0, 2**53)")
        expected = self._lumped_for(count)
        if type(lumped) is not int or lumped != expected:
            raise ValueError(f"state['lumped'] = {lumped!r} is inconsistent with count = {count} (must be {expected})")
        history = _float_matrix(state.get("history"), self.channels, self.direct_lags, "history")
        modes = _float_matrix(state.get("modes"), self.channels, self.mode_count - lumped, "modes")
        moments = _float_matrix(state.get("moments"), self.channels, MOMENTS, "moments")
        self._count, self._moments = count, moments
        self._set_history(np.array(history, dtype=float).reshape(self.channels, self.direct_lags))
        self._set_lumped(lumped, np.array(modes, dtype=float).reshape(self.channels, self.mode_count - lumped))

    def flat_state(self) -> list[float]:
        """The state in the C layout: count, lumped, then per channel history[N0], z[M] (the lumped
        slots zero), moments[5]."""
        flat: list[float] = [float(self._count), float(self._lumped_count)]
        for channel in range(self.channels):
            flat += self._history[channel].tolist() + [0.0] * self._lumped_count + self._modes[channel].tolist()
            flat += self._moments[channel]
        return flat


class TruncatedGrunwaldLetnikov:
    """The short-memory variant: the GL sum over the last `memory_length` samples only, O(N) per step.

    D^a x_k ~= h^-a * fsum_{j=0}^{min(k, N-1)} w_j x_{k-j}   (plain floats and math.fsum, no BLAS)

    Weights and history are array('d') buffers, not lists of float objects: a long window (the FMU
    allows 1e6 samples) is then one block of memory that is returned when the instance is freed,
    where millions of float objects left the process's memory fragmented (measured: 2.4 MB kept per
    instantiate/free cycle with N = 1e5, tests/test_robustness.py's endurance test).
    """

    KIND = "gl-truncated-v1"

    def __init__(self, order: float, channels: int, step: float, memory_length: int = 1000) -> None:
        _check_order_step(order, step)
        if channels < 1 or memory_length < 1:
            raise ValueError(f"channels = {channels!r} and memory_length = {memory_length!r} must be >= 1")
        self.order, self.channels, self.step = float(order), int(channels), float(step)
        self.memory_length = int(memory_length)
        self._weights = array("d", grunwald_letnikov_weights(self.order, self.memory_length))
        self._scale = math.pow(self.step, -self.order)
        self._history = [array("d", bytes(8 * self.memory_length)) for _ in range(self.channels)]  # newest first

    def update(self, sample: Sequence[float]) -> list[float]:
        out = []
        for channel in range(self.channels):
            history = self._history[channel]
            history.insert(0, float(sample[channel]))
            history.pop()
            out.append(self._scale * math.fsum([w * x for w, x in zip(self._weights, history)]))
        return out

    def state(self) -> dict:
        return {"kind": self.KIND, "order": self.order, "step": self.step,
                "memory_length": self.memory_length, "history": [list(h) for h in self._history]}

    def restore(self, state: dict) -> None:
        _check_keys(state, {"order": self.order, "step": self.step,
                            "memory_length": self.memory_length}, self.KIND)
        history = _float_matrix(state.get("history"), self.channels, self.memory_length, "history")
        self._history = [array("d", values) for values in history]
