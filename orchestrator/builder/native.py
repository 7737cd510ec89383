"""Build the native (C99) FMUs: the same variables as the pythonfmu FMUs, no Python inside.

For each model the pythonfmu FMU's modelDescription.xml is the source of truth for names, value
references, causalities, units, ranges and defaults: it is read at build time and transformed
(a GUID of its own, no needsExecutionTool, the capability flags of the C code). A C header,
fmu_variables.h, is generated from it; the C model (native/models/<model>/model.h) must define a
field M_<name> for every variable, so a variable the Python FMU declares and the C model does not
know stops the build with its name. The linux64 binary is compiled by builder.c_objects (the
sources in parallel, objects cached by content), and sources/ plus sources/buildDescription.xml let
any importer compile the FMU for its own platform.
"""
from __future__ import annotations

import functools
import hashlib
import math
import re
import shutil
import tempfile
import uuid
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

from .. import __version__ as ARMCOSIM_VERSION
from ..fmu_support.log_categories import STEP_REFUSED_CATEGORY
from .c_objects import (RELEASE_FLAGS, CompileError, LibraryBuild, build_library, compile_flags, find_compiler,
                        fmi_headers, in_parallel, native_folder)
from .fmu_files import fresh_under_lock, staged
from .fmu_folders import NATIVE_FOLDER
from .generated_text import c_string_literal

NATIVE = native_folder()
#: Compiler flags of the build here (and the tests): C99, warnings are errors, no FMA contraction
#: (x * y + z must round twice, as Python's float arithmetic does, for bit-identical results).
#: sin and cos stay separate calls, as in Python (GCC would otherwise merge sin(x), cos(x) into sincos).
C_FLAGS = ("-std=c99 -Wall -Wextra -Werror -ffp-contract=off -fno-builtin-sin -fno-builtin-cos "
           "-fvisibility=hidden")
#: What importers need beyond C99 and libm for the same bits: no contraction of a * b + c into one
#: fused operation, and the libm calls the code makes (GCC's spelling; other compilers have their own).
IMPORTER_COMPILER_OPTIONS = "-ffp-contract=off -fno-builtin-sin -fno-builtin-cos"
#: What the FMI 2.0 and FMI 3.0 glues share (native_fmi3.GLUE3 lists it too).
GLUE_COMMON = ("fmi/glue_common.c", "fmi/glue_common.h", "fmi/armcosim_model.h", "fmi/armcosim_symbols.h",
               "fmi/libm_versions.h", "fmi/pyformat.c", "fmi/pyformat.h", "fmi/call_arguments.c",
               "fmi/call_arguments.h")
GLUE = ("fmi/fmi2_glue.c", *GLUE_COMMON)
#: Forced into every C file of the build (-include): binds libm's oldest symbol versions, so the
#: binaries load on glibc 2.17 (see the header).
LIBM_VERSIONS = "libm_versions.h"
COMMON = ("models/common/arm_dynamics.c", "models/common/arm_dynamics.h")
#: A namespace for the native FMUs' GUIDs (uuid5 of the model's description and sources).
GUID_NAMESPACE = uuid.UUID("6f0c3f7e-4b7a-5d43-9a51-0b7c1f0e2a13")


class NativeBuildError(RuntimeError):
    """The native FMUs cannot be built: a tool is missing, or the C model and the FMU disagree."""


@dataclass(frozen=True)
class NativeRecipe:
    """One native FMU: its pythonfmu twin's file name, the C model directory, the model's sources.

    A source named `dir/file` is native/models/dir/file (a part shared with another model), a plain
    name is in the model's own directory. `generated` are headers written for this one build (a
    robot FMU's robot_description.h): (file name, text)."""

    file_name: str
    model_dir: str
    sources: tuple[str, ...]
    common: tuple[str, ...] = COMMON
    generated: tuple[tuple[str, str], ...] = ()
    #: A library beyond libm (the MuJoCo plant's libmujoco): compiler flags (its include folder), the
    #: shared library linked (found at run time through the rpath $ORIGIN, beside the FMU's binary),
    #: the files the FMU carries for it ((path in the FMU, file): the library, its licence) and the
    #: sentence of documentation/licenses/license.txt that names it.
    extra_c_flags: str = ""
    shared_library: str | None = None
    bundled: tuple[tuple[str, str], ...] = ()
    bundled_licence: str = ""

    @property
    def model_identifier(self) -> str:
        return self.file_name.removesuffix(".fmu")

    def source_paths(self) -> list[Path]:
        return [NATIVE / name for name in (*GLUE, *self.common, *(
            f"models/{s}" if "/" in s else f"models/{self.model_dir}/{s}" for s in self.sources))]


