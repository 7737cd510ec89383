"""A sweep's worker keeps a record of the run it executes, which outlives it (sweeps.executing): real
runs of the native FMUs in a real Dask worker write it without a message per run, and it goes with
the worker."""
from __future__ import annotations

import tempfile

from pathlib import Path

from armcosim.application.scenario_files import load_scenario
from armcosim.sweeps.executing import Executing, dead_workers_record, parse, record_topic
from armcosim.sweeps.runner import FmuFiles, dask_client, run_batch
from armcosim.sweeps.spec import SweepRun

from helpers import ROOT


def test_a_workers_record_names_its_task_and_the_run_it_started_last_and_goes_with_it(native_fmu_dir):
    base = load_scenario(ROOT / "scenarios" / "paper-native.toml", fmu_dir=native_fmu_dir.parent).with_overrides(
        ["simulation.stop_time=0.2"])
    fmus = FmuFiles.of(base)
    runs = [SweepRun(index, index, {"plant.model_error": 0.1 * index}) for index in range(5)]
    with dask_client(1) as client:
        (address,) = client.scheduler_info()["workers"]
        first = client.submit(run_batch, base, fmus, runs[:2], 0.02, False, pure=False)
        assert [run[1] for run in first.result().runs] == ["", ""]           # both runs passed
        second = client.submit(run_batch, base, fmus, runs[2:], 0.02, False, pure=False)
        assert [run[0] for run in second.result().runs] == [2, 3, 4]
        events = client.get_events(record_topic(address))
        # one event for the worker process, at its first batch: none per run, none per batch after it
        assert [message for _, message in events] == [{"worker": address, "record": events[0][1]["record"]}]
        path = Path(events[0][1]["record"])
        # the last run the worker started, of the task it ran last (as a dead worker's would be read)
        assert parse(path.read_text()) == Executing(str(second.key), 4)
        assert len(path.read_bytes()) == 512
        worker = type("WorkerState", (), {"address": address, "host": "127.0.0.1", "pid": 0})()
        assert dead_workers_record(client, worker) == Executing(str(second.key), 4)
        assert not path.exists()                    # read once, removed: it was a dead worker's
        third = client.submit(run_batch, base, fmus, runs[:1], 0.02, False, pure=False)
        third.result()                              # the worker writes on into its (unlinked) file, unharmed
        events = client.get_events(record_topic(address))
        assert len(events) == 1
    unknown = type("WorkerState", (), {"address": "tcp://127.0.0.1:1", "host": "127.0.0.1", "pid": 0})()
    assert parse("") is None and parse("task\n") is None and parse("task\nnot a number\n") is None
    assert dead_workers_record(_NoEvents(), unknown) is None


def test_a_workers_record_file_is_removed_as_the_worker_closes(native_fmu_dir):
    base = load_scenario(ROOT / "scenarios" / "paper-native.toml", fmu_dir=native_fmu_dir.parent).with_overrides(
        ["simulation.stop_time=0.1"])
    with dask_client(1) as client:
        (address,) = client.scheduler_info()["workers"]
        client.submit(run_batch, base, FmuFiles.of(base), [SweepRun(0, 0, {})], 0.02, False, pure=False).result()
        path = Path(client.get_events(record_topic(address))[0][1]["record"])
        assert path.is_file()
    assert not path.exists()                        # the preload's teardown removed it


class _NoEvents:
    def get_events(self, topic):
        return []


def test_a_dead_workers_record_on_another_machine_is_read_there_by_a_live_worker_of_its_host(tmp_path):
    from armcosim.sweeps.executing import read_and_remove

    dead = type("WorkerState", (), {"address": "tcp://10.0.0.9:4000", "host": "10.0.0.9", "pid": 12})()
    there = tmp_path / "armcosim-executing-12-00ff"            # not on this machine

    class Client:
        asked = []

        def get_events(self, topic):
            assert topic == record_topic(dead.address)
            return [(0.0, {"worker": dead.address, "record": str(there)})]

        def scheduler_info(self):
            return {"workers": {"tcp://10.0.0.8:4001": {"host": "10.0.0.8"}, "tcp://10.0.0.9:4002": {"host": "10.0.0.9"}}}

        def run(self, function, path, workers):
            self.asked.append((function, path, workers))
            return {workers[0]: "run_batch-5f3a\n17\n"}

    assert dead_workers_record(Client(), dead) == Executing("run_batch-5f3a", 17)
    assert Client.asked == [(read_and_remove, str(there), ["tcp://10.0.0.9:4002"])]


def test_only_record_files_are_read_and_removed_as_a_dead_workers_record(tmp_path, monkeypatch):
    from armcosim.sweeps.executing import read_and_remove

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    elsewhere = tmp_path / "results" / "armcosim-executing-3-ef"   # a record's name outside the temporary folder
    elsewhere.parent.mkdir()
    elsewhere.write_text("task\n3\n")
    assert read_and_remove(str(elsewhere)) is None and elsewhere.is_file()
    other = tmp_path / "results.csv"                   # a path an event names that is no record: left alone
    other.write_text("task\n3\n")
    assert read_and_remove(str(other)) is None and other.read_text() == "task\n3\n"
    link = tmp_path / "armcosim-executing-1-ab"        # a record's name on a link to another file: left alone
    link.symlink_to(other)
    assert read_and_remove(str(link)) is None and link.is_symlink() and other.is_file()
    record = tmp_path / "armcosim-executing-2-cd"
    record.write_text("task\n3\n")
    assert parse(read_and_remove(str(record))) == Executing("task", 3) and not record.exists()
    assert read_and_remove(str(record)) is None        # read once
