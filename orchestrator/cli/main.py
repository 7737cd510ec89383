# PYTHON_ARGCOMPLETE_OK  (the marker argcomplete's shell hook looks for: completion, docs/usage.md)
"""The `armcosim` command line: build the FMUs, run a scenario, and the commands built on them."""
from __future__ import annotations

import argparse
import contextlib
import importlib
import logging
import sys
from pathlib import Path

from armcosim import __version__
from armcosim.cli.options import (DEFAULT_BAND, EXIT_BAD_INPUT, EXIT_RUN_FAILED, add_native_option, add_output_options,
                                  add_robot_options, add_scenario_options, check_band, check_robot_options,
                                  checked_run, figure_kinds, fmu_dir)
from armcosim.cli.native_default import add_python_fmus_option, choose_robot_fmus
from armcosim.cli.suggest import SuggestingParser, unrecognized_message

#: Modules that each add subcommands through register(commands: argparse._SubParsersAction).
#: They keep heavy imports inside their handlers so that `armcosim --help` stays fast.
COMMAND_MODULES: tuple[str, ...] = (
    "armcosim.cli.results",
    "armcosim.cli.interop",
    "armcosim.cli.reproduce",
    "armcosim.cli.sweep",
    "armcosim.cli.tune",
)


def command_build(args: argparse.Namespace) -> int:
    from armcosim.builder.pythonfmu_build import ensure_built

    check_robot_options(args)
    if args.robot is not None:
        return build_robot(args)
    directory, force = fmu_dir(args), args.force
    if args.native:
        from armcosim.builder.native import ensure_native_built, require_tools
        from armcosim.builder.native_fmi3 import ensure_native_fmi3_built

        require_tools()                  # say what is missing before building anything
        native = ensure_native_fmi3_built if args.fmi3 else ensure_native_built
        built = ensure_built(directory, force=force) + native(directory, force=force)   # from the FMI 2.0 ones
    else:
        built = ensure_built(directory, force=force, fmi3=args.fmi3)
    for path, rebuilt in built:
        print(f"{'built' if rebuilt else 'up to date'}: {path}")
    return 0


