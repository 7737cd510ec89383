"""The layout of docs/architecture.md holds in the code: imports point down, the models stand alone.

Read from the source with ast (every import, also those inside functions), so a new upward or
circular import fails here before it confuses anyone.
"""
from __future__ import annotations

import ast
from pathlib import Path

from helpers import ROOT

#: The tool's subpackages and the ones each may import (besides itself); the CLI sits on top.
MAY_IMPORT = {
    "master": set(),
    "builder": {"master"},
    "pages": {"master"},
    "application": {"master", "builder", "interop", "tasks"},
    "study": {"master", "application", "builder", "pages"},
    "interop": {"master", "builder"},
    "sweeps": {"master", "application", "builder", "study", "pages"},
    "tasks": {"master", "builder"},
    "tuning": {"master", "application", "builder", "study", "sweeps", "pages"},
    "cli": {"master", "application", "builder", "study", "interop", "sweeps", "tasks", "tuning", "pages"},
}
#: The model packages bundled into the FMUs, and which others each may import (relatively).
MODEL_MAY_IMPORT = {
    "parameter_table": set(),
    "fmu_support": {"parameter_table"},
    "robot_model": {"parameter_table"},
    "plant_fmu": {"robot_model", "fmu_support", "parameter_table"},
    "controller_fmu": {"robot_model", "fmu_support", "parameter_table"},
    "trajectory_fmu": {"robot_model", "fmu_support", "parameter_table"},
    "sensor_fmu": {"robot_model", "fmu_support", "parameter_table"},
}
#: Model packages the tool itself may import: it reads a robot description (load_urdf) to check it
#: and to build that robot's FMUs, which still carry their own copy of robot_model; and it computes a
#: motion's table (trajectory_fmu.table) that the trajectory FMU carries and evaluates with its own copy.
TOOL_MAY_IMPORT_MODEL = {"robot_model", "trajectory_fmu"}
#: Modules of other model packages the tool may import: plain constants that the FMUs and the tool
#: must agree on, written once (the release number, the refused step's log category).
TOOL_MAY_IMPORT_MODULES = {"armcosim.fmu_support.release", "armcosim.fmu_support.log_categories"}
MODEL_FOLDERS = {name: ROOT / name for name in MODEL_MAY_IMPORT}


def _imports(path: Path, package: list[str]) -> list[str]:
    """Every module a file imports, relative imports resolved against its package (dotted names)."""
    names = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = package[:len(package) - node.level + 1] if node.level else []
            module = ".".join(base + ([node.module] if node.module else []))
            names += [module] if node.module else [f"{module}.{alias.name}" for alias in node.names]
    return names


def _tool_modules() -> dict[str, Path]:
    """armcosim.<subpackage>... -> file, for every module of orchestrator/ but the root __init__."""
    return {"armcosim." + ".".join(path.relative_to(ROOT / "orchestrator").with_suffix("").parts): path
            for path in (ROOT / "orchestrator").rglob("*.py") if path.parent != ROOT / "orchestrator"}


def test_tool_subpackages_import_only_downwards():
    wrong = []
    for module, path in _tool_modules().items():
        own = module.split(".")[1]
        for name in _imports(path, module.split(".")[:-1]):
            parts = name.split(".")
            if parts[0] != "armcosim" or len(parts) < 2 or parts[1] == own:
                continue
            if parts[1] in MODEL_MAY_IMPORT and parts[1] not in TOOL_MAY_IMPORT_MODEL and \
                    name not in TOOL_MAY_IMPORT_MODULES:
                wrong.append(f"{module} imports the model package {name} (the tool builds it by path)")
            elif parts[1] in MAY_IMPORT and parts[1] not in MAY_IMPORT[own]:
                wrong.append(f"{module} ({own}) imports {name} ({parts[1]})")
    assert not wrong, "\n".join(wrong)


def _model_modules() -> dict[str, Path]:
    """armcosim.<model package>.<module> -> file, for every module of the model packages."""
    return {".".join(["armcosim", package, *path.relative_to(folder).with_suffix("").parts]): path
            for package, folder in MODEL_FOLDERS.items() for path in folder.rglob("*.py")}


def _assert_no_import_cycle(modules: dict[str, Path]) -> None:
    """Depth first over the imports among `modules` (those under `if TYPE_CHECKING:` count too: a
    circle that only type hints close is still a circle to the reader)."""
    graph = {module: {name for name in _imports(path, module.split(".")[:-1]) if name in modules}
             for module, path in modules.items()}
    state: dict[str, str] = {}

    def visit(module: str, trail: list[str]) -> None:
        state[module] = "open"
        for child in sorted(graph[module]):
            assert state.get(child) != "open", "import cycle: " + " -> ".join(trail + [module, child])
            if child not in state:
                visit(child, trail + [module])
        state[module] = "done"

    for module in sorted(graph):
        if module not in state:
            visit(module, [])


def test_tool_modules_have_no_import_cycle():
    _assert_no_import_cycle(_tool_modules())


def test_model_modules_have_no_import_cycle():
    """robot_model's readers, model and dynamics (and every other bundled module) import one way."""
    modules = _model_modules()
    assert "armcosim.robot_model.urdf_reader" in modules and "armcosim.robot_model.dynamics" in modules
    _assert_no_import_cycle(modules)


