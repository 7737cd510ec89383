"""Make one FMI callback of an armcosim FMU fail, in a fresh process, the way a careless host could.

    python tests/callback_probe.py FMU.fmu CASE

CASE names a call below (a get or set of each type with a value reference the FMU has not got or
of another type, a model whose getter raises, a malformed FMU state handed to fmi2SetFMUstate, ...).
The FMU is instantiated and initialised, the call is made, then one doStep and fmi2Terminate.
Prints one JSON line: the status of the call, of the step and of terminate ("ok" or the FMI status
number) and every message the FMU logged. A crash shows as a negative return code in the parent.
"""
from __future__ import annotations

import json
import shutil
import sys

from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave)

from armcosim.application.process_exit import exit_process
from helpers import recording_callbacks

NO_SUCH_VR = 99_999


def _state_with(fmu: FMU2Slave, change) -> int:
    """fmi2SetFMUstate of this FMU's own serialized state after change(state_dict)."""
    state = fmu.getFMUstate()
    data = json.loads(bytes(fmu.serializeFMUstate(state)).decode())
    fmu.freeFMUstate(state)
    change(data)
    fmu.setFMUstate(fmu.deSerializeFMUstate(json.dumps(data).encode()))


def _gains_as_a_table(data: dict) -> None:
    data["state"]["law"]["k1_hat"] = {"joint 1": 1.0}


def _first_real(variables: dict, causality: str) -> int:
    return next(v.valueReference for v in variables.values() if v.causality == causality and v.type == "Real")


CASES = {
    "getReal of an unknown value reference": lambda fmu, v: fmu.getReal([NO_SUCH_VR]),
    "getInteger of a Real": lambda fmu, v: fmu.getInteger([_first_real(v, "output")]),
    "getBoolean of a Real": lambda fmu, v: fmu.getBoolean([_first_real(v, "output")]),
    "getString of a Real": lambda fmu, v: fmu.getString([_first_real(v, "output")]),
    "setReal of an unknown value reference": lambda fmu, v: fmu.setReal([NO_SUCH_VR], [1.0]),
    "setInteger of a Real": lambda fmu, v: fmu.setInteger([_first_real(v, "input")], [1]),
    "setBoolean of a Real": lambda fmu, v: fmu.setBoolean([_first_real(v, "input")], [True]),
    "setString of a Real": lambda fmu, v: fmu.setString([_first_real(v, "input")], ["x"]),
    "getReal of outputs whose model raises": lambda fmu, v: fmu.getReal(
        [x.valueReference for x in v.values() if x.causality == "output"]),
    "state: not JSON": lambda fmu, v: fmu.setFMUstate(fmu.deSerializeFMUstate(b"\xff not a state")),
    "state: a list": lambda fmu, v: fmu.setFMUstate(fmu.deSerializeFMUstate(b"[1, 2, 3]")),
    "state: a key missing": lambda fmu, v: _state_with(fmu, lambda d: d.pop("start_time")),
    "state: a parameter that is a string": lambda fmu, v: _state_with(
        fmu, lambda d: d["parameters"].update({next(iter(d["parameters"])): "fast"})),
    "state: adaptive gains as a table": lambda fmu, v: _state_with(fmu, _gains_as_a_table),
    "state: torque of the wrong length": lambda fmu, v: _state_with(fmu, lambda d: d["state"].update(tau=[0.0])),
    "state: inputs of the wrong type": lambda fmu, v: _state_with(
        fmu, lambda d: d["state"].update(inputs={key: "x" for key in d["state"]["inputs"]})),
}


def call(function, *args) -> str | int:
    try:
        function(*args)
        return "ok"
    except FMICallException as error:
        return error.status


def main(path: str, case: str, parameters: dict) -> dict:
    messages: list[list] = []

    description = read_model_description(path)
    variables = {v.name: v for v in description.modelVariables}
    unzip_dir = extract(path)
    fmu = FMU2Slave(guid=description.guid, unzipDirectory=unzip_dir,
                    modelIdentifier=description.coSimulation.modelIdentifier, instanceName="probe")
    callbacks = recording_callbacks(lambda status, _category, text: messages.append([status, text]))
    fmu.instantiate(callbacks=callbacks, loggingOn=True)
    for name, value in parameters.items():
        fmu.setReal([variables[name].valueReference], [value])
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.doStep(0.0, 1e-3)                  # a state with some history
    report = {"call": call(CASES[case], fmu, variables), "step": call(fmu.doStep, 1e-3, 1e-3),
              "terminate": call(fmu.terminate)}
    fmu.freeInstance()
    shutil.rmtree(unzip_dir, ignore_errors=True)
    report["messages"] = messages
    return report


if __name__ == "__main__":
    print(json.dumps(main(sys.argv[1], sys.argv[2], json.loads(sys.argv[3]) if len(sys.argv) > 3 else {})))
    exit_process(0)     # pythonfmu's library finalizers can abort a normal exit (see there)