def build_robot(args: argparse.Namespace) -> int:
    """build --robot FILE.urdf: the robot's three FMUs (and with --native their C twins), each on a line
    as `built: PATH`, as `armcosim build` says it."""
    from armcosim.builder.fmu_folders import FMI3_NATIVE_FOLDER, NATIVE_FOLDER
    from armcosim.builder.robot_fmus import ensure_robot_built, robot_fmu_folder
    from armcosim.master.scenario import ScenarioError
    from armcosim.robot_scenario import RobotBases, robot_file

    file = robot_file(str(args.robot), Path.cwd() / "build", "--robot")    # a file, or a shipped robot's name
    plant = args.plant or "newton-euler"
    bases = RobotBases()
    robot, prefix = bases.load(file, args.joints, args.name, file, plant, "--plant", dict(args.xacro_args),
                               dict(args.packages))     # refusals before writing
    if args.native and args.fmi3 and plant == "mujoco":
        from armcosim.builder.robot_native import MUJOCO_FMI2_ONLY
        raise ScenarioError(MUJOCO_FMI2_ONLY)
    if args.fmi3:
        from armcosim.builder.robot_fmus import check_fmi3_robot
        try:
            check_fmi3_robot(robot)
        except ValueError as error:
            raise ScenarioError(f"--fmi3: {error}") from None
    if args.native:                      # say what is missing (or a chain too long for C) before building anything
        from armcosim.builder.native import require_tools
        from armcosim.builder.robot_native import (check_joint_count, check_native_plant, robot_native_built,
                                                   robot_native_fmi3_built)
        require_tools()
        check_joint_count(robot)
        check_native_plant(plant)        # a C twin, and for MuJoCo libmujoco and its headers, or exit 2 saying so
    motion = None
    if args.reference is not None:        # the motion is read and checked before anything is written
        from armcosim.cli.options import reference_limits
        from armcosim.tasks.motion import MotionError, load_motion

        try:
            motion = load_motion(args.reference, robot, file, args.tool, dict(reference_limits(args)))
        except MotionError as error:
            raise ScenarioError(str(error)) from None
    from armcosim.cli.options import sensor_settings

    sensor_settings(args)                  # --sensor checked before anything is written
    folder = robot_fmu_folder(fmu_dir(args), robot, prefix)      # named by the description's content
    source = bases.source(prefix, fmu_dir(args))     # a xacro file: its URDF, kept beside the FMUs
    built = [path for path, _ in ensure_robot_built(folder, robot, prefix, force=True, plant=plant,
                                                    source=source, fmi3=args.fmi3 and not args.native)]
    for path in built:
        print(f"built: {path}")
    native = folder / (FMI3_NATIVE_FOLDER if args.fmi3 else NATIVE_FOLDER)   # --fmi3 --native: from the FMI 2.0 pythonfmu FMUs
    if args.native:
        if args.fmi3:
            native_built = robot_native_fmi3_built(robot, built, native, force=True)
        else:
            native_built = robot_native_built(robot, built, native, force=True, plant=plant)
        for path, _ in native_built:
            print(f"built: {path}")
    if args.sensor is not None:           # the sensor FMU (its settings are its parameters, set at run time)
        from armcosim.builder.robot_fmus import ensure_sensor_built

        path, _ = ensure_sensor_built(folder, robot, prefix, force=True, fmi3=args.fmi3 and not args.native)
        print(f"built: {path}")
        if args.native:
            from armcosim.builder.robot_native import sensor_native_built
            print(f"built: {sensor_native_built(robot, path, native, force=True, fmi3=args.fmi3)[0]}")
    if motion is not None:
        from armcosim.builder.robot_fmus import ensure_motion_built

        path, _ = ensure_motion_built(folder, robot, prefix, motion, force=True, fmi3=args.fmi3 and not args.native)
        print(f"built: {path}")
        if args.native:
            from armcosim.builder.robot_native import motion_native_built
            print(f"built: {motion_native_built(motion, path, native, force=True, fmi3=args.fmi3)[0]}")
    return 0


def command_scenarios(args: argparse.Namespace) -> int:
    from armcosim.locations import scenario_summary, shipped_scenarios

    import textwrap

    shipped = shipped_scenarios()
    width = max(len(name) for name in shipped)
    for name, path in shipped.items():
        kind, comment = scenario_summary(path)
        print(textwrap.fill(comment, width=100, initial_indent=f"{name:<{width}}  {kind:<8}  ",
                            subsequent_indent=" " * (width + 12)))
    print(f"\nin {next(iter(shipped.values())).parent}; run one with `armcosim run NAME` "
          "(a sweep: `armcosim sweep NAME`), or give a path to your own TOML file")
    return 0


