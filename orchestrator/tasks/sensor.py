"""A robot scenario with its joint sensors: `[robot] sensor = { counts = 4096, noise = 1e-4, ... }`
(or `run --robot R --sensor counts=4096,noise=1e-4,delay=1,seed=3`).

The sensor FMU (sensor_fmu.joint_sensor_slave, {prefix}Sensor.fmu) goes between plant and
controller: it reads the plant's q as its angle[i], and the controller reads its q[i] and dq[i]
instead of the plant's. It steps first, so that the controller samples the measurement of t_k.
The tracking table follows the true angle (plant.q[i]); the controller's own error sample is left
out of it, as it is taken against the measured angle.
"""
from __future__ import annotations

import math

from armcosim.builder.robot_fmus import sensor_file_name
from armcosim.master.scenario import ScenarioError, shown

#: The sensor's settings, the FMU's parameters (sensor_fmu.encoder.SENSOR_PARAMETERS), and their types.
SENSOR_KEYS = {"counts": int, "noise": float, "delay": int, "seed": int, "velocity_filter": float}


def parse_sensor(text: str) -> dict:
    """--sensor counts=4096,noise=1e-4,delay=1,seed=3 as a dict (ints and floats)."""
    settings = {}
    for part in text.split(","):
        key, equals, value = (piece.strip() for piece in part.partition("="))
        if key not in SENSOR_KEYS or not equals:
            raise ScenarioError(f"--sensor {text!r}: give KEY=VALUE pairs separated by commas, KEY one of "
                                f"{', '.join(SENSOR_KEYS)}")
        try:
            settings[key] = SENSOR_KEYS[key](value)
        except ValueError:
            raise ScenarioError(f"--sensor {key}={value!r} is not {'an integer' if SENSOR_KEYS[key] is int else 'a number'}") \
                from None
    return settings


def sensor_scenario(base: dict, prefix: str, n: int, settings: object, where: object) -> None:
    """Wire the sensor FMU into the robot scenario's data `base` (robot_scenario.robot_scenario_data)."""
    if not isinstance(settings, dict):
        raise ScenarioError(f"{where}: robot.sensor = {shown(settings)} must be a table of {', '.join(SENSOR_KEYS)}")
    for key, value in settings.items():
        kind = SENSOR_KEYS.get(key)
        if kind is None:
            raise ScenarioError(f"{where}: robot.sensor.{key}: unknown key (known: {', '.join(SENSOR_KEYS)})")
        if isinstance(value, bool) or not isinstance(value, (int, float)) or (kind is int and value != int(value)) \
                or not math.isfinite(value):
            raise ScenarioError(f"{where}: robot.sensor.{key} = {shown(value)} must be "
                                f"{'an integer' if kind is int else 'a finite number'}")
    joints = range(1, n + 1)
    base["instances"]["sensor"] = {"fmu": sensor_file_name(prefix), "parameters": {
        key: SENSOR_KEYS[key](value) for key, value in settings.items()}}
    base["simulation"]["order"] = ["sensor", *base["simulation"]["order"]]
    connections = {}
    for target, source in base["connections"].items():
        name = target.removeprefix("controller.")
        if name.startswith(("q[", "dq[")) and source == f"plant.{name}":
            source = f"sensor.{name}"             # the controller reads the measurement
        connections[target] = source
    connections.update({f"sensor.angle[{i}]": f"plant.q[{i}]" for i in joints})
    base["connections"] = connections
    for i, joint in enumerate(base["tracking"]["joints"], start=1):
        joint["measured"] = f"plant.q[{i}]"
        joint.pop("sampled_error", None)
