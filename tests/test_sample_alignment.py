"""Metrics pair every controller output with the instant it was sampled, whatever the master's stepping.

docs/master.md: in Gauss-Seidel with the controller first (the paper scenario) and in Jacobi, row
t_(k+1) holds the controller's sample of t_k; with the plant first it holds the sample of t_(k+1).
The controller's own output e = q_ref - q is the same double as the plant and trajectory columns
of the instant it sampled, so a pairing shifted by one row fails these tests.
"""
from __future__ import annotations

import numpy as np
import pytest

from armcosim.master.cosimulation import Master
from armcosim.master.result import Result
from armcosim.study.metrics import controller_sample_lag, controller_samples, observer_error, tracking_error

SHORT = ["simulation.stop_time=0.3"]      # 300 samples: the error is far from constant over them


@pytest.fixture(scope="module")
def runs(paper_scenario):
    orders = {"controller first": [], "jacobi": ['simulation.algorithm="jacobi"'],
              "plant first": ['simulation.order=["plant", "trajectory", "controller"]']}
    return {name: Master(paper_scenario.with_overrides(SHORT + extra)).run() for name, extra in orders.items()}


@pytest.mark.parametrize("name, lag", [("controller first", 1), ("jacobi", 1), ("plant first", 0)])
def test_sampled_error_is_the_tracking_error_of_its_instant(runs, name, lag):
    result = runs[name]
    assert controller_sample_lag(result) == lag
    for joint in (1, 2):
        times, sampled = controller_samples(result, f"controller.e[{joint}]")
        at = np.searchsorted(result.times, times)
        np.testing.assert_array_equal(sampled, tracking_error(result, joint)[at])      # bit for bit
        # One row off is a different instant: the error moves between samples, so a shift is caught.
        shifted = tracking_error(result, joint)[at + (1 if lag else -1)]
        assert not np.any(sampled[1:-1] == shifted[1:-1])


def test_observer_error_pairs_the_estimate_of_t_k_with_d_of_t_k(runs):
    result = runs["controller first"]
    for joint in (1, 2):
        times, error = observer_error(result, joint)
        d_hat, d = result.column(f"controller.d_hat[{joint}]"), result.column(f"plant.d[{joint}]")
        # Row t_(k+1) holds d_hat of the sample at t_k; the plant's d of t_k is in row t_k.
        np.testing.assert_array_equal(times, result.times[:-1])
        np.testing.assert_array_equal(error, d_hat[1:] - d[:-1])
        assert not np.array_equal(error, d_hat[1:] - d[1:])


def test_a_controller_that_samples_no_recorded_instant_is_refused(runs):
    result = runs["controller first"]
    values = result.values.copy()
    values[:, result.names.index("controller.e[1]")] += 1e-3      # an e that is no q_ref - q of the run
    with pytest.raises(ValueError, match=r"controller.e\[1\] matches trajectory.q_ref\[1\] - plant.q\[1\] of no recorded instant"):
        controller_sample_lag(Result(result.names, result.time, values, result.rows))


@pytest.mark.parametrize("name", ["controller first", "jacobi", "plant first"])
def test_metrics_of_one_last_block_follow_one_lag_and_are_those_of_both(runs, name):
    """joint_metrics feeds the run as its one and last block: lag 0 is then followed only where lag 1
    is not borne out (the plant first), and every metric is that of following both, to the bit."""
    import dataclasses

    from armcosim.study.metrics import MetricsAccumulator, joint_metrics

    result = runs[name]
    both = MetricsAccumulator(result.names)
    both.write(result.times, result.values[: result.rows])
    lean = joint_metrics(result)
    assert [dataclasses.astuple(m) for m in lean] == [dataclasses.astuple(m) for m in both.metrics()]
