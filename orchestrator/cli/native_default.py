"""`run --robot FILE` on the robot's native (C) FMUs by default, the Python FMUs one flag away.

A robot's pythonfmu FMUs run a 6-joint arm near real time; its native twins compute the same bits
(docs/native-fmus.md) about a hundred times faster and build in seconds. So `run --robot` takes the
twins whenever they can be built here (a C compiler; for `--plant mujoco`, the mujoco package's
libmujoco and headers too), and warns once, on stderr, why it runs the Python FMUs when they cannot.
`--python-fmus` asks for the Python FMUs, `--native` for the twins (an error when they cannot be built).
"""
from __future__ import annotations

import argparse
import logging

LOG = logging.getLogger("armcosim.cli")


def add_python_fmus_option(parser: argparse.ArgumentParser) -> None:
    """--python-fmus: with --robot, the robot's pythonfmu FMUs instead of their native twins."""
    parser.add_argument("--python-fmus", action="store_true",
                        help="with --robot: run the robot's Python (pythonfmu) FMUs instead of their native C "
                             "twins, which --robot runs by default when a C compiler is found (the same numbers)")


def why_not_native(plant: str | None) -> str | None:
    """Why the robot's native FMUs cannot be built here (None: they can)."""
    from armcosim.builder.native import NativeBuildError, require_tools
    from armcosim.builder.robot_native import check_native_plant

    try:
        require_tools()
        check_native_plant(plant)
    except NativeBuildError as problem:
        return str(problem)
    return None


def choose_robot_fmus(args: argparse.Namespace) -> None:
    """Set args.native for `run`: --native and --python-fmus as given, else the native twins for
    --robot where they can be built (a warning once, on stderr, when they cannot)."""
    from armcosim.master.scenario import ScenarioError

    if args.python_fmus and args.native:
        raise ScenarioError("--native and --python-fmus: give one (--robot runs the native FMUs by default)")
    if args.python_fmus and args.robot is None:
        raise ScenarioError("--python-fmus goes with --robot (a scenario names its FMUs; --native swaps in the "
                            "native twins)")
    if args.native or args.python_fmus or args.robot is None:
        return
    problem = why_not_native(getattr(args, "plant", None))
    if problem is None:
        args.native = True
    else:
        LOG.warning("running the robot's Python FMUs, not their native twins: %s (--python-fmus chooses the Python "
                    "FMUs without this warning)", problem)
