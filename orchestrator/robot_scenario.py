"""The default tracking scenario of a robot description, as the generated scenario base "robot".

A scenario file that says

    base = "robot"
    [robot]
    description = "ur5e"          # a shipped robot (armcosim.robots), or a URDF file beside the scenario
    joints = ["shoulder_pan_joint", ...]   # optional: the actuated joints (default: every movable one)
    name = "Ur5e"                 # optional: the FMUs' name prefix (default: from <robot name>)

runs the robot's three FMUs (armcosim.builder.robot_fmus) wired for its n joints: the controller
first, then the plant and the trajectory at 1 ms for 10 s, every default in the FMUs (docs/robots.md),
and a tracking table row per joint; the file states only what differs (gains, stop time, ...).
`armcosim run --robot FILE.urdf` runs that base alone.
"""
from __future__ import annotations

from pathlib import Path
from typing import Sequence

from armcosim.builder.robot_fmus import check_prefix, check_robot_names, robot_file_names, robot_prefix
from armcosim.master.scenario import GeneratedBase, ScenarioError, shown
from armcosim.robot_model.description import RobotDescription, RobotDescriptionError, load_urdf
from armcosim.robots import SHIPPED, shipped_robot

ROBOT_BASE = "robot"
_ROBOT_KEYS = ("description", "joints", "name")


def robot_scenario_data(prefix: str, n: int) -> dict:
    """The scenario data (as a scenario file's TOML) of a robot's FMUs named by prefix, n joints."""
    arm, controller, trajectory = robot_file_names(prefix)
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
        robot, prefix = self.load(robot_file(table["description"], path, f"{path}: robot.description"), joints,
                                  table.get("name"), path)
        return robot_scenario_data(prefix, robot.n), data

    def load(self, file: Path, joints: Sequence[str] | None, name: object, where: object) -> tuple[RobotDescription, str]:
        """Read a URDF file (refusals as ScenarioError naming the element) and remember it with its prefix."""
        try:
            robot = load_urdf(Path(file), joints)
            check_robot_names(robot)
            prefix = check_prefix(robot_prefix(robot.name) if name is None else name if isinstance(name, str) else repr(name))
        except (RobotDescriptionError, ValueError, LookupError) as error:   # LookupError: an unknown encoding
            message = str(error)          # load_urdf names the file itself where the whole file is at fault
            raise ScenarioError(message if message.startswith(f"{where}: ") else f"{where}: {message}") from None
        self.robots.append((robot, prefix))
        return robot, prefix


def robot_run_data(given: Path, joints: Sequence[str] | None, name: str | None) -> dict:
    """The data of `armcosim run --robot FILE [--joints ...] [--name P]`: the robot base alone
    (FILE a URDF file or a shipped robot's name)."""
    table: dict = {"description": str(robot_file(str(given), Path.cwd() / "run", "--robot").resolve())}
    if joints is not None:
        table["joints"] = list(joints)
    if name is not None:
        table["name"] = name
    return {"base": ROBOT_BASE, "robot": table}
