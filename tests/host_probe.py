"""Drive one FMU as other FMI 2.0 hosts do, in a fresh process; print one JSON line of what happened.

    python tests/host_probe.py FMU.fmu

Cases (tests/test_hosts.py judges them): fmpy's simulate_fmu into a refusal at initialisation
(a Real parameter set to NaN), into a non-finite input and into divergence (inputs of 1e300); a day and a hundred days of simulated
time with the step arithmetic of fmpy (t_k = t_0 + k h, h_k = t_(k+1) - t_k), libcosim (integer
nanoseconds, t = ns / 1e9), Ecos (t += h) and armcosim's master (t_k = t_0 + k h, h fixed); a time
jump, a repeated point, a step after an earlier refusal and a doubled step, at t = 0 and after a day.
A pythonfmu FMU's refusal can leave its heap damaged (docs/fmi-notes.md), hence the fresh process.
"""
from __future__ import annotations

import json
import math
import shutil
import sys
import time as clock

import numpy as np
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi2 import fmi2Terminated

from armcosim.application.process_exit import exit_process
from helpers import recording_callbacks

H = 1e-3
DAY = 86400.0
LONG_STEPS = 1000
RETRY_TIMEOUT = 10.0        # s


def _simulate(path: str, **options) -> dict:
    messages: list = []

    def logger(component, instance, status, category, message) -> None:
        messages.append([status, category.decode(), message.decode("utf-8", "replace")])

    started = clock.perf_counter()
    try:
        # fmpy's own timeout ends a host loop that retries a refused step (it would never end).
        result = simulate_fmu(path, logger=logger, debug_logging=True, timeout=RETRY_TIMEOUT, **options)
        outcome = {"rows": len(result), "last_time": float(result["time"][-1])}
    except FMICallException as error:
        outcome = {"raised": str(error)}
    return outcome | {"seconds": clock.perf_counter() - started, "messages": messages}


class _Host:
    """One instance, initialised at `start`, stepped by hand; records statuses and messages."""

    def __init__(self, path: str, start: float) -> None:
        self.description = read_model_description(path)
        self.unzipped = extract(path)
        self.messages: list = []
        self.statuses: list = []
        self.fmu = FMU2Slave(guid=self.description.guid, unzipDirectory=self.unzipped,
                             modelIdentifier=self.description.coSimulation.modelIdentifier, instanceName="probe")
        self.callbacks = recording_callbacks(                # kept alive as long as the instance
            lambda status, category, text: self.messages.append([status, category, text]))
        self.fmu.instantiate(loggingOn=True, callbacks=self.callbacks)
        self.fmu.setupExperiment(startTime=start)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def step(self, t: float, h: float) -> int:
        try:
            self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            status = 0
        except FMICallException as error:
            status = error.status
        self.statuses.append(status)
        return status

    def report(self) -> dict:
        report = {"statuses": self.statuses, "messages": self.messages}
        if self.statuses and self.statuses[-1] == 2:
            report["terminated"] = bool(self.fmu.getBooleanStatus(fmi2Terminated))
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.unzipped, ignore_errors=True)
        return report


def _run(path: str, start: float, points, past_refusals: bool = False) -> dict:
    """Step through (t, h) pairs (until one is refused, unless past_refusals); that instance's report."""
    host = _Host(path, start)
    for t, h in points:
        if host.step(t, h) != 0 and not past_refusals:
            break
    return host.report()


def _long_runs(path: str) -> dict:
    found = {}
    for label, start in (("a day", DAY), ("a hundred days", 100 * DAY)):
        fmpy_times = [start + k * H for k in range(LONG_STEPS + 1)]
        nanoseconds = [round(start * 1e9) + k * 1_000_000 for k in range(LONG_STEPS + 1)]
        libcosim_times = [ns / 1e9 for ns in nanoseconds]
        ecos_times = [start]
        for _ in range(LONG_STEPS):
            ecos_times.append(ecos_times[-1] + H)
        found[f"fmpy, {label}"] = _run(path, start, [(a, b - a) for a, b in zip(fmpy_times, fmpy_times[1:])])
        found[f"libcosim, {label}"] = _run(path, start, [(a, b - a) for a, b in zip(libcosim_times, libcosim_times[1:])])
        found[f"Ecos, {label}"] = _run(path, start, [(t, H) for t in ecos_times[:-1]])
        found[f"armcosim, {label}"] = _run(path, start, [(t, H) for t in fmpy_times[:-1]])
    found["simulate_fmu, a day"] = _simulate(path, start_time=DAY, stop_time=DAY + 1.0, output_interval=H)
    return found


def _refusals(path: str) -> dict:
    description = read_model_description(path)
    variables = description.modelVariables
    real_parameter = next(v.name for v in variables if v.causality == "parameter" and v.type == "Real")
    inputs = [v.name for v in variables if v.causality == "input"]
    found = {"bad parameter": _simulate(path, stop_time=1.0, output_interval=H,
                                        start_values={real_parameter: math.nan})}
    for label, value in (("non-finite input", math.nan), ("huge input", 1e300)):    # the second: divergence
        if inputs:
            signals = np.array([(0.0, *[value] * len(inputs)), (1.0, *[value] * len(inputs))],
                               dtype=[("time", float)] + [(name, float) for name in inputs])
            found[label] = _simulate(path, stop_time=1.0, output_interval=H, input=signals)
    for label, start in (("", 0.0), (" after a day", DAY)):
        after = start + H
        found["time jump" + label] = _run(path, start, [(start, H), (start + 5.0, H)])
        found["small time jump" + label] = _run(path, start, [(start, H), (after + 1e-6, H)])
        found["repeated point" + label] = _run(path, start, [(start, H), (start, H)])
        found["after a refusal" + label] = _run(path, start, [(start, H), (start + 5.0, H), (after, H)], past_refusals=True)
        found["doubled step" + label] = _run(path, start, [(start, H), (after, 2 * H)])
        found["step changed by 1e-6" + label] = _run(path, start, [(start, H), (after, H * (1 + 1e-6))])
    return found


def main(path: str) -> dict:
    return {"refusals": _refusals(path), "long runs": _long_runs(path)}


if __name__ == "__main__":
    sys.stdout.write(json.dumps(main(sys.argv[1])) + "\n")
    exit_process(0)
