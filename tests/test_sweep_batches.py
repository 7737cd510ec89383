"""A sweep's runs go to the workers in batches (sweeps.batches), each checked run of the base scenario
is the whole way's bit for bit (application.prepared_base), and a dead worker's batch blames only the run it
was executing (sweeps.worker_loss)."""
from __future__ import annotations

import copy
import os
import tempfile

import pytest

from armcosim.master.cosimulation import Master
from armcosim.master.scenario import ScenarioError
from armcosim.sweeps.batches import IN_FLIGHT_PER_WORKER, MAX_BATCH, BatchQueue
from armcosim.application.prepared_base import prepared_base
from armcosim.sweeps.runner import FmuFiles
from armcosim.sweeps.spec import SweepRun
from armcosim.sweeps.executing import ExecutingRecord
from armcosim.sweeps.worker_loss import WorkerLoss


def _runs(count: int) -> list[SweepRun]:
    return [SweepRun(index, index, {}) for index in range(count)]


def test_batches_start_at_one_run_per_worker_grow_and_shrink_to_end_together():
    queue = BatchQueue(_runs(10_000))
    first = [len(queue.take(2)) for _ in range(6)]
    assert first == [1, 1, 2, 2, 4, 4]                # the first rows come after one run per worker
    queue.measured(100, 100 * 0.016)                  # native 10 s runs: 16 ms each
    assert queue.size(2) == 8                         # still doubling per round of batches
    for _ in range(20):
        queue.take(2)
    assert queue.size(2) == 125                       # about BATCH_SECONDS = 2 s of CPU: 125 runs of 16 ms
    fast = BatchQueue(_runs(10_000))
    fast._taken = 100
    fast.measured(100, 100 * 0.001)
    assert fast.size(2) == MAX_BATCH                  # never more than MAX_BATCH
    queue.measured(100, 100 * 3.0)                    # slow runs (1.5 s each on average now): one per batch
    assert queue.size(2) == 1
    tail = BatchQueue(_runs(6))
    tail._taken = 100
    assert tail.size(2) == -(-6 // (IN_FLIGHT_PER_WORKER * 2))   # the last ones: a share of what is left


class _Worker:
    """A Dask worker as ExecutingRecord sees it: its address and the events it logs."""

    def __init__(self, address: str, events: dict) -> None:
        self.address, self.events = address, events

    def log_event(self, topic, message) -> None:
        self.events.setdefault(topic, []).append((0.0, message))


class _Client:
    def __init__(self, events: dict) -> None:
        self.events = events

    def get_events(self, topic):
        return self.events.get(topic, [])

    def scheduler_info(self):
        return {"workers": {}}


class _Died:
    def __init__(self, address: str) -> None:
        self.last_worker = type("W", (), {"address": address, "pid": 1, "host": "127.0.0.1"})()


def _executed(address: str, task: str, run: int, events: dict) -> None:
    """The worker at `address` made its record and started run `run` of task `task` (then died)."""
    record = ExecutingRecord(_Worker(address, events))
    record.started("an earlier task", 7)
    record.started(task, run)
    os.close(record._fd)                              # as the process's death closes it; the file stays


def test_a_dead_workers_batch_blames_the_run_it_was_executing_and_sends_the_others_again(tmp_path, monkeypatch):
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    runs, events = _runs(4), {}
    _executed("tcp://a", "batch-1", 2, events)
    _executed("tcp://b", "batch-1", 2, events)
    _executed("tcp://c", "batch-9", 9, events)
    loss = WorkerLoss()
    failed = loss.batch_died(_Client(events), _Died("tcp://a"), "batch-1", runs, 1, {"tcp://a"},
                             say=lambda *a, **k: None)
    assert failed == [] and loss.retried == [2]
    assert sorted((w.run.index, w.attempt, w.fresh) for w in loss.waiting) == [
        (0, 1, False), (1, 1, False), (2, 2, True), (3, 1, False)]
    # the dead worker's other batch, only waiting there: its record (read once, then removed) names the task
    # executing, not this one
    loss.batch_died(_Client(events), _Died("tcp://a"), "batch-2", _runs(6)[4:], 1, set(), say=lambda *a, **k: None)
    assert loss.retried == [2] and loss.resubmitted == 5
    only_waiting = WorkerLoss()                       # the worker was executing a run of another batch
    only_waiting.batch_died(_Client(events), _Died("tcp://c"), "batch-1", runs, 1, set(), say=lambda *a, **k: None)
    assert only_waiting.retried == [] and only_waiting.resubmitted == 4
    again = WorkerLoss()                              # the retry of a run that kills every worker
    failed = again.batch_died(_Client(events), _Died("tcp://b"), "batch-1", [runs[2]], 2, set(),
                              say=lambda *a, **k: None)
    assert [outcome.run.index for outcome in failed] == [2] and failed[0].attempts == 2
    unknown = WorkerLoss()                            # no record: every run of the batch retried alone
    unknown.batch_died(_Client(events), _Died("tcp://d"), "batch-1", runs, 1, set(), say=lambda *a, **k: None)
    assert unknown.retried == [0, 1, 2, 3] and unknown.resubmitted == 0
    assert list(tmp_path.iterdir()) == []             # the dead workers' records, read, are gone


def test_a_prepared_base_runs_each_value_set_as_the_whole_way_does(paper_scenario):
    base = paper_scenario.with_overrides(["simulation.stop_time=0.5"])
    fmus = FmuFiles.of(base)
    values = [{"plant.model_error": 0.1 * i, "plant.q0[2]": 0.1 - 0.07 * i, "controller.variant": 1 + i % 4}
              for i in range(4)]
    prepared = prepared_base(base, fmus.localise)
    assert prepared_base(base, fmus.localise) is prepared          # once per process for the same scattered inputs
    ours = [prepared.master_for(v).run().values.copy() for v in values]
    for value, result in zip(values, ours):
        whole = Master(base.with_overrides([f"{key}={value!r}" for key, value in value.items()])).run()
        assert (whole.values == result).all()
    with pytest.raises(ScenarioError, match="model_error"):      # a refused value is refused as before
        prepared.master_for({"plant.model_error": float("nan"), "plant.q0[2]": 0.0, "controller.variant": 1})
    timed = prepared.master_for({"simulation.stop_time": 0.2})   # a simulation key: the whole way
    assert timed.scenario.stop_time == 0.2 and len(timed.run().time) == 201
    untouched = copy.deepcopy(base)
    assert base.instances["plant"].parameters == untouched.instances["plant"].parameters


@pytest.mark.parametrize("implementation", ["python", "native"])
def test_runs_recording_only_their_metrics_signals_give_the_same_metrics(implementation, request):
    """A sweep that keeps no results records only what its metrics read (sweeps.joints): the FMUs'
    other outputs are not read, and every metric is the full recording's to the bit."""
    import logging

    from armcosim.application.scenario_files import load_scenario
    from armcosim.sweeps.joints import recording_metric_signals
    from armcosim.sweeps.runner import run_one

    from helpers import PAPER

    fmu_dir = request.getfixturevalue("fmu_dir" if implementation == "python" else "native_fmu_dir")
    full = load_scenario(PAPER, fmu_dir=fmu_dir).with_overrides(["simulation.stop_time=2.5"])
    master = Master(full)
    lean = recording_metric_signals(full, master.record_names)
    assert len(lean.record) == 14 < len(master.record_names) == 30   # 7 signals per joint of 30 outputs
    assert full.record is None                                      # the base scenario is left as it was
    runs = [SweepRun(index, index, {"plant.model_error": 0.05 * index, "controller.variant": 1 + index})
            for index in range(4)]
    outcomes = {name: [run_one(base, FmuFiles.of(base), run, 0.02, keep_result=True) for run in runs]
                for name, base in (("full", full), ("lean", lean))}
    # run_one silences the FMUs' log for its run only: a run in this process leaves it as it was
    assert not logging.getLogger("armcosim.fmu").disabled
    for whole, lean_run in zip(outcomes["full"], outcomes["lean"]):
        assert whole.ok and lean_run.ok, (whole.error, lean_run.error)
        assert dict(lean_run.metrics) == dict(whole.metrics)        # == on floats: bit for bit (no NaN here)
        assert lean_run.result.names == lean.record
        for name in lean.record:                                    # and the recorded signals themselves
            assert (lean_run.result.column(name) == whole.result.column(name)).all()


def test_the_metrics_table_reads_back_every_runs_floats_and_keeps_other_names_as_they_are():
    import pickle

    from armcosim.sweeps.outcome import CompactMetrics, MetricsTable

    table = MetricsTable()
    names = ("rmse[1]", "settling_time[1]")
    given = [(0.1 * i + 1e-17, float("inf") if i == 2 else 2.0 ** -i) for i in range(5)]
    rows = [table.add(names, values) for values in given]
    assert all(isinstance(row, CompactMetrics) for row in rows)
    assert [tuple(row.values()) for row in rows] == given        # == on floats: the same doubles
    assert len(table.values) == 10 and list(rows[3]) == list(names)
    assert pickle.loads(pickle.dumps(rows[4])) == dict(zip(names, given[4]))   # sent on as a plain dict
    other = table.add(names[::-1], (1.0, 0.5))                   # another order: a dict, not misread
    assert other == {"settling_time[1]": 1.0, "rmse[1]": 0.5} and len(table.values) == 10
    assert table.add((), ()) == {}                               # a failed run's empty metrics
    with pytest.raises(KeyError):
        rows[0]["rmse[2]"]


def test_a_batch_comes_back_as_its_values_and_reads_as_the_outcomes_of_the_runs_sent():
    """A worker sends back the metrics' values without the runs (sweeps.outcome.BatchReturn): the
    submitting process reads the same outcomes, of the very runs it sent."""
    import pickle

    from armcosim.sweeps.outcome import BatchReturn, MetricsTable, RunOutcome

    runs = [SweepRun(index, index, {"plant.q0[2]": 0.01 * index, "plant.model_error": 0.3}) for index in range(6)]
    metrics = [{"rmse[1]": 0.5 + index / 3, "rmse[2]": float("nan") if index == 4 else index * 1e-9} for index in range(6)]
    outcomes = [RunOutcome(pickle.loads(pickle.dumps(run)), metrics=m) for run, m in zip(runs, metrics)]
    outcomes[2] = RunOutcome(outcomes[2].run, error="plant diverged at t = 1.2 s")
    outcomes[5] = RunOutcome(outcomes[5].run, metrics={"rmse[2]": 1.0, "rmse[1]": 2.0})   # names of its own
    sent_back = pickle.loads(pickle.dumps(BatchReturn.of(outcomes, 0.25)))
    assert sent_back.seconds == 0.25
    assert len(pickle.dumps(sent_back)) < len(pickle.dumps(outcomes)) / 2      # no runs, the names once
    read = sent_back.outcomes({run.index: run for run in runs}, MetricsTable())
    assert [outcome.run for outcome in read] == runs and all(a is b for a, b in zip((o.run for o in read), runs))
    assert [outcome.error for outcome in read] == [outcome.error for outcome in outcomes]
    for mine, theirs in zip(read, outcomes):                    # the same doubles, NaN included
        assert list(mine.metrics) == list(theirs.metrics)
        assert [repr(value) for value in mine.metrics.values()] == [repr(value) for value in theirs.metrics.values()]


def test_the_sweeps_dask_keeps_a_bounded_record_of_the_batches_it_sent():
    """Dask keeps the last messages of every stream for its developers (1,000 by default: every batch
    of a sweep with its runs' values); the sweep's cluster keeps RECORDS of them, so what the
    submitting process holds of the batches stops growing after a few (runner.RECORDS)."""
    import gc

    from armcosim.sweeps.runner import RECORDS, dask_client

    kept = RECORDS["distributed.admin.low-level-log-length"]
    first = 7_000_000       # indices no other test uses: a run left alive by another test is not a copy of ours
    with dask_client(1) as client:
        sent = []
        for batch in range(3 * kept):
            runs = [SweepRun(first + batch * 10 + i, i, {"plant.q0[2]": 0.01 * i}) for i in range(10)]
            sent.extend(runs)
            assert client.submit(len, runs, pure=False).result() == 10
        gc.collect()
        ours = {id(run) for run in sent}
        copies = sum(isinstance(o, SweepRun) and o.index >= first and id(o) not in ours for o in gc.get_objects())
    # the scheduler's stream to the worker keeps its last `kept` messages, a batch in at most each of them
    # (Dask's default, 1,000 messages, kept all 3 * kept batches: 480 copies)
    assert copies <= 10 * kept
