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


def first_order_sobol(inputs: dict[str, np.ndarray], output: np.ndarray) -> dict[str, tuple[float, float]]:
    """{input: (S1, its 95 % confidence half-width)} of the output's variance, RBD-FAST on the given
    draws (SALib). NaN for every input when the output has no spread, is not finite everywhere or
    there are too few runs (fewer than 9)."""
    names = list(inputs)
    output = np.asarray(output, dtype=float)
    runs = len(output)
    harmonics = min(HARMONICS, (runs - 1) // 4)
    if not names or harmonics < 2 or not np.all(np.isfinite(output)) or np.all(output == output[0]):
        return {name: (math.nan, math.nan) for name in names}
    from SALib.analyze import rbd_fast

    draws = np.column_stack([np.asarray(inputs[name], dtype=float) for name in names])
    problem = {"num_vars": len(names), "names": names,
               "bounds": [[float(column.min()), float(column.max()) or 1.0] for column in draws.T]}
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        found = rbd_fast.analyze(problem, draws, output, M=harmonics, num_resamples=SOBOL_RESAMPLES,
                                 conf_level=CONFIDENCE, seed=SOBOL_SEED, print_to_console=False)
    return {name: (float(s1), float(conf)) for name, s1, conf in zip(names, found["S1"], found["S1_conf"])}
