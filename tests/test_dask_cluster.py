"""A sweep through --scheduler on a cluster started as users deploy one: `dask scheduler` and three
`dask worker` processes (Dask's own commands, on loopback), giving the runs.csv of in-process runs."""
from __future__ import annotations

import json
import logging
import subprocess
import sys
import time
from pathlib import Path

import pytest

from armcosim.cli.main import main
from armcosim.locations import resolve_scenario
from armcosim.application.scenario_files import load_scenario
from armcosim.sweeps.runner import FmuFiles, run_one, write_runs_csv
from armcosim.sweeps.spec import load_sweep

from helpers import ROOT, fmu_arguments

DASK = str(Path(sys.executable).with_name("dask"))


@pytest.mark.slow
def test_a_sweep_on_dask_scheduler_and_three_dask_workers(fmu_dir, native_fmu_dir, tmp_path, monkeypatch):
    # run_one silences the FMUs' logger as a worker does (their messages go into the outcome); this
    # process is the test session's, so the logger's state is given back afterwards.
    monkeypatch.setattr(logging.getLogger("armcosim.fmu"), "disabled", False)
    address_file = tmp_path / "scheduler.json"
    processes = [subprocess.Popen([DASK, "scheduler", "--host", "127.0.0.1", "--port", "0", "--dashboard-address",
                                   ":0", "--scheduler-file", str(address_file)],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        for _ in range(3):
            processes.append(subprocess.Popen(
                [DASK, "worker", "--scheduler-file", str(address_file), "--nthreads", "1", "--no-dashboard",
                 "--preload", "armcosim.sweeps.worker_setup"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        deadline = time.monotonic() + 60
        while not address_file.is_file() and time.monotonic() < deadline:
            time.sleep(0.2)
        address = json.loads(address_file.read_text())["address"]
        out = tmp_path / "out"
        # 4 controllers x 3 samples of 1 s on the native FMUs; --workers 3 waits until all three joined.
        assert main(["sweep", "montecarlo", "--native", "--samples", "3", "--set", "simulation.stop_time=1.0",
                     *fmu_arguments(fmu_dir), "--scheduler", address,
                     "--workers", "3", "--out", str(out)]) == 0
    finally:
        for process in processes:
            process.terminate()
        for process in processes:
            process.wait(timeout=60)
    spec = load_sweep(resolve_scenario("montecarlo", "sweep")).with_samples(3)
    base = load_scenario(ROOT / "scenarios" / "paper-native.toml", fmu_dir=fmu_dir).with_overrides(
        ["simulation.stop_time=1.0"])
    expected = [run_one(base, FmuFiles.of(base), run, spec.band, False) for run in spec.runs()]
    assert (out / "runs.csv").read_bytes() == write_runs_csv(tmp_path / "expected.csv", spec, expected).read_bytes()
