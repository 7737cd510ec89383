"""GL vs the analytic Riemann-Liouville derivatives D^a t = t^(1-a)/Gamma(2-a), D^a t^2 = 2 t^(2-a)/Gamma(3-a).

GL is first-order in h: for these smooth f with f(0) = 0 the leading error is
(a h / 2) d/dt D^a f (the GL sum is second order at the shifted point t - a h / 2), i.e. a relative
error a (1 - a) h / (2 t) for f = t and a (2 - a) h / (2 t) for t^2; both <= h / t. We assert
relative error <= h / t at t = 0.5, 1, 2 and that halving h halves the error (ratio in [1.8, 2.2]).

Then the integral representation of the weights behind the sum-of-exponentials tail, checked by
quadrature, the tail's weights against the recurrence, and the log n growth of the explicit modes
(controller_fmu/fractional.py explains the method; tests/test_fractional_accuracy.py compares it with
the direct full-history sum over 100 s).
"""
import math

import mpmath
import pytest
from scipy.integrate import quad

from armcosim.controller_fmu.fractional import FullHistoryGrunwaldLetnikov, _expm1, grunwald_letnikov_weights

CASES = {"t": (lambda t: t, lambda t, a: t ** (1 - a) / math.gamma(2 - a)),
         "t^2": (lambda t: t * t, lambda t, a: 2 * t ** (2 - a) / math.gamma(3 - a))}


def run(order, step, f, times):
    d = FullHistoryGrunwaldLetnikov(order, 1, step)
    wanted = {round(t / step): t for t in times}
    out = {}
    for k in range(max(wanted) + 1):
        value = d.update((f(k * step),))[0]
        if k in wanted:
            out[wanted[k]] = value
    return out


@pytest.mark.parametrize("order", [0.3, 0.5, 0.7])
@pytest.mark.parametrize("case", list(CASES))
def test_analytic_first_order(order, case):
    f, exact = CASES[case]
    times = [0.5, 1.0, 2.0]
    h = 1e-3
    coarse, fine = run(order, h, f, times), run(order, h / 2, f, times)
    for t in times:
        e_coarse = abs(coarse[t] - exact(t, order)) / exact(t, order)
        e_fine = abs(fine[t] - exact(t, order)) / exact(t, order)
        assert e_coarse <= h / t, (t, e_coarse)
        assert 1.8 <= e_coarse / e_fine <= 2.2, (t, e_coarse, e_fine)


@pytest.mark.parametrize("order", [0.3, 0.5, 0.95])
def test_laplace_representation_of_gl_weights(order):
    # w_j = -(sin(pi a)/pi) int_0^inf e^{-x (j - a)} (1 - e^{-x})^a dx  for j >= 1
    weights = grunwald_letnikov_weights(order, 40)
    for j in (1, 2, 5, 39):
        integral, _ = quad(lambda x, j=j: math.exp(-x * (j - order)) * (1.0 - math.exp(-x)) ** order,
                           0.0, math.inf, epsabs=0.0, epsrel=1e-13, limit=200)
        assert -(math.sin(math.pi * order) / math.pi) * integral == pytest.approx(weights[j], rel=1e-11)


def test_soe_reproduces_weights_beyond_direct_window():
    order = 0.7
    d = FullHistoryGrunwaldLetnikov(order, 1, 1e-3)
    n0 = d.direct_lags
    weights = grunwald_letnikov_weights(order, 3000)
    for j in (n0, n0 + 1, 100, 2999):
        soe = math.fsum(c * r ** (j - n0) for c, r in zip(d._weights, d._decays))
        assert abs(soe / weights[j] - 1.0) < 5e-12


def test_mode_counts_grow_like_log_n():
    d = FullHistoryGrunwaldLetnikov(0.5, 1, 1e-3)
    counts = []
    for n in (10, 100, 1000, 10000):
        while d._count < n:
            d.update((1.0,))
        counts.append(d.active_mode_count)
    steps = [b - a for a, b in zip(counts, counts[1:])]
    assert all(6 <= s <= 9 for s in steps), counts        # ln(10) / du = 7.7 modes per decade


def test_truncated_memory_of_one_sample_is_the_scaled_sample_and_zero_is_refused():
    # N = 1 keeps only w_0 = 1: D^a x_k = h^-a x_k (written out here).
    from armcosim.controller_fmu.fractional import TruncatedGrunwaldLetnikov

    one = TruncatedGrunwaldLetnikov(0.4, channels=2, step=0.01, memory_length=1)
    for x in ((1.0, -2.0), (3.0, 0.5)):
        assert one.update(x) == pytest.approx([v * 0.01 ** -0.4 for v in x], rel=1e-15)
    with pytest.raises(ValueError, match=r"memory_length = 0 must be >= 1"):
        TruncatedGrunwaldLetnikov(0.4, channels=2, step=0.01, memory_length=0)


def exact_weight(order: float, j: int) -> float:
    """w_j = (-1)^j binom(a, j) = (-a)_j / j! (rising factorial), in 40-digit arithmetic (mpmath)."""
    with mpmath.workdps(40):
        return float(mpmath.rf(-mpmath.mpf(order), j) / mpmath.factorial(j))


