"""Build the test FMUs of tests/fmus_src/ (C sources written for these tests) with gcc and fmpy's
FMI 2.0 headers: small FMUs of another origin than pythonfmu, for the corners of the FMI standard
that the armcosim FMUs do not exercise (a terminate request, a pending step, warnings, direct
feedthrough chains and loops, String, Enumeration and Boolean variables, no FMU state).

    build_test_fmu("gain", out_dir) -> out_dir / "Gain.fmu"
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


@dataclass(frozen=True)
class Var:
    name: str
    type: str            # Real, Integer, Boolean, String, Enumeration
    vr: int
    causality: str       # parameter, input, output
    start: str | None = None
    depends: tuple[str, ...] = ()         # outputs: the inputs they feed through


MODELS: dict[str, tuple[str, list[Var], dict[str, str]]] = {
    "terminator": ("Terminator", [
        Var("stop_at", "Real", 0, "parameter", "0.35"),
        Var("pending_polls", "Integer", 1, "parameter", "0"),
        Var("x", "Real", 1, "output"),
        Var("steps", "Integer", 0, "output"),
    ], {"canRunAsynchronuously": "true"}),
    "gain": ("Gain", [
        Var("u", "Real", 0, "input", "1.0"),
        Var("k", "Real", 1, "parameter", "2.0"),
        Var("rate", "Real", 2, "parameter", "0.0"),
        Var("y", "Real", 3, "output", depends=("u",)),
    ], {}),
    "labels": ("Labels", [
        Var("text_in", "String", 0, "input", ""),
        Var("mode_in", "Enumeration", 1, "input", "1"),
        Var("label", "String", 1, "output"),
        Var("echo", "String", 2, "output", depends=("text_in",)),
        Var("mode", "Enumeration", 0, "output"),
        Var("mode_echo", "Enumeration", 2, "output", depends=("mode_in",)),
        Var("high", "Boolean", 0, "output"),
        Var("t_out", "Real", 0, "output"),
    ], {}),
}
_MODE_TYPE = """  <TypeDefinitions>
    <SimpleType name="Mode"><Enumeration><Item name="Low" value="1"/><Item name="High" value="2"/></Enumeration></SimpleType>
  </TypeDefinitions>
"""


def model_description(model: str, identifier: str, variables: list[Var], options: dict[str, str],
                      undeclared: bool) -> str:
    lines = []
    for v in variables:
        variability = {"parameter": "fixed"}.get(v.causality, "continuous" if v.type == "Real" else "discrete")
        typed = "<Enumeration declaredType=\"Mode\"" if v.type == "Enumeration" else f"<{v.type}"
        start = f' start="{v.start}"' if v.start is not None and v.causality != "output" else ""
        initial = ' initial="calculated"' if v.causality == "output" else ""
        lines.append(f'    <ScalarVariable name="{v.name}" valueReference="{v.vr}" causality="{v.causality}" '
                     f'variability="{variability}"{initial}>{typed}{start}/></ScalarVariable>')
    index = {v.name: position for position, v in enumerate(variables, start=1)}
    outputs = []
    for v in variables:
        if v.causality == "output":
            dependencies = "" if undeclared else f' dependencies="{" ".join(str(index[d]) for d in v.depends)}"'
            outputs.append(f'      <Unknown index="{index[v.name]}"{dependencies}/>')
    extra = "".join(f' {key}="{value}"' for key, value in options.items())
    enumeration = _MODE_TYPE if any(v.type == "Enumeration" for v in variables) else ""
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="{identifier}" guid="{{{uuid.uuid5(uuid.NAMESPACE_URL, identifier)}}}"
  generationTool="armcosim tests/fmus_src (C)" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="{identifier}" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="false" canSerializeFMUstate="false" canNotUseMemoryManagementFunctions="true"{extra}/>
{enumeration}  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.001"/>
  <ModelVariables>
{chr(10).join(lines)}
  </ModelVariables>
  <ModelStructure>
    <Outputs>
{chr(10).join(outputs)}
    </Outputs>
    <InitialUnknowns>
{chr(10).join(outputs)}
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"""


def build_test_fmu(model: str, out_dir: Path, undeclared: bool = False) -> Path:
    """Compile tests/fmus_src/<model>.c into out_dir/<Identifier>.fmu; undeclared: the model
    description leaves out every `dependencies` attribute (FMI 2.0: depends on all inputs)."""
    identifier, variables, options = MODELS[model]
    if undeclared:
        identifier += "Undeclared"
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="armcosim-testfmu-") as staging:
        library = Path(staging) / f"{identifier}.so"
        subprocess.run(["gcc", "-shared", "-fPIC", "-O1", "-Wall", "-Werror", "-Wno-unused-function",
                        "-Wno-unused-parameter", f"-I{HEADERS}", "-DFMI2_FUNCTION_PREFIX=",
                        f'-DMODEL="{model}.c"', "-I", str(HERE), "-o", str(library), str(HERE / "fmi2_slave.c")],
                       check=True, capture_output=True, text=True)
        path = out_dir / f"{identifier}.fmu"
        with zipfile.ZipFile(path, "w") as archive:
            archive.writestr("modelDescription.xml",
                             model_description(model, identifier, variables, options, undeclared))
            archive.write(library, f"binaries/linux64/{identifier}.so")
    return path
