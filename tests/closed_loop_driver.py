"""The paper's closed loop driven step by step through fmpy, with FMU state save, restore and replay.

Gauss-Seidel in the master's order (controller, plant, trajectory) with the paper's connections, so
that a test can stop at step k, take fmi2GetFMUstate of every FMU, and replay. Also a script: in a
fresh process, restore serialized states and continue

    python tests/closed_loop_driver.py FMU_DIR STATES.json FIRST_STEP LAST_STEP

printing the outputs of each step as JSON (json writes floats with repr, so they round-trip exactly).
"""
from __future__ import annotations

import base64
import json
import sys
from pathlib import Path

from helpers import SingleFmu

from armcosim.application.process_exit import exit_process

H = 1e-3
FMUS = {"controller": "FoNftsmController.fmu", "plant": "TwoLinkArm.fmu", "trajectory": "SineTrajectory.fmu"}
#: controller input <- (instance, output), as in scenarios/paper.toml
CONTROLLER_INPUTS = {**{f"{name}[{i}]": ("plant", f"{name}[{i}]") for name in ("q", "dq") for i in (1, 2)},
                     **{f"{name}[{i}]": ("trajectory", f"{name}[{i}]")
                        for name in ("q_ref", "dq_ref", "ddq_ref") for i in (1, 2)}}
OUTPUTS = {
    "controller": [f"{n}[{i}]" for n in ("tau", "e", "s", "d_hat", "k1_hat", "k3_hat", "b3_hat", "s_a") for i in (1, 2)],
    "plant": [f"{n}[{i}]" for n in ("q", "dq", "ddq", "d") for i in (1, 2)],
    "trajectory": [f"{n}[{i}]" for n in ("q_ref", "dq_ref", "ddq_ref") for i in (1, 2)],
}
#: D^a over the whole history (the default), a = 0.3 so that it weighs in, and a non-trivial start.
PARAMETERS = {"controller": {"fo_memory_length": 0, "a": 0.3}, "plant": {"q0[2]": 0.3, "dq0[1]": -0.5},
              "trajectory": {}}


class ClosedLoop:
    def __init__(self, fmu_dir: Path, parameters: dict[str, dict] | None = None, start_time: float = 0.0) -> None:
        parameters = PARAMETERS if parameters is None else parameters
        self.fmus = {name: SingleFmu(Path(fmu_dir) / file, parameters.get(name, {}), start_time)
                     for name, file in FMUS.items()}
        self.read_outputs()

    def read_outputs(self) -> dict[str, list[float]]:
        """Read every output of every FMU (after initialisation or a restore) as the loop's current values."""
        self.current = {name: fmu.get(*OUTPUTS[name]) for name, fmu in self.fmus.items()}
        return self.current

    def _value(self, instance: str, variable: str) -> float:
        return self.current[instance][OUTPUTS[instance].index(variable)]

    def step(self, k: int) -> list[float]:
        """One Gauss-Seidel step from t_k; return every output at t_(k+1)."""
        t = k * H
        controller, plant, trajectory = self.fmus["controller"], self.fmus["plant"], self.fmus["trajectory"]
        controller.set_values({name: self._value(*source) for name, source in CONTROLLER_INPUTS.items()})
        controller.step(t, H)
        self.current["controller"] = controller.get(*OUTPUTS["controller"])
        plant.set_values({f"tau[{i}]": self._value("controller", f"tau[{i}]") for i in (1, 2)})
        plant.step(t, H)
        self.current["plant"] = plant.get(*OUTPUTS["plant"])
        trajectory.step(t, H)
        self.current["trajectory"] = trajectory.get(*OUTPUTS["trajectory"])
        return [v for name in FMUS for v in self.current[name]]

    def run(self, first: int, last: int) -> list[list[float]]:
        return [self.step(k) for k in range(first, last)]

    def get_states(self) -> dict:
        return {name: fmu.fmu.getFMUstate() for name, fmu in self.fmus.items()}

    def set_states(self, states: dict) -> None:
        for name, state in states.items():
            self.fmus[name].fmu.setFMUstate(state)
        self.read_outputs()

    def free_states(self, states: dict) -> None:
        for name, state in states.items():
            self.fmus[name].fmu.freeFMUstate(state)

    def serialize(self, states: dict) -> dict[str, str]:
        return {name: base64.b64encode(self.fmus[name].fmu.serializeFMUstate(state)).decode()
                for name, state in states.items()}

    def deserialize(self, serialized: dict[str, str]) -> dict:
        return {name: self.fmus[name].fmu.deSerializeFMUstate(base64.b64decode(text))
                for name, text in serialized.items()}

    def close(self) -> None:
        for fmu in self.fmus.values():
            fmu.close()


def continue_from_serialized(fmu_dir: Path, serialized: dict[str, str], first: int, last: int) -> list[list[float]]:
    """Fresh FMUs with default parameters, the serialized states restored, then steps first..last-1."""
    loop = ClosedLoop(fmu_dir, parameters={})
    states = loop.deserialize(serialized)
    loop.set_states(states)
    loop.free_states(states)
    rows = loop.run(first, last)
    loop.close()
    return rows


if __name__ == "__main__":
    directory, states_file, first_step, last_step = sys.argv[1:]
    print(json.dumps(continue_from_serialized(Path(directory), json.loads(Path(states_file).read_text()),
                                              int(first_step), int(last_step))))
    exit_process(0)     # pythonfmu's library finalizers can abort a normal exit (see there)