# fractional.py states the effective SOE weights are within 3.0e-12 of w_j (measured in exact
# arithmetic over N0 <= j <= 1e9).
SOE_RELATIVE = 3.0e-12
# The impulse response, in doubles with the lumped Taylor modes, measured: 6.2e-13 at a = 0.001,
# 8.4e-13 at 0.5, 2.4e-12 at 0.95 (deterministic: the same every run); about 1.5x that, and the
# method's 3e-12 at 0.95. (The lumped modes' x^4 term with its sign flipped gives 2.8e-12 at 0.001.)
IMPULSE_RELATIVE = {0.001: 1.0e-12, 0.5: 1.3e-12, 0.95: 3.0e-12}
LAGS = sorted({0, 1, 5, 7, 8, 9, 10, 50, 99, 100, 101} | {int(10 ** (e / 10)) for e in range(10, 43)})


@pytest.mark.parametrize("order", [0.001, 0.5, 0.95])
def test_impulse_response_is_the_gl_weights(order):
    # D^a of a unit impulse at t = 0 is h^-a w_k at sample k (h = 1 here): the direct window, the
    # lumped modes and every mode activated up to 20000 samples. Channel 2 (impulse -1 at k = 5)
    # must give -w_(k-5) independently of channel 1 (impulse 2 at k = 0).
    d = FullHistoryGrunwaldLetnikov(order, 2, 1.0)
    out = [d.update((2.0 if k == 0 else 0.0, -1.0 if k == 5 else 0.0)) for k in range(LAGS[-1] + 1)]
    for k in LAGS:
        w = exact_weight(order, k)
        assert abs(out[k][0] / 2.0 - w) <= IMPULSE_RELATIVE[order] * abs(w), (k, out[k][0] / 2.0, w)
        expected = -exact_weight(order, k - 5) if k >= 5 else 0.0
        assert abs(out[k][1] - expected) <= IMPULSE_RELATIVE[order] * abs(expected), (k, out[k][1], expected)


@pytest.mark.parametrize("order", [0.001, 0.5, 0.95])
def test_soe_weights_hold_up_to_the_largest_lag(order):
    # w_(N0+m) = sum_i C_i exp(-x_i m) for every lag up to max_lag = 1e9 (exp(-x m), not r^m, which
    # would lose m ulp): the lower cut of the grid (x_min) and its upper end are wide enough.
    d = FullHistoryGrunwaldLetnikov(order, 1, 1.0)
    n0 = d.direct_lags
    for j in (n0, n0 + 1, 100, 10 ** 4, 10 ** 6, 10 ** 8, 10 ** 9):
        soe = math.fsum(c * math.exp(-x * (j - n0)) for c, x in zip(d._weights, d._nodes))
        assert abs(soe / exact_weight(order, j) - 1.0) <= SOE_RELATIVE, j
    # the trapezoidal grid is uniform in u = log x with step du = 0.3 (x_i = exp(i du): i du rounds
    # by up to 1 ulp of |u| <= 52, 1e-14 relative in x), and r_i = exp(-x_i)
    assert all(abs(b / a / math.exp(0.3) - 1.0) <= 1e-14 for a, b in zip(d._nodes, d._nodes[1:]))
    assert all(r == math.exp(-x) for r, x in zip(d._decays, d._nodes))


def test_expm1_without_cancellation():
    # against the C library's expm1, on both sides of the switch at x = 0.5 (a few ulp: the Horner
    # series to x^17/18! has truncation error < 0.5^18 / 19! = 3e-23 relative)
    # (1.0 .. 1.49: the series cut there would be 1e-14 off, 60 ulp)
    for x in (1e-300, 1e-12, 1e-3, 0.1, 0.3, 0.4999, 0.5, 0.7, 1.0, 1.35, 1.49, 2.0, 30.0):
        assert abs(_expm1(x) - math.expm1(x)) <= 4 * math.ulp(math.expm1(x)), x


def _integral_share(order: float, lag: float, lower: float, upper) -> float:
    """int_lower^upper e^{-x j} (e^x - 1)^a dx over the whole integral B(j - a, a + 1) (40 digits):
    the share of w_j that the trapezoidal nodes in [lower, upper] stand for (Euler's Beta integral)."""
    with mpmath.workdps(40):
        f = lambda x: mpmath.exp(-x * lag) * mpmath.expm1(x) ** order   # noqa: E731
        points = [lower, upper] if upper != mpmath.inf else [lower, 2 * lower, 4 * lower, mpmath.inf]
        return float(mpmath.quad(f, points) / mpmath.beta(lag - order, order + 1))


@pytest.mark.parametrize("order", [0.001, 0.3, 0.5, 0.7, 0.95])
def test_the_mode_grid_covers_the_integral_and_no_more_than_needed(order):
    # The grid's ends, against the integral they cut, at the lags where each cut matters most:
    # below x_0, the share of the integral left out grows with the lag, so at max_lag = 1e9 it must be
    # < eps = 1e-13 (measured 6e-14 .. 1e-13); two nodes higher it would exceed eps (measured
    # 1.3e-13 .. 2.7e-13), so the grid does not start needlessly low. Above the last node (from
    # half a node up, where the trapezoid's share ends) the share at lag N0 is below 1e-3 eps
    # relative, 1e-16 (measured <= 8.4e-16 at a = 0.95: within 1e-15); from half a node below it,
    # it is > 1e-15 (measured >= 4e-14), so the last node is needed.
    d = FullHistoryGrunwaldLetnikov(order, 1, 1.0)
    du, x_first, x_last = 0.3, d._nodes[0], d._nodes[-1]
    assert _integral_share(order, 1e9, 0.0, x_first) <= 1e-13 < _integral_share(order, 1e9, 0.0, x_first * math.exp(2 * du))
    half = math.exp(du / 2)
    assert _integral_share(order, 8, x_last * half, mpmath.inf) <= 1e-15 < _integral_share(order, 8, x_last / half, mpmath.inf)