def command_run(args: argparse.Namespace) -> int:
    from armcosim.cli.crash_guard import run_in_fork
    from armcosim.interop.result_files import (MatWriter, check_format_available, numeric_parameters,
                                               result_file_name)
    from armcosim.latest_link import point_latest
    from armcosim.locations import RESULTS_DIR
    from armcosim.notes import note
    from armcosim.master.cosimulation import Master
    from armcosim.master.fmi_call_log import FmiCallLog, check_log_name
    from armcosim.master.interrupt import stop_on_signals
    from armcosim.application.output_folder import OutputFolder
    from armcosim.master.result import csv_size
    from armcosim.study.figure_process import FigureProcess
    from armcosim.study.plot_sample import figure_files

    check_band(args.band)
    check_robot_options(args)
    choose_robot_fmus(args)                  # --robot: the native twins by default
    check_format_available(args.format)
    checked = checked_run(args)
    scenario = checked.scenario
    # Absolute from the start: a failed FMU library load can leave the process in another folder.
    out_dir = Path(args.out or RESULTS_DIR / checked.run_name).absolute()
    master = Master(scenario)                 # every check against the FMUs, before the folder is touched
    name = result_file_name(args.format)
    rows = len(range(0, scenario.step_count + 1, scenario.output_every))
    # The folder is checked (writable, room for the rows, not a file, no file of someone else's that
    # this run would overwrite), locked and cleared of the previous run's files before the first step;
    # the lock is held until the command ends.
    writes = (name, "run.json", "index.html", *figure_files(args.figures))
    if args.log_fmi is not None:
        writes += (check_log_name(args.log_fmi, taken=writes),)
    with OutputFolder(out_dir, csv_size(rows, len(master.record_names)), writes) as folder:
        if folder.left_alone:
            print(folder.left_alone_notice(), file=sys.stderr)
        if folder.removed:
            note(f"replacing the previous run in {out_dir} ({', '.join(path.name for path in folder.removed)})")
        # From the first step on, a stop signal stops at the next communication point, and once the
        # run is complete it no longer changes the outcome (armcosim.master.interrupt).
        with stop_on_signals():
            def run_and_report() -> int:
                # the FMI call log (--log-fmi), closed (flushed) before the child ends
                with (FmiCallLog(folder.claim(args.log_fmi)) if args.log_fmi is not None
                      else contextlib.nullcontext()) as call_log:
                    master.call_log = call_log
                    return write_and_report()

            def write_and_report() -> int:
                result_path = folder.claim(name)
                if args.format == "mat":          # a MAT file cannot be appended to: its rows wait in memory
                    writer = MatWriter(result_path, master.memory_result(),
                                       lambda: numeric_parameters(master.parameters_used()))
                else:
                    from armcosim.master.result import ResultWriter
                    writer = ResultWriter(result_path, master.record_names, master.text_names)
                if not args.figures:
                    return _run_and_report(args, checked, master, folder, writer, None)
                figures = FigureProcess()          # matplotlib loads there while the co-simulation runs here
                try:
                    return _run_and_report(args, checked, master, folder, writer, figures)
                finally:
                    figures.close()

            # In a forked child: an FMU that crashes the process kills the child, and this one says so.
            code, crashed_by = run_in_fork(run_and_report)
            folder.adopt(writes)                  # the files the child wrote are this command's
            if crashed_by is None:
                if code == 0:
                    point_latest(out_dir)
                return code
            return _crashed_run(folder, scenario, master, name, crashed_by)


def _crashed_run(folder, scenario, master, name: str, signum: int) -> int:
    """The report of a run whose process a signal killed: a message naming what is known (the FMU
    being loaded, or the time of the last row written), the whole rows kept, run.json as partial."""
    from armcosim.cli.crash_guard import crash_message, kept_rows, unpacked_count
    from armcosim.master.cosimulation import CoSimulationError
    from armcosim.master.result import RunSummary, partial_path
    from armcosim.application.scratch import session_temp_dir

    with session_temp_dir() as session:           # the command's own (re-entrant): the child's FMUs are there
        unpacked = unpacked_count(session)
    final = folder.path / name
    if name.endswith(".csv"):
        folder.claim(name)                    # before the rows appear under it: they are this run's
        rows, last_time = kept_rows(partial_path(final), final)
    else:                                     # other formats hold their rows in the child's memory
        partial_path(final).unlink(missing_ok=True)
        rows, last_time = 0, None
    instance, time, stage, message = crash_message(scenario, signum, unpacked, rows, last_time)
    summary = RunSummary(master.record_names, len(range(0, scenario.step_count + 1, scenario.output_every)),
                         rows, last_time)
    error = CoSimulationError(message, instance, time, summary, stage)
    _, said = _write_record(folder, scenario, master, summary, error, name if rows else None)
    kept = f"partial results ({rows} rows, up to t = {last_time:.9g} s) in {final}" if rows else "no results recorded"
    print(f"error: {scenario.name}: {message}\n{kept}; {said}", file=sys.stderr)
    return EXIT_RUN_FAILED


