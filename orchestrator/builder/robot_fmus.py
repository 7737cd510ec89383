"""The three FMUs of a robot description: its plant, controller and trajectory (docs/robots.md).

Each is built like the paper's FMUs (pythonfmu_build) from the generic slave of its model package
(RobotArm, RobotController, RobotTrajectory), with a subclass named as the robot's model identifier
that carries the description as JSON, so the FMU needs no URDF file, and the private package name
covers the robot: FMUs of two robots share a folder and a process.
"""
from __future__ import annotations

import json
import re
from pathlib import Path

from .generated_text import NAME_LIMIT, GeneratedTextError, check_name, html_text
from .pythonfmu_build import ensure_recipe_built
from .recipes import RECIPES, FmuRecipe

#: (file name suffix, generic slave, bundled packages, the paper FMU whose options and model text it shares)
_ROLES = (
    ("Arm", "plant_fmu.robot_arm_slave:RobotArm",
     ("plant_fmu", "robot_model", "arm_model", "fmu_support", "parameter_table"), "TwoLinkArm.fmu"),
    ("Controller", "controller_fmu.robot_controller_slave:RobotController",
     ("controller_fmu", "robot_model", "arm_model", "fmu_support", "parameter_table"), "FoNftsmController.fmu"),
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


def robot_recipes(robot, prefix: str) -> tuple[FmuRecipe, FmuRecipe, FmuRecipe]:
    """The plant, controller and trajectory recipes of a RobotDescription under the name prefix."""
    check_robot_names(robot)
    robot_json = json.dumps(robot.to_dict(), sort_keys=True)
    text = ROBOT_MODEL_TEXT.format(name=html_text(robot.name), n=robot.n,
                                   joints=html_text(", ".join(robot.joint_names)))
    return tuple(FmuRecipe(f"{prefix}{suffix}.fmu", slave, packages, dict(RECIPES[paper].options),
                           model=text + RECIPES[paper].model, identifier=f"{prefix}{suffix}", robot_json=robot_json)
                 for suffix, slave, packages, paper in _ROLES)


def robot_file_names(prefix: str) -> tuple[str, str, str]:
    """PArm.fmu, PController.fmu, PTrajectory.fmu."""
    return tuple(f"{prefix}{suffix}.fmu" for suffix, *_ in _ROLES)


def check_fmi3_robot(robot) -> None:
    """A robot whose FMUs can be FMI 3.0 ones: their joint signals are arrays (q, tau, ...), and an
    FMI 3.0 array has one unit, so every actuated joint must be of one type (ValueError: why not)."""
    kinds = sorted(set(robot.joint_types))
    if len(kinds) > 1:
        prismatic = ", ".join(name for name, kind in zip(robot.joint_names, robot.joint_types) if kind == "prismatic")
        raise ValueError(f"robot {robot.name}: FMI 3.0 FMUs are not built for a robot with both revolute and "
                         f"prismatic joints (prismatic: {prismatic}): an FMI 3.0 array such as q has one unit, "
                         "rad or m; build its FMI 2.0 FMUs (without --fmi3), or choose joints of one type with --joints")


def ensure_robot_built(fmu_dir: Path, robot, prefix: str, force: bool = False,
                       hold: bool = False, fmi3: bool = False) -> list[tuple[Path, bool]]:
    """Build the robot's three FMUs into fmu_dir where missing, stale or another robot's (their
    private package names cover the robot), each under its lock (hold: kept shared until
    armcosim.builder.fmu_files.release_held, so no other robot's build replaces them meanwhile);
    (path, rebuilt) pairs. fmi3: their FMI 3.0 versions (pythonfmu3), into fmu_dir/fmi3
    (check_fmi3_robot first)."""
    if fmi3:
        check_fmi3_robot(robot)
    return [ensure_recipe_built(recipe, Path(fmu_dir), force, fmi3, hold=hold)
            for recipe in robot_recipes(robot, prefix)]
