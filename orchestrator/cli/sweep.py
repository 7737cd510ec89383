"""`armcosim sweep`: the command line of parameter and Monte Carlo sweeps (armcosim.sweeps)."""
from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from armcosim.cli.options import add_native_option, add_scenario_options, run_options


def command_sweep(args: argparse.Namespace) -> int:
    import sys

    from armcosim.master.interrupt import exit_code, stop_on_signals
    from armcosim.application.process_exit import EXIT_RUN_FAILED
    from armcosim.sweeps.runner import OutputFailed, SchedulerLost, SweepInterrupted, run_sweep
    from armcosim.locations import RESULTS_DIR, resolve_scenario, safe_folder_name
    from armcosim.sweeps.spec import SweepError, load_sweep

    if args.robot is not None or args.plant is not None:
        given = " ".join(f"--{name} {value}" for name, value in (("robot", args.robot), ("plant", args.plant))
                         if value is not None)
        raise SweepError(f"{given}: a sweep runs the robot and plant of its sweep file's base scenario "
                         "([sweep] scenario); the Panda on MuJoCo is the shipped sweep "
                         "`armcosim sweep montecarlo-panda-mujoco` (docs/robots.md); for another robot, "
                         "copy it and set scenario to your robot's scenario (docs/sweeps.md)")
    spec = load_sweep(resolve_scenario(args.sweep, "sweep"))
    if args.samples is not None:
        spec = spec.with_samples(args.samples)
    options = run_options(args)          # the sweep's base: its file's scenario, [set], then --set
    clashing = sorted({override.key for override in options.overrides} & set(spec.varied_keys))
    if clashing:
        raise SweepError(f"--set {', '.join(clashing)}: {args.sweep} varies these, so a fixed value would be "
                         "overwritten in every run; change the sweep file instead")
    checked = dataclasses.replace(options, scenario=spec.scenario,
                                  overrides=(*spec.fixed_overrides(), *options.overrides)).check()
    base = checked.scenario
    out_dir = args.out or RESULTS_DIR / safe_folder_name(spec.name)
    try:
        with stop_on_signals():     # from here a signal stops the sweep after the runs executing, keeping runs.csv
            outcomes = run_sweep(spec, base, out_dir, args.workers, args.scheduler, args.save_results, args.progress,
                                 sweep_command(args, options, out_dir))
    except SweepInterrupted as stop:
        print(f"{spec.name}: {stop}; runs.csv holds the {_finished(out_dir)} runs finished, in "
              f"{out_dir / 'runs.csv'}", file=sys.stderr)
        return exit_code(stop.signal)
    except (SchedulerLost, OutputFailed) as lost:
        print(f"error: {spec.name}: {lost}; runs.csv holds the {_finished(out_dir)} runs finished, in "
              f"{out_dir / 'runs.csv'}", file=sys.stderr)
        return EXIT_RUN_FAILED
    from armcosim.latest_link import point_latest
    from armcosim.sweeps.joints import joint_numbers
    from armcosim.sweeps.summary import summary_table

    point_latest(out_dir)

    failed = [outcome for outcome in outcomes if not outcome.ok]
    print(f"{spec.name}: {len(outcomes)} runs of {base.name} ({base.stop_time - base.start_time:g} s at "
          f"{base.step_size:g} s), {len(outcomes) - len(failed)} ok, {len(failed)} failed; results in {out_dir}")
    joints = joint_numbers(base)
    print(summary_table(spec, outcomes, joints))
    if spec.error_bound is not None:
        from armcosim.sweeps.montecarlo import montecarlo_table

        print(montecarlo_table(spec, outcomes, joints))
    for outcome in failed[:5]:
        print(f"  run {outcome.run.index} failed: {outcome.error}")
    if len(failed) > 5:
        print(f"  ... and {len(failed) - 5} more (see runs.csv)")
    return EXIT_RUN_FAILED if failed else 0


def sweep_command(args: argparse.Namespace, options, out_dir: Path) -> list[str]:
    """The `armcosim sweep` command that makes this sweep folder again (--workers and --scheduler
    left out: they change where the runs go, not what they give); options: the command's RunOptions."""
    words = ["armcosim", "sweep", str(args.sweep)]
    if args.samples is not None:
        words += ["--samples", str(args.samples)]
    for override in options.all_overrides():
        words += ["--set", override.text]
    if args.fmu_dir is not None:
        words += ["--fmu-dir", str(args.fmu_dir)]
    words += ["--native"] if args.native else []
    words += ["--save-results"] if args.save_results else []
    return words + ["--out", str(out_dir)]


def _finished(out_dir: Path) -> int:
    """Rows of runs.csv (one per finished run)."""
    import csv

    try:
        with (out_dir / "runs.csv").open(newline="") as handle:
            return max(0, sum(1 for _ in csv.reader(handle)) - 1)
    except OSError:
        return 0


def register(commands) -> None:
    sweep = commands.add_parser(
        "sweep", help="run a parameter / Monte Carlo sweep on Dask and write runs.csv and plots",
        description="Run every co-simulation of a sweep file (a base scenario, [grid] lists and [random] "
                    "draws) in Dask worker processes and write runs.csv (one row per run: values, "
                    "metrics, outcome) and RMSE plots. See docs/sweeps.md.")
    sweep.add_argument("sweep", metavar="SWEEP",
                       help="a sweep TOML file, or the name of a shipped one (e.g. robustness)")
    sweep.add_argument("--out", type=Path, help="output directory (default: results/SWEEP_NAME)")
    sweep.add_argument("--workers", type=int, metavar="N",
                       help="worker processes of the local cluster (default: one per core); with "
                            "--scheduler, wait until N workers have joined")
    sweep.add_argument("--scheduler", metavar="ADDRESS",
                       help="run on an existing Dask cluster (e.g. tcp://HOST:8786) instead of a local one")
    sweep.add_argument("--samples", type=int, metavar="N",
                       help="Monte Carlo samples per grid point instead of the file's sweep.samples (the first "
                            "N draws are the same whatever N)")
    sweep.add_argument("--save-results", action="store_true",
                       help="also write every run's recorded rows into results.parquet (one table, a column "
                            "`run`; docs/sweeps.md)")
    add_scenario_options(sweep, scenario_file=False)   # --set, --stop, ... apply to every run, after [set]
    add_native_option(sweep)
    for option in ("--robot", "--plant"):        # refused with a pointer to the sweep file that does it
        sweep.add_argument(option, metavar="NAME", help="not taken: the robot and plant are the sweep "
                           "file's scenario's (e.g. montecarlo-panda-mujoco); refused with exit 2")
    sweep.set_defaults(handler=command_sweep)
