"""The statistics a sweep reports, each from the library made for it and with one definition
wherever armcosim shows it (the printed tables, percentiles.csv, sensitivity.csv, the pages):

- percentiles and medians: those of the empirical distribution (numpy's "inverted_cdf": the
  smallest value with at least p % of the runs at or below it), so a median is always one run's
  value, an infinite settling time (never settled) is a value like any other and no percentile is
  an average of two runs; the median is the 50th percentile;
- the probability that a run exceeds a bound: the share of runs, with the two-sided 95 % Wilson score
  interval (Wilson 1927) and the one-sided 95 % Clopper-Pearson upper bound (exact, from the
  binomial distribution), both from scipy.stats.binomtest. Wilson's interval is used rather than
  the normal approximation, which collapses to a point when no run (or every run) exceeds the
  bound; the Clopper-Pearson bound is the statement "P <= upper at 95 % confidence" (0 of n runs:
  1 - 0.05^(1/n), about 3/n);
- Spearman's rank correlation rho (scipy.stats.spearmanr): how monotonically a metric follows an
  input, its sign the direction;
- the first-order Sobol index S1 (SALib's RBD-FAST estimator, which works on the sweep's own random
  draws): the share of the metric's variance that the input explains alone, with its bootstrap
  95 % confidence half-width.
These describe the runs' inputs as drawn from the sweep's stated distributions: a probability is
one under those distributions, not a bound over every possible input (not a worst case).
"""
from __future__ import annotations

import functools
import math
import warnings

import numpy as np

PERCENTILE_METHOD = "inverted_cdf"
CONFIDENCE = 0.95
#: RBD-FAST's harmonics (SALib's default 10), fewer for small samples: it needs more than 2 M runs.
HARMONICS = 10
SOBOL_RESAMPLES = 100           # bootstrap resamples of S1's confidence
SOBOL_SEED = 0                  # its bootstrap draws: the same runs give the same indices


def percentiles(values: np.ndarray, ps) -> list[float]:
    """The ps-th percentiles of the values that are not NaN (NaN: none), of the empirical distribution."""
    kept = np.asarray(values, dtype=float)
    kept = kept[~np.isnan(kept)]
    if not len(kept):
        return [math.nan] * len(ps)
    return [float(v) for v in np.percentile(kept, ps, method=PERCENTILE_METHOD)]


def median(values) -> float:
    """The 50th percentile as percentiles() defines it: the value of one run."""
    return percentiles(np.asarray(values, dtype=float), [50])[0]