def test_model_packages_import_only_their_declared_neighbours_relatively():
    wrong = []
    for package, folder in MODEL_FOLDERS.items():
        for path in folder.rglob("*.py"):
            dotted = ["armcosim", package, *path.relative_to(folder).with_suffix("").parts]
            source = path.read_text()
            for node in ast.walk(ast.parse(source)):
                if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module and \
                        node.module.split(".")[0] in ("armcosim", *MODEL_MAY_IMPORT):
                    wrong.append(f"{path.relative_to(ROOT)}: absolute import of {node.module} "
                                 "(bundled code must import its neighbours relatively)")
            for name in _imports(path, dotted[:-1]):
                parts = name.split(".")
                # nothing from the root above them either (the release number is fmu_support's own)
                if parts[0] == "armcosim" and len(parts) > 1 and parts[1] != package and \
                        parts[1] not in MODEL_MAY_IMPORT[package]:
                    wrong.append(f"{path.relative_to(ROOT)} imports {name}")
    assert not wrong, "\n".join(wrong)


def test_the_constants_the_tool_shares_with_the_fmus_import_nothing():
    """The tool reads them without loading the FMU glue (pythonfmu) they sit beside."""
    for module in sorted(TOOL_MAY_IMPORT_MODULES):
        path = ROOT / module.split(".")[1] / (module.split(".")[2] + ".py")
        assert _imports(path, module.split(".")[:-1]) == [], module


#: What the engine (armcosim.master) must not reach for: a command's arguments, progress bars, child
#: processes, armcosim's own places and messages, the constants armcosim's FMUs share with the tool
#: (fmu_support: the release, the log categories). Those are the application's (armcosim.application).
NOT_THE_ENGINES = ("argparse", "tqdm", "multiprocessing", "armcosim.locations", "armcosim.notes",
                   "armcosim.robot_scenario", "armcosim.api", "armcosim.__version__", "armcosim.latest_link",
                   "armcosim.fmu_support")
#: The application's infrastructure, which lives in application/ and nowhere in master/.
APPLICATION_MODULES = ("output_folder", "run_record", "child_run", "scratch", "progress", "process_exit",
                       "kept_master", "run_options", "checked_run", "recorded_run", "overrides")


def test_the_engine_holds_no_application_infrastructure():
    master = ROOT / "orchestrator" / "master"
    wrong = [f"master/{name}.py belongs in application/" for name in APPLICATION_MODULES
             if (master / f"{name}.py").exists()]
    assert all((ROOT / "orchestrator" / "application" / f"{name}.py").is_file() for name in APPLICATION_MODULES)
    for path in master.glob("*.py"):
        for name in _imports(path, ["armcosim", "master"]):
            if any(name == banned or name.startswith(banned + ".") for banned in NOT_THE_ENGINES):
                wrong.append(f"{path.relative_to(ROOT)} imports {name}")
    assert not wrong, "\n".join(wrong)


#: What armcosim's application tells the engine rather than the engine knowing it: the folders of its FMU
#: directory (builder.fmu_folders, handed over as a master.scenario.FmuDirectory), the log category of
#: its FMUs' refused step (fmu_support.log_categories, handed over as Scenario.refused_step_categories)
#: and the package of its shipped scenarios (locations.SCENARIO_PACKAGE, as a ShippedScenarios).
ARMCOSIM_SETTINGS_MODULES = ("armcosim.builder.fmu_folders", "armcosim.fmu_support.log_categories")


def _settings_values() -> set[str]:
    """Every string the two settings modules define (folder names, category names)."""
    import importlib

    values: set[str] = set()
    for module in ARMCOSIM_SETTINGS_MODULES:
        for value in vars(importlib.import_module(module)).values():
            values.update(str(item) for item in (value if isinstance(value, tuple) else (value,))
                          if isinstance(item, (str, Path)) and str(item) != ".")
    from armcosim.locations import SCENARIO_PACKAGE

    return values | {SCENARIO_PACKAGE}


def test_the_engine_knows_neither_armcosim_fmu_folders_nor_its_log_categories():
    """master/ imports neither settings module (not even the log categories every other room may read)
    and spells none of their values: a folder name, a category or the shipped scenarios' package in the
    engine would be armcosim's layout known below the application, where a change of it could not be seen."""
    values = _settings_values()
    assert {"native", "fmi3/native", "logStepRefused", "armcosim.scenarios"} <= values   # what it guards
    wrong = []
    for path in (ROOT / "orchestrator" / "master").glob("*.py"):
        tree = ast.parse(path.read_text())
        for name in _imports(path, ["armcosim", "master"]):
            if any(name == module or name.startswith(module + ".") for module in ARMCOSIM_SETTINGS_MODULES):
                wrong.append(f"{path.relative_to(ROOT)} imports {name}")
        for node in ast.walk(tree):
            if isinstance(node, ast.Constant) and isinstance(node.value, str) and (
                    node.value in values or any(value in node.value for value in values if value.startswith("log"))):
                wrong.append(f"{path.relative_to(ROOT)}:{node.lineno} spells {node.value[:60]!r}")
    assert not wrong, "\n".join(wrong)


def test_no_committed_file_holds_merge_conflict_markers():
    # A merge left its markers in a doc once and every test still passed: the text files git tracks
    # must hold none (a line that is exactly a marker; the seven-character runs git writes).
    import subprocess

    tracked = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    markers = ("<" * 7 + " ", "=" * 7 + "\n", ">" * 7 + " ")
    found = []
    for name in tracked:
        path = ROOT / name
        text_file = path.suffix in {".py", ".md", ".c", ".h", ".toml", ".txt", ".html", ".cfg", ".sh", ""}
        if not text_file or not path.is_file():
            continue
        for number, line in enumerate(path.read_text(errors="replace").splitlines(keepends=True), 1):
            if line.startswith(markers) or line == "=" * 7:
                found.append(f"{name}:{number}")
    assert not found, found
