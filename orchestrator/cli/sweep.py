"""`armcosim sweep`: the command line of parameter and Monte Carlo sweeps (armcosim.sweeps)."""
from __future__ import annotations

import argparse
import contextlib
import dataclasses
from pathlib import Path

from armcosim.cli.native_default import add_python_fmus_option, choose_robot_fmus
from armcosim.cli.options import (add_native_option, add_robot_options, add_scenario_options, check_robot_options,
                                  robot_words, run_options)


def command_sweep(args: argparse.Namespace) -> int:
    with contextlib.ExitStack() as command:
        return _sweep(args, command)


def _sweep(args: argparse.Namespace, command: contextlib.ExitStack) -> int:
    """The sweep command; `command` holds what lasts as long as it."""
    import sys

    from armcosim.builder.plants import DEFAULT_PLANT
    from armcosim.locations import RESULTS_DIR, resolve_scenario, safe_folder_name
    from armcosim.sweeps.spec import EVERY_JOINT, load_sweep

    check_robot_options(args)               # --plant, --joints, ... only with --robot: as `armcosim run`
    choose_robot_fmus(args)                 # --robot: the native twins by default, as `armcosim run`
    robot = args.robot is not None
    spec = load_sweep(resolve_scenario(args.sweep, "sweep"), robot=robot, plant=args.plant or DEFAULT_PLANT)
    if args.samples is not None:
        spec = spec.with_samples(args.samples)
    if args.scheduler is None:   # the sweep file is read: the local cluster's workers will fork from the fork
        from armcosim.sweeps.fork_server import forked_workers   # server, whose imports go on beside the checks

        command.enter_context(forked_workers())
    from armcosim.master.interrupt import exit_code, stop_on_signals
    from armcosim.application.process_exit import EXIT_RUN_FAILED
    from armcosim.sweeps.runner import OutputFailed, SchedulerLost, SweepInterrupted, run_sweep
    from armcosim.application.overrides import override
    from armcosim.master.cosimulation import Master
    from armcosim.notes import note
    from armcosim.sweeps.base_keys import base_value, resolved

    options = run_options(args)          # the sweep's base: its file's scenario (or --robot's), [set], then --set
    given = {given.key for given in options.overrides}
    _refuse_clashes(args, given, spec.varied_keys)
    plain = [override for override in spec.fixed_overrides() if not override.key.endswith(EVERY_JOINT)]
    checked = dataclasses.replace(options, scenario=None if robot else spec.scenario,
                                  overrides=(*plain, *options.overrides)).check()
    base = checked.scenario
    if robot:
        note(f"{spec.name}: the base scenario is --robot {args.robot}'s (as `armcosim run --robot`), not "
             f"{spec.scenario.name}" + (f"; on it the sweep file's {spec.tables}" if spec.tables else ""))
    spec = resolved(spec, base_value(base, Master(base)))      # NAME[*] per joint, draws relative to the base
    _refuse_clashes(args, given, spec.varied_keys)
    taken = {o.key for o in (*plain, *options.all_overrides())}
    every_joint = [override(key, value) for key, value in spec.fixed.items() if key not in taken]
    if every_joint:                        # [set] NAME[*]: known per joint only now
        base = base.with_values(every_joint)
        base.check()
    # on a robot beside the sweep file's own folder, never over it: results/montecarlo-robot-panda-mujoco
    out_dir = args.out or RESULTS_DIR / safe_folder_name(spec.name + (f"-robot-{checked.folder_name}" if robot else ""))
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


def _refuse_clashes(args: argparse.Namespace, given: set[str], varied: list[str]) -> None:
    """--set of a key the sweep varies: refused (its value would be overwritten in every run)."""
    from armcosim.sweeps.spec import SweepError

    clashing = sorted(given & set(varied))
    if clashing:
        raise SweepError(f"--set {', '.join(clashing)}: {args.sweep} varies these, so a fixed value would be "
                         "overwritten in every run; change the sweep file instead")


def sweep_command(args: argparse.Namespace, options, out_dir: Path) -> list[str]:
    """The `armcosim sweep` command that makes this sweep folder again (--workers and --scheduler
    left out: they change where the runs go, not what they give); options: the command's RunOptions."""
    words = ["armcosim", "sweep", str(args.sweep)]
    if args.samples is not None:
        words += ["--samples", str(args.samples)]
    words += robot_words(args)
    for override in options.all_overrides():
        words += ["--set", override.text]
    if args.fmu_dir is not None:
        words += ["--fmu-dir", str(args.fmu_dir)]
    words += ["--native"] if args.native else ["--python-fmus"] if args.robot is not None else []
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
    add_native_option(sweep, robot_default=True)
    add_robot_options(sweep, "the sweep's base scenario: this robot's default scenario, as `armcosim run "
                             "--robot` builds it, instead of the sweep file's (its [robot] tables then apply; "
                             "docs/sweeps.md)")
    add_python_fmus_option(sweep)
    sweep.set_defaults(handler=command_sweep)
