"""What every scenario-running command shares: its options, the exit codes, preparing the scenario."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from armcosim.master.process_exit import EXIT_BAD_INPUT, EXIT_RUN_FAILED  # noqa: F401 - the commands' exit codes

DEFAULT_SCENARIO = Path("scenarios/paper.toml")
DEFAULT_FMU_DIR = Path("fmus")


def add_scenario_options(parser: argparse.ArgumentParser, scenario_file: bool = True) -> None:
    """Options shared by every command that runs a scenario (scenario_file: the positional SCENARIO too)."""
    if scenario_file:
        parser.add_argument("scenario", nargs="?", type=Path, default=DEFAULT_SCENARIO,
                            help=f"scenario TOML file or SSP 1.0 package (.ssp) (default: {DEFAULT_SCENARIO})")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="override a value: INSTANCE.PARAMETER=VALUE (e.g. controller.variant=3, "
                             "plant.q0[2]=0.5) or simulation.KEY=VALUE; repeatable; VALUE is TOML")
    parser.add_argument("--stop", type=float, metavar="SECONDS", help="stop time (simulation.stop_time)")
    parser.add_argument("--step", type=float, metavar="SECONDS",
                        help="communication step size (simulation.step_size)")
    parser.add_argument("--algorithm", choices=("gauss-seidel", "jacobi"),
                        help="master algorithm (simulation.algorithm; default from the scenario)")
    parser.add_argument("--fmu-dir", type=Path, default=DEFAULT_FMU_DIR,
                        help=f"where bare FMU names of the scenario live and `build` writes (default: {DEFAULT_FMU_DIR})")
    parser.add_argument("--no-build", action="store_true",
                        help="do not build missing or outdated armcosim FMUs before running")
    parser.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                        help="show a progress bar (default: only on a terminal)")


def prepare_scenario(args: argparse.Namespace):
    """Load the scenario, apply --set/--stop/--step/--algorithm, build our FMUs, check everything."""
    from armcosim.build.pythonfmu_build import ensure_built
    from armcosim.build.recipes import RECIPES
    from armcosim.master.scenario import load_scenario

    if args.scenario.suffix.lower() == ".ssp":        # an SSP 1.0 package, ours or another tool's
        from armcosim.interop.ssp_import import load_ssp

        scenario = load_ssp(args.scenario, fmu_dir=args.fmu_dir, step_size=args.step)
    else:
        scenario = load_scenario(args.scenario, fmu_dir=args.fmu_dir)
    overrides = list(args.overrides)
    for key, value in (("stop_time", args.stop), ("step_size", args.step)):
        if value is not None:
            overrides.append(f"simulation.{key}={value!r}")
    if args.algorithm:
        overrides.append(f'simulation.algorithm="{args.algorithm}"')
    scenario = scenario.with_overrides(overrides)
    scenario.check()
    if not args.no_build:
        ours = sorted({spec.fmu.name for spec in scenario.instances.values()
                       if spec.fmu.name in RECIPES and spec.fmu.parent == args.fmu_dir})
        for path, rebuilt in ensure_built(args.fmu_dir, ours):
            if rebuilt:
                print(f"built {path}", file=sys.stderr)
    return scenario
