"""The paper's scenario through the three FMUs and the fmpy master."""
from __future__ import annotations

import numpy as np
import pytest

from armcosim.master.cosimulation import Master
from armcosim.study.metrics import joint_metrics, tracking_error


@pytest.fixture(scope="module")
def runs(paper_scenario):
    """Controllers 1 and 3 over the full 10 s of Section V."""
    return {v: Master(paper_scenario.with_overrides([f"controller.variant={v}"])).run() for v in (1, 3)}


def test_result_has_every_communication_point_and_output(runs, paper_scenario):
    result = runs[1]
    assert result.complete and len(result.times) == paper_scenario.step_count + 1 == 10001
    assert result.times[0] == 0.0 and result.times[-1] == pytest.approx(10.0, abs=1e-12)
    assert "plant.q[1]" in result.names and "controller.tau[2]" in result.names
    assert "trajectory.ddq_ref[2]" in result.names and len(result.names) == 30


def test_controller_1_tracks_within_table_1_bounds(runs):
    metrics = {m.joint: m for m in joint_metrics(runs[1])}
    # Table 1 prints RMSE 0.026 rad for joint 1. The arm of reference [33] and k_hat(0) are not
    # given (paper notes 8-9); within the plausible choices the paper's 0.026 moves by +-0.01, so
    # joint 1 must stay below 0.035 rad.
    assert metrics[1].rmse < 0.035
    # Joint 2 starts 1 rad off (q(0) = 0, q_d2(0) = cos 0 = 1): even a perfect exponential
    # approach over ~1 s gives an RMSE over 10 s of ~0.15 rad (paper note 10), so the paper's
    # 0.035 is out of reach; 0.18 rad bounds a loop that converges as fast as Table 1's 1.35 s.
    assert metrics[2].rmse < 0.18
    # After the transient (t > 2 s; Table 1 settles by 1.35 s) tracking must be tight on both.
    assert metrics[1].rmse_after_transient < 1e-3 and metrics[2].rmse_after_transient < 1e-3
    assert metrics[1].settling_time < 1.5 and metrics[2].settling_time < 1.6


def test_controller_1_beats_controller_3_on_both_joints(runs):
    for joint in (1, 2):
        assert np.sqrt(np.mean(tracking_error(runs[1], joint) ** 2)) < \
            np.sqrt(np.mean(tracking_error(runs[3], joint) ** 2))


def test_observer_tracks_the_lumped_disturbance(runs):
    # d varies by ~5 rad/s2 in this run. After 1 s the AFSMDO error RMS is measured at 0.0164 / 0.0255
    # rad/s2 (the independent simulation of the paper's scenario gives about 0.015); the bounds are
    # 1.3x those, room for changes in how D^a is computed (the error follows d', set by the
    # reference and tau_d once the loop tracks). Feeding eq. 17 the previous sample's torque gives
    # 0.035 / 0.040, and test_observer_convergence.py checks the observer against theory.
    bounds = {1: 0.0214, 2: 0.0331}
    for m in joint_metrics(runs[1]):
        assert m.observer_error_rms < bounds[m.joint], (m.joint, m.observer_error_rms)


def test_same_scenario_gives_bit_identical_results(paper_scenario):
    short = paper_scenario.with_overrides(["simulation.stop_time=0.5"])
    first, second = Master(short).run(), Master(short).run()
    assert np.array_equal(first.values, second.values)


def test_jacobi_adds_one_step_of_torque_delay(paper_scenario):
    short = paper_scenario.with_overrides(["simulation.stop_time=3.0"])
    gauss_seidel = Master(short).run()
    jacobi = Master(short.with_overrides(['simulation.algorithm="jacobi"'])).run()
    # In Jacobi the plant gets the torque the controller computed one step earlier, so the plant's
    # first step runs with the controller's initial output (zero torque) ...
    assert jacobi.column("controller.tau[1]")[1] == gauss_seidel.column("controller.tau[1]")[1]
    assert jacobi.column("plant.q[1]")[1] != gauss_seidel.column("plant.q[1]")[1]
    # ... yet the loop still tracks: a 1 ms delay is small against the 2 s period of the reference,
    # so after the transient (t > 2 s) the error stays within the 1e-3 rad bound of Gauss-Seidel.
    for joint in (1, 2):
        assert np.max(np.abs(tracking_error(jacobi, joint)[jacobi.times > 2.0])) < 1e-3


def test_observer_stability_bound_of_the_sampled_afsmdo():
    # (2 / (h b1 h1))^(1/(h1 - 1)) with b1 = 80, h1 = 1.2 (Section V): the derivation is in
    # controller_fmu/observer.py; these are its values at 1, 10 and 15 ms.
    from armcosim.controller_fmu.gains import JointGains
    from armcosim.controller_fmu.observer import stable_error_bound

    gains = JointGains()
    assert stable_error_bound(gains, 1e-3) == pytest.approx((2 / 0.096) ** 5, rel=1e-12)
    assert stable_error_bound(gains, 1e-2) == pytest.approx(39.25, abs=0.01)
    assert stable_error_bound(gains, 1.5e-2) == pytest.approx(5.17, abs=0.01)


def test_long_steps_warn_then_diverge_as_the_bound_predicts(paper_scenario):
    from armcosim.master.cosimulation import CoSimulationError

    # At 10 ms the bound (39 rad/s2) is far above the paper's |d| <= ~6 rad/s2: the run completes,
    # with a warning from the controller.
    master = Master(paper_scenario.with_overrides(["simulation.step_size=0.01", "simulation.stop_time=1.0"]))
    master.run()
    warnings = [text for status, text in master.instances["controller"].messages if status == "warning"]
    assert any("long for the sampled AFSMDO" in text for text in warnings)
    # At 15 ms the bound (5.2 rad/s2) is below the initial |d| (~5.4 rad/s2): the loop diverges and
    # the master stops with a failure instead of writing a plausible-looking curve.
    with pytest.raises(CoSimulationError):
        Master(paper_scenario.with_overrides(["simulation.step_size=0.015", "simulation.stop_time=1.5"])).run()
