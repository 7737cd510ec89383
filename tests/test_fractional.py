"""The streaming Grunwald-Letnikov derivative against analytic fractional derivatives."""
from math import gamma

import numpy as np
import pytest

from armcosim.controller_fmu.fractional import GrunwaldLetnikovDerivative, grunwald_letnikov_weights


def _derivative_series(order: float, h: float, samples: np.ndarray, memory: int) -> np.ndarray:
    operator = GrunwaldLetnikovDerivative(order, memory, channels=1)
    return np.array([operator.update([x], h)[0] for x in samples])


@pytest.mark.parametrize("order", [0.3, 0.5, 0.7])
def test_matches_analytic_derivatives_of_powers(order):
    # Riemann-Liouville derivatives from 0: D^a t = t^(1-a)/Gamma(2-a), D^a t^2 = 2 t^(2-a)/Gamma(3-a).
    # GL is first-order accurate, error ~ C h; at h = 1e-3 the relative error at t = 1 is O(1e-3),
    # so 5e-3 leaves margin while still catching a wrong weight or a wrong h^-a (errors of O(1)).
    h = 1e-3
    t = np.arange(0, 1001) * h
    for samples, exact in ((t, t ** (1 - order) / gamma(2 - order)),
                           (t ** 2, 2 * t ** (2 - order) / gamma(3 - order))):
        approx = _derivative_series(order, h, samples, memory=len(t))
        assert approx[-1] == pytest.approx(exact[-1], rel=5e-3)
        assert np.max(np.abs(approx[100:] - exact[100:])) < 5e-3


@pytest.mark.parametrize("order", [0.3, 0.5, 0.7])
def test_converges_at_first_order(order):
    # Halving h must roughly halve the error at t = 1 (GL is O(h)): ratio within [1.6, 2.4].
    errors = []
    for h in (2e-3, 1e-3):
        t = np.arange(0, round(1 / h) + 1) * h
        exact = t[-1] ** (1 - order) / gamma(2 - order)
        errors.append(abs(_derivative_series(order, h, t, memory=len(t))[-1] - exact))
    assert 1.6 < errors[0] / errors[1] < 2.4


def test_short_memory_equals_truncated_sum_and_stays_bounded():
    order, h, memory = 0.5, 1e-3, 50
    rng = np.random.default_rng(1)
    samples = rng.normal(size=(400, 2))
    operator = GrunwaldLetnikovDerivative(order, memory, channels=2)
    weights = grunwald_letnikov_weights(order, memory)
    for k, sample in enumerate(samples):
        got = operator.update(sample, h)
        window = samples[max(0, k - memory + 1): k + 1][::-1]          # newest first
        expected = weights[: len(window)] @ window * h ** -order
        np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12)
    # Memory is fixed by memory_length, not by the number of samples fed.
    assert operator.state()["history"] and len(operator.state()["history"][0]) == 2 * memory


def test_order_zero_limit_is_identity():
    # D^a x -> x as a -> 0: with a = 1e-9 the operator returns the sample itself (to 1e-6).
    operator = GrunwaldLetnikovDerivative(1e-9, 100, channels=1)
    for x in (0.3, -1.2, 2.5):
        assert operator.update([x], 1e-3)[0] == pytest.approx(x, abs=1e-6)
