"""The three FMUs of a robot description: its plant, controller and trajectory (docs/robots.md).

Each is built like the paper's FMUs (pythonfmu_build) from the generic slave of its model package
(RobotArm, RobotController, RobotTrajectory), with a subclass named as the robot's model identifier
that carries the description as JSON, so the FMU needs no URDF file, and the private package name
covers the robot: FMUs of two robots share a process.

A run or `armcosim build --robot` puts a robot's FMUs in a folder of their own, robot_fmu_folder:
robots/PREFIX-DIGEST/ of the FMU directory (its native twins in native/ there), DIGEST naming the
description's content. Two descriptions whose names give one prefix (my-arm, my_arm) therefore never
resolve to the same FMU file, and an edited description gets FMUs of its own.
"""
from __future__ import annotations

import hashlib
import json
import re
from pathlib import Path

from .plants import DEFAULT_PLANT, PLANTS, RobotPlant  # noqa: F401 - RobotPlant: this module's API
from .generated_text import NAME_LIMIT, GeneratedTextError, check_name, html_text
from .pythonfmu_build import ensure_recipe_built
from .recipes import RECIPES, FmuRecipe

#: What every plant FMU of a robot carries: the plant package and the model packages it imports.
PLANT_PACKAGES = ("plant_fmu", "robot_model", "fmu_support", "parameter_table")


#: (file name suffix, generic slave, bundled packages, the paper FMU whose options and model text it
#: shares) of the controller and the trajectory; the plant's is its RobotPlant's.
_ROLES = (
    ("Controller", "controller_fmu.robot_controller_slave:RobotController",
     ("controller_fmu", "robot_model", "fmu_support", "parameter_table"), "FoNftsmController.fmu"),
    ("Trajectory", "trajectory_fmu.robot_trajectory_slave:RobotTrajectory",
     ("trajectory_fmu", "robot_model", "fmu_support", "parameter_table"), "SineTrajectory.fmu"),
)
ROBOT_MODEL_TEXT = """
<p>Built by <code>armcosim build --robot</code> for the robot <code>{name}</code> ({n} joints:
{joints}); its description is carried inside the FMU. The interface and the equations for n joints
are in armcosim's docs/robots.md; per joint they are those of the paper's FMU described below.</p>"""


#: The most actuated joints a robot's FMUs are built for: the modelDescription's dependency lists grow
#: as the square of the joints (400 joints: 176 MB of XML and minutes of build).
MAX_BUILT_JOINTS = 64


def check_robot_names(robot) -> None:
    """Refuse, before anything is built, a robot whose name or joint names generated C, XML, HTML or
    TOML cannot hold, or with more joints than MAX_BUILT_JOINTS (GeneratedTextError, a ValueError)."""
    check_name(robot.name, "robot name")
    for index, joint in enumerate(robot.joint_names, start=1):
        check_name(joint, f"joint {index} name")
    if robot.n > MAX_BUILT_JOINTS:
        raise GeneratedTextError(f"robot {robot.name}: {robot.n} actuated joints; armcosim builds FMUs for at most "
                                 f"{MAX_BUILT_JOINTS} (choose fewer with --joints)")


def robot_prefix(robot_name: str) -> str:
    """The FMUs' name prefix: the robot's name in CamelCase, letters and digits only (ur5e -> Ur5e)."""
    words = [word for word in re.split(r"[^A-Za-z0-9]+", robot_name) if word]
    prefix = "".join(word[0].upper() + word[1:] for word in words) or "Robot"
    return prefix if prefix[0].isalpha() else "Robot" + prefix


def check_prefix(prefix: str) -> str:
    """A prefix for a robot's FMUs: a letter, then letters and digits (a model identifier and a file
    name), naming no FMU of the paper's (which it would replace in the FMU directory)."""
    if not re.fullmatch(r"[A-Za-z][A-Za-z0-9]*", prefix) or len(prefix) > NAME_LIMIT:
        raise ValueError(f"--name {prefix!r}: give a letter followed by letters and digits, at most "
                         f"{NAME_LIMIT} characters (it names the FMUs and their model identifiers)")
    taken = sorted(set(robot_file_names(prefix)) & set(RECIPES))
    if taken:
        raise ValueError(f"the FMU name prefix {prefix!r} gives {', '.join(taken)}, one of the paper's FMUs: "
                         "choose another with --name (or name = ... in [robot])")
    return prefix


#: The FMU directory's folder of robot FMUs, one folder per description.
ROBOT_FOLDER = "robots"


def robot_json(robot) -> str:
    """The description as its FMUs carry it (JSON, keys sorted): every number, name and chosen joint."""
    return json.dumps(robot.to_dict(), sort_keys=True)


