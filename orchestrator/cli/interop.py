"""`armcosim export-ssp` and `armcosim describe`: the command line of armcosim.interop."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from armcosim.cli.options import add_scenario_options, checked_run, fmu_dir


def command_export_ssp(args) -> int:
    from armcosim.interop.ssp import export_notes, export_ssp, fmi3_warning
    from armcosim.master.cosimulation import Master

    checked = checked_run(args)
    scenario = checked.scenario
    master = Master(scenario)          # checks every parameter, type and connection against the FMUs
    descriptions = {name: instance.description for name, instance in master.instances.items()}
    warning = fmi3_warning(descriptions)
    if warning:
        print(f"warning: {warning}", file=sys.stderr, flush=True)
    path = export_ssp(scenario, descriptions, args.output or _default_ssp(args, checked.folder_name))
    print(f"wrote {path}: {len(scenario.instances)} components, {len(scenario.connections)} connections, "
          f"{sum(len(s.parameters) for s in scenario.instances.values())} parameter values, "
          f"{scenario.step_count} steps of {scenario.step_size:g} s")
    for note in export_notes(descriptions):
        print(f"note: {note}")
    if scenario.algorithm != "jacobi":
        print(f"note: SSP 1.0 has no master algorithm; libcosim steps every FMU from the outputs of t_k, "
              f"which is `armcosim run --algorithm jacobi`, not this scenario's {scenario.algorithm}")
    return 0


def _default_ssp(args: argparse.Namespace, name: str) -> Path:
    """Beside the FMUs when they are the user's own folder (--fmu-dir, a checkout's fmus/), else in
    the current directory: a package written into the per-user cache would be hard to find."""
    from armcosim.locations import checkout_root

    if args.fmu_dir is None and checkout_root() is None:
        return Path(f"{name}.ssp")
    return fmu_dir(args) / f"{name}.ssp"


def command_describe(args: argparse.Namespace) -> int:
    from armcosim.interop.describe import format_interface
    from armcosim.master.archive import check_archive
    from armcosim.master.descriptions import model_description

    from armcosim.master.scenario import ScenarioError

    if not args.fmu.is_file():
        args.fmu = _armcosim_fmu(args)
    check_archive(args.fmu)                 # unsafe or oversized FMUs are refused before fmpy reads them
    try:
        description = model_description(args.fmu)     # bounded: sizes, array elements
    except Exception as error:  # noqa: BLE001 - any unreadable file is reported, not raised
        raise ScenarioError(f"{args.fmu} is not a readable FMU: {error}") from None
    print(format_interface(description, args.fmu))
    return 0


def _armcosim_fmu(args: argparse.Namespace) -> Path:
    """An armcosim FMU given by name (TwoLinkArm or TwoLinkArm.fmu): the built one of the kind that
    --fmi3 and --native choose, built if missing."""
    from armcosim.builder.fmu_folders import FMI3_FOLDER, NATIVE_FOLDER
    from armcosim.builder.pythonfmu_build import ensure_built
    from armcosim.builder.recipes import RECIPES
    from armcosim.master.names import did_you_mean
    from armcosim.master.scenario import ScenarioError

    name = args.fmu.name if args.fmu.suffix == ".fmu" else f"{args.fmu.name}.fmu"
    if name not in RECIPES:
        raise ScenarioError(f"FMU file {str(args.fmu)!r} not found, and it names none of armcosim's FMUs "
                            f"({', '.join(RECIPES)}){did_you_mean(name, RECIPES)}")
    if args.fmu.parent != Path("."):
        # a path to one of ours that is not there (fmus/ is a checkout's folder; elsewhere they are built
        # into the per-user cache): its name and the folder's kind find the built one
        kind = [flag for flag, folder in (("--fmi3", FMI3_FOLDER), ("--native", NATIVE_FOLDER)) if folder in args.fmu.parent.parts]
        raise ScenarioError(f"FMU file {str(args.fmu)!r} not found; armcosim's own {name} of that kind: "
                            f"`armcosim describe {' '.join([args.fmu.stem, *kind])}` (built if missing)")
    directory = fmu_dir(args)
    if not args.native:
        ((path, _),) = ensure_built(directory, [name], fmi3=args.fmi3)
        return path
    from armcosim.builder.native import ensure_native_built, require_tools
    from armcosim.builder.native_fmi3 import ensure_native_fmi3_built

    require_tools()                      # say what is missing before building anything
    ((path, _),) = (ensure_native_fmi3_built if args.fmi3 else ensure_native_built)(directory, names=[name])
    return path


def register(commands: argparse._SubParsersAction) -> None:
    parser = commands.add_parser(
        "export-ssp", help="write the scenario as an SSP 1.0 package for other FMI tools",
        description="Write SYSTEM.ssp: SystemStructure.ssd (components named as the scenario's instances, "
                    "their connectors, every parameter value after --set, the connections, start/stop time "
                    "and step size) and the FMUs under resources/. Runs in libcosim and Ecos.")
    add_scenario_options(parser)
    parser.add_argument("-o", "--output", type=Path, metavar="FILE.ssp",
                        help="where to write the package (default: SCENARIO_NAME.ssp beside the FMUs in a checkout "
                             "or with --fmu-dir, else in the current directory)")
    parser.set_defaults(handler=command_export_ssp)
    parser = commands.add_parser(
        "describe", help="print an FMU's variables: causality, variability, unit, start value, range",
        description="Print an FMU's interface: every variable with its causality, variability, type, unit, "
                    "start value, allowed range [min, max] and description.")
    parser.add_argument("fmu", type=Path, metavar="FMU",
                        help="an FMU file, or the name of one of armcosim's (TwoLinkArm, FoNftsmController, "
                             "SineTrajectory: the one in the FMU directory, built if missing)")
    parser.add_argument("--fmu-dir", type=Path, default=None,
                        help="where armcosim's FMUs are (default: as for `run`)")
    parser.add_argument("--fmi3", action="store_true",
                        help="with an FMU's name: its FMI 3.0 version (FMU_DIR/fmi3; docs/fmi3.md)")
    parser.add_argument("--native", action="store_true",
                        help="with an FMU's name: its native C twin (FMU_DIR/native, or FMU_DIR/fmi3/native "
                             "with --fmi3; needs CMake and a C compiler)")
    parser.set_defaults(handler=command_describe)