RECIPES: dict[str, NativeRecipe] = {recipe.file_name: recipe for recipe in (
    NativeRecipe("TwoLinkArm.fmu", "two_link_arm", ("manipulator.c", "manipulator.h", "plant.h", "plant_model.h",
                                                    "plant_arm.c", "model.c", "model.h")),
    NativeRecipe("FoNftsmController.fmu", "fo_nftsm_controller",
                 ("gains.c", "gains.h", "observer.c", "observer.h", "gl_fractional.c", "gl_fractional.h",
                  "controller_joints.h", "fractional.c", "fractional.h", "nominal.h", "nominal_model.h",
                  "nominal_arm.c", "control_law.c", "control_law.h", "controller_model.h", "model.c", "model.h")),
    NativeRecipe("SineTrajectory.fmu", "sine_trajectory",
                 ("sine.c", "sine.h", "sine_joints.h", "trajectory_model.h", "model.c", "model.h")),
)}


def c_name(name: str) -> str:
    """The C identifier of an FMI variable name: q[1] -> q_1."""
    identifier = re.sub(r"\[(\d+)\]", r"_\1", name)
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", identifier):
        raise NativeBuildError(f"variable {name!r} has no C identifier (only names like x or x[1] are supported)")
    return identifier


def c_double_literal(value: float) -> str:
    if math.isinf(value):
        return "INFINITY" if value > 0 else "(-INFINITY)"
    text = repr(float(value))
    return text if any(c in text for c in ".en") else text + ".0"


def require_tools() -> str:
    """The C compiler this build needs (CC, else cc, gcc or clang on PATH), or NativeBuildError saying so."""
    compiler = find_compiler()
    if not compiler:
        raise NativeBuildError("building the native FMUs needs a C99 compiler (cc, gcc or clang; or set CC) on PATH; "
                               "install one (e.g. apt-get install gcc) and run again")
    return compiler


def compile_sources(compiler: str, build: LibraryBuild, identifier: str) -> None:
    """build_library, its failure a NativeBuildError naming the FMU."""
    try:
        build_library(compiler, build)
    except CompileError as error:
        raise NativeBuildError(f"compiling the native {identifier} failed: {error}") from error


# ----- model description -----------------------------------------------------------------------------
def native_model_description(python_xml: bytes, sources_digest: str) -> tuple[ET.Element, str]:
    """The native FMU's modelDescription: the pythonfmu one with its own GUID and the C code's flags."""
    root = ET.fromstring(python_xml)
    for element in root.iter():            # the Python GUID and build time must not decide the new GUID
        element.tail = element.tail
    variables = ET.tostring(root.find("ModelVariables"))
    guid = "{" + str(uuid.uuid5(GUID_NAMESPACE, root.get("modelName") + sources_digest +
                                hashlib.sha256(variables).hexdigest())) + "}"
    root.set("guid", guid)
    root.set("generationTool", f"armcosim {ARMCOSIM_VERSION} native C99 FMU")
    root.attrib.pop("generationDateAndTime", None)
    cosim = root.find("CoSimulation")
    cosim.attrib.pop("needsExecutionTool", None)
    cosim.set("canBeInstantiatedOnlyOncePerProcess", "false")
    cosim.set("canNotUseMemoryManagementFunctions", "false")   # memory comes from the importer's callbacks
    cosim.set("canGetAndSetFMUstate", "true")
    cosim.set("canSerializeFMUstate", "true")
    cosim.set("canInterpolateInputs", "false")
    cosim.set("providesDirectionalDerivative", "false")
    return root, guid