def _run_and_report(args: argparse.Namespace, checked, master, folder, writer, figures) -> int:
    """Run the CheckedRun with the rows streaming into `writer`, the tracking metrics and the figures'
    sample; write run.json, print the table; the figures come from `figures` (another process; None: no
    figures)."""
    from armcosim.application.recorded_run import stream_run
    from armcosim.master.cosimulation import RunInterrupted
    from armcosim.master.interrupt import exit_code, requested, signal_name
    from armcosim.study.plot_sample import PlotSample, figure_files
    from armcosim.study.joint_limits import table_labels, tracked_names
    from armcosim.study.metrics import (MetricsAccumulator, metrics_table, recorded, torque_limit_report,
                                        torque_limits, tracked_joints, unpaired_on_multirate)
    from armcosim.pages.run_page import write_run_page

    out_dir, names, scenario = folder.path, master.record_names, checked.scenario
    result_name = writer.path.name
    sample = PlotSample(names, len(range(0, scenario.step_count + 1, scenario.output_every)))
    metrics: MetricsAccumulator | None = None
    joints: tuple = ()
    unrecorded: list[str] = []            # tracked signals the figures draw that the run does not record
    no_table = ""
    if not scenario.tracking:
        no_table = "the scenario names no tracked signals ([tracking] joints, docs/scenarios.md)"
    else:
        joints, left_out = recorded(tracked_joints(scenario), names)
        joints = unpaired_on_multirate(joints, scenario.step_multiples())
        unrecorded = [name for key, name in left_out if key in ("torque", "estimate", "disturbance")]
        try:
            metrics = MetricsAccumulator(names, band=args.band, joints=joints)
        except KeyError as missing:
            no_table = f"{missing.args[0]}"
    sinks = [writer, sample] + ([metrics] if metrics is not None else [])
    joint_limits = None        # a robot's joints: where the run left their position and velocity limits
    joint_names = tracked_names(scenario, joints) if joints else None      # a robot's: URDF names and units
    if joints:
        from armcosim.study.joint_limits import JointLimitMonitor, declared_joint_limits

        declared = declared_joint_limits(scenario, joints, names)
        if declared:
            joint_limits = JointLimitMonitor(names, declared)
            sinks.append(joint_limits)

    task = _task_metrics(scenario, master, joints) if metrics is not None else None
    sinks += [task] if task is not None else []
    task_found = None                     # the task's metrics once the run is complete

    def record(outcome, error=None, result_file=None, limits_reached=None, table=None, drawn=()) -> tuple[bool, str]:
        """run.json, and index.html once the run has an outcome (not for the record before the first step)."""
        why = no_table if error is None else "the run did not complete"
        page = None if outcome is None else \
            (lambda facts: write_run_page(folder, facts, run_command(args, checked, out_dir), table, why, drawn))
        return _write_record(folder, scenario, master, outcome, error, result_file, task_found, limits_reached,
                             joint_limits, joint_names, page)

    # run.json before the first step: a process that an FMU crashes (a segmentation fault while its
    # library loads, say) leaves a record saying the run never ended, with its inputs.
    record(None, RUN_NEVER_ENDED, None)
    folder.stamp_written()               # a killed run's record is replaced by the next run into the folder
    ended = stream_run(master, writer, sinks[1:], args.progress, scenario.name)
    if ended.error is not None:
        # Keep what was computed: the result file up to the last good communication point (whole
        # rows), and run.json saying it is partial or interrupted, why, and with what inputs and software.
        error, kept = ended.error, ended.kept
        if ended.keep_failed is not None:
            failure = ended.keep_failed
            print(f"error: writing {writer.path} failed: {failure.strerror or failure}", file=sys.stderr)
        _, said = record(error.result, error, kept.name if kept else None)
        if isinstance(error, RunInterrupted):
            kept_text = f"{error.result.rows} rows in {kept}" if kept else "no results recorded"
            print(f"{scenario.name}: {error}; {kept_text}; {said}", file=sys.stderr)
            return exit_code(error.signal)
        rows_kept = f"partial results ({error.result.rows} rows, up to t = {error.result.last_time:.9g} s) in " \
                    f"{kept}" if kept else "no results recorded"
        print(f"error: {error}\n{rows_kept}; {said}", file=sys.stderr)
        # An FMU that refused its parameters at initialisation is bad input, refused before any step.
        return EXIT_BAD_INPUT if error.stage == "initialisation" else EXIT_RUN_FAILED
    summary = ended.rows
    table = limit_report = None
    if metrics is not None:
        try:
            limits = torque_limits(joints, dict(scenario.connections), master.parameters_used())
            table = metrics_table(metrics.metrics(), scenario.stop_time, args.band, limits=limits,
                                  labels=table_labels(joint_names))
            limit_report = torque_limit_report(metrics.metrics(), limits)
        except (KeyError, ValueError) as problem:   # ValueError: a sampled_error that is no sample of the error
            no_table = f"{problem.args[0]}"
    if task is not None and table is not None:
        from armcosim.study.task_metrics import task_table

        task_found = task.metrics()
        table += "\n\n" + task_table(*task_found)
    # A signal after the last step stops what is left to do but not the outcome: the run is complete.
    drawing = figures is not None and table is not None and requested() is None and not unrecorded
    if drawing:
        for name in figure_files(args.figures):
            folder.claim(name)
        figures.draw(sample.result, out_dir, joints=sample.joints(joints), kinds=args.figures,  # drawn there
                     names=joint_names)
        # while the result file closes here
    try:
        path = writer.close()
    except OSError as error:
        if drawing:
            _collect(figures)
        _, said = record(summary, error, None)
        print(f"error: writing {writer.path} failed: {error.strerror or error}; {said}", file=sys.stderr)
        return EXIT_RUN_FAILED
    drawn, no_figures, figure_error = [], None, None
    if drawing:
        try:
            drawn = figures.wait()
        except KeyError as missing:        # the figures draw the reference, measurement, torque and observer
            no_figures = f"{missing.args[0]}"
        except (OSError, RuntimeError) as error:      # RuntimeError: the figure process's own failure
            figure_error = f"writing the figures into {out_dir} failed: {getattr(error, 'strerror', None) or error}"
    written, said = record(summary, None, result_name, limit_report, table, drawn)   # after the figures: it lists those written
    if not written:
        print(f"error: {said} (results complete in {path})", file=sys.stderr)
        return EXIT_RUN_FAILED
    every = f", a row every {scenario.output_interval:g} s" if scenario.output_interval else ""
    print(f"{scenario.name}: {scenario.step_count} steps of {scenario.step_size:g} s, {scenario.algorithm}"
          f"{every}; results in {path}")
    if summary.terminated:
        print(f"{summary.ended_by}: {summary.rows} rows, up to t = {summary.last_time:.9g} s")
    if table is None:
        print(f"no tracking table: {no_table}")
        return 0
    print(table)
    for line in joint_limits.lines() if joint_limits is not None else ():
        print(line)
    if figures is not None and unrecorded:
        print(f"no figures: they draw {', '.join(unrecorded)}, which the run did not record (--record)")
    elif figures is not None and not drawing:
        print(f"{signal_name(requested())} after the run completed: figures not drawn", file=sys.stderr)
    if no_figures is not None:
        print(f"no figures: {no_figures}")
    if figure_error is not None:
        print(f"error: {figure_error}", file=sys.stderr)
        return EXIT_RUN_FAILED
    for figure in drawn:
        print(f"figure: {figure}")
    if (out_dir / "index.html").is_file():
        print(f"page: {out_dir / 'index.html'}")
    return 0


