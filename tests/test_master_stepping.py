"""The master's stepping against a Gauss-Seidel and a Jacobi loop written here with plain FMI calls.

Master.run must give, bit for bit, what this module's loops give when they drive the same FMUs
with the same parameters through fmpy's FMU2Slave (tests/helpers.py SingleFmu):
- Gauss-Seidel: for each instance in `order`, set its inputs from the latest outputs, doStep, read
  its outputs (so the plant integrates with the torque the controller computed in the same step);
- Jacobi: set every instance's inputs from the outputs of the previous step, then doStep all, then
  read all.
The initial exchange (before the first step) propagates the same way, since the plant's ddq and d
follow its torque input at once. Both loops are short (40 steps) and exact: doubles passed through
the same FMI calls in the same order are the same doubles.
"""
from __future__ import annotations

import numpy as np
import pytest

from armcosim.master.cosimulation import Master

from helpers import SingleFmu


def _hand_loop(scenario, gauss_seidel: bool) -> tuple[list[str], np.ndarray]:
    fmus = {name: SingleFmu(spec.fmu, spec.parameters, scenario.start_time)
            for name, spec in scenario.instances.items()}
    try:
        outputs = {name: [v.name for v in fmu.description.modelVariables if v.causality == "output"]
                   for name, fmu in fmus.items()}
        inputs = {name: [(target.split(".", 1)[1], source) for target, source in scenario.connections.items()
                         if target.split(".", 1)[0] == name] for name in fmus}
        current: dict[str, float] = {}

        def read(name):
            current.update(zip((f"{name}.{o}" for o in outputs[name]), fmus[name].get(*outputs[name])))

        def write(name):
            if inputs[name]:
                fmus[name].set_values({variable: current[source] for variable, source in inputs[name]})

        for name in scenario.order:
            read(name)
        for name in scenario.order:                  # initial exchange
            write(name)
            if gauss_seidel:
                read(name)
        if not gauss_seidel:
            for name in scenario.order:
                read(name)
        names = [f"{name}.{o}" for name in scenario.order for o in outputs[name]]
        rows = [[current[n] for n in names]]
        for k in range(scenario.step_count):
            t = scenario.start_time + k * scenario.step_size
            if gauss_seidel:
                for name in scenario.order:
                    write(name)
                    fmus[name].step(t, scenario.step_size)
                    read(name)
            else:
                for name in scenario.order:
                    write(name)
                for name in scenario.order:
                    fmus[name].step(t, scenario.step_size)
                for name in scenario.order:
                    read(name)
            rows.append([current[n] for n in names])
        return names, np.array(rows)
    finally:
        for fmu in fmus.values():
            fmu.close()


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
@pytest.mark.parametrize("start", [0.0, 0.25])
def test_master_steps_as_the_hand_written_loop(paper_scenario, algorithm, start):
    scenario = paper_scenario.with_overrides([f"simulation.start_time={start}", f"simulation.stop_time={start + 0.04}",
                                              f'simulation.algorithm="{algorithm}"'])
    result = Master(scenario).run()
    names, expected = _hand_loop(scenario, algorithm == "gauss-seidel")
    assert result.complete and len(result.times) == scenario.step_count + 1 == 41
    np.testing.assert_array_equal(result.times, start + np.arange(41) * 1e-3)
    assert sorted(result.names) == sorted(names)
    got = np.column_stack([result.column(n) for n in names])
    np.testing.assert_array_equal(got, expected)


def test_gauss_seidel_and_jacobi_differ_by_the_torque_delay(paper_scenario):
    # Sanity of the comparison above: the two algorithms give different plant motions (Jacobi's plant
    # integrates each step with the torque of the step before), so a swap could not pass both.
    scenario = paper_scenario.with_overrides(["simulation.stop_time=0.01"])
    gauss_seidel = _hand_loop(scenario, True)[1]
    jacobi = _hand_loop(scenario, False)[1]
    assert not np.array_equal(gauss_seidel, jacobi)


def test_a_refused_initialisation_names_the_fmu_and_records_nothing(paper_scenario):
    from armcosim.master.cosimulation import CoSimulationError

    # p1 p2 < p3^2 is inside every declared range but no arm (the FMU refuses it at initialisation).
    scenario = paper_scenario.with_overrides(["plant.p3=2.0", "simulation.stop_time=0.01"])
    with pytest.raises(CoSimulationError) as caught:
        Master(scenario).run()
    error = caught.value
    assert (error.instance, error.time, error.stage, error.result.rows) == ("plant", 0.0, "initialisation", 0)
    assert "FMU 'plant' (TwoLinkArm.fmu) failed in initialisation at t = 0 s" in str(error)
    assert "positive definite" in str(error)


def test_a_failed_step_names_the_time_and_keeps_the_rows_before_it(paper_scenario):
    from armcosim.master.cosimulation import CoSimulationError

    # At h = 15 ms the sampled observer diverges (paper note 7): the torque blows up and the plant
    # refuses the step in which its state becomes NaN (at t = 0.21 s today).
    scenario = paper_scenario.with_overrides(["simulation.step_size=0.015", "simulation.stop_time=1.5"])
    with pytest.raises(CoSimulationError) as caught:
        Master(scenario).run()
    error = caught.value
    k = round(error.time / 0.015)
    assert error.instance == "plant" and error.stage == "doStep" and 0 < k < 100
    assert error.time == k * 0.015                 # t_k of the refused step, as the master computes it
    assert error.result.rows == k + 1              # t_0 .. t_k recorded, nothing after
    assert np.all(np.isfinite(error.result.values[: k + 1])) and np.all(np.isnan(error.result.values[k + 1:]))
    assert f"failed in doStep at t = {error.time:.9g} s" in str(error) and "diverged" in str(error)
