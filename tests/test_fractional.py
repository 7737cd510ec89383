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

import pytest
from scipy.integrate import quad

from armcosim.controller_fmu.fractional import FullHistoryGrunwaldLetnikov, grunwald_letnikov_weights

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
        integral, _ = quad(lambda x: math.exp(-x * (j - order)) * (1.0 - math.exp(-x)) ** order,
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
