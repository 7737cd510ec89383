"""What every scenario-running command shares: its options and exit codes; the options become, once,
the armcosim.application.run_options.RunOptions that the Python API uses as well."""
from __future__ import annotations

import argparse
import math
from pathlib import Path

from armcosim.application.process_exit import EXIT_BAD_INPUT, EXIT_RUN_FAILED  # noqa: F401 - the commands' exit codes
from armcosim.application.run_options import RunOptions
from armcosim.master.scenario import Override
from armcosim.study.settling_band import DEFAULT_BAND, check_band  # noqa: F401 - for the commands


def add_scenario_options(parser: argparse.ArgumentParser, scenario_file: bool = True) -> None:
    """Options shared by every command that runs a scenario (scenario_file: the positional SCENARIO too)."""
    if scenario_file:
        parser.add_argument("scenario", nargs="?", default=None, metavar="SCENARIO",
                            help="a scenario TOML file or SSP 1.0 package (.ssp), or the name of a shipped "
                                 "scenario (default: paper; `armcosim scenarios` lists them)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="override a value: INSTANCE.PARAMETER=VALUE (e.g. controller.variant=3, "
                             "'plant.q0[2]=0.5') or simulation.KEY=VALUE; repeatable; VALUE is TOML")
    parser.add_argument("--stop", type=float, metavar="SECONDS", help="stop time (simulation.stop_time)")
    parser.add_argument("--step", type=float, metavar="SECONDS",
                        help="communication step size (simulation.step_size)")
    parser.add_argument("--algorithm", choices=("gauss-seidel", "jacobi"),
                        help="master algorithm (simulation.algorithm; default from the scenario)")
    parser.add_argument("--fmu-dir", type=Path, default=None,
                        help="where bare FMU names of the scenario live and armcosim builds its FMUs "
                             "(default: fmus/ in an armcosim checkout, else the per-user cache "
                             "$XDG_CACHE_HOME/armcosim/fmus/VERSION)")
    parser.add_argument("--no-build", action="store_true",
                        help="do not build missing or outdated armcosim FMUs before running")
    parser.add_argument("--max-unpacked", type=positive_mib, metavar="MIB",
                        help="the most an FMU or SSP package may unpack to, in MiB (default: 1024; refused "
                             "beyond it, before anything is written)")
    parser.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                        help="show a progress bar (default: only on a terminal)")


def positive_mib(text: str) -> float:
    """--max-unpacked: a finite number of MiB > 0."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"{text!r}: give a number of MiB > 0")
    return value


def add_native_option(parser: argparse.ArgumentParser, robot_default: bool = False) -> None:
    """--native: the same study on the native (C) twins of armcosim's FMUs (armcosim.builder.native_twin);
    robot_default: the command's --robot runs them unasked (cli.native_default)."""
    parser.add_argument("--native", action="store_true",
                        help="run on the native (C) twins of armcosim's FMUs (fmus/native/, built when missing): "
                             "the same numbers, about 10 times faster per step" +
                             ("; --robot runs them by default when a C compiler is found" if robot_default else ""))


def add_output_options(parser: argparse.ArgumentParser) -> None:
    """What a run records and how it stores it."""
    parser.add_argument("--record", nargs="+", metavar="PATTERN",
                        help="record only these variables: names or patterns with * and ? "
                             "(e.g. 'plant.q*' 'controller.tau*'; simulation.record; default: every output)")
    parser.add_argument("--output-interval", type=float, metavar="SECONDS",
                        help="record a row every SECONDS, a whole number of steps (simulation.output_interval; "
                             "default: every step)")
    parser.add_argument("--format", choices=("csv", "mat"), default="csv",
                        help="result file: result.csv (default) or result.mat (MATLAB 5, compressed; "
                             "needs scipy: pip install scipy)")