def wilson_interval(exceeding: int, runs: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """The two-sided Wilson score interval of the proportion exceeding / runs."""
    from scipy.stats import binomtest

    _check_counts(exceeding, runs, "wilson_interval")
    found = binomtest(exceeding, runs).proportion_ci(confidence_level=confidence, method="wilson")
    return max(0.0, float(found.low)), min(1.0, float(found.high))


def clopper_pearson_upper(exceeding: int, runs: int, confidence: float = CONFIDENCE) -> float:
    """The one-sided Clopper-Pearson (exact) upper confidence bound of the proportion exceeding / runs."""
    from scipy.stats import binomtest

    _check_counts(exceeding, runs, "clopper_pearson_upper")
    return float(binomtest(exceeding, runs, alternative="less").proportion_ci(
        confidence_level=confidence, method="exact").high)


def _check_counts(exceeding: int, runs: int, name: str) -> None:
    if runs < 1 or not 0 <= exceeding <= runs:
        raise ValueError(f"{name}({exceeding}, {runs}): needs 0 <= exceeding <= runs and runs >= 1")


def spearman_rho(x: np.ndarray, y: np.ndarray) -> float:
    """Spearman's rank correlation of x and y (ties take their mean rank; inf ranks as the largest;
    NaN where either has no spread or fewer than 3 pairs)."""
    from scipy.stats import spearmanr

    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if len(x) < 3 or np.all(x == x[0]) or np.all(y == y[0]):
        return math.nan
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return float(spearmanr(x, y).statistic)


def spearman_of_ranks(x_ranks: np.ndarray, y_ranks: np.ndarray) -> float:
    """spearman_rho from the two samples' ranks (ranks()), for ranks taken once and paired with many
    others: the same number as spearman_rho of the samples (scipy's spearmanr correlates the ranks it
    takes with np.corrcoef of the same two columns). NaN where spearman_rho gives NaN."""
    if x_ranks is None or y_ranks is None:
        return math.nan
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        # scipy's spearmanr: np.corrcoef of the ranks laid out as rows of one C-ordered array
        return float(np.corrcoef(np.vstack((x_ranks, y_ranks)))[1, 0])


def ranks(x: np.ndarray) -> np.ndarray | None:
    """The sample's ranks as spearman_rho takes them (ties their mean rank; inf the largest), or None
    where spearman_rho is NaN whatever the other sample (fewer than 3 values, no spread, a NaN)."""
    from scipy.stats import rankdata

    x = np.asarray(x, dtype=float)
    if len(x) < 3 or np.all(x == x[0]) or np.isnan(x).any():
        return None
    return rankdata(x)


@functools.lru_cache(maxsize=8)
def _bootstrap_samples(runs: int, inputs: int) -> tuple[np.ndarray, ...]:
    """The bootstrap's half-size resamples of SALib's rbd_fast for each of `inputs` inputs in turn: its
    generator (seeded SOBOL_SEED) draws them in this order, SOBOL_RESAMPLES per input."""
    rng = np.random.default_rng(SOBOL_SEED)        # the resamples of one call: the draws of SOBOL_RESAMPLES calls
    return tuple(rng.choice(runs, replace=True, size=(SOBOL_RESAMPLES, runs // 2)) for _ in range(inputs))


@functools.lru_cache(maxsize=8)
def _psd_window(length: int) -> np.ndarray:
    """scipy.signal.periodogram's window for `length` samples: boxcar, scaled to a power spectral density."""
    from scipy.signal import ShortTimeFFT, get_window

    return ShortTimeFFT(get_window("boxcar", length), length, 1.0, fft_mode="onesided", mfft=length,
                        scale_to="psd").win


def periodograms(rows: np.ndarray) -> np.ndarray:
    """scipy.signal.periodogram(rows, axis=-1)'s power (boxcar window, constant detrend, density
    scaling, one-sided) of each row of a C-contiguous 2-D array, in the same floating-point operations
    (scipy's welch/csd through ShortTimeFFT: the mean removed, times the window, rfft, |X|^2, the bins
    other than 0 and Nyquist doubled), so the same bits, without the copies of its general path."""
    from scipy.fft import rfft

    length = rows.shape[-1]
    detrended = rows - np.mean(rows, axis=-1, keepdims=True)
    detrended *= _psd_window(length)            # boxcar: one factor, as scipy multiplies by it
    spectrum = rfft(detrended, n=length, axis=-1)
    power = spectrum.real ** 2
    power += spectrum.imag ** 2
    power[..., 1:-1 if length % 2 == 0 else None] *= 2
    return power


class SobolDesign:
    """RBD-FAST's orderings of the runs by each input (the whole sample and the bootstrap's resamples),
    which depend on the draws alone: made once, then first_order_sobol of every metric over the same
    runs (indices()) costs the metric's periodograms only."""

    def __init__(self, inputs: dict[str, np.ndarray]) -> None:
        self.names = list(inputs)
        draws = [np.ascontiguousarray(inputs[name], dtype=float) for name in self.names]
        self.runs = len(draws[0]) if draws else 0
        # M harmonics need more than 2 M points in each bootstrap half-sample (SALib divides by 1 - 2M/n).
        self.harmonics = min(HARMONICS, (self.runs - 1) // 4, (self.runs // 2 - 1) // 2)
        if not self.names or self.harmonics < 2:
            return
        # rbd_fast.permute_outputs: sorted by the input, even ranks up and odd ranks down
        self._whole = np.stack([_rbd_order(values) for values in draws])
        resampled = []
        for samples, values in zip(_bootstrap_samples(self.runs, len(self.names)), draws):
            order = np.argsort(values[samples], axis=1)
            order = np.concatenate([order[:, ::2], order[:, 1::2][:, ::-1]], axis=1)
            resampled.append(np.take_along_axis(samples, order, axis=1))
        self._resampled = np.concatenate(resampled)      # (inputs x SOBOL_RESAMPLES, runs // 2)

    def indices(self, output: np.ndarray) -> dict[str, tuple[float, float]]:
        """first_order_sobol of `output` (one value per run of the design's draws)."""
        from scipy.stats import norm
        from SALib.analyze.rbd_fast import unskew_S1

        output = np.asarray(output, dtype=float)
        harmonics = self.harmonics
        if not self.names or harmonics < 2 or not np.all(np.isfinite(output)) or np.all(output == output[0]):
            return {name: (math.nan, math.nan) for name in self.names}
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            power = periodograms(output[self._whole])
            whole = unskew_S1(np.sum(power[:, 1:harmonics + 1], axis=1) / np.sum(power[:, 1:], axis=1),
                              harmonics, self.runs)
            power = periodograms(output[self._resampled])
            resampled = unskew_S1(np.sum(power[:, 1:harmonics + 1], axis=1) / np.sum(power[:, 1:], axis=1),
                                  harmonics, self.runs // 2).reshape(len(self.names), SOBOL_RESAMPLES)
            spread = norm.ppf(0.5 + CONFIDENCE / 2.0)
            return {name: (float(whole[i]), float(spread * np.ascontiguousarray(resampled[i]).std(ddof=1)))
                    for i, name in enumerate(self.names)}


def _rbd_order(values: np.ndarray) -> np.ndarray:
    order = np.argsort(values)
    return np.concatenate([order[::2], order[1::2][::-1]])


def first_order_sobol(inputs: dict[str, np.ndarray], output: np.ndarray) -> dict[str, tuple[float, float]]:
    """{input: (S1, its 95 % confidence half-width)} of the output's variance, RBD-FAST on the given
    draws (SALib's estimator). NaN for every input when the output has no spread, is not finite
    everywhere or there are too few runs (fewer than 9).

    The numbers are those of SALib's rbd_fast.analyze with the same seed: its index (compute_first_order,
    unskew_S1) and its bootstrap, whose resamples come from the same generator in the same order; but
    the periodograms of every input's ordering and resample are taken in one pass (periodograms(),
    scipy's numbers) where SALib makes one call of scipy's periodogram per resample (100 per input and
    metric: minutes for a 10,000-run sweep), and the orderings, which depend on the draws and not on
    the output, are made once for all the metrics of the same runs (SobolDesign)."""
    return SobolDesign(inputs).indices(output)
