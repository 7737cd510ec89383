"""The default tracking scenario of a robot description, as the generated scenario base "robot".

A scenario file that says

    base = "robot"
    [robot]
    description = "ur5e"          # a shipped robot (armcosim.robots), or a URDF file beside the scenario
    joints = ["shoulder_pan_joint", ...]   # optional: the actuated joints (default: every movable one)
    name = "Ur5e"                 # optional: the FMUs' name prefix (default: from <robot name>)
    reference = "pick.csv"        # optional: the motion to track (docs/tasks.md; default: the sine)
    tool = "tool0"                # optional: the link of a tool-pose motion (default: the chain's last)
    limits = { acceleration = 4.0, jerk = 40.0 }   # optional: over the motion file's limits
    sensor = { counts = 4096, noise = 1e-4, delay = 1, seed = 3 }   # optional: joint sensors (docs/tasks.md)
    plant = "mujoco"              # optional: the plant stepped by MuJoCo (default "newton-euler")
    xacro_args = { reach = "0.5" }          # a .xacro description: its arguments (NAME:=VALUE)
    packages = { my_robot = "../my_robot" } # and the folders of the packages it finds (beside the file)

runs the robot's three FMUs (armcosim.builder.robot_fmus) wired for its n joints: the controller
first, then the plant and the trajectory at 1 ms for 10 s, every default in the FMUs (docs/robots.md),
and a tracking table row per joint; the file states only what differs (gains, stop time, ...).
`armcosim run --robot FILE.urdf` runs that base alone.

In such a scenario the robot's FMUs are named as in their own folder: `Ur5eArm.fmu`, or
`native/Ur5eArm.fmu` for the C twin; robot_fmus_placed puts them in the description's folder of the
FMU directory (robot_fmu_folder: robots/PREFIX-DIGEST/), so that the name never meets another
description's FMU.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path
from collections.abc import Mapping, Sequence

from armcosim.builder.robot_fmus import (DEFAULT_PLANT, PLANTS, check_prefix, check_robot_names, robot_file_names,
                                         robot_fmu_folder, robot_prefix)
from armcosim.builder.fmu_folders import FMU_DIR_FOLDERS
from armcosim.master.scenario import GeneratedBase, Scenario, ScenarioError, shown
from armcosim.robot_model.description import RobotDescription, RobotDescriptionError
from armcosim.robot_model.urdf_reader import load_urdf
from armcosim.robot_model.xacro_reader import expand_xacro, is_xacro
from armcosim.robots import SHIPPED, shipped_robot

ROBOT_BASE = "robot"
_ROBOT_KEYS = ("description", "joints", "name", "reference", "tool", "limits", "sensor", "plant", "xacro_args",
               "packages")


def robot_scenario_data(prefix: str, n: int, plant: str = "newton-euler") -> dict:
    """The scenario data (as a scenario file's TOML) of a robot's FMUs named by prefix, n joints, on
    the plant named (robot_fmus.PLANTS)."""
    arm, controller, trajectory = robot_file_names(prefix, plant)
    joints = range(1, n + 1)
    # In the order the FMUs declare their inputs, as paper.toml's: the master then sets them with
    # one call the slaves take as a whole (ArmcosimSlave.set_real's fast path).
    connections = {}
    for name, source in (("q", "plant"), ("dq", "plant"), ("q_ref", "trajectory"), ("dq_ref", "trajectory"),
                         ("ddq_ref", "trajectory")):
        connections.update({f"controller.{name}[{i}]": f"{source}.{name}[{i}]" for i in joints})
    connections.update({f"plant.tau[{i}]": f"controller.tau[{i}]" for i in joints})
    tracking = [{"reference": f"controller.q_ref[{i}]", "measured": f"controller.q[{i}]",
                 "torque": f"controller.tau[{i}]", "estimate": f"controller.d_hat[{i}]",
                 "disturbance": f"plant.d[{i}]", "surface": f"controller.s[{i}]",
                 "sampled_error": f"controller.e[{i}]"} for i in joints]
    return {"simulation": {"start_time": 0.0, "stop_time": 10.0, "step_size": 0.001, "algorithm": "gauss-seidel",
                           "order": ["controller", "plant", "trajectory"]},
            "instances": {"trajectory": {"fmu": trajectory}, "controller": {"fmu": controller},
                          "plant": {"fmu": arm}},
            "connections": connections, "tracking": {"joints": tracking}}


def load_description(file: Path, joints: Sequence[str] | None) -> RobotDescription:
    """The robot of a URDF or MJCF file (an MJCF model: its root element is <mujoco>; needs mujoco)."""
    from armcosim.robot_model.mujoco_model import is_mjcf

    if is_mjcf(file):
        from armcosim.robot_model.mjcf_reader import load_mjcf
        from armcosim.robot_model.mujoco_model import MujocoMissing

        try:
            return load_mjcf(file, joints)
        except MujocoMissing as error:
            raise RobotDescriptionError(f"{file}: an MJCF model: {error}") from None
    return load_urdf(file, joints)


def robot_file(description: str, beside: Path, where: str) -> Path:
    """A URDF file given as a path (relative to `beside`'s folder) or as a shipped robot's name;
    `where` names the option or key in the message when it is neither."""
    path = beside.parent / description
    if path.is_file():
        return path
    name = Path(description).stem if Path(description).suffix == ".urdf" else description
    if Path(description).parent == Path(".") and name in SHIPPED:
        return shipped_robot(name)
    raise ScenarioError(f"{where} = {description!r}: no such file, and armcosim ships no robot of that name "
                        f"(shipped: {', '.join(SHIPPED)})")


class RobotBases:
    """The generated base "robot" for load_scenario, remembering every robot it loaded (to build its FMUs)."""

    def __init__(self) -> None:
        self.robots: list[tuple[RobotDescription, str]] = []      # (description, FMU name prefix)
        self.motions: list[tuple[RobotDescription, str, object]] = []   # (description, prefix, tasks Motion)
        self.sensors: list[tuple[RobotDescription, str]] = []            # robots with their sensor FMU
        self.plants: dict[str, tuple[str, Path]] = {}            # prefix -> (plant, description file)
        self.expanded: dict[str, str] = {}                       # prefix -> a xacro file's URDF
        self.default_motions: list[tuple[RobotDescription, str, object]] = []   # on the default sine: (description,
                                                                             # prefix, default_motion.DefaultMotion)

    @property
    def generated(self) -> dict[str, GeneratedBase]:
        return {ROBOT_BASE: self}

    def __call__(self, data: dict, path: Path) -> tuple[dict, dict]:
        data = dict(data)
        table = data.pop("robot", None)
        if not isinstance(table, dict) or not isinstance(table.get("description"), str):
            raise ScenarioError(f'{path}: base = "robot" needs [robot] description = "FILE.urdf" (or a shipped '
                                f"robot: {', '.join(SHIPPED)})")
        unknown = set(table) - set(_ROBOT_KEYS)
        if unknown:
            raise ScenarioError(f"{path}: robot: unknown key(s) {', '.join(sorted(unknown))} (known: {', '.join(_ROBOT_KEYS)})")
        joints = table.get("joints")
        if joints is not None and (not isinstance(joints, list) or not all(isinstance(j, str) for j in joints)):
            raise ScenarioError(f"{path}: robot.joints = {shown(joints)} must be a list of joint names")
        plant = table.get("plant", DEFAULT_PLANT)
        for key in ("xacro_args", "packages"):
            value = table.get(key, {})
            if not isinstance(value, dict) or not all(isinstance(v, str) for v in value.values()):
                raise ScenarioError(f"{path}: robot.{key} = {shown(value)} must be a table of strings")
        packages = {name: path.parent / folder for name, folder in table.get("packages", {}).items()}
        file = robot_file(table["description"], path, f"{path}: robot.description")
        robot, prefix = self.load(file, joints, table.get("name"), path, plant, f"{path}: robot.plant",
                                  table.get("xacro_args", {}), packages)
        base = robot_scenario_data(prefix, robot.n, plant)
        if table.get("reference") is not None:
            from armcosim.tasks.scenario import motion_scenario

            motion = motion_scenario(base, robot, prefix, file, table, path)
            self.motions.append((robot, prefix, motion))
        elif "tool" in table or "limits" in table:
            raise ScenarioError(f"{path}: robot.tool and robot.limits go with robot.reference = \"MOTION.csv\"")
        else:
            from armcosim.robot_model.default_motion import default_motion

            self.default_motions.append((robot, prefix, default_motion(robot)))
        if table.get("sensor") is not None:
            from armcosim.tasks.sensor import sensor_scenario

            sensor_scenario(base, prefix, robot.n, table["sensor"], path)
            self.sensors.append((robot, prefix))
        return base, data

    def load(self, file: Path, joints: Sequence[str] | None, name: object, where: object,
             plant: object = DEFAULT_PLANT, plant_where: str = "--plant", xacro_args: Mapping[str, str] | None = None,
             packages: Mapping[str, Path] | None = None) -> tuple[RobotDescription, str]:
        """Read a URDF, xacro or MJCF file (refusals as ScenarioError naming the element) and remember
        it with its prefix and plant (one of PLANTS; "mujoco" refused when the mujoco package is
        missing); a xacro file is expanded with its arguments and packages (xacro_reader)."""
        if plant not in PLANTS:
            raise ScenarioError(f"{plant_where} = {shown(plant)}: give one of {', '.join(PLANTS)}")
        if plant == "mujoco":
            from armcosim.robot_model.mujoco_model import MujocoMissing, import_mujoco
            try:
                import_mujoco()
            except MujocoMissing as error:
                raise ScenarioError(f"{plant_where} = \"mujoco\": {error}") from None
        expanded = None
        try:
            if is_xacro(Path(file)):
                expanded = expand_xacro(Path(file), xacro_args, packages)
                robot = load_urdf(expanded, joints)
            else:
                robot = load_description(Path(file), joints)
            check_robot_names(robot)
            prefix = check_prefix(robot_prefix(robot.name) if name is None else name if isinstance(name, str) else repr(name))
        except (RobotDescriptionError, ValueError, LookupError) as error:   # LookupError: an unknown encoding
            message = str(error)          # load_urdf names the file itself where the whole file is at fault
            raise ScenarioError(message if message.startswith(f"{where}: ") else f"{where}: {message}") from None
        self.robots.append((robot, prefix))
        self.plants[prefix] = (str(plant), Path(file))
        if expanded is not None:
            self.expanded[prefix] = expanded
        return robot, prefix

    def source(self, prefix: str, fmu_dir: Path) -> Path:
        """The description file of the robot under prefix as MuJoCo should read it: a xacro file's
        expansion written beside the FMUs (fmu_dir/PREFIX.urdf, for the user to read), else the file."""
        if prefix not in self.expanded:
            return self.plants[prefix][1]
        from armcosim.builder.fmu_files import staged

        target = Path(fmu_dir) / f"{prefix}.urdf"
        with staged(target) as partial:     # written beside it and moved over it: a link is replaced, not followed
            partial.write_text(self.expanded[prefix])
        return target


def robot_run_data(given: Path, joints: Sequence[str] | None, name: str | None, reference: dict | None = None,
                   plant: str | None = None, xacro_args: Mapping[str, str] | None = None,
                   packages: Mapping[str, Path] | None = None) -> dict:
    """The data of `armcosim run --robot FILE [--joints ...] [--name P] [--plant PLANT]`: the robot
    base alone (FILE a URDF file or a shipped robot's name)."""
    table: dict = {"description": str(robot_file(str(given), Path.cwd() / "run", "--robot").resolve())}
    if joints is not None:
        table["joints"] = list(joints)
    if name is not None:
        table["name"] = name
    table.update(reference or {})          # --reference MOTION [--tool LINK] [--limits ...]: docs/tasks.md
    if plant is not None:
        table["plant"] = plant
    if xacro_args:
        table["xacro_args"] = dict(xacro_args)
    if packages:
        table["packages"] = {package: str(Path(folder).resolve()) for package, folder in packages.items()}
    return {"base": ROBOT_BASE, "robot": table}


def robot_fmus_placed(scenario: Scenario, bases: RobotBases, fmu_dir: Path) -> Scenario:
    """The scenario with each instance of a robot's FMU (its three, its sensor, its motion's trajectory)
    named as in its folder (fmu_dir/PArm.fmu, fmu_dir/native/PArm.fmu) on that FMU in the robot's
    folder of fmu_dir (robot_fmu_folder)."""
    from armcosim.builder.robot_fmus import motion_file_name, sensor_file_name

    named = [(robot, prefix, robot_file_names(prefix, bases.plants.get(prefix, ("newton-euler",))[0]))
             for robot, prefix in bases.robots]
    named += [(robot, prefix, (sensor_file_name(prefix),)) for robot, prefix in bases.sensors]
    named += [(robot, prefix, (motion_file_name(prefix, motion.name),)) for robot, prefix, motion in bases.motions]
    places = {}
    for robot, prefix, names in named:
        folder = robot_fmu_folder(fmu_dir, robot, prefix)
        for name in names:
            for inside in FMU_DIR_FOLDERS:      # ., native/, fmi3/, fmi3/native/
                places.setdefault(Path(fmu_dir) / inside / name, folder / inside / name)
    instances = {name: dataclasses.replace(spec, fmu=places[spec.fmu]) if spec.fmu in places else spec
                 for name, spec in scenario.instances.items()}
    return dataclasses.replace(scenario, instances=instances)
