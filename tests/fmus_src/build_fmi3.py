"""Build the FMI 3.0 test FMUs of tests/fmus_src/ (fmi3_slave.c around fmi3_<model>.c, written for
these tests) with gcc and fmpy's FMI 3.0 headers: FMUs of another origin for the master's FMI 3.0
adapter (every value type, arrays with a structural parameter, event mode, terminate requests).

    build_fmi3_test_fmu("arrays", out_dir) -> out_dir / "Arrays3.fmu"
"""
from __future__ import annotations

import subprocess
import tempfile
import uuid
import zipfile
from dataclasses import dataclass
from pathlib import Path

import fmpy

HERE = Path(__file__).resolve().parent
HEADERS = Path(fmpy.__file__).parent / "c-code"
UNSUPPORTED = HERE.parents[1] / "native" / "fmi" / "fmi3_unsupported.c"


@dataclass(frozen=True)
class Var:
    name: str
    type: str                  # Float64, Int8, ..., Boolean, String, Binary, Enumeration
    vr: int
    causality: str             # parameter, structuralParameter, input, output
    start: str | None = None
    depends: tuple[int, ...] = ()          # outputs: value references of the inputs they feed through
    dimensions: tuple[str, ...] = ()       # "3" (a fixed size) or "@1" (the structural parameter of vr 1)
    variability: str | None = None         # None: fixed for parameters, continuous for floats, else discrete


ARRAYS = [
    Var("n", "UInt64", 1, "structuralParameter", "3"),
    Var("k", "Float64", 2, "parameter", "2"),
    Var("u", "Float64", 3, "input", "1 2 3", dimensions=("@1",)),
    Var("y", "Float64", 4, "output", depends=(3,), dimensions=("@1",)),
    Var("m", "Float64", 5, "output", dimensions=("2", "2")),
    Var("x32", "Float32", 6, "output"),
    Var("count8", "Int8", 7, "output"),
    Var("count16", "UInt16", 8, "output"),
    Var("big", "Int64", 9, "output"),
    Var("odd", "Boolean", 10, "output"),
    Var("flag_in", "Boolean", 11, "input", "false"),
    Var("flag_echo", "Boolean", 12, "output", depends=(11,)),
    Var("label", "String", 13, "output"),
    Var("text_in", "String", 14, "input", "none"),
    Var("text_echo", "String", 15, "output", depends=(14,)),
    Var("blob", "Binary", 16, "output"),
    Var("blob_in", "Binary", 17, "input", "00ff"),
    Var("blob_echo", "Binary", 18, "output", depends=(17,)),
    Var("scalar_in", "Float64", 19, "input", "0"),
    Var("scalar_out", "Float64", 20, "output", depends=(19,)),
    Var("level", "Int32", 21, "input", "0"),
    Var("level_echo", "Int32", 22, "output", depends=(21,)),
    Var("mode", "Enumeration", 23, "output"),
    Var("u8", "UInt8", 24, "parameter", "7"),
    Var("i16", "Int16", 25, "parameter", "-5"),
    Var("u32", "UInt32", 26, "parameter", "4000000000"),
    Var("small_sum", "Float64", 27, "output"),
]
EVENTS = [
    Var("period", "Float64", 1, "parameter", "0.0125"),
    Var("stop_at", "Float64", 2, "parameter", "1e9"),
    Var("stop_after", "Int32", 3, "parameter", "0"),
    Var("count", "Int32", 4, "output"),
    Var("updates", "Int32", 5, "output"),
    Var("x", "Float64", 6, "output"),
    Var("level", "Float64", 7, "output", variability="discrete"),
    Var("warn_from", "Float64", 8, "parameter", "1e9"),
    Var("early_at", "Float64", 9, "parameter", "1e9"),
]
MODELS = {"arrays": ("Arrays3", ARRAYS, False), "events": ("Events3", EVENTS, True)}
_CONTINUOUS = {"Float64", "Float32"}
_TEXT = {"String", "Binary"}


def _variable(v: Var) -> str:
    variability = v.variability or {"parameter": "fixed", "structuralParameter": "fixed"}.get(
        v.causality, "continuous" if v.type in _CONTINUOUS else "discrete")
    attributes = f'name="{v.name}" valueReference="{v.vr}" causality="{v.causality}" variability="{variability}"'
    if v.type == "Enumeration":
        attributes += ' declaredType="Mode"'
    if v.start is not None and v.type not in _TEXT:
        attributes += f' start="{v.start}"'
    children = [f'<Start value="{v.start}"/>'] if v.start is not None and v.type in _TEXT else []
    children += [f'<Dimension valueReference="{d[1:]}"/>' if d.startswith("@") else f'<Dimension start="{d}"/>'
                 for d in v.dimensions]
    if not children:
        return f"    <{v.type} {attributes}/>"
    return f"    <{v.type} {attributes}>{''.join(children)}</{v.type}>"


def model_description(identifier: str, variables: list[Var], event_mode: bool) -> str:
    outputs = "\n".join(f'    <Output valueReference="{v.vr}" dependencies="{" ".join(map(str, v.depends))}"/>'
                        if v.depends else f'    <Output valueReference="{v.vr}" dependencies=""/>'
                        for v in variables if v.causality == "output")
    initial = outputs.replace("<Output ", "<InitialUnknown ")
    enumeration = ('  <TypeDefinitions>\n    <EnumerationType name="Mode"><Item name="Low" value="1"/>'
                   '<Item name="High" value="2"/></EnumerationType>\n  </TypeDefinitions>\n'
                   if any(v.type == "Enumeration" for v in variables) else "")
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="{identifier}"
  instantiationToken="{{{uuid.uuid5(uuid.NAMESPACE_URL, identifier)}}}"
  generationTool="armcosim tests/fmus_src (C)" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="{identifier}" canHandleVariableCommunicationStepSize="true"
    hasEventMode="{'true' if event_mode else 'false'}" canGetAndSetFMUState="false" canSerializeFMUState="false"/>
{enumeration}  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.001"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
{chr(10).join(_variable(v) for v in variables)}
  </ModelVariables>
  <ModelStructure>
{outputs}
{initial}
  </ModelStructure>
</fmiModelDescription>
"""


def build_fmi3_test_fmu(model: str, out_dir: Path) -> Path:
    """Compile tests/fmus_src/fmi3_<model>.c into out_dir/<Identifier>.fmu."""
    identifier, variables, event_mode = MODELS[model]
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="armcosim-testfmu3-") as staging:
        library = Path(staging) / f"{identifier}.so"
        subprocess.run(["gcc", "-shared", "-fPIC", "-O1", "-std=c99", "-D_POSIX_C_SOURCE=200809L", "-Wall",
                        "-Werror", "-Wno-unused-function", "-Wno-unused-parameter", f"-I{HEADERS}",
                        f'-DMODEL="fmi3_{model}.c"', "-I", str(HERE), "-o", str(library),
                        str(HERE / "fmi3_slave.c"), str(UNSUPPORTED)],
                       check=True, capture_output=True, text=True)
        path = out_dir / f"{identifier}.fmu"
        with zipfile.ZipFile(path, "w") as archive:
            archive.writestr("modelDescription.xml", model_description(identifier, variables, event_mode))
            archive.write(library, f"binaries/x86_64-linux/{identifier}.so")
    return path