def _collect(figures) -> None:
    """Wait for figures being drawn, whatever comes of it (the run has failed already)."""
    try:
        figures.wait()
    except (KeyError, OSError, RuntimeError):
        pass


#: What run.json says while the run goes on: it stays so when the process dies before the run ends.
RUN_NEVER_ENDED = RuntimeError("the run did not end: the armcosim process running it died (killed, or crashed by "
                               "an FMU) before it could record the outcome")


def _task_metrics(scenario, master, joints):
    """The task metrics' sink of a robot on a motion (scenario.task), else None."""
    if scenario.task is None:
        return None
    from armcosim.study.task_metrics import TaskMetricsAccumulator, effort_limits, measured_velocities

    robot, motion = scenario.task
    names = master.record_names
    return TaskMetricsAccumulator(names, joints, measured_velocities(joints, names),
                                  lambda: effort_limits(scenario, joints, master.parameters_used()),
                                  robot, motion.tool)


def _write_record(folder, scenario, master, outcome, error, result_file, task=None,
                  torque_limits=None, joint_limits=None, joint_names=None, page=None) -> tuple[bool, str]:
    """run.json of the run: its inputs, how it ended, and the files of the run that exist (itself too);
    task: the task's metrics (study.task_metrics), for a robot on a motion; torque_limits: the joints'
    torques against their effort limits (study.metrics.torque_limit_report, where the plant has them);
    joint_names: a robot's tracked joints (URDF name, unit); joint_limits: a JointLimitMonitor, where
    the run left their position and velocity limits; page(record): writes index.html from the record
    first, listed in it (a page that cannot be written is said on stderr and left out of the record)."""
    from armcosim.application.recorded_run import record_run
    from armcosim.pages.render import PAGE

    path = folder.claim("run.json")
    extra: dict = {}
    if joint_names is not None:
        extra["joints"] = [{"joint": number, "name": name, "unit": unit}
                           for number, (name, unit) in enumerate(joint_names, start=1)]
    if joint_limits is not None:
        extra["joint_limits"] = joint_limits.report()
    if task is not None:
        from armcosim.study.task_metrics import task_record
        extra["task"] = task_record(*task)
    if torque_limits:
        extra["torque_limits"] = torque_limits
    extra["files"] = sorted({*folder.present(), "run.json", *([PAGE] if page is not None else [])})

    def write_page(record: dict) -> None:
        try:
            page(record)
        except OSError as failure:
            print(f"error: writing {folder.path / PAGE} failed: {failure.strerror or failure}", file=sys.stderr)
            record["files"].remove(PAGE)

    return record_run(path, scenario, master.parameters_used(), outcome, error, result_file, extra,
                      write_page if page is not None else None)


