"""`armcosim tune`: the command line of the gain tuning (armcosim.tuning)."""
from __future__ import annotations

import argparse
from pathlib import Path

from armcosim.cli.options import add_native_option, joint_names


def command_tune(args: argparse.Namespace) -> int:
    import sys

    from armcosim.master.interrupt import exit_code
    from armcosim.application.process_exit import EXIT_RUN_FAILED
    from armcosim.tuning.session import TuneFailed, TuneInterrupted, tune

    from armcosim.tuning.space import TuneError

    if args.scenario is not None and args.robot is not None:
        raise TuneError(f"give the scenario once: SCENARIO {args.scenario!r} or --robot {args.robot!r}, not both")
    args.robot = args.scenario or args.robot or "paper"
    try:
        result = tune(args.robot, native=args.native, trials=args.trials, samples=args.samples, space=args.space,
                      workers=args.workers, scheduler=args.scheduler, storage=args.storage, out=args.out,
                      seed=args.seed, sampler=args.sampler, held_out=args.held_out, stop=args.stop, step=args.step,
                      fmu_dir=args.fmu_dir, build=not args.no_build, show_progress=args.progress,
                      reference=args.reference, plant=args.plant, joints=args.joints, name=args.name)
    except TuneInterrupted as stop:
        print(f"{args.robot}: {stop}", file=sys.stderr)
        return exit_code(stop.signal)
    except TuneFailed as failure:
        print(f"error: {failure}", file=sys.stderr)
        return EXIT_RUN_FAILED
    default, tuned = result.default, result.tuned
    print(f"{args.robot}: {result.trials} trials ({result.added} this run, {result.seconds:.0f} s); best trial "
          f"{result.best_trial}, objective {result.best_value:.4g}; results in {result.out_dir}")
    for name, value in result.best_params.items():
        print(f"  {name} = {value:.6g}")
    for label, held in (("default", default), ("tuned", tuned)):
        p50, p90 = held.percentiles(held.worst_rmse)[:2]
        print(f"  held-out {label}: largest RMSE p50 {p50:.3g}, p90 {p90:.3g} rad over {held.draws} draws; "
              f"P(exceed) {held.probability:.3f} [{held.low:.3f}, {held.high:.3f}], {held.failed} failed")
    print(f"run it: armcosim run {result.tuned_scenario}")
    return 0


def register(commands) -> None:
    from armcosim.builder.plants import PLANTS
    from armcosim.tuning.session import DEFAULT_HELD_OUT, DEFAULT_SAMPLES, DEFAULT_TRIALS
    from armcosim.tuning.study import SAMPLERS

    tune = commands.add_parser(
        "tune", help="tune the controller's gains over Monte Carlo draws of the plant (optuna on Dask)",
        description="Search the controller's gains (the space file's) for the least objective over K drawn "
                    "plants, trials on Dask workers, the study in an optuna storage (resumable), and write "
                    "tuned.toml, trials.csv, figures and report.md. See docs/tuning.md.")
    tune.add_argument("scenario", nargs="?", default=None, metavar="SCENARIO",
                      help="the scenario to tune (file or shipped name), as --robot SCENARIO")
    tune.add_argument("--robot", default=None, metavar="FILE|SCENARIO",
                      help="a robot description (FILE.urdf or a shipped robot) or a scenario (file or shipped name; "
                           "default: paper)")
    tune.add_argument("--joints", type=joint_names, metavar="NAME,NAME,...",
                      help="with --robot FILE.urdf: the actuated joints")
    tune.add_argument("--name", metavar="PREFIX", help="with --robot FILE.urdf: the FMUs' name prefix")
    tune.add_argument("--trials", type=int, default=DEFAULT_TRIALS, metavar="N",
                      help=f"trials the study is to have (default {DEFAULT_TRIALS}); a resumed study runs the rest")
    tune.add_argument("--samples", type=int, default=DEFAULT_SAMPLES, metavar="K",
                      help=f"drawn plants per trial, the same for every trial (default {DEFAULT_SAMPLES})")
    tune.add_argument("--held-out", type=int, default=DEFAULT_HELD_OUT, metavar="K'",
                      help=f"held-out draws of the report's comparison (default {DEFAULT_HELD_OUT})")
    tune.add_argument("--space", metavar="FILE",
                      help="the space file: gains, ranges, objective, draws (default: the shipped tune-space)")
    tune.add_argument("--workers", type=int, metavar="N",
                      help="worker processes of the local cluster (default: one per core); with --scheduler, "
                           "wait until N workers have joined")
    tune.add_argument("--scheduler", metavar="ADDRESS", help="run on an existing Dask cluster (tcp://HOST:8786)")
    tune.add_argument("--storage", metavar="URL",
                      help="the optuna storage (default: sqlite:///OUT/tune.db); any optuna storage URL")
    tune.add_argument("--out", type=Path, help="output directory (default: results/tune-NAME)")
    tune.add_argument("--seed", type=int, default=0, help="the sampler's seed (default 0)")
    tune.add_argument("--sampler", choices=SAMPLERS, default="cmaes",
                      help="optuna's CMA-ES (default) or TPE sampler")
    tune.add_argument("--stop", type=float, metavar="SECONDS", help="stop time of every run")
    tune.add_argument("--step", type=float, metavar="SECONDS", help="communication step size of every run")
    tune.add_argument("--reference", metavar="MOTION.csv",
                      help="with --robot FILE.urdf: tune on this motion (docs/tasks.md), as armcosim run --robot F "
                           "--reference M runs it: the run stops at the motion's end, the transient is 0")
    tune.add_argument("--plant", choices=tuple(PLANTS), default=None,
                      help="with --robot FILE.urdf: the plant's physics, as armcosim run's (mujoco needs pip "
                           "install 'armcosim[mujoco]'; draw its armature[*], frictionloss[*], payload_mass ... "
                           "in the space file: scenarios/tune-space-mujoco.toml)")
    tune.add_argument("--fmu-dir", type=Path, default=None, help="where the FMUs live and are built")
    tune.add_argument("--no-build", action="store_true", help="do not build missing or outdated FMUs")
    tune.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                      help="show a progress bar (default: only on a terminal)")
    add_native_option(tune)
    tune.set_defaults(handler=command_tune)