def _variables(root: ET.Element) -> list[dict]:
    found = []
    for node in root.find("ModelVariables"):
        typed = node[0]
        found.append(dict(name=node.get("name"), vr=int(node.get("valueReference")),
                          causality=node.get("causality", "local"), type=typed.tag, start=typed.get("start"),
                          min=typed.get("min"), max=typed.get("max"), description=node.get("description")))
    return found


#: The allowed range as the Python FMUs print it, at the end of each parameter's description.
RANGE_TEXT = re.compile(r"; allowed ([\[(][^;]*[\])])$")


def _bound(text: str | None, integer: bool, default: float) -> str:
    """A declared min or max as a C literal (none: unbounded)."""
    if text is None:
        return c_double_literal(default)
    return str(int(text)) + ".0" if integer else c_double_literal(float(text))


#: An indexed FMI variable: base[1], base[2][3].
INDEXED_NAME = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])+)")
#: A family of indexed variables in model.h: `#define M_q_(i) (m->q[(i) - 1])`, `#define M_x_(i, k) ...`.
FAMILY_MACRO = re.compile(r"#define\s+M_(\w+)_\(([A-Za-z_][\w, ]*)\)")


def family_aliases(names: list[str], model_header_text: str) -> dict[str, str]:
    """FMI name -> its family's macro call, for the indexed names that model.h declares as a family.

    A model of n joints (n fixed when the FMU is built) declares `M_q_(i)` once instead of M_q_1 ..
    M_q_n; q[3] is then M_q_(3). Names of no family (or of the wrong number of indices) are left out.
    """
    families = {base: len(parameters.split(",")) for base, parameters in FAMILY_MACRO.findall(model_header_text)}
    aliases = {}
    for name in names:
        found = INDEXED_NAME.fullmatch(name)
        if found is None:
            continue
        indices = re.findall(r"\d+", found.group(2))
        if families.get(found.group(1)) == len(indices):
            aliases[name] = f"M_{found.group(1)}_({', '.join(indices)})"
    return aliases