def run_command(args: argparse.Namespace, checked, out_dir: Path) -> list[str]:
    """The `armcosim run` command that makes this run folder again: the CheckedRun's overrides as --set."""
    words = ["armcosim", "run"] + ([str(args.scenario)] if args.scenario is not None else [])
    for option in ("robot", "fmu_dir"):
        if getattr(args, option, None) is not None:
            words += [f"--{option.replace('_', '-')}", str(getattr(args, option))]
    if args.joints:
        words += ["--joints", ",".join(args.joints)]
    if args.name:
        words += ["--name", args.name]
    for override in checked.overrides:
        words += ["--set", override.text]
    if args.format != "csv":
        words += ["--format", args.format]
    if tuple(args.figures) != ("png",):
        words += ["--figures", ",".join(args.figures) or "none"]
    if args.band != DEFAULT_BAND:
        words += ["--band", repr(args.band)]
    return words + ["--out", str(out_dir)]


def build_parser() -> argparse.ArgumentParser:
    parser = SuggestingParser(
        prog="armcosim",
        description="Co-simulate a robust robot controller (the paper's adaptive FO-NFTSM with the AFSMDO "
                    "disturbance observer) against a manipulator model: plant, controller and trajectory are "
                    "separate FMI co-simulation FMUs (FMI 2.0, or 3.0 with --fmi3; Python or native C with "
                    "--native) stepped by an fmpy master. The paper's two-link arm, or any robot of n joints "
                    "from a URDF, xacro or MJCF description (--robot; docs/robots.md), on the Newton-Euler "
                    "plant or MuJoCo's physics (--plant mujoco), along the paper's sine or a task's motion "
                    "(--reference; docs/tasks.md); `tune` fits the gains to an arm (docs/tuning.md). Each "
                    "run, reproduce, sweep and tune writes its folder under results/ with an index.html to "
                    "open in a browser; results/latest is the newest. First steps: docs/quick-start.md.")
    parser.add_argument("--version", action="version", version=f"armcosim {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND",
                                     parser_class=SuggestingParser)

    build = commands.add_parser("build", help="build the FMUs into the FMU directory",
                                description="Build TwoLinkArm.fmu, FoNftsmController.fmu and SineTrajectory.fmu "
                                            "with pythonfmu, only those missing or older than their sources.")
    build.add_argument("--fmu-dir", type=Path, default=None,
                       help="output directory (default: fmus/ in an armcosim checkout, else the per-user cache "
                            "$XDG_CACHE_HOME/armcosim/fmus/VERSION)")
    build.add_argument("--force", action="store_true", help="rebuild even when up to date")
    build.add_argument("--native", action="store_true",
                       help="also build the native C FMUs into FMU_DIR/native (needs a C compiler)")
    build.add_argument("--fmi3", action="store_true",
                       help="the FMUs as FMI 3.0 co-simulation FMUs, into FMU_DIR/fmi3 (pythonfmu3; with --native: "
                            "the native ones, into FMU_DIR/fmi3/native; docs/fmi3.md)")
    add_robot_options(build, "build the plant, controller and trajectory FMUs of this robot description "
                             "(PArm.fmu, PController.fmu, PTrajectory.fmu) into FMU_DIR/robots/P-DIGEST/, a folder "
                             "of the description's own (docs/robots.md), and print their paths")
    build.set_defaults(handler=command_build)

    scenarios = commands.add_parser("scenarios", help="list the scenario and sweep files shipped with armcosim",
                                    description="List the scenarios and sweeps that `armcosim run NAME` and "
                                                "`armcosim sweep NAME` find by name, from any directory.")
    scenarios.set_defaults(handler=command_scenarios)

    run = commands.add_parser("run", help="run a scenario and write result.csv, a table and figures",
                              description="Run a scenario (default: paper, the paper's Section V with controller "
                                          "1), print RMSE, settling time, peak torque and observer error per "
                                          "joint, and write the result file, run.json and figures (PNG; --figures) into "
                                          "results/RUN_NAME/ (the scenario's name and its overrides).")
    add_scenario_options(run)
    add_output_options(run)
    run.add_argument("--out", type=Path, help="output directory (default: results/RUN_NAME, e.g. "
                                              "results/paper__stop_time-5.0)")
    run.add_argument("--figures", type=figure_kinds, default=("png",), metavar="FORMATS",
                     help="the four figures as png, pdf, png,pdf, or none (default: png)")
    run.add_argument("--band", type=float, default=DEFAULT_BAND,
                     help=f"settling band on |e| in rad, > 0 (default: {DEFAULT_BAND})")
    run.add_argument("--log-fmi", metavar="FILE",
                     help="write every FMI call with its arguments and status to FILE in the output folder "
                          "(e.g. fmi-calls.log; the run steps in Python then, with the same results)")
    add_robot_options(run, "run the default tracking scenario of this robot description (its FMUs built "
                           "first; docs/robots.md) instead of a SCENARIO")
    add_native_option(run, robot_default=True)
    add_python_fmus_option(run)
    run.set_defaults(handler=command_run)
    for module in COMMAND_MODULES:
        importlib.import_module(module).register(commands)
    add_verbosity_options(parser, commands)
    return parser


