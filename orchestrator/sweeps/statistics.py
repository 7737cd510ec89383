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


@functools.lru_cache(maxsize=64)
def _bootstrap_samples(runs: int, inputs: int) -> tuple[np.ndarray, ...]:
    """The bootstrap's half-size resamples of SALib's rbd_fast for each of `inputs` inputs in turn: its
    generator (seeded SOBOL_SEED) draws them in this order, SOBOL_RESAMPLES per input."""
    rng = np.random.default_rng(SOBOL_SEED)
    return tuple(np.stack([rng.choice(runs, replace=True, size=runs // 2) for _ in range(SOBOL_RESAMPLES)])
                 for _ in range(inputs))


@functools.lru_cache(maxsize=256)
def _resample_order(runs: int, position: int, inputs: int, draws: bytes) -> tuple[np.ndarray, np.ndarray]:
    """(the resamples of the input at `position` of `inputs`, each one's RBD ordering: rbd_fast.
    permute_outputs's sort by the input, even ranks up and odd ranks down)."""
    samples = _bootstrap_samples(runs, inputs)[position]
    order = np.argsort(np.frombuffer(draws)[samples], axis=1)
    return samples, np.concatenate([order[:, ::2], order[:, 1::2][:, ::-1]], axis=1)


def first_order_sobol(inputs: dict[str, np.ndarray], output: np.ndarray) -> dict[str, tuple[float, float]]:
    """{input: (S1, its 95 % confidence half-width)} of the output's variance, RBD-FAST on the given
    draws (SALib's estimator). NaN for every input when the output has no spread, is not finite
    everywhere or there are too few runs (fewer than 9).

    The numbers are those of SALib's rbd_fast.analyze with the same seed: the index is its own
    functions', and the bootstrap draws its resamples from the same generator in the same order, but
    takes the periodograms of all resamples of an input in one call where SALib makes one call per
    resample (100 calls of scipy's periodogram per input and metric: minutes for a 10,000-run sweep);
    the resamples and their orderings, which depend on the draws and not on the output, are made once
    for all the metrics of the same runs (_resample_order)."""
    from scipy.signal import periodogram
    from scipy.stats import norm
    from SALib.analyze.rbd_fast import compute_first_order, permute_outputs, unskew_S1

    names = list(inputs)
    output = np.asarray(output, dtype=float)
    runs = len(output)
    # M harmonics need more than 2 M points in each bootstrap half-sample (SALib divides by 1 - 2M/n).
    harmonics = min(HARMONICS, (runs - 1) // 4, (runs // 2 - 1) // 2)
    if not names or harmonics < 2 or not np.all(np.isfinite(output)) or np.all(output == output[0]):
        return {name: (math.nan, math.nan) for name in names}
    half = runs // 2
    found = {}
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        for position, name in enumerate(names):
            draws = np.ascontiguousarray(inputs[name], dtype=float)
            index = unskew_S1(compute_first_order(permute_outputs(draws, output), harmonics), harmonics, runs)
            samples, order = _resample_order(runs, position, len(names), draws.tobytes())
            permuted = np.take_along_axis(output[samples], order, axis=1)
            _, power = periodogram(permuted, axis=-1)
            resampled = unskew_S1(np.sum(power[:, 1:harmonics + 1], axis=1) / np.sum(power[:, 1:], axis=1),
                                  harmonics, half)
            found[name] = (float(index), float(norm.ppf(0.5 + CONFIDENCE / 2.0) * resampled.std(ddof=1)))
    return found