def add_robot_options(parser: argparse.ArgumentParser, what: str) -> None:
    """--robot FILE.urdf, --joints NAME,NAME,... and --name PREFIX (docs/robots.md)."""
    from armcosim.builder.plants import PLANTS
    from armcosim.robots import SHIPPED as SHIPPED_ROBOTS

    parser.add_argument("--robot", type=Path, metavar="FILE.urdf",
                        help=what + f"; a shipped robot by name too ({', '.join(SHIPPED_ROBOTS)})")
    parser.add_argument("--joints", type=joint_names, metavar="NAME,NAME,...",
                        help="with --robot: the actuated joints (default: every revolute and prismatic joint "
                             "of the chain); the others are locked at 0")
    parser.add_argument("--name", metavar="PREFIX",
                        help="with --robot: the FMUs' name prefix (default: the robot's name in CamelCase)")
    parser.add_argument("--reference", type=Path, metavar="MOTION.csv",
                        help="with --robot: track this motion (joint waypoints, a recorded motion or tool poses; "
                             "docs/tasks.md) instead of the default sine")
    parser.add_argument("--tool", metavar="LINK",
                        help="with --reference: the link whose poses the motion gives (default: the chain's last)")
    parser.add_argument("--limits", metavar="KEY=VALUE,...",
                        help="with --reference: velocity, acceleration and jerk limits (rad/s, rad/s2, rad/s3) "
                             "over the motion file's, e.g. acceleration=4,jerk=40")
    parser.add_argument("--sensor", metavar="KEY=VALUE,...",
                        help="with --robot: joint sensors between plant and controller, e.g. "
                             "counts=4096,noise=1e-4,delay=1,seed=3 (velocity_filter=SECONDS too; docs/tasks.md)")
    parser.add_argument("--plant", choices=tuple(PLANTS), default=None,
                        help="with --robot: the plant's physics: the description's Newton-Euler model "
                             "(default) or the MuJoCo engine on the same description (PMujocoArm.fmu; "
                             "needs pip install 'armcosim[mujoco]'; docs/robots.md)")
    parser.add_argument("--xacro-arg", dest="xacro_args", action="append", type=xacro_argument, default=[],
                        metavar="NAME:=VALUE", help="with --robot FILE.xacro: an argument of the xacro file "
                                                    "(repeatable; docs/robot-model.md)")
    parser.add_argument("--package", dest="packages", action="append", type=package_folder, default=[],
                        metavar="NAME=DIR", help="with --robot FILE.xacro: the folder of a ROS package the file "
                                                 "finds ($(find NAME), package://NAME/; repeatable)")


def xacro_argument(text: str) -> tuple[str, str]:
    """--xacro-arg NAME:=VALUE."""
    name, separator, value = text.partition(":=")
    if not separator or not name.strip():
        raise argparse.ArgumentTypeError(f"{text!r}: give NAME:=VALUE")
    return name.strip(), value


def package_folder(text: str) -> tuple[str, Path]:
    """--package NAME=DIR, DIR an existing folder."""
    name, separator, folder = text.partition("=")
    if not separator or not name.strip() or not folder:
        raise argparse.ArgumentTypeError(f"{text!r}: give NAME=DIR")
    if not Path(folder).is_dir():
        raise argparse.ArgumentTypeError(f"{text!r}: {folder} is not a folder")
    return name.strip(), Path(folder)


def joint_names(text: str) -> list[str]:
    """--joints a,b,c: the names, none empty."""
    names = [name.strip() for name in text.split(",")]
    if not all(names):
        raise argparse.ArgumentTypeError(f"{text!r}: give joint names separated by commas, none empty")
    return names


def robot_words(args: argparse.Namespace) -> list[str]:
    """The robot options of a command (add_robot_options) as the words that give them again."""
    if args.robot is None:
        return []
    words = ["--robot", str(args.robot)]
    for option, flag in (("joints", "--joints"), ("name", "--name"), ("plant", "--plant"), ("reference", "--reference"),
                         ("tool", "--tool"), ("limits", "--limits"), ("sensor", "--sensor")):
        value = getattr(args, option)
        if value is not None:
            words += [flag, ",".join(value) if option == "joints" else str(value)]
    for name, value in args.xacro_args:
        words += ["--xacro-arg", f"{name}:={value}"]
    for name, folder in args.packages:
        words += ["--package", f"{name}={folder}"]
    return words


