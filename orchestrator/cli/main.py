"""The `armcosim` command line: build the FMUs, run a scenario, and the commands built on them."""
from __future__ import annotations

import argparse
import importlib
import logging
import sys
from pathlib import Path

from armcosim import __version__
from armcosim.cli.options import DEFAULT_FMU_DIR, EXIT_BAD_INPUT, EXIT_RUN_FAILED, add_scenario_options, prepare_scenario

#: Modules that each add one subcommand through register(commands: argparse._SubParsersAction).
#: They keep heavy imports inside their handlers so that `armcosim --help` stays fast.
COMMAND_MODULES: tuple[str, ...] = (
    "armcosim.cli.interop",
    "armcosim.cli.reproduce",
    "armcosim.cli.sweep",
)


def command_build(args: argparse.Namespace) -> int:
    from armcosim.build.pythonfmu_build import ensure_built

    for path, rebuilt in ensure_built(args.fmu_dir, force=args.force):
        print(f"{'built' if rebuilt else 'up to date'}: {path}")
    return 0


def command_run(args: argparse.Namespace) -> int:
    from armcosim.master.cosimulation import Master
    from armcosim.study.figure_process import FigureProcess

    scenario = prepare_scenario(args)
    out_dir = args.out or Path("results") / scenario.name
    master = Master(scenario)
    figures = FigureProcess()          # matplotlib loads there while the co-simulation runs here
    try:
        return _run_and_report(args, scenario, master, out_dir, figures)
    finally:
        figures.close()


def _run_and_report(args: argparse.Namespace, scenario, master, out_dir: Path, figures) -> int:
    """Run, write result.csv and run.json, print the table; the figures come from `figures`."""
    from armcosim.master.cosimulation import CoSimulationError
    from armcosim.master.progress import run_with_progress
    from armcosim.master.run_record import run_record, write_run_record
    from armcosim.study.metrics import TrackedJoint, joint_metrics, metrics_table

    try:
        result = run_with_progress(master, args.progress, scenario.name)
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
    no_table, metrics, joints = None, None, ()
    if not scenario.tracking:
        no_table = "the scenario names no tracked signals ([tracking] joints, docs/scenarios.md)"
    else:
        joints = tuple(TrackedJoint(**{key: scenario.signal(ref) for key, ref in joint.items()})
                       for joint in scenario.tracking)
        try:
            metrics = joint_metrics(result, band=args.band, joints=joints)
        except (KeyError, ValueError) as missing:  # ValueError: a sampled_error that is no sample of the error
            no_table = str(missing)
    if metrics is not None:
        figures.draw(result, out_dir, joints=joints)      # drawn there while result.csv is written here
    path = result.write_csv(out_dir / "result.csv")
    write_run_record(out_dir / "run.json", run_record(scenario, master.parameters_used(), result))
    print(f"{scenario.name}: {scenario.step_count} steps of {scenario.step_size:g} s, {scenario.algorithm}; "
          f"results in {path}")
    if result.terminated:
        print(f"{result.ended_by}: {result.rows} rows, up to t = {result.times[-1]:.9g} s")
    if metrics is None:
        print(f"no tracking table: {no_table}")
        return 0
    print(metrics_table(metrics, scenario.stop_time, args.band))
    try:
        drawn = figures.wait()
    except KeyError as missing:        # the figures draw the reference, measurement, torque and observer
        print(f"no figures: {missing}")
        drawn = []
    for figure in drawn:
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
    build.add_argument("--fmu-dir", type=Path, default=DEFAULT_FMU_DIR, help=f"output directory (default: {DEFAULT_FMU_DIR})")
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
    from armcosim.master.scenario import ScenarioError

    logging.basicConfig(format="%(message)s", level=logging.WARNING, stream=sys.stderr)
    args = build_parser().parse_args(argv)
    try:
        return args.handler(args)
    except ScenarioError as error:
        print(f"error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT


def console_main() -> None:
    """The `armcosim` console script: main(), then an exit that cannot crash in pythonfmu's finalizers."""
    from armcosim.master.process_exit import exit_process

    exit_process(main())


if __name__ == "__main__":
    console_main()
