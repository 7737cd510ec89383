"""`armcosim reproduce`: Section V of the paper through the FMUs, Table 1 and Figures 2 to 7 side by side.

Runs controllers 1 to 4 (controller FMU parameter `variant`) on the scenario, each as its own
co-simulation through orchestrator.master.Master, and writes into the output folder:
controllerN_result.csv (every recorded FMU output of run N) and controllerN_run.json (its
run record: parameters the FMUs reported, software versions), table1.csv and table1.md, the figures
fig2..fig7 and report.md. Every number is computed from the recorded FMU outputs.
"""
from __future__ import annotations

import argparse
import math
import shlex
import sys
from pathlib import Path

from orchestrator.cli import (DEFAULT_SCENARIO, EXIT_BAD_INPUT, EXIT_RUN_FAILED, add_scenario_options,
                              prepare_scenario, run_scenario)

CONTROLLER_VARIANTS = (1, 2, 3, 4)
DEFAULT_OUT = Path("results/reproduction")
TRANSIENT = 2.0            # s; RMSE after the transient and chattering use t > TRANSIENT (Table 1 settles by 1.5 s)
OBSERVER_TRANSIENT = 1.0   # s; the AFSMDO's fixed-time transient is over well before 1 s at h = 1 ms


def register(commands: argparse._SubParsersAction) -> None:
    parser = commands.add_parser(
        "reproduce", help="run controllers 1-4 and write Table 1, Figures 2-7 and a report",
        description="Reproduce Section V of the paper: run controllers 1, 2, 3 and 4 through the FMU "
                    "co-simulation (each its own run), then write table1.csv, table1.md, the PNG figures "
                    "fig2..fig7, every run's result CSV and report.md into the output folder, and print the table.")
    add_scenario_options(parser)
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help=f"output directory (default: {DEFAULT_OUT})")
    parser.add_argument("--band", type=float, default=0.02, help="settling band on |e| in rad (default: 0.02)")
    parser.set_defaults(handler=command_reproduce)


def _check_arguments(args: argparse.Namespace) -> None:
    from orchestrator.scenario import ScenarioError

    if not (math.isfinite(args.band) and args.band > 0):
        raise ScenarioError(f"--band {args.band!r}: the settling band must be a finite number > 0 rad")
    for assignment in args.overrides:
        if assignment.partition("=")[0].strip() == "controller.variant":
            raise ScenarioError(f"--set {assignment!r}: reproduce runs controller.variant = "
                                f"{', '.join(map(str, CONTROLLER_VARIANTS))} itself; use `armcosim run` for one "
                                "controller")


def command_line(args: argparse.Namespace) -> str:
    """The armcosim command that regenerates this reproduction."""
    words = ["armcosim", "reproduce"]
    if args.scenario != DEFAULT_SCENARIO:
        words.append(str(args.scenario))
    for assignment in args.overrides:
        words += ["--set", assignment]
    for option, value in (("--stop", args.stop), ("--step", args.step), ("--algorithm", args.algorithm)):
        if value is not None:
            words += [option, str(value)]
    if args.fmu_dir != Path("fmus"):
        words += ["--fmu-dir", str(args.fmu_dir)]
    if args.band != 0.02:
        words += ["--band", str(args.band)]
    words += ["--out", str(args.out)]
    return shlex.join(words)


def command_reproduce(args: argparse.Namespace) -> int:
    from orchestrator.master import CoSimulationError, Master
    from orchestrator.paper_figures import write_paper_figures
    from orchestrator.paper_report import write_report
    from orchestrator.paper_table import build_table1
    from orchestrator.run_record import run_record, write_run_record

    from orchestrator.scenario import ScenarioError

    _check_arguments(args)
    scenario = prepare_scenario(args)
    if scenario.stop_time <= TRANSIENT:
        raise ScenarioError(f"simulation.stop_time = {scenario.stop_time!r}: reproduce measures the RMSE and the "
                            f"chattering for t > {TRANSIENT:g} s, so the stop time must be > {TRANSIENT:g} s")
    runs = {variant: scenario.with_overrides([f"controller.variant={variant}"]) for variant in CONTROLLER_VARIANTS}
    masters = {variant: Master(run) for variant, run in runs.items()}   # every check before the first run
    out_dir: Path = args.out
    out_dir.mkdir(parents=True, exist_ok=True)
    results, result_files = {}, {}
    for variant, run in runs.items():
        path = out_dir / f"controller{variant}_result.csv"
        record = out_dir / f"controller{variant}_run.json"
        try:
            result = run_scenario(run, args.progress, label=f"controller {variant}", master=masters[variant])
        except CoSimulationError as error:
            kept = f"partial results ({error.result.rows} rows) in {error.result.write_csv(path)}" \
                if error.result.rows else "no results recorded"
            write_run_record(record, run_record(run, masters[variant].parameters_used(), error.result, error,
                                                result_file=path.name))
            print(f"error: controller {variant}: {error}\n{kept}; run record in {record}", file=sys.stderr)
            return EXIT_BAD_INPUT if error.stage == "initialisation" else EXIT_RUN_FAILED
        results[variant], result_files[variant] = result, result.write_csv(path)
        write_run_record(record, run_record(run, masters[variant].parameters_used(), result, result_file=path.name))
        print(f"controller {variant}: {run.step_count} steps of {run.step_size:g} s, {run.algorithm}; "
              f"results in {path}", file=sys.stderr)
    table = build_table1(results, band=args.band, stop_time=scenario.stop_time, transient=TRANSIENT,
                         observer_transient=OBSERVER_TRANSIENT)
    table.write_csv(out_dir / "table1.csv")
    (out_dir / "table1.md").write_text(table.to_markdown() + "\n")
    figures = write_paper_figures(results, out_dir)
    reported = {variant: master.parameters_used() for variant, master in masters.items()}
    report = write_report(out_dir / "report.md", scenario, table, results, reported, figures, command_line(args),
                          result_files)
    print(f"wrote {out_dir / 'table1.csv'}, {out_dir / 'table1.md'}, {report} and {len(figures)} figures "
          f"({', '.join(figure.name for figure in figures)}) in {out_dir}")
    print(table.to_text())
    return 0
