"""Build the armcosim FMUs with pythonfmu from the model packages' source folders.

Every FMU of one process shares one interpreter and one sys.modules, and pythonfmu imports an
FMU's bundled code by plain module name: two FMUs bundling a package of the same name (or a host that
imported it first) would silently share one copy. So each FMU carries its Python under a package name
private to that FMU and those sources:

    resources/armcosim_twolinkarm_0_2_0_<digest>/            __init__.py (the release's __version__)
        plant_fmu/  robot_model/  fmu_support/                 copies of the model packages
    resources/armcosim_twolinkarm_0_2_0_<digest>_slave.py     the slave module, which pythonfmu loads

The digest is a hash of every bundled file, so a changed source gives another name. The FMI 3.0
versions (`armcosim build --fmi3`, into fmi3/) are built the same way with pythonfmu3: their
package is armcosim3_<model>_..., and their script defines the FMI 3.0 slave around the FMI 2.0 slave
class (fmu_support/fmi3_slave.py). An FMU's binary is then armcosim's own wrapper
(builder/python_wrapper.py) where a C compiler is found. The model
packages import each other relatively (`from ..robot_model.closed_form import ...`), so the copies run
unchanged; only the slave module, which pythonfmu loads as a top-level script, has its relative
imports spelled out with the private name. (A script that merely imports the slave class from the
package fails from the second instantiation on: pythonfmu 0.7.0 keeps no reference of its own to the
script module it loads, so the class must be defined in that module.) Nothing here imports a model
package: their folders are found on disk.
"""
from __future__ import annotations

import hashlib
import importlib.util
import json
import re
import shutil
import sys
import tempfile
import zipfile
from pathlib import Path

from .. import __version__
from .documentation import add_documentation
from .fmu_folders import FMI3_FOLDER
from .fmu_files import fresh_under_lock, staged
from .python_wrapper import install_wrapper, wrapper_kind
from .recipes import RECIPES, FmuRecipe

SLAVE_MODULE_ENTRY = "resources/slavemodule.txt"     # where pythonfmu records the module it imports


def package_folders(names: tuple[str, ...] | list[str]) -> dict[str, Path]:
    """The source folder of each armcosim model package (armcosim.plant_fmu, ...), without importing it."""
    folders = {}
    for name in names:
        spec = importlib.util.find_spec(f"{__package__.rpartition('.')[0]}.{name}")
        if spec is None or not spec.submodule_search_locations:
            raise FileNotFoundError(f"the model package {name!r} is not installed with armcosim")
        folders[name] = Path(list(spec.submodule_search_locations)[0])
    return folders


def bundled_files(folders: dict[str, Path]) -> list[tuple[str, Path]]:
    """(path inside the private package, source file) of every Python file the FMU carries, sorted."""
    return sorted((f"{name}/{path.relative_to(folder).as_posix()}", path)
                  for name, folder in folders.items() for path in folder.rglob("*.py")
                  if "__pycache__" not in path.parts)


def private_package_name(recipe: FmuRecipe, folders: dict[str, Path], fmi3: bool = False) -> str:
    """armcosim_<model>_<release>_<digest of the bundled sources> (FMI 3.0: armcosim3_...): unique to this
    FMU, its FMI version and these sources."""
    digest = hashlib.sha256(__version__.encode())
    for relative, path in bundled_files(folders):
        digest.update(relative.encode() + b"\0" + path.read_bytes() + b"\0")
    digest.update(recipe.robot_json.encode())           # a robot's FMU: the robot it carries
    digest.update(recipe.reference_json.encode())       # a motion's trajectory FMU: its table
    for name, text in recipe.resources:                 # and any FMU's data files
        digest.update(name.encode() + b"\0" + text.encode() + b"\0")
    digest.update(wrapper_kind(fmi3).encode())          # and the binary: armcosim's wrapper or pythonfmu's
    release = __version__.replace(".", "_")
    return f"armcosim{'3' if fmi3 else ''}_{recipe.model_identifier.lower()}_{release}_{digest.hexdigest()[:12]}"


