"""run.json: what a run was (scenario, every parameter value used, versions) and how it ended.

Written beside result.csv for every run, complete or not, so that a result file can always be traced
to the exact inputs and software that produced it. It holds no wall-clock time: the same scenario
gives the same run.json, like the same result.csv.
"""
from __future__ import annotations

import json
import os
import platform
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

from armcosim import __version__
from armcosim.master.interrupt import signal_name
from armcosim.master.result import Result, RunSummary, partial_path
from armcosim.master.scenario import Scenario

FORMAT = "armcosim run record 1"


def software_versions() -> dict[str, str]:
    """Versions of armcosim and of what it runs on."""
    found = {"armcosim": __version__}
    for package in ("fmpy", "pythonfmu", "numpy"):
        try:
            found[package] = version(package)
        except PackageNotFoundError:
            found[package] = "not installed"
    found["python"] = platform.python_version()
    return found


def run_record(scenario: Scenario, parameters_used: dict[str, dict[str, object]], result: Result | RunSummary | None,
               error: Exception | None = None, result_file: str | None = "result.csv") -> dict:
    """The record as a dict. parameters_used: per instance, every parameter as the FMU reported it
    after initialisation (defaults included); instances that never got there have none.
    status: "complete", "terminated by FMU ...", "interrupted" (SIGINT/SIGTERM; `signal` names it)
    or "partial" (a failure)."""
    rows = result.rows if result is not None else 0
    signum = getattr(error, "signal", None)
    if error is None and result is not None and result.terminated:
        status = result.ended_by            # "terminated by FMU 'x' at t = ... s": an FMU asked to stop
    elif signum is not None:
        status = "interrupted"
    else:
        status = "complete" if error is None and result is not None and result.complete else "partial"
    outcome = {
        "status": status,
        "rows": rows,
        "last_time": result.last_time if rows else None,
        "stop_time": scenario.stop_time,
        "error": str(error) if error is not None else None,
        "failed_instance": getattr(error, "instance", None),
        "failed_at": getattr(error, "time", None),
        "failed_in": getattr(error, "stage", None),
        "result_file": result_file if rows else None,
        "step_loop": getattr(result, "step_loop", None),
    }
    if signum is not None:
        outcome["signal"] = signal_name(signum)
    instances = {
        name: {"fmu": str(spec.fmu), "parameters_set": dict(spec.parameters),
               "parameters_used": parameters_used.get(name, {})}
        for name, spec in scenario.instances.items()
    }
    for name, spec in scenario.instances.items():
        if spec.step is not None:              # multi-rate: the instance's own communication step
            instances[name]["step"] = spec.step
    return {
        "format": FORMAT,
        "outcome": outcome,
        "scenario": {
            "name": scenario.name,
            "source": str(scenario.source) if scenario.source else None,
            "start_time": scenario.start_time,
            "stop_time": scenario.stop_time,
            "step_size": scenario.step_size,
            "algorithm": scenario.algorithm,
            "order": list(scenario.order),
            "record": scenario.record,
            "output_interval": scenario.output_interval,
            "instances": instances,
            "connections": dict(scenario.connections),
            **({"default_motion": scenario.default_motion} if scenario.default_motion is not None else {}),
        },
        "versions": software_versions(),
    }


def write_run_record(path: Path | str, record: dict) -> Path:
    """Write the record as indented JSON; floats keep every digit (json writes repr). Written under
    a hidden name, then renamed: a run.json is always whole."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    hidden = partial_path(path)
    try:
        hidden.write_text(json.dumps(record, indent=2) + "\n")
        os.replace(hidden, path)
    except BaseException:
        hidden.unlink(missing_ok=True)
        raise
    return path


def record_and_say(path: Path | str, record: dict) -> tuple[bool, str]:
    """Write the record: (written, the words that tell the user where it is or why there is none)."""
    try:
        return True, f"run record in {write_run_record(path, record)}"
    except OSError as error:            # a full disk, say
        return False, f"no run record: writing {path} failed: {error.strerror or error}"