def variables_header(root: ET.Element, guid: str, model_header: Path) -> str:
    """fmu_variables.h: X-macro tables of every variable, generated from the model description.

    Everything comes from the description: value references, names, start values (written with
    repr by the Python slaves, so exact), and min/max. The Python FMUs declare an open bound by its
    nearest allowed double (l2 in (1, 2) as min = 1.0000000000000002), so "refuse below min or above
    max" refuses exactly the doubles the Python check refuses; the message's interval text is the
    one the Python FMU puts at the end of the parameter's description ("; allowed (1, 2)").
    """
    identifier = root.find("CoSimulation").get("modelIdentifier")
    variables = _variables(root)
    text = model_header.read_text()
    known = set(re.findall(r"#define\s+M_(\w+)", text))
    aliases = family_aliases([v["name"] for v in variables if c_name(v["name"]) not in known], text)
    unknown = [v["name"] for v in variables if c_name(v["name"]) not in known and v["name"] not in aliases]
    if unknown:
        raise NativeBuildError(f"the Python FMU {identifier} declares {', '.join(unknown)}, which the C model "
                               f"{model_header} does not know: add M_{c_name(unknown[0])} "
                               "(and the code behind it) there")
    categories = {c.get("name") for c in root.iter("Category")}
    lines = [f"/* Generated by armcosim's native build from the pythonfmu {identifier} modelDescription.xml."
             " Do not edit. */",
             "#ifndef ARMCOSIM_FMU_VARIABLES_H", "#define ARMCOSIM_FMU_VARIABLES_H", "", "#include <math.h>", "",
             f"#define ARMCOSIM_MODEL_IDENTIFIER {c_string_literal(identifier)}",
             f"#define ARMCOSIM_GUID {c_string_literal(guid)}",
             f"#define ARMCOSIM_CHECKSUM 0x{hashlib.sha256(guid.encode()).hexdigest()[:8]}u"]
    for status in ("Ok", "Warning", "Discard", "Error", "Fatal"):
        category = f"logStatus{status}"
        lines.append(f"#define ARMCOSIM_CATEGORY_{status.upper()} "
                     f"{c_string_literal(category if category in categories else 'logAll')}")
    refused = STEP_REFUSED_CATEGORY if STEP_REFUSED_CATEGORY in categories else "logStatusDiscard"
    lines.append(f"#define ARMCOSIM_CATEGORY_STEP_REFUSED {c_string_literal(refused)}")
    if aliases:
        lines += ["", "/* The variables of the model's families: M_q_3 is M_q_(3) */"]
        lines += [f"#define M_{c_name(name)} {alias}" for name, alias in aliases.items()]
    lines += ["", "/* X(vr, REAL|INTEGER, c_name, name, start, min, max, range_text): refused below min or above max */",
              "#define ARMCOSIM_PARAMETERS(X) \\"]
    for v in variables:
        if v["causality"] != "parameter":
            continue
        if v["type"] not in ("Real", "Integer") or v["start"] is None:
            raise NativeBuildError(f"{identifier}: parameter {v['name']} is a {v['type']} without start; the C "
                                   "glue has Real and Integer parameters with start values")
        integer = v["type"] == "Integer"
        found = RANGE_TEXT.search(v["description"] or "")
        if found is None:
            raise NativeBuildError(f"{identifier}: the description of parameter {v['name']} does not end with "
                                   "'; allowed <range>', which the refusal messages quote")
        start = str(int(v["start"])) if integer else c_double_literal(float(v["start"]))
        lines.append(f"    X({v['vr']}, {v['type'].upper()}, {c_name(v['name'])}, {c_string_literal(v['name'])}, {start}, "
                     f"{_bound(v['min'], integer, -math.inf)}, {_bound(v['max'], integer, math.inf)}, "
                     f"{c_string_literal(found.group(1))}) \\")
    lines += ["", "", "/* X(vr, c_name, name, start) */", "#define ARMCOSIM_REAL_INPUTS(X) \\"]
    for v in variables:
        if v["causality"] == "input":
            if v["type"] != "Real":
                raise NativeBuildError(f"{identifier}: input {v['name']} is {v['type']}; the C glue has Real inputs only")
            lines.append(f"    X({v['vr']}, {c_name(v['name'])}, {c_string_literal(v['name'])}, "
                         f"{c_double_literal(float(v['start'] or 0.0))}) \\")
    lines += ["", "", "/* X(vr, c_name, name) */", "#define ARMCOSIM_REAL_OUTPUTS(X) \\"]
    for v in variables:
        if v["causality"] == "output":
            if v["type"] != "Real":
                raise NativeBuildError(f"{identifier}: output {v['name']} is {v['type']}; the C glue has Real outputs only")
            lines.append(f"    X({v['vr']}, {c_name(v['name'])}, {c_string_literal(v['name'])}) \\")
    others = [v["name"] for v in variables if v["causality"] not in ("parameter", "input", "output")]
    if others:
        raise NativeBuildError(f"{identifier}: variables {others} have a causality the C glue does not handle")
    lines += ["", "", "#endif", ""]
    return "\n".join(lines)


def build_description(identifier: str, sources: list[str], shared_library: str | None = None) -> str:
    """sources/buildDescription.xml (FMI 2.0.4 takes FMI 3.0's build description)."""
    root = ET.Element("fmiBuildDescription", fmiVersion="3.0")
    configuration = ET.SubElement(root, "BuildConfiguration", modelIdentifier=identifier,
                                  description="C99 and libm only; compile without floating-point contraction "
                                              "(-ffp-contract=off) for results bit-identical to the Python FMUs")
    files = ET.SubElement(configuration, "SourceFileSet", language="C99", compilerOptions=IMPORTER_COMPILER_OPTIONS)
    for name in sources:
        if name.endswith(".c"):
            ET.SubElement(files, "SourceFile", name=name)
    ET.SubElement(configuration, "Library", name="m", external="true", description="the C math library")
    if shared_library:
        ET.SubElement(configuration, "Library", name=Path(shared_library).name, external="false",
                      description="carried in binaries/linux64/; its headers are the ones of its version")
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