def robot_fmu_folder(fmu_dir: Path, robot, prefix: str) -> Path:
    """fmu_dir/robots/PREFIX-DIGEST: the folder of this description's FMUs under this prefix, DIGEST
    the first 16 hex digits of the SHA-256 of the prefix and robot_json (the joints chosen included)."""
    digest = hashlib.sha256(f"{prefix}\n{robot_json(robot)}".encode()).hexdigest()[:16]
    return Path(fmu_dir) / ROBOT_FOLDER / f"{prefix}-{digest}"


def robot_recipes(robot, prefix: str, plant: str = DEFAULT_PLANT, source: Path | None = None
                  ) -> tuple[FmuRecipe, FmuRecipe, FmuRecipe]:
    """The plant (PLANTS[plant]), controller and trajectory recipes of a RobotDescription under the name
    prefix; a plant that carries the MJCF (MuJoCo) makes it from the description file `source`."""
    check_robot_names(robot)
    text = ROBOT_MODEL_TEXT.format(name=html_text(robot.name), n=robot.n,
                                   joints=html_text(", ".join(robot.joint_names)))
    kind = PLANTS[plant]
    resources: tuple[tuple[str, str], ...] = ()
    if kind.mjcf:
        from ..robot_model.mujoco_model import MJCF_FILE, robot_mjcf
        resources = ((MJCF_FILE, robot_mjcf(Path(source), robot)),)
    paper_plant = RECIPES["TwoLinkArm.fmu"]
    plant_recipe = FmuRecipe(f"{prefix}{kind.suffix}.fmu", kind.slave, PLANT_PACKAGES, dict(paper_plant.options),
                             model=text + kind.model_text + paper_plant.model, identifier=f"{prefix}{kind.suffix}",
                             robot_json=robot_json(robot), resources=resources)
    return (plant_recipe, *(FmuRecipe(f"{prefix}{suffix}.fmu", slave, packages, dict(RECIPES[paper].options),
                                      model=text + RECIPES[paper].model, identifier=f"{prefix}{suffix}",
                                      robot_json=robot_json(robot))
                            for suffix, slave, packages, paper in _ROLES))


def robot_file_names(prefix: str, plant: str = DEFAULT_PLANT) -> tuple[str, str, str]:
    """PArm.fmu (PMujocoArm.fmu on the MuJoCo plant: PREFIX + the plant's suffix), PController.fmu,
    PTrajectory.fmu."""
    return (f"{prefix}{PLANTS[plant].suffix}.fmu", *(f"{prefix}{suffix}.fmu" for suffix, *_ in _ROLES))


def check_fmi3_robot(robot) -> None:
    """A robot whose FMUs can be FMI 3.0 ones: their joint signals are arrays (q, tau, ...), and an
    FMI 3.0 array has one unit, so every actuated joint must be of one type (ValueError: why not)."""
    kinds = sorted(set(robot.joint_types))
    if len(kinds) > 1:
        prismatic = ", ".join(name for name, kind in zip(robot.joint_names, robot.joint_types) if kind == "prismatic")
        raise ValueError(f"robot {robot.name}: FMI 3.0 FMUs are not built for a robot with both revolute and "
                         f"prismatic joints (prismatic: {prismatic}): an FMI 3.0 array such as q has one unit, "
                         "rad or m; build its FMI 2.0 FMUs (without --fmi3), or choose joints of one type with --joints")


def ensure_robot_built(fmu_dir: Path, robot, prefix: str, force: bool = False, hold: bool = False,
                       plant: str = DEFAULT_PLANT, source: Path | None = None,
                       fmi3: bool = False) -> list[tuple[Path, bool]]:
    """Build the robot's three FMUs into fmu_dir (fmi3: their FMI 3.0 versions, into fmu_dir/fmi3)
    where missing, stale or another robot's (their private package names cover the robot), each
    under its lock (hold: kept shared until armcosim.builder.fmu_files.release_held, so no other
    robot's build replaces them meanwhile); (path, rebuilt) pairs (plant, source: as robot_recipes).
    fmi3: check_fmi3_robot first."""
    if fmi3:
        check_fmi3_robot(robot)
    return [ensure_recipe_built(recipe, Path(fmu_dir), force, fmi3, hold=hold)
            for recipe in robot_recipes(robot, prefix, plant, source)]

MOTION_MODEL_TEXT = """
<p>Built by <code>armcosim build --robot ... --reference {source}</code> for the robot <code>{name}</code>
({n} joints: {joints}): the {kind} motion of {source}, {knots} knots from {start:g} s to {end:g} s, carried
inside the FMU as a table (docs/tasks.md in armcosim). Per joint and interval [t_k, t_(k+1)], s = t - t_k:</p>
<pre>q_ref = c0 + s (c1 + s (c2 + s (c3 + s (c4 + s c5))))
dq_ref = c1 + s (2 c2 + s (3 c3 + s (4 c4 + s 5 c5)))
ddq_ref = 2 c2 + s (6 c3 + s (12 c4 + s 20 c5))</pre>
<p>Before the first knot and after the last, the first and the last position, at rest.</p>"""


