"""`armcosim reproduce`: the command line of the paper's reproduction (armcosim.study.reproduce)."""
from __future__ import annotations

import argparse
import shlex
from pathlib import Path

from armcosim.cli.options import DEFAULT_BAND, add_native_option, add_scenario_options, check_band, run_options

#: The folder's name for the paper's scenario; another scenario adds its own, overrides add theirs
#: as for `armcosim run`, and --controllers (results/reproduction__stop_time-3.0,
#: results/reproduction__controllers-1+4, results/reproduction-mine).
FOLDER_NAME = "reproduction"


def register(commands: argparse._SubParsersAction) -> None:
    parser = commands.add_parser(
        "reproduce", help="run controllers 1-4 and write Table 1, Figures 2-9 and a report",
        description="Reproduce Section V of the paper: run controllers 1, 2, 3 and 4 (or those --controllers "
                    "names) through the FMU co-simulation (each its own run), then the study runs (numerical "
                    "noise with 4x the plant substeps, the paper's unknown k_hat(0) and initial state, the "
                    "observer's initial error; 15 for the four controllers), "
                    "write table1.csv, table1.md, the figures fig2..fig9 (PNG and PDF), every controller's "
                    "result CSV, studies.csv and report.md into the output folder, and print the table.")
    add_scenario_options(parser)
    add_native_option(parser)
    parser.add_argument("--out", type=Path, help=f"output directory (default: results/{FOLDER_NAME} for the paper's "
                                                 f"scenario, with the overrides added as for `run`: e.g. "
                                                 f"results/{FOLDER_NAME}__stop_time-3.0)")
    parser.add_argument("--band", type=float, default=DEFAULT_BAND,
                        help=f"settling band on |e| in rad, > 0 (default: {DEFAULT_BAND})")
    parser.add_argument("--controllers", default=None, metavar="LIST",
                        help="the controllers to run, comma-separated, of 1, 2, 3, 4 (default: all four); the "
                             "report states only the claims these can test")
    parser.set_defaults(handler=command_reproduce)


def controllers(text: str | None) -> tuple[int, ...]:
    """--controllers: '1,3' -> (1, 3); None -> all four. ScenarioError naming the value otherwise."""
    from armcosim.master.scenario import ScenarioError
    from armcosim.study.reproduce import CONTROLLER_VARIANTS

    if text is None:
        return CONTROLLER_VARIANTS
    words = [word.strip() for word in text.split(",")]
    if not words or any(word not in {str(v) for v in CONTROLLER_VARIANTS} for word in words) \
            or len(set(words)) < len(words):
        raise ScenarioError(f"--controllers {text!r}: give controllers of {', '.join(map(str, CONTROLLER_VARIANTS))} "
                            "separated by commas, each once (e.g. --controllers 1 or --controllers 1,4)")
    return tuple(sorted(int(word) for word in words))


def _check_arguments(args: argparse.Namespace) -> None:
    from armcosim.master.scenario import ScenarioError
    from armcosim.study.reproduce import CONTROLLER_VARIANTS

    check_band(args.band)
    controllers(args.controllers)
    for assignment in args.overrides:
        if assignment.partition("=")[0].strip() == "controller.variant":
            raise ScenarioError(f"--set {assignment!r}: reproduce runs controller.variant = "
                                f"{', '.join(map(str, CONTROLLER_VARIANTS))} itself; choose them with "
                                "--controllers, or use `armcosim run` for one controller's run alone")


def output_folder(args: argparse.Namespace, checked=None) -> Path:
    """--out, or results/ + the name of the reproduction's inputs (as `armcosim run` names its folder);
    checked: the command's CheckedRun (None: named from the options alone, before any checking)."""
    from armcosim.application.overrides import override
    from armcosim.locations import DEFAULT_SCENARIO, RESULTS_DIR, run_name

    if args.out is not None:
        return args.out
    if checked is None:
        options = run_options(args)
        name, overrides = options.folder_name(), options.all_overrides()
    else:
        name, overrides = checked.folder_name, checked.overrides
    chosen = [override("controllers", list(controllers(args.controllers)))] if args.controllers else []
    chosen += [override("native", True)] if getattr(args, "native", False) else []
    return RESULTS_DIR / run_name(FOLDER_NAME if name == DEFAULT_SCENARIO else f"{FOLDER_NAME}-{name}",
                                  [*overrides, *chosen])


def command_line(args: argparse.Namespace, out_dir: Path) -> str:
    """The armcosim command that regenerates this reproduction."""
    words = ["armcosim", "reproduce"]
    if args.scenario is not None:
        words.append(str(args.scenario))
    for assignment in args.overrides:
        words += ["--set", assignment]
    for option, value in (("--stop", args.stop), ("--step", args.step), ("--algorithm", args.algorithm)):
        if value is not None:
            words += [option, str(value)]
    if args.fmu_dir is not None:
        words += ["--fmu-dir", str(args.fmu_dir)]
    if args.native:
        words.append("--native")
    if args.band != DEFAULT_BAND:
        words += ["--band", str(args.band)]
    if args.controllers is not None:
        words += ["--controllers", ",".join(map(str, controllers(args.controllers)))]
    words += ["--out", str(out_dir)]
    return shlex.join(words)


def command_reproduce(args: argparse.Namespace) -> int:
    from armcosim.master.interrupt import stop_on_signals
    from armcosim.study.reproduce import check_reproducible, reproduce

    _check_arguments(args)
    checked = run_options(args).check()
    check_reproducible(checked.scenario)
    from armcosim.latest_link import point_latest

    out_dir = output_folder(args, checked)
    with stop_on_signals():        # from the first run on, a signal stops at the next communication point
        code = reproduce(checked.scenario, out_dir, args.band, command_line(args, out_dir), args.progress,
                         controllers(args.controllers))
    if code == 0:
        point_latest(out_dir)
    return code
