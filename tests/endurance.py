"""Instantiate, initialise, step and free one FMU many times in this process; report memory growth.

    python tests/endurance.py FMU.fmu CYCLES '{"fo_memory_length": 100000}'

Prints one JSON line: cycles, resident memory after a warm-up and at the end, and the growth per
cycle in KiB (resident memory from /proc/self/statm, Linux).
"""
from __future__ import annotations

import gc
import json
import os
import shutil
import sys

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from armcosim.application.process_exit import exit_process

WARM_UP = 5
STEPS = 10


def resident_kib() -> float:
    gc.collect()                 # count only what stays (fmpy and the host may hold cycles of their own)
    with open("/proc/self/statm") as handle:
        return int(handle.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1024


def cycles(path: str, count: int, parameters: dict) -> dict:
    description = read_model_description(path)
    variables = {v.name: v for v in description.modelVariables}
    unzip_dir = extract(path)
    start = None
    for cycle in range(count):
        if cycle == min(WARM_UP, count - 1):
            start = resident_kib()
        # a new FMU2Slave per cycle: fmpy's freeInstance also unloads the FMU's library (as a host that
        # loads an FMU per instance does), so its function pointers are not called again
        fmu = FMU2Slave(guid=description.guid, unzipDirectory=unzip_dir,
                        modelIdentifier=description.coSimulation.modelIdentifier, instanceName="endurance")
        fmu.instantiate(loggingOn=False)
        for name, value in parameters.items():
            setter = fmu.setInteger if variables[name].type == "Integer" else fmu.setReal
            setter([variables[name].valueReference], [value])
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        for k in range(STEPS):
            fmu.doStep(k * 1e-3, 1e-3)
        fmu.terminate()
        fmu.freeInstance()
    end = resident_kib()
    shutil.rmtree(unzip_dir, ignore_errors=True)
    measured = max(1, count - min(WARM_UP, count - 1))
    return {"fmu": os.path.basename(path), "cycles": count, "rss_after_warm_up_kib": round(start),
            "rss_end_kib": round(end), "growth_per_cycle_kib": round((end - start) / measured, 1)}


if __name__ == "__main__":
    print(json.dumps(cycles(sys.argv[1], int(sys.argv[2]), json.loads(sys.argv[3]) if len(sys.argv) > 3 else {})))
    exit_process(0)     # pythonfmu's library finalizers can abort a normal exit (see there)