#: The sentence of the pythonfmu FMU's documentation that says how it runs, and the native one's.
PYTHONFMU_SENTENCE = re.compile(r"with pythonfmu\s*\(a Python slave: the host needs Python with numpy\)")
NATIVE_SENTENCE = ("as native C99 code (no Python: the C library and libm only; sources/ and "
                   "sources/buildDescription.xml build it for any platform)")


def _native_documentation(archive: zipfile.ZipFile) -> dict[str, str]:
    """documentation/ of the pythonfmu FMU (the model, its equations, its variables: the same here),
    saying how the native FMU runs, with the licence of what the native FMU bundles."""
    names = set(archive.namelist())
    found = {}
    if "documentation/index.html" in names:
        page, replaced = PYTHONFMU_SENTENCE.subn(NATIVE_SENTENCE, archive.read("documentation/index.html").decode())
        if replaced == 1:                  # only a page that no longer says it needs Python
            found["documentation/index.html"] = page
    if "documentation/licenses/armcosim-LICENSE.txt" in names:
        found["documentation/licenses/armcosim-LICENSE.txt"] = archive.read(
            "documentation/licenses/armcosim-LICENSE.txt").decode()
        found["documentation/licenses/license.txt"] = (
            "This native FMU bundles only armcosim's C code, under sources/ and compiled under binaries/ "
            "(armcosim-LICENSE.txt, MIT).\n")
    return found


def bundle_library(unzip: Path, recipe: NativeRecipe) -> None:
    """Copy the files the recipe bundles into the FMU folder unzip and say so in its licence list."""
    for name, source in recipe.bundled:
        (unzip / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(source, unzip / name)
    page = unzip / "documentation" / "index.html"
    if recipe.shared_library and page.is_file():         # the page says what the binary needs
        page.write_text(page.read_text().replace(
            "(no Python: the C library and libm only;",
            f"(no Python: the C library, libm and {Path(recipe.shared_library).name}, which the FMU carries in "
            "binaries/linux64/;"))
    listed = unzip / "documentation" / "licenses" / "license.txt"
    if recipe.bundled_licence and listed.is_file():
        listed.write_text(listed.read_text().replace("bundles only armcosim's C code", "bundles armcosim's C code")
                          + recipe.bundled_licence + "\n")


def stage_fmu_files(unzip: Path, sources: list[Path], documentation: dict[str, str]) -> list[str]:
    """Copy the C sources into the FMU folder unzip's sources/ and write its documentation files
    (path in the FMU -> text); return the sources' names, in order."""
    (unzip / "sources").mkdir(parents=True)
    for source in sources:
        shutil.copy2(source, unzip / "sources" / source.name)
    for name, text in documentation.items():
        (unzip / name).parent.mkdir(parents=True, exist_ok=True)
        (unzip / name).write_text(text)
    return [source.name for source in sources]


def pack_fmu(unzip: Path, target: Path) -> None:
    """Zip the FMU folder unzip into target (written beside it under a temporary name and moved over
    it: target is whole or absent, and a link there is replaced, never written through)."""
    with staged(target) as partial:
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as archive:
            for path in sorted(unzip.rglob("*")):
                if path.is_file():
                    archive.write(path, path.relative_to(unzip).as_posix())


# ----- the build --------------------------------------------------------------------------------------------
def build_native_fmu(recipe: NativeRecipe, python_fmu: Path, out_dir: Path) -> Path:
    """Build one native FMU from its pythonfmu twin's description into out_dir; return its path."""
    compiler = require_tools()
    sources = recipe.source_paths()
    digest = hashlib.sha256(b"".join(p.name.encode() + p.read_bytes() for p in sources) +
                            b"".join(name.encode() + text.encode() for name, text in recipe.generated)).hexdigest()
    with zipfile.ZipFile(python_fmu) as archive:
        python_xml = archive.read("modelDescription.xml")
        documentation = _native_documentation(archive)
    root, guid = native_model_description(python_xml, digest)
    header = variables_header(root, guid, NATIVE / "models" / recipe.model_dir / "model.h")
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=f"armcosim-native-{recipe.model_identifier}-") as work:
        unzip = Path(work) / "fmu"
        names = stage_fmu_files(unzip, sources, documentation)
        for name, text in recipe.generated:
            (unzip / "sources" / name).write_text(text)
            names.append(name)
        (unzip / "sources" / "fmu_variables.h").write_text(header)
        (unzip / "sources" / "buildDescription.xml").write_text(build_description(recipe.model_identifier, names,
                                                                                      recipe.shared_library))
        # FMI 2.0's own list of sources (fmpy's CMake build reads it) beside the FMI 2.0.4 buildDescription.
        listed = ET.SubElement(root.find("CoSimulation"), "SourceFiles")
        for name in names:
            if name.endswith(".c"):
                ET.SubElement(listed, "File", name=name)
        ET.indent(root, space="\t")
        (unzip / "modelDescription.xml").write_bytes(
            ET.tostring(root, encoding="UTF-8", xml_declaration=True) + b"\n")
        bundle_library(unzip, recipe)
        binary = unzip / "binaries" / "linux64" / f"{recipe.model_identifier}.so"
        binary.parent.mkdir(parents=True, exist_ok=True)
        flags = compile_flags(["-I" + str(fmi_headers()), "-I."], C_FLAGS, recipe.extra_c_flags,
                              ["-include", LIBM_VERSIONS], RELEASE_FLAGS)
        libraries, rpath = ("-lm",), ()
        if recipe.shared_library:        # linked by its file, found beside the binary at run time
            libraries, rpath = (recipe.shared_library, "-lm"), ("-Wl,-rpath,$ORIGIN",)
        compile_sources(compiler, LibraryBuild(unzip / "sources", Path(work) / "objects",
                                               tuple(n for n in names if n.endswith(".c")), flags, rpath,
                                               libraries, binary), recipe.model_identifier)
        target = out_dir / recipe.file_name
        pack_fmu(unzip, target)
    return target