def add_verbosity_options(parser: argparse.ArgumentParser, commands) -> None:
    """-q/--quiet and -v/--verbose, before the command or after it (`armcosim -q run`, `armcosim run -q`)."""
    for where, default in ((parser, None), *((command, argparse.SUPPRESS) for command in commands.choices.values())):
        group = where.add_mutually_exclusive_group()
        group.add_argument("-q", "--quiet", action="store_true", default=default or False,
                           help="print only results and errors: no notes, warnings or progress bars")
        group.add_argument("-v", "--verbose", action="store_true", default=default or False,
                           help="also print details: every message the FMUs log")


def set_verbosity(args: argparse.Namespace) -> None:
    """--quiet: notes, warnings and progress bars off; --verbose: the FMUs' messages and debug lines too."""
    from armcosim import notes

    if args.quiet and args.verbose:
        raise SystemExit("armcosim: error: --quiet and --verbose exclude each other")
    if args.quiet:
        notes.set_level(notes.QUIET)
        logging.getLogger().setLevel(logging.ERROR)
        if getattr(args, "progress", None) is None:
            args.progress = False
    elif args.verbose:
        notes.set_level(notes.VERBOSE)
        logging.getLogger().setLevel(logging.DEBUG)
        for name in ("distributed", "bokeh", "matplotlib", "PIL", "asyncio", "tornado", "fsspec"):
            logging.getLogger(name).setLevel(logging.WARNING)      # other libraries' debug chatter
    else:
        notes.set_level(notes.NORMAL)


