"""Drive one FMU through fmpy the way another FMI tool might, in a fresh process; print what happened.

    python tests/fmu_probe.py FMU.fmu '{"parameters": {"l2": 2.0}, "inputs": {"tau[1]": NaN}, "steps": 2}'

Parameters are set without any range check (another tool may set anything), then the FMU is
initialised, the inputs are set before each step, and it is terminated and freed. Prints one JSON
line: the status of initialisation and of each step ("ok" or the FMI status number) and every
message the FMU logged. A crash shows as a negative return code in the parent (a signal).
"""
from __future__ import annotations

import json
import shutil
import sys

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi1 import FMICallException

from armcosim.application.process_exit import exit_process
from helpers import recording_callbacks


def call(function, *args) -> str | int:
    try:
        function(*args)
        return "ok"
    except FMICallException as error:
        return error.status


def main(path: str, case: dict) -> dict:
    messages: list[list] = []

    description = read_model_description(path)
    variables = {v.name: v for v in description.modelVariables}
    unzip_dir = extract(path)
    fmu = FMU2Slave(guid=description.guid, unzipDirectory=unzip_dir,
                    modelIdentifier=description.coSimulation.modelIdentifier, instanceName="probe")
    callbacks = recording_callbacks(lambda status, _category, text: messages.append([status, text]))
    fmu.instantiate(callbacks=callbacks, loggingOn=True)
    for name, value in case.get("parameters", {}).items():
        variable = variables[name]
        setter = fmu.setInteger if variable.type == "Integer" else fmu.setReal
        setter([variable.valueReference], [value])
    fmu.setupExperiment(startTime=0.0)
    report = {"enter": call(fmu.enterInitializationMode), "exit": call(fmu.exitInitializationMode)}
    steps = []
    for k in range(case.get("steps", 1)):
        inputs = case.get("inputs", {})
        if inputs:
            fmu.setReal([variables[n].valueReference for n in inputs], list(inputs.values()))
        steps.append(call(fmu.doStep, k * 1e-3, 1e-3))
    report["steps"] = steps
    report["terminate"] = call(fmu.terminate)
    fmu.freeInstance()
    shutil.rmtree(unzip_dir, ignore_errors=True)
    report["messages"] = messages
    return report


if __name__ == "__main__":
    print(json.dumps(main(sys.argv[1], json.loads(sys.argv[2]))))
    exit_process(0)     # pythonfmu's library finalizers can abort a normal exit (see there)