def is_out_of_date(target: Path, inputs: Iterable[Path]) -> bool:
    """target is missing or older than one of the files it is built from."""
    if not target.is_file():
        return True
    built = target.stat().st_mtime
    return any(p.stat().st_mtime > built for p in inputs)


def native_is_stale(target: Path, recipe: NativeRecipe, python_fmu: Path) -> bool:
    return is_out_of_date(target, (*recipe.source_paths(), python_fmu, Path(__file__)))


def ensure_native_fmus(fmu_dir: Path | str, force: bool, names: list[str] | None, folder: str,
                       inputs: Callable[[NativeRecipe], Iterable[Path]],
                       build: Callable[[NativeRecipe, Path, Path], Path]) -> list[tuple[Path, bool]]:
    """Build the pythonfmu FMUs (the source of the descriptions), then with build(recipe, python FMU,
    out folder) each native FMU of fmu_dir/folder that force asks for anew, is missing, or is older
    than its pythonfmu twin or one of inputs(recipe); return (path, rebuilt) of each."""
    from .pythonfmu_build import ensure_built

    fmu_dir = Path(fmu_dir)
    wanted = names if names is not None else list(RECIPES)
    ensure_built(fmu_dir, wanted)

    def made(name: str) -> tuple[Path, bool]:
        recipe = RECIPES[name]
        target = fmu_dir / folder / recipe.file_name
        return target, fresh_under_lock(target, lambda: not is_out_of_date(target, (*inputs(recipe), fmu_dir / name)),
                                        lambda: build(recipe, fmu_dir / name, fmu_dir / folder), force)

    return in_parallel([functools.partial(made, name) for name in wanted])


def ensure_native_built(fmu_dir: Path | str = "fmus", force: bool = False,
                        names: list[str] | None = None) -> list[tuple[Path, bool]]:
    """Build the pythonfmu FMUs (the source of the descriptions) and the native ones into fmu_dir/native."""
    return ensure_native_fmus(fmu_dir, force, names, NATIVE_FOLDER,
                              lambda recipe: (*recipe.source_paths(), Path(__file__)), build_native_fmu)