def absolute_imports(source: str, module: str) -> str:
    """The source of `module` (dotted name) with its relative imports made absolute."""
    package = module.split(".")

    def absolute(match: re.Match) -> str:
        indent, dots, rest = match.groups()
        return f"{indent}from {'.'.join(package[:len(package) - len(dots)] + ([rest] if rest else []))} import"

    return re.sub(r"^([ \t]*)from (\.+)([\w.]*) import", absolute, source, flags=re.M)


def robot_subclass(recipe: FmuRecipe) -> str:
    """For a robot's FMU, the source of the slave class's subclass that carries the robot (pythonfmu
    takes the most derived slave class of the module, named as the model identifier); else nothing."""
    if not recipe.robot_json:
        return ""
    robot = json.loads(recipe.robot_json)
    base = recipe.slave.partition(":")[2]
    return (f"\n\nclass {recipe.identifier}({base}):\n"
            f"    robot_json = {recipe.robot_json!r}\n"
            + (f"    reference_json = {recipe.reference_json!r}\n" if recipe.reference_json else "") +
            f"    description = {robot['name'] + ' (' + str(len(robot['joint_names'])) + ' joints): '!r} + {base}.description\n")


def reentry_tail(recipe: FmuRecipe, private: str) -> str:
    """The FMI 2.0 script's last statement: what pythonfmu 0.7.0 leaves behind when it runs the
    script again at every instantiation, settled (fmu_support/script_reentry.py)."""
    return (f"\n\nfrom {private}.fmu_support.script_reentry import settle_reexecution  # noqa: E402\n\n"
            f"settle_reexecution(globals(), locals(), {recipe.model_identifier!r})\n")


def slave_module_of(fmu_path: Path) -> str | None:
    """The module name pythonfmu loads from a built FMU, or None when the file is no such FMU."""
    try:
        with zipfile.ZipFile(fmu_path) as archive:
            return archive.read(SLAVE_MODULE_ENTRY).decode().strip()
    except (OSError, KeyError, zipfile.BadZipFile):
        return None


def fmi3_script(recipe: FmuRecipe, private: str) -> str:
    """The FMI 3.0 FMU's slave script: the FMI 3.0 slave class around the FMI 2.0 one (a robot's FMU:
    its robot subclass, defined here as in the FMI 2.0 script). pythonfmu3's builder finds the class
    by `Fmi3Slave` among its bases, and takes the last one bound to the model identifier."""
    module, _, base = recipe.slave.partition(":")
    name = recipe.model_identifier
    return (f'"""The FMI 3.0 slave of {recipe.file_name}: armcosim\'s FMI 2.0 slave through '
            f'fmu_support.fmi3_slave."""\n'
            f"from pythonfmu3 import Fmi3Slave\n\n"
            f"from {private}.fmu_support.fmi3_slave import ArmcosimFmi3Slave\n"
            f"from {private}.{module} import {base}\n"
            f"{robot_subclass(recipe)}\n"
            f"Fmi2Slave = {name}\n\n\n"
            f"class {name}(ArmcosimFmi3Slave, Fmi3Slave):\n"
            f"    inner_class = Fmi2Slave\n"
            f"    fmi2_options = {dict(recipe.options)!r}\n")


