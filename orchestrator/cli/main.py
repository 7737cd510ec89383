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
    from armcosim.master.cosimulation import CoSimulationError, Master, RunInterrupted
    from armcosim.master.interrupt import exit_code, requested, signal_name
    from armcosim.master.output_folder import OutputFolder
    from armcosim.master.progress import run_with_progress
    from armcosim.master.result import ResultWriter, csv_size
    from armcosim.master.run_record import record_and_say, run_record
    from armcosim.study.figures import FIGURE_FILES, PlotSample
    from armcosim.study.metrics import MetricsAccumulator, TrackedJoint

    scenario = prepare_scenario(args)
    out_dir = args.out or Path("results") / scenario.name
    master = Master(scenario)
    rows, names = scenario.step_count + 1, master.record_names
    with OutputFolder(out_dir, csv_size(rows, len(names)), ("result.csv", "run.json", *FIGURE_FILES)) as folder:
        # The rows stream into result.csv, the tracking metrics and the figures' sample as the run goes.
        writer = ResultWriter(folder.claim("result.csv"), names, master.text_names)
        sample = PlotSample(names, rows)
        metrics: MetricsAccumulator | str | None = None
        if not scenario.tracking:
            metrics = "no tracking table: the scenario names no tracked signals ([tracking] joints, docs/scenarios.md)"
        else:
            joints = tuple(TrackedJoint(**{key: scenario.signal(ref) for key, ref in joint.items()})
                           for joint in scenario.tracking)
            try:
                metrics = MetricsAccumulator(names, band=args.band, joints=joints)
            except KeyError as missing:
                metrics = f"no tracking table: {missing}"
        sinks = [writer, sample] + ([metrics] if isinstance(metrics, MetricsAccumulator) else [])
        try:
            summary = run_with_progress(master, args.progress, scenario.name, sinks)
        except CoSimulationError as error:
            # Keep what was computed: result.csv up to the last good communication point (whole rows),
            # and run.json saying it is partial or interrupted, why, and with what inputs and software.
            kept = writer.abort()
            _, record = record_and_say(folder.claim("run.json"), run_record(
                scenario, master.parameters_used(), error.result, error))
            if isinstance(error, RunInterrupted):
                kept_text = f"{error.result.rows} rows in {kept}" if kept else "no results recorded"
                print(f"{scenario.name}: {error}; {kept_text}; {record}", file=sys.stderr)
                return exit_code(error.signal)
            rows_kept = f"partial results: {error.result.rows} rows up to t = {error.result.last_time:.9g} s in " \
                        f"{kept}" if kept else "no results recorded"
            print(f"error: {error}\n{rows_kept}; {record}", file=sys.stderr)
            # An FMU that refused its parameters at initialisation is bad input, refused before any step.
            return EXIT_BAD_INPUT if error.stage == "initialisation" else EXIT_RUN_FAILED
        except BaseException:
            writer.discard()
            raise
        path = writer.close()
        written, record = record_and_say(folder.claim("run.json"), run_record(scenario, master.parameters_used(),
                                                                             summary))
        if not written:
            print(f"error: {record} (results complete in {path})", file=sys.stderr)
            return EXIT_RUN_FAILED
        print(f"{scenario.name}: {scenario.step_count} steps of {scenario.step_size:g} s, {scenario.algorithm}; "
              f"results in {path}")
        if summary.terminated:
            print(f"{summary.ended_by}: {summary.rows} rows, up to t = {summary.last_time:.9g} s")
        if not isinstance(metrics, MetricsAccumulator):
            print(metrics)
            return 0
        from armcosim.study.figures import write_figures      # matplotlib: only once there is something to draw
        from armcosim.study.metrics import metrics_table

        try:
            table = metrics_table(metrics.metrics(), scenario.stop_time, args.band)
        except ValueError as problem:      # a sampled_error that is no sample of the error
            print(f"no tracking table: {problem}")
            return 0
        print(table)
        if requested() is not None:
            print(f"interrupted by {signal_name(requested())} after the run: figures not drawn", file=sys.stderr)
            return exit_code(requested())
        for name in FIGURE_FILES:
            folder.claim(name)
        try:
            figures = write_figures(sample.result, out_dir, joints=sample.joints(joints))
        except KeyError as missing:        # the figures draw the reference, measurement, torque and observer
            print(f"no figures: {missing}")
            figures = []
        except OSError as error:
            print(f"error: writing the figures into {out_dir} failed: {error.strerror or error}", file=sys.stderr)
            return EXIT_RUN_FAILED
        for figure in figures:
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

    from armcosim.master.interrupt import exit_code, requested, signal_name, stop_on_signals

    logging.basicConfig(format="%(message)s", level=logging.WARNING, stream=sys.stderr)
    args = build_parser().parse_args(argv)
    # From here on SIGINT and SIGTERM only ask to stop: the commands stop at the next communication
    # point or between their steps, keep what is done, and exit with 130 or 143.
    with stop_on_signals():
        try:
            code = args.handler(args)
        except ScenarioError as error:
            print(f"error: {error}", file=sys.stderr)
            code = EXIT_BAD_INPUT
        if requested() is not None and code == 0:
            print(f"interrupted by {signal_name(requested())}", file=sys.stderr)
            code = exit_code(requested())
        return code


def console_main() -> None:
    """The `armcosim` console script: main(), then an exit that cannot crash in pythonfmu's finalizers."""
    from armcosim.master.process_exit import exit_process

    exit_process(main())


if __name__ == "__main__":
    console_main()