def check_robot_options(args: argparse.Namespace) -> None:
    """--joints and --name only with --robot."""
    from armcosim.master.scenario import ScenarioError

    for option, flag in (("joints", "--joints"), ("name", "--name"), ("reference", "--reference"),
                         ("sensor", "--sensor"), ("plant", "--plant"), ("xacro_args", "--xacro-arg"),
                         ("packages", "--package")):
        if getattr(args, option) and args.robot is None:
            raise ScenarioError(f"{flag} goes with --robot FILE.urdf")
    for option in ("tool", "limits"):
        if getattr(args, option) is not None and args.reference is None:
            raise ScenarioError(f"--{option} goes with --reference MOTION.csv")


def figure_kinds(text: str) -> tuple[str, ...]:
    """--figures: 'png', 'pdf', 'png,pdf' (in any order) or 'none' (no figures: the empty tuple)."""
    from armcosim.study.plot_sample import FIGURE_KINDS

    if text.strip() == "none":
        return ()
    kinds = {kind.strip() for kind in text.split(",")}
    if not kinds <= set(FIGURE_KINDS):
        raise argparse.ArgumentTypeError(f"{text!r}: give png, pdf, png,pdf or none")
    return tuple(kind for kind in FIGURE_KINDS if kind in kinds)


def run_options(args: argparse.Namespace) -> RunOptions:
    """The parsed options of a scenario-running command as the RunOptions the Python API uses too.

    `run --record 'plant.q*' paper`: --record takes every word up to the next option, so a last word
    that names a scenario (locations.is_scenario_word: no signal pattern does) is the scenario."""
    from armcosim.locations import is_scenario_word

    record, scenario = getattr(args, "record", None), getattr(args, "scenario", None)
    if record and scenario is None and len(record) > 1 and is_scenario_word(record[-1]):
        record, scenario = record[:-1], record[-1]
    return RunOptions(scenario=scenario, overrides=tuple(Override.parse(text) for text in args.overrides),
                      stop=args.stop, step=args.step, algorithm=args.algorithm,
                      record=tuple(record) if record else None,
                      output_interval=getattr(args, "output_interval", None), fmu_dir=args.fmu_dir,
                      build=not args.no_build, native=getattr(args, "native", False),
                      robot=getattr(args, "robot", None),
                      joints=tuple(args.joints) if getattr(args, "joints", None) else None,
                      robot_name=getattr(args, "name", None), reference=getattr(args, "reference", None),
                      tool=getattr(args, "tool", None), limits=reference_limits(args), sensor=sensor_settings(args),
                      plant=getattr(args, "plant", None), xacro_args=tuple(getattr(args, "xacro_args", ())),
                      packages=tuple(getattr(args, "packages", ())))


def sensor_settings(args: argparse.Namespace) -> tuple[tuple[str, float], ...] | None:
    """--sensor as (key, value) pairs (ScenarioError when malformed), None without it."""
    if getattr(args, "sensor", None) is None:
        return None
    from armcosim.tasks.sensor import parse_sensor

    return tuple(parse_sensor(args.sensor).items())


def reference_limits(args: argparse.Namespace) -> tuple[tuple[str, float], ...]:
    """--limits as (key, value) pairs; refused (ScenarioError) when malformed."""
    if getattr(args, "limits", None) is None:     # the common case: no import of the motion code (a robot model)
        return ()
    from armcosim.master.scenario import ScenarioError
    from armcosim.tasks.limits import MotionError, parse_limits

    try:
        return tuple(parse_limits(args.limits).items())
    except MotionError as error:
        raise ScenarioError(str(error)) from None


def fmu_dir(args: argparse.Namespace) -> Path:
    """--fmu-dir, or its default (RunOptions.fmu_directory)."""
    return RunOptions(fmu_dir=args.fmu_dir).fmu_directory()



def checked_run(args: argparse.Namespace):
    """The command's options made, once, into the run it asks for (RunOptions.check: a CheckedRun)."""
    return run_options(args).check()
