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

import ctypes
from pathlib import Path

import numpy as np
import pytest

from armcosim.master.cosimulation import CoSimulationError, Master

from helpers import SingleFmu


def _hand_loop(scenario, gauss_seidel: bool, refresh: tuple[str, ...] = ()) -> tuple[list[str], np.ndarray]:
    """refresh: instances whose inputs are set and outputs read again after the Gauss-Seidel sweep
    (an FMU with feedthrough outputs stepped before the FMU that feeds it)."""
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
                for name in refresh:
                    write(name)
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

    # At h = 15 ms the sampled observer diverges (paper note 7): within about 0.2 s either the
    # controller refuses its diverged torque or the plant its NaN state, whichever sees it first.
    scenario = paper_scenario.with_overrides(["simulation.step_size=0.015", "simulation.stop_time=1.5"])
    with pytest.raises(CoSimulationError) as caught:
        Master(scenario).run()
    error = caught.value
    k = round(error.time / 0.015)
    assert error.instance in ("controller", "plant") and error.stage == "doStep" and 0 < k < 100
    assert error.time == k * 0.015                 # t_k of the refused step, as the master computes it
    assert error.result.rows == k + 1              # t_0 .. t_k recorded, nothing after
    assert np.all(np.isfinite(error.result.values[: k + 1])) and np.all(np.isnan(error.result.values[k + 1:]))
    assert f"failed in doStep at t = {error.time:.9g} s" in str(error) and "diverged" in str(error)


def test_a_recorded_subset_is_those_columns_of_the_full_loop(paper_scenario):
    from dataclasses import replace

    record = ["plant.q[2]", "controller.tau[1]", "trajectory.q_ref[1]"]
    scenario = replace(paper_scenario.with_overrides(["simulation.stop_time=0.02"]), record=record)
    result = Master(scenario).run()
    names, expected = _hand_loop(scenario, True)
    assert result.names == record
    np.testing.assert_array_equal(result.values[: result.rows], expected[:, [names.index(n) for n in record]])