def main(argv: list[str] | None = None) -> int:
    from armcosim import notes
    from armcosim.master.interrupt import StopSignal, exit_code, handle_stop_signals

    # -q/-v hold for this command only: a command run in-process (a test, a script calling main)
    # leaves the notes' level and the root logger's level as it found them.
    notes_level, root_level = notes.level(), logging.getLogger().level
    # From here on a stop signal (SIGINT, SIGTERM, SIGHUP) ends the command at once while it reads,
    # checks, builds or unpacks (StopSignal), and at the next communication point while FMUs run
    # (armcosim.master.interrupt); either way with 128 + its number and what is done kept.
    with handle_stop_signals():
        try:
            return _main(argv)
        except StopSignal as stop:
            print(f"{stop}", file=sys.stderr)
            return exit_code(stop.signal)
        finally:
            notes.set_level(notes_level)
            logging.getLogger().setLevel(root_level)


def _main(argv: list[str] | None) -> int:
    from armcosim.builder.native import NativeBuildError
    from armcosim.master.scenario import ScenarioError
    from armcosim.master.archive import unpacked_limit_set
    from armcosim.application.scratch import session_temp_dir

    logging.basicConfig(format="%(message)s", level=logging.WARNING, stream=sys.stderr)
    parser = build_parser()
    _complete(parser)
    args, extras = parser.parse_known_args(argv)
    set_verbosity(args)
    if extras:
        parser.error(unrecognized_message(parser, args.command, extras))
    # Every temporary file of the command in one folder removed with it; --max-unpacked for every
    # unpacking of the command, in Dask's workers too (they inherit the environment).
    with session_temp_dir(), unpacked_limit_set(getattr(args, "max_unpacked", None)):
        try:
            return args.handler(args)
        except (ScenarioError, NativeBuildError) as error:
            from armcosim.locations import without_shipped_paths

            print(f"error: {without_shipped_paths(str(error))}", file=sys.stderr)
            return EXIT_BAD_INPUT
        finally:                         # the robot FMUs the command's run held: others may rebuild them
            from armcosim.builder.fmu_files import release_held

            release_held()


def _complete(parser: argparse.ArgumentParser) -> None:
    """Shell completion with argcomplete when it is installed (pip install 'armcosim[completion]') and the
    shell asks (it exits then); nothing otherwise."""
    import os

    if "_ARGCOMPLETE" not in os.environ:
        return
    try:
        import argcomplete
    except ImportError:
        return
    argcomplete.autocomplete(parser)


def console_main() -> None:
    """The `armcosim` console script: main(), then an exit that cannot crash in pythonfmu's finalizers."""
    from armcosim.application.process_exit import exit_process

    # A stop signal before main() installs its handlers (Python still importing) ends the command
    # with 128 + its number (armcosim.cli.entry installs the handlers that raise SystemExit).
    for stream in (sys.stdout, sys.stderr):   # a path or a name the terminal cannot show: escaped, not fatal
        if hasattr(stream, "reconfigure"):
            stream.reconfigure(errors="backslashreplace")
    try:
        code = main()
    except SystemExit as stopped:       # an early stop signal, or argparse's own exit
        code = stopped.code if isinstance(stopped.code, int) else 0 if stopped.code is None else 2
    except BrokenPipeError:             # `armcosim describe X.fmu | head`: the reader has seen enough
        code = 0
    except KeyboardInterrupt:           # SIGINT before the handlers were installed (while Python started)
        code = 130
    exit_process(code)


if __name__ == "__main__":
    console_main()
