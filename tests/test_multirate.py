"""Multi-rate runs (docs/master.md): an instance with `step = m h` acts at every m-th base step with
doStep(t_k, m h), its outputs held in between; refused unless m is whole and divides the run."""
from __future__ import annotations

import copy

import numpy as np
import pytest

from armcosim.cli.main import main
from armcosim.master.cosimulation import Master
from armcosim.master.scenario import ScenarioError

#: A binary base step: k h and (k / m) (m h) are then the same double, so runs on different grids
#: can be compared bit for bit.
H = 2.0 ** -10


def paper(paper_scenario, stop: float = 0.25, algorithm: str = "gauss-seidel", **steps):
    scenario = copy.deepcopy(paper_scenario)
    scenario.stop_time, scenario.step_size, scenario.algorithm = stop, H, algorithm
    for name, step in steps.items():
        scenario.instances[name].step = step
    return scenario


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_every_instance_at_m_steps_is_the_single_rate_run_at_m_h(paper_scenario, algorithm):
    m = 4
    multi = Master(paper(paper_scenario, algorithm=algorithm, plant=m * H, controller=m * H, trajectory=m * H)).run()
    single = paper(paper_scenario, algorithm=algorithm)
    single.step_size = m * H
    single = Master(single).run()
    assert np.array_equal(multi.time[::m], single.time)
    assert np.array_equal(multi.values[::m], single.values)          # the same calls, the same bits
    for offset in range(1, m):       # in between: the outputs of the step made at k (row k + 1) held
        assert np.array_equal(multi.values[offset::m], single.values[1:])


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_a_slow_controller_samples_the_fast_plant_and_holds_its_torque(paper_scenario, algorithm):
    m = 8
    result = Master(paper(paper_scenario, algorithm=algorithm, controller=m * H)).run()
    tau, e = result.column("controller.tau[1]"), result.column("controller.e[1]")
    error = result.column("trajectory.q_ref[1]") - result.column("plant.q[1]")
    steps = len(result.time) - 1
    # The controller (first in the order) steps at k = 0, m, 2m, ...: row k + 1 holds the sample of
    # t_k, to the bit, under both algorithms (its inputs are the outputs of t_k), until row k + m.
    for k in range(0, steps, m):
        assert e[k + 1] == error[k]
        assert np.all(tau[k + 1:k + m + 1] == tau[k + 1])
    assert len(set(tau[1:])) == steps // m                            # a new torque at each sample only
    # The plant steps every base step: q changes at every row.
    q = result.column("plant.q[1]")
    assert np.all(np.diff(q[1:]) != 0)


def test_a_step_that_is_no_multiple_or_does_not_divide_the_run_is_refused(paper_scenario, tmp_path, capsys):
    with pytest.raises(ScenarioError, match=r"instances\.controller\.step = 0\.0015 must be a whole multiple of "
                                            r"simulation\.step_size = 0\.001 s \(it is 1\.5 steps\)"):
        scenario = copy.deepcopy(paper_scenario)
        scenario.instances["controller"].step = 0.0015
        scenario.check()
    with pytest.raises(ScenarioError, match=r"instances\.plant\.step = 0\.003 must divide the run"):
        scenario = copy.deepcopy(paper_scenario)
        scenario.instances["plant"].step = 0.003
        scenario.check()
    file = tmp_path / "slow.toml"
    file.write_text('base = "paper"\n[instances.controller]\nstep = -0.01\n')
    assert main(["run", str(file), "--fmu-dir", str(tmp_path / "fmus"), "--figures", "none",
                 "--out", str(tmp_path / "out")]) == 2
    assert "instances.controller.step = -0.01 must be a finite number > 0 s" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_a_multi_rate_scenario_is_not_exported_as_a_single_rate_ssp(paper_scenario, tmp_path):
    from armcosim.interop.ssp import export_ssp

    scenario = paper(paper_scenario, controller=4 * H)
    with pytest.raises(ScenarioError, match=r"instance\(s\) controller have a step of their own"):
        export_ssp(scenario, {}, tmp_path / "x.ssp")
    assert not (tmp_path / "x.ssp").exists()