@pytest.mark.parametrize("steps", [150, 302])
def test_progress_reports_every_chunk_of_about_a_hundredth_of_the_steps(paper_scenario, steps):
    # progress(n) is called after every `chunk` = max(1, steps // 100) steps with n = chunk:
    # 150 steps give 150 calls of 1, 302 steps 100 calls of 3 (the last 2 steps are not reported).
    calls = []
    Master(paper_scenario.with_overrides([f"simulation.stop_time={steps * 1e-3}"])).run(calls.append)
    chunk = max(1, steps // 100)
    assert calls == [chunk] * (steps // chunk)


def test_a_failure_in_the_first_step_keeps_only_the_initial_row(paper_scenario):
    from armcosim.master.cosimulation import CoSimulationError

    # A start velocity of 1e200 rad/s makes the controller's first torque diverge: it refuses t = 0.
    with pytest.raises(CoSimulationError) as caught:
        Master(paper_scenario.with_overrides(["plant.dq0[1]=1e200", "simulation.stop_time=0.01"])).run()
    assert (caught.value.instance, caught.value.time, caught.value.result.rows) == ("controller", 0.0, 1)


def test_a_failure_before_any_fmu_runs_names_the_first_instance_and_its_cause(paper_scenario, tmp_path):
    import shutil
    from dataclasses import replace

    from armcosim.master.cosimulation import CoSimulationError

    # The controller's FMU is replaced by garbage after the master read its model description:
    # unpacking fails in set-up, with no message from any FMU, so the cause is the exception's.
    broken = tmp_path / "FoNftsmController.fmu"
    shutil.copy(paper_scenario.instances["controller"].fmu, broken)
    instances = dict(paper_scenario.instances)
    instances["controller"] = replace(instances["controller"], fmu=broken)
    master = Master(replace(paper_scenario, instances=instances, stop_time=0.01))
    broken.write_bytes(b"not a zip file")
    with pytest.raises(CoSimulationError) as caught:
        master.run()
    assert (caught.value.instance, caught.value.stage, caught.value.result.rows) == ("controller", "set-up", 0)
    assert "FMU 'controller' (FoNftsmController.fmu) failed in set-up at t = 0 s: File is not a zip file" \
        in str(caught.value)


class _Stub:
    """Stands for an instance or channel: an FMI function that returns a chosen status."""

    def __init__(self, status: int) -> None:
        self.status, self.arguments_seen = status, None

    def __call__(self, *arguments):
        self.arguments_seen = arguments
        return self.status


@pytest.mark.parametrize("status, fails", [(0, False), (1, False), (3, True), (4, True)])
def test_fmi_calls_fail_above_warning_naming_function_and_status(status, fails):
    # FMI 2.0: fmi2OK = 0 and fmi2Warning = 1 go on; fmi2Error = 3 and fmi2Fatal = 4 stop the run.
    from types import SimpleNamespace

    from fmpy.fmi1 import FMICallException

    from armcosim.master.cosimulation import _get, _Instance, _set
    from armcosim.master.fmi2_adapter import Fmi2Adapter

    current = np.array([1.0, 2.0, 3.0])
    channel = SimpleNamespace(call=_Stub(status), arguments=("component", "vrs", 2, "values"), function="fmi2GetReal",
                              positions=np.array([2, 0]), view=np.array([7.0, 8.0]), codec=None, values=None,
                              in_place=False)
    step = _Stub(status)
    instance = _Instance("stub", Path("stub.fmu"), None, outputs=[channel], inputs=[channel])   # its InstanceReport
    adapter = Fmi2Adapter.__new__(Fmi2Adapter)      # the adapter's doStep around a stub function
    adapter.owner, adapter.component, adapter._do_step = instance, "component", step
    for call, name in ((lambda: _get(instance, [channel], current), "fmi2GetReal"),
                       (lambda: _set(instance, [channel], current), "fmi2GetReal"),
                       (lambda: adapter.do_step(0.5, ctypes.c_double(1e-3)), "fmi2DoStep")):
        if fails:
            with pytest.raises(FMICallException) as caught:
                call()
            assert (caught.value.function, caught.value.status) == (name, status)
        else:
            call()
    assert channel.call.arguments_seen == ("component", "vrs", 2, "values")
    assert step.arguments_seen[0] == "component" and step.arguments_seen[1].value == 0.5
    assert step.arguments_seen[2].value == 1e-3
    assert step.arguments_seen[3].value == 1          # noSetFMUStatePriorToCurrentPoint = fmi2True
    assert instance.warnings == (3 if status == 1 else 0)     # each warning counted


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_the_initial_exchange_reaches_feedthrough_outputs(paper_scenario, algorithm):
    # The plant's ddq and d follow its torque input at once. With the paper's wiring the torque
    # before the first step is 0 either way, so here plant.tau[2] is wired to the controller's
    # k1_hat[1] (8 before any sample): row 0 must hold the plant's ddq for that torque, in both
    # algorithms, exactly as the hand-written exchange gives it.
    connections = {**paper_scenario.connections, "plant.tau[2]": "controller.k1_hat[1]"}
    from dataclasses import replace

    scenario = replace(paper_scenario.with_overrides(["simulation.stop_time=0.005", f'simulation.algorithm="{algorithm}"']),
                       connections=connections)
    result = Master(scenario).run()
    names, expected = _hand_loop(scenario, algorithm == "gauss-seidel")
    np.testing.assert_array_equal(np.column_stack([result.column(n) for n in names]), expected)
    with SingleFmu(scenario.instances["plant"].fmu) as plant:            # ddq at tau = 0, for contrast
        assert result.column("plant.ddq[2]")[0] != plant.get("ddq[2]")[0]


def test_a_failure_in_the_initial_exchange_is_reported_as_such(paper_scenario, monkeypatch):
    from fmpy.fmi1 import FMICallException

    from armcosim.master import cosimulation

    def failing_get(instance, current):
        raise FMICallException(function="fmi2GetReal", status=3)

    monkeypatch.setattr(cosimulation, "_get", failing_get)
    with pytest.raises(cosimulation.CoSimulationError) as caught:
        Master(paper_scenario.with_overrides(["simulation.stop_time=0.01"])).run()
    assert (caught.value.instance, caught.value.stage, caught.value.result.rows) == ("controller", "initial exchange", 0)
    assert "FMU 'controller' (FoNftsmController.fmu) failed in initial exchange at t = 0 s" in str(caught.value)


class _Blocks:
    """A sink that keeps a copy of every block of rows it is handed (the master hands views)."""

    def __init__(self) -> None:
        self.times, self.values = [], []

    def write(self, time, values) -> None:
        self.times.append(np.array(time))
        self.values.append(np.array(values))

    def rows(self) -> tuple[np.ndarray, np.ndarray]:
        return np.concatenate(self.times), np.concatenate(self.values)


@pytest.mark.parametrize("every", [1, 2, 4])
def test_sinks_get_every_nth_row_of_the_loop_in_blocks(paper_scenario, every, monkeypatch):
    # 40 steps in blocks of 16 rows: the sinks get rows 0, n, 2n, ... of the hand-written loop at
    # t_k = k h, in blocks of at most 16 rows (memory stays bounded); the summary counts them.
    from dataclasses import replace

    from armcosim.master import cosimulation

    monkeypatch.setattr(cosimulation, "BLOCK_ROWS", 16)
    scenario = paper_scenario.with_overrides(["simulation.stop_time=0.04"])
    if every > 1:
        scenario = replace(scenario, output_interval=every * 1e-3)
    names, expected = _hand_loop(scenario, True)
    sink, calls = _Blocks(), []
    summary = Master(scenario).run(calls.append, sinks=[sink])
    kept = np.arange(0, 41, every)
    times, values = sink.rows()
    np.testing.assert_array_equal(times, kept * 1e-3)
    master_names = Master(scenario).record_names
    np.testing.assert_array_equal(values, expected[kept][:, [names.index(n) for n in master_names]])
    if every == 1:
        assert [len(t) for t in sink.times] == [16, 16, 9]
    assert all(len(t) <= 16 for t in sink.times)
    assert (summary.names, summary.rows, summary.expected_rows) == (master_names, len(kept), len(kept))
    assert summary.complete and summary.last_time == kept[-1] * 1e-3 and summary.ended_by is None
    assert calls == [1] * 40                      # progress as in a run into memory (chunk = 1 for 40 steps)


def test_a_one_step_run_records_its_two_rows(paper_scenario):
    scenario = paper_scenario.with_overrides(["simulation.stop_time=0.001"])
    names, expected = _hand_loop(scenario, True)
    result = Master(scenario).run()
    assert result.complete and result.rows == 2 and list(result.times) == [0.0, 0.001]
    np.testing.assert_array_equal(np.column_stack([result.column(n) for n in names]), expected)


@pytest.mark.parametrize("every", [1, 4])
def test_a_failed_streamed_run_keeps_its_rows_in_the_sinks(paper_scenario, every, monkeypatch):
    # As test_a_failed_step_... with sinks, in blocks of 16: the sinks hold rows t_0 .. t_k (every
    # n-th of them and the last one, t_k, so a partial file ends at its last good point), and the
    # error's summary counts them.
    from dataclasses import replace

    from armcosim.master import cosimulation

    monkeypatch.setattr(cosimulation, "BLOCK_ROWS", 16)
    scenario = paper_scenario.with_overrides(["simulation.step_size=0.015", "simulation.stop_time=1.5"])
    if every > 1:
        scenario = replace(scenario, output_interval=every * 0.015)
    sink = _Blocks()
    with pytest.raises(cosimulation.CoSimulationError) as caught:
        Master(scenario).run(sinks=[sink])
    k = round(caught.value.time / 0.015)
    kept = sorted(set(range(0, k + 1, every)) | {k})
    times, values = sink.rows()
    np.testing.assert_array_equal(times, np.array(kept) * 0.015)
    assert np.all(np.isfinite(values))
    summary = caught.value.result
    assert (summary.rows, summary.last_time, summary.complete) == (len(kept), kept[-1] * 0.015, False)
    assert summary.expected_rows == len(range(0, 101, every))


def test_keep_loaded_keeps_the_instances_after_a_good_run_and_frees_them_after_a_failure(paper_scenario):
    master = Master(paper_scenario.with_overrides(["simulation.stop_time=0.002"]), keep_loaded=True)
    try:
        master.run()
        assert all(instance.instantiated for instance in master.instances.values())
        master.reuse_for(paper_scenario.with_overrides(["plant.dq0[1]=1e200", "simulation.stop_time=0.002"]))
        with pytest.raises(CoSimulationError):
            master.run()
        assert not any(instance.instantiated for instance in master.instances.values())
    finally:
        master.close()


def test_fmi_warnings_of_getters_and_setters_are_logged_per_instance_and_the_run_goes_on(paper_scenario, monkeypatch,
                                                                                          caplog):
    # FMI 2.0: fmi2Warning means the call succeeded. Every get, set and doStep answers it here (the
    # real call runs first): the rows are those of a run without warnings, and each instance logs
    # its first 5 warnings, the initial exchange's included, naming itself.
    import logging

    from armcosim.master import adapter

    scenario = paper_scenario.with_overrides(["simulation.stop_time=0.01"])
    clean = Master(scenario).run()
    real = adapter.raw_function

    def warning_after(fmu, name):
        function = real(fmu, name)

        def call(*arguments):
            status = function(*arguments)
            return status or 1                      # fmi2Warning
        return call

    monkeypatch.setattr(adapter, "raw_function", warning_after)
    with caplog.at_level(logging.WARNING, logger="armcosim"):
        result = Master(scenario).run()
    np.testing.assert_array_equal(result.values, clean.values)
    # Calls per instance: the trajectory gets its outputs once before the first step, then steps and
    # gets (1 + 2 x 10); the controller sets and gets once, then sets, steps, gets (2 + 3 x 10); the
    # plant gets, sets and gets its feedthrough outputs ddq and d once, then as the controller (3 + 30).
    for name, calls in {"trajectory": 21, "controller": 32, "plant": 33}.items():
        lines = [r.getMessage() for r in caplog.records if r.getMessage().startswith(f"[{name}] ")]
        assert len(lines) == 6 and all(" returned fmi2Warning" in line for line in lines[:5]), lines
        assert lines[4].endswith("(further warnings are counted, not shown)")
        assert lines[5] == f"[{name}] {calls} calls returned fmi2Warning in all (the first 5 are shown above)"


def test_an_empty_record_keeps_only_the_time_axis(paper_scenario):
    # record = [] is a valid scenario (a run for its outcome only): every row, no column.
    from dataclasses import replace

    result = Master(replace(paper_scenario.with_overrides(["simulation.stop_time=0.003"]), record=[])).run()
    assert result.names == [] and result.values.shape == (4, 0) and result.complete
    np.testing.assert_array_equal(result.times, np.arange(4) * 1e-3)


def test_gauss_seidel_with_the_plant_first_rereads_its_feedthrough_outputs(paper_scenario):
    # Stepped before the controller, the plant's ddq and d (which follow its torque at once) are
    # stale once the controller has its new torque: the master sets the torque again and reads them
    # again, a read of part of the plant's outputs in the step plan (straight into the exchange vector).
    scenario = paper_scenario.with_overrides(['simulation.order=["plant", "trajectory", "controller"]',
                                              "simulation.stop_time=0.04"])
    result = Master(scenario).run()
    names, expected = _hand_loop(scenario, True, refresh=("plant",))
    got = np.column_stack([result.column(n) for n in names])
    np.testing.assert_array_equal(got, expected)
    _, stale = _hand_loop(scenario, True)
    ddq = names.index("plant.ddq[1]")
    assert not np.array_equal(stale[1:, ddq], expected[1:, ddq])      # the second read is what the row holds