def build_fmu(recipe: FmuRecipe, fmu_dir: Path, folders: dict[str, Path] | None = None, fmi3: bool = False) -> Path:
    """Build one FMU into fmu_dir from the packages' folders (default: the installed ones); fmi3: the
    FMI 3.0 version, with pythonfmu3."""
    if fmi3:
        try:
            from pythonfmu3.builder import FmuBuilder
        except ImportError:
            from armcosim.master.scenario import ScenarioError

            raise ScenarioError("building the FMI 3.0 FMUs needs pythonfmu3, which is not installed: "
                                "pip install 'armcosim[fmi3]'") from None
    else:
        from pythonfmu.builder import FmuBuilder

    folders = folders or package_folders(recipe.packages)
    private = private_package_name(recipe, folders, fmi3)
    module = recipe.slave.partition(":")[0]
    fmu_dir.mkdir(parents=True, exist_ok=True)
    saved_path = list(sys.path)        # pythonfmu inserts the script folder into sys.path for good
    with tempfile.TemporaryDirectory(prefix="armcosim-build-") as staging:
        root = Path(staging) / private
        for relative, source in bundled_files(folders):
            target = root / relative
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(source, target)
        (root / "__init__.py").write_text(
            f'"""armcosim {__version__}: the model code of {recipe.file_name}, private to this FMU."""\n'
            f'__version__ = "{__version__}"\n')
        slave_file = root / (module.replace(".", "/") + ".py")
        script = Path(staging) / f"{private}_slave.py"
        if fmi3:                           # the FMI 2.0 slave stays in the package, the script wraps it
            script.write_text(fmi3_script(recipe, private))
        else:
            script.write_text(absolute_imports(slave_file.read_text(), f"{private}.{module}") + robot_subclass(recipe)
                              + reentry_tail(recipe, private))
            slave_file.unlink()            # the script is the slave module; no second copy of it
        project_files = [root]
        for name, text in recipe.resources:          # into resources/ beside the private package
            (Path(staging) / name).write_text(text)
            project_files.append(Path(staging) / name)
        # pythonfmu writes straight to its destination (and the documentation is appended there): it
        # writes into a temporary folder beside the target, and the whole FMU is moved over it.
        with staged(fmu_dir / recipe.file_name) as partial:
            try:
                built = (FmuBuilder.build_FMU(script, dest=partial.parent, project_files=project_files) if fmi3 else
                         FmuBuilder.build_FMU(script, dest=partial, project_files=project_files, **recipe.options))
            finally:
                sys.path[:] = saved_path
            if Path(built) != partial:
                raise RuntimeError(f"pythonfmu wrote {built}, not {partial}")
            install_wrapper(partial, recipe.model_identifier, fmi3)
            add_documentation(partial, recipe)
    return fmu_dir / recipe.file_name


def ensure_recipe_built(recipe: FmuRecipe, fmu_dir: Path, force: bool = False,
                        fmi3: bool = False, hold: bool = False) -> tuple[Path, bool]:
    """Build one FMU if it is missing or stale (or force), under its lock (armcosim.builder.fmu_files;
    hold: kept shared until release_held); (its path, whether it was built).
    fmi3: its FMI 3.0 version, into fmu_dir/fmi3."""
    fmu_dir = fmu_dir / (FMI3_FOLDER if fmi3 else "")
    path = fmu_dir / recipe.file_name
    rebuilt = fresh_under_lock(path, lambda: not is_stale(path, recipe, fmi3),
                               lambda: build_fmu(recipe, fmu_dir, fmi3=fmi3), force, hold)
    return path, rebuilt


def is_stale(fmu_path: Path, recipe: FmuRecipe, fmi3: bool = False) -> bool:
    """True when the FMU is missing or was built from other sources (or another release) than today's."""
    return slave_module_of(fmu_path) != f"{private_package_name(recipe, package_folders(recipe.packages), fmi3)}_slave"


def ensure_built(fmu_dir: Path | str = "fmus", names: list[str] | None = None,
                 force: bool = False, fmi3: bool = False) -> list[tuple[Path, bool]]:
    """Build the named FMUs (default: all) that are missing or stale; return (path, rebuilt) pairs.
    fmi3: the FMI 3.0 versions, into fmu_dir/fmi3."""
    return [ensure_recipe_built(RECIPES[name], Path(fmu_dir), force, fmi3)
            for name in (names if names is not None else list(RECIPES))]