def motion_file_name(prefix: str, motion_name: str) -> str:
    """PMotionTrajectory.fmu: the robot's prefix and the motion's name (its file's) in CamelCase, letters
    and digits only; refused (GeneratedTextError) when that is longer than NAME_LIMIT."""
    identifier = f"{prefix}{robot_prefix(motion_name)}Trajectory"
    if len(identifier) > NAME_LIMIT:
        raise GeneratedTextError(f"motion {motion_name!r}: the trajectory FMU's name {identifier[:40]}... has "
                                 f"{len(identifier)} characters, over {NAME_LIMIT}: give the motion file a shorter name")
    return identifier + ".fmu"


def motion_recipe(robot, prefix: str, motion) -> FmuRecipe:
    """The trajectory FMU that carries a tasks.motion.Motion for the robot."""
    file_name = motion_file_name(prefix, motion.name)
    text = MOTION_MODEL_TEXT.format(source=html_text(motion.source.name), name=html_text(robot.name), n=robot.n,
                                    joints=html_text(", ".join(robot.joint_names)), kind=motion.kind,
                                    knots=len(motion.table.knots), start=motion.table.start_time,
                                    end=motion.end_time)
    return FmuRecipe(file_name, "trajectory_fmu.table_trajectory_slave:TableTrajectory",
                     ("trajectory_fmu", "robot_model", "fmu_support", "parameter_table"),
                     dict(RECIPES["SineTrajectory.fmu"].options), model=text,
                     identifier=file_name.removesuffix(".fmu"),
                     robot_json=json.dumps(robot.to_dict(), sort_keys=True), reference_json=motion.table.to_json())


def ensure_motion_built(fmu_dir: Path, robot, prefix: str, motion, force: bool = False,
                        hold: bool = False, fmi3: bool = False) -> tuple[Path, bool]:
    """Build the motion's trajectory FMU into fmu_dir (fmi3: its FMI 3.0 version, into fmu_dir/fmi3) where
    missing or stale, under its lock (hold: kept shared until fmu_files.release_held); (path, rebuilt)."""
    if fmi3:                                   # its arrays have one unit, as the robot's
        check_fmi3_robot(robot)
    return ensure_recipe_built(motion_recipe(robot, prefix, motion), Path(fmu_dir), force, fmi3, hold=hold)


SENSOR_MODEL_TEXT = """
<p>Built by <code>armcosim build --robot ... --sensor</code> for the robot <code>{name}</code> ({n} joints:
{joints}): the joints' encoders between the plant (inputs <code>angle[i]</code>) and the controller
(outputs <code>q[i]</code>, <code>dq[i]</code>). A sampled device: doStep(t, h) measures the angles of t.
Per joint, z standard normal from a seeded splitmix64 generator by Box-Muller (docs/tasks.md in armcosim):</p>
<pre>q_m = r floor((angle + noise z) / r + 1/2),  r = 2 pi / counts   (counts = 0: not quantised)
dq_m = (q_m - q_m,previous) / h, low-passed with time constant velocity_filter when it is > 0
outputs: (q_m, dq_m) of delay samples before</pre>"""


def sensor_file_name(prefix: str) -> str:
    return f"{prefix}Sensor.fmu"


def sensor_recipe(robot, prefix: str) -> FmuRecipe:
    """The joint-sensor FMU of a robot (sensor_fmu.joint_sensor_slave)."""
    file_name = sensor_file_name(prefix)
    text = SENSOR_MODEL_TEXT.format(name=html_text(robot.name), n=robot.n,
                                    joints=html_text(", ".join(robot.joint_names)))
    return FmuRecipe(file_name, "sensor_fmu.joint_sensor_slave:JointSensor",
                     ("sensor_fmu", "robot_model", "fmu_support", "parameter_table"),
                     dict(RECIPES["SineTrajectory.fmu"].options), model=text, identifier=file_name.removesuffix(".fmu"),
                     robot_json=json.dumps(robot.to_dict(), sort_keys=True))


def ensure_sensor_built(fmu_dir: Path, robot, prefix: str, force: bool = False,
                        hold: bool = False, fmi3: bool = False) -> tuple[Path, bool]:
    """Build the robot's sensor FMU into fmu_dir (fmi3: its FMI 3.0 version, into fmu_dir/fmi3) where
    missing or stale, under its lock (hold: kept shared until fmu_files.release_held); (path, rebuilt)."""
    if fmi3:                                   # its arrays have one unit, as the robot's
        check_fmi3_robot(robot)
    return ensure_recipe_built(sensor_recipe(robot, prefix), Path(fmu_dir), force, fmi3, hold=hold)
