"""The `armcosim` command line: build the FMUs, run a scenario, and the commands built on them."""
from __future__ import annotations

import argparse
import importlib
import logging
import sys
from pathlib import Path

from orchestrator import __version__

DEFAULT_SCENARIO = Path("scenarios/paper.toml")
EXIT_BAD_INPUT = 2
EXIT_RUN_FAILED = 1
#: Modules that each add one subcommand through register(commands: argparse._SubParsersAction).
#: They keep heavy imports inside their handlers so that `armcosim --help` stays fast.
COMMAND_MODULES: tuple[str, ...] = (
    "orchestrator.ssp",
    "orchestrator.describe",
    "orchestrator.reproduce",
    "orchestrator.sweep",
)


def add_scenario_options(parser: argparse.ArgumentParser, scenario_file: bool = True) -> None:
    """Options shared by every command that runs a scenario (scenario_file: the positional SCENARIO too)."""
    if scenario_file:
        parser.add_argument("scenario", nargs="?", type=Path, default=DEFAULT_SCENARIO,
                            help=f"scenario TOML file (default: {DEFAULT_SCENARIO})")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="override a value: INSTANCE.PARAMETER=VALUE (e.g. controller.variant=3, "
                             "plant.q0[2]=0.5) or simulation.KEY=VALUE; repeatable; VALUE is TOML")
    parser.add_argument("--stop", type=float, metavar="SECONDS", help="stop time (simulation.stop_time)")
    parser.add_argument("--step", type=float, metavar="SECONDS",
                        help="communication step size (simulation.step_size)")
    parser.add_argument("--algorithm", choices=("gauss-seidel", "jacobi"),
                        help="master algorithm (simulation.algorithm; default from the scenario)")
    parser.add_argument("--fmu-dir", type=Path, default=Path("fmus"),
                        help="where bare FMU names of the scenario live and `build` writes (default: fmus)")
    parser.add_argument("--no-build", action="store_true",
                        help="do not build missing or outdated armcosim FMUs before running")
    parser.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                        help="show a progress bar (default: only on a terminal)")


def prepare_scenario(args: argparse.Namespace):
    """Load the scenario, apply --set/--stop/--step/--algorithm, build our FMUs, check everything."""
    from orchestrator.fmu_build import RECIPES, ensure_built
    from orchestrator.scenario import load_scenario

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


def run_scenario(scenario, show_progress: bool | None, label: str = "", master=None):
    """Run one co-simulation with an optional progress bar; return the Result.

    Pass a Master made from the scenario to read what it knows after the run (parameter values)."""
    from tqdm import tqdm

    from orchestrator.master import Master

    master = master or Master(scenario)
    with tqdm(total=scenario.step_count, unit="step", desc=label or scenario.name, disable=not show_progress
              if show_progress is not None else None, leave=False, file=sys.stderr) as bar:
        return master.run(progress=bar.update)


def command_build(args: argparse.Namespace) -> int:
    from orchestrator.fmu_build import ensure_built

    for path, rebuilt in ensure_built(args.fmu_dir, force=args.force):
        print(f"{'built' if rebuilt else 'up to date'}: {path}")
    return 0


def command_run(args: argparse.Namespace) -> int:
    from orchestrator.master import CoSimulationError, Master
    from orchestrator.run_record import run_record, write_run_record

    scenario = prepare_scenario(args)
    out_dir = args.out or Path("results") / scenario.name
    master = Master(scenario)
    try:
        result = run_scenario(scenario, args.progress, master=master)
    except CoSimulationError as error:
        # Keep what was computed: result.csv up to the last good communication point, and run.json
        # saying it is partial, why, and with what inputs and software.
        rows = error.result.rows
        kept = f"partial results ({rows} rows, up to t = {error.result.times[-1]:.9g} s) in " \
               f"{error.result.write_csv(out_dir / 'result.csv')}" if rows else "no results recorded"
        record = write_run_record(out_dir / "run.json", run_record(scenario, master.parameters_used(),
                                                                   error.result, error))
        print(f"error: {error}\n{kept}; run record in {record}", file=sys.stderr)
        # An FMU that refused its parameters at initialisation is bad input, refused before any step.
        return EXIT_BAD_INPUT if error.stage == "initialisation" else EXIT_RUN_FAILED
    path = result.write_csv(out_dir / "result.csv")
    write_run_record(out_dir / "run.json", run_record(scenario, master.parameters_used(), result))
    from orchestrator.figures import write_figures          # matplotlib: only once there is something to draw
    from orchestrator.metrics import joint_metrics, metrics_table

    print(f"{scenario.name}: {scenario.step_count} steps of {scenario.step_size:g} s, {scenario.algorithm}; "
          f"results in {path}")
    try:
        metrics = joint_metrics(result, band=args.band)
    except KeyError as missing:
        print(f"no tracking table: {missing}")
        return 0
    print(metrics_table(metrics, scenario.stop_time, args.band))
    for figure in write_figures(result, out_dir):
        print(f"figure: {figure}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="armcosim",
        description="Co-simulate the paper's adaptive FO-NFTSM controller with AFSMDO observer against a "
                    "two-link manipulator, as separate FMI 2.0 co-simulation FMUs stepped by an fmpy master.")
    parser.add_argument("--version", action="version", version=f"armcosim {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    build = commands.add_parser("build", help="build the FMUs into the FMU directory",
                                description="Build TwoLinkArm.fmu, FoNftsmController.fmu and SineTrajectory.fmu "
                                            "with pythonfmu, only those missing or older than their sources.")
    build.add_argument("--fmu-dir", type=Path, default=Path("fmus"), help="output directory (default: fmus)")
    build.add_argument("--force", action="store_true", help="rebuild even when up to date")
    build.set_defaults(handler=command_build)

    run = commands.add_parser("run", help="run a scenario and write result.csv, a table and figures",
                              description="Run a scenario (default: the paper's Section V with controller 1), "
                                          "print RMSE, settling time, peak torque and observer error per joint, "
                                          "and write result.csv and PNG figures.")
    add_scenario_options(run)
    run.add_argument("--out", type=Path, help="output directory (default: results/SCENARIO_NAME)")
    run.add_argument("--band", type=float, default=0.02,
                     help="settling band on |e| in rad (default: 0.02)")
    run.set_defaults(handler=command_run)
    for module in COMMAND_MODULES:
        importlib.import_module(module).register(commands)
    return parser


def main(argv: list[str] | None = None) -> int:
    from orchestrator.scenario import ScenarioError

    logging.basicConfig(format="%(message)s", level=logging.WARNING, stream=sys.stderr)
    args = build_parser().parse_args(argv)
    try:
        return args.handler(args)
    except ScenarioError as error:
        print(f"error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT


def console_main() -> None:
    """The `armcosim` console script: main(), then an exit that cannot crash in pythonfmu's finalizers."""
    from orchestrator.process_exit import exit_process

    exit_process(main())


if __name__ == "__main__":
    console_main()
