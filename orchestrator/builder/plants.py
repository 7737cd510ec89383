"""The plant kinds a robot's FMUs may run on (`--plant NAME`, `[robot] plant = NAME`), by name: read by
every command's argument parser and by the sweep files' checks, so this module imports nothing of the
build (armcosim.builder.robot_fmus builds them).
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class RobotPlant:
    """A plant kind a robot's FMUs may run on (`--plant NAME`, `[robot] plant = NAME`): its plant FMU is
    PREFIX + `suffix` + .fmu, the `slave` class (module:class of plant_fmu, a plant_slave.PlantSlave
    over the kind's plant_model.PlantKind) with the paper plant's options, the description as JSON."""

    name: str
    suffix: str
    slave: str
    model_text: str = ""            # added to the FMU's documentation
    mjcf: bool = False              # carries the robot's MJCF as resources (robot_model.mujoco_model)
    native: bool = False            # a C twin exists (builder.robot_native); else --native refuses it


MUJOCO_MODEL_TEXT = """
<p>This plant is stepped by the MuJoCo physics engine on the robot's MJCF model, carried in
resources/ (the host's Python needs the mujoco package); its extra parameters (integrator,
armature, frictionloss, joint_limits, payload) are in armcosim's docs/robots.md.</p>"""
#: The plants a robot's FMUs may run on, by name, the default first: the Newton-Euler model of the
#: description or MuJoCo on the same description (plant_fmu.mujoco_arm_slave; needs the mujoco package).
#: A new plant kind is its module in plant_fmu/ and one entry here.
PLANTS = {plant.name: plant for plant in (
    RobotPlant("newton-euler", "Arm", "plant_fmu.robot_arm_slave:RobotArm", native=True),
    RobotPlant("mujoco", "MujocoArm", "plant_fmu.mujoco_arm_slave:MujocoArm", MUJOCO_MODEL_TEXT, mjcf=True,
               native=True),
)}
DEFAULT_PLANT = next(iter(PLANTS))
