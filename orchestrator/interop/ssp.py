"""Export a scenario as an SSP 1.0 package that other FMI tools (libcosim, Ecos, ...) can run.

The package is a zip with SystemStructure.ssd at its root and the FMUs under resources/. The SSD
holds one Component per scenario instance (named as the instance), a Connector for each of its
inputs, outputs and parameters, the scenario's parameter values as an inline ParameterSet, the
connections, and a DefaultExperiment with the start and stop time and the step size.

Choices made for the tools that read it (docs/fmi-notes.md):
- no system-level connectors: libcosim and Ecos reject them;
- the exact prefixes ssd:, ssc:, ssv: (libcosim matches element names literally, not namespaces);
- the step size as libcosim's `com.opensimulationplatform` annotation (SSP 1.0 has no field for it);
- real values written with repr(), the shortest text that reads back as the same double.
SSP 1.0 has no master algorithm: libcosim steps all FMUs in parallel from the outputs of t_k
(armcosim's "jacobi"); the scenario's algorithm and order are kept in an armcosim annotation.

FMI 3.0 components (SSP 1.0 predates FMI 3.0, docs/fmi3.md): a connector per scalar of SSP 1.0's
types, Float32 and Float64 as ssc:Real, the integer types that fit its 32-bit ssc:Integer
(Int8 to Int32, UInt8, UInt16) as ssc:Integer, Binary as ssc:Binary. SSP 1.0 has no arrays: an array
is exported as one connector per element named as armcosim names them (q[1], q[2]), which
armcosim reads back but a tool that looks connectors up as FMI variable names does not find; UInt32,
Int64, UInt64 and Clock variables get no connector (export_notes says so for the scenario).
"""
from __future__ import annotations

import os
import tempfile
import zipfile
from pathlib import Path
from xml.etree.ElementTree import Element, SubElement, indent, register_namespace, tostring

from armcosim.builder.generated_text import xml_text
from armcosim.master.adapter import ports_of
from armcosim.master.scenario import Scenario, ScenarioError, split_reference

NAMESPACES = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
    "armcosim": "urn:armcosim:ssp:scenario",
}
OSP_ANNOTATION = "com.opensimulationplatform"
ARMCOSIM_ANNOTATION = "org.armcosim.scenario"
SSD_NAME = "SystemStructure.ssd"
CONNECTOR_KINDS = ("input", "output", "parameter")   # FMI causalities that are also SSP connector kinds
#: FMI type -> SSP 1.0 connector type (ssc:...); FMI 3.0 types SSP 1.0 cannot hold are absent.
SSP_TYPES = {"Real": "Real", "Integer": "Integer", "Boolean": "Boolean", "String": "String",
             "Enumeration": "Enumeration", "Float64": "Real", "Float32": "Real", "Int8": "Integer",
             "UInt8": "Integer", "Int16": "Integer", "UInt16": "Integer", "Int32": "Integer", "Binary": "Binary"}

for _prefix, _uri in NAMESPACES.items():
    register_namespace(_prefix, _uri)


def _tag(prefix: str, name: str) -> str:
    return f"{{{NAMESPACES[prefix]}}}{name}"


def format_value(kind: str, value: object) -> str:
    """An SSV value attribute: repr() for reals (round-trips exactly), lower-case booleans."""
    if kind == "Real":
        return repr(float(value))
    if kind == "Boolean":
        return "true" if value else "false"
    return str(value)


def _enumeration_item(variable, value: object) -> str:
    """An Enumeration parameter's SSV value: the name of the item whose value it is."""
    for item in variable.declaredType.items if variable.declaredType is not None else ():
        if int(item.value) == value:
            return item.name
    return str(value)


def resource_names(scenario: Scenario) -> dict[str, str]:
    """instance -> 'resources/File.fmu'; instances of the same FMU file share one resource."""
    by_name: dict[str, Path] = {}
    sources = {}
    for name, spec in scenario.instances.items():
        known = by_name.setdefault(spec.fmu.name, spec.fmu.resolve())
        if known != spec.fmu.resolve():
            raise ScenarioError(f"instance {name!r}: FMU {str(spec.fmu)!r} has the same file name as "
                                f"{str(known)!r}; an SSP keeps FMUs by file name under resources/")
        sources[name] = f"resources/{spec.fmu.name}"
    return sources


def system_structure(scenario: Scenario, descriptions: dict[str, object]) -> Element:
    """The SSD element tree for a checked scenario; descriptions: instance -> fmpy ModelDescription."""
    sources = resource_names(scenario)
    root = Element(_tag("ssd", "SystemStructureDescription"), {"version": "1.0", "name": scenario.name})
    system = SubElement(root, _tag("ssd", "System"), {
        "name": scenario.name,
        "description": f"armcosim scenario {scenario.name!r} exported as SSP 1.0"})
    elements = SubElement(system, _tag("ssd", "Elements"))
    for name in scenario.order:
        elements.append(_component(name, sources[name], descriptions[name],
                                   scenario.instances[name].parameters))
    connections = SubElement(system, _tag("ssd", "Connections"))
    for target, source in scenario.connections.items():
        start_element, start_connector = split_reference(source)
        end_element, end_connector = split_reference(target)
        SubElement(connections, _tag("ssd", "Connection"), {
            "startElement": start_element, "startConnector": start_connector,
            "endElement": end_element, "endConnector": end_connector})
    enumerations = {v.declaredType.name: v.declaredType for d in descriptions.values() for v in d.modelVariables
                    if v.type == "Enumeration" and v.declaredType is not None and v.causality in CONNECTOR_KINDS}
    if enumerations:
        listed = SubElement(root, _tag("ssd", "Enumerations"))
        for name, declared in sorted(enumerations.items()):
            enumeration = SubElement(listed, _tag("ssc", "Enumeration"), {"name": name})
            for item in declared.items:
                SubElement(enumeration, _tag("ssc", "Item"), {"name": item.name, "value": str(item.value)})
    experiment = SubElement(root, _tag("ssd", "DefaultExperiment"), {
        "startTime": repr(float(scenario.start_time)), "stopTime": repr(float(scenario.stop_time))})
    annotations = SubElement(experiment, _tag("ssd", "Annotations"))
    osp = SubElement(annotations, _tag("ssc", "Annotation"), {"type": OSP_ANNOTATION})
    algorithm = SubElement(osp, _tag("osp", "Algorithm"))
    SubElement(algorithm, _tag("osp", "FixedStepAlgorithm"), {"baseStepSize": repr(float(scenario.step_size))})
    ours = SubElement(annotations, _tag("ssc", "Annotation"), {"type": ARMCOSIM_ANNOTATION})
    master = SubElement(ours, _tag("armcosim", "Master"), {
        "algorithm": scenario.algorithm, "order": " ".join(scenario.order),
        "instances": " ".join(scenario.instances)})          # the scenario's instance order: its CSV columns
    for ref in scenario.record or []:
        SubElement(master, _tag("armcosim", "Record"), {"variable": ref})
    for joint in scenario.tracking:            # an ssc:Annotation holds one element: all inside Master
        SubElement(master, _tag("armcosim", "Joint"), dict(joint))
    return root


def _component(name: str, source: str, description, parameters: dict[str, object]) -> Element:
    component = Element(_tag("ssd", "Component"), {
        "name": name, "type": "application/x-fmu-sharedlibrary", "source": source})
    connectors = SubElement(component, _tag("ssd", "Connectors"))
    variables = ports_of(description)          # FMI 2.0 variables; FMI 3.0 arrays as their elements
    for variable in variables.values():
        if variable.causality in CONNECTOR_KINDS and variable.type in SSP_TYPES:
            connector = SubElement(connectors, _tag("ssd", "Connector"),
                                   {"name": variable.name, "kind": variable.causality})
            if variable.type == "Enumeration":     # SSP 1.0: the type by name (ssd:Enumerations)
                SubElement(connector, _tag("ssc", "Enumeration"), {"name": variable.declaredType.name})
            else:
                SubElement(connector, _tag("ssc", SSP_TYPES[variable.type]))
    if parameters:
        bindings = SubElement(component, _tag("ssd", "ParameterBindings"))
        binding = SubElement(bindings, _tag("ssd", "ParameterBinding"))
        values = SubElement(binding, _tag("ssd", "ParameterValues"))
        parameter_set = SubElement(values, _tag("ssv", "ParameterSet"), {"version": "1.0", "name": name})
        listed = SubElement(parameter_set, _tag("ssv", "Parameters"))
        for parameter, value in parameters.items():
            kind = SSP_TYPES.get(variables[parameter].type)
            if kind is None or kind == "Binary":
                raise ScenarioError(f"instance {name!r}, parameter {parameter!r}: an SSP 1.0 parameter set has no "
                                    f"{variables[parameter].type} values")
            entry = SubElement(listed, _tag("ssv", "Parameter"), {"name": parameter})
            text = _enumeration_item(variables[parameter], value) if kind == "Enumeration" else format_value(kind, value)
            SubElement(entry, _tag("ssv", kind), {"value": text})
    return component


def export_notes(descriptions: dict[str, object]) -> list[str]:
    """What an SSP 1.0 package cannot say about these FMUs (FMI 3.0 arrays and types), one line each."""
    notes = []
    for name, description in descriptions.items():
        if description.fmiVersion != "3.0":
            continue
        arrays = sorted({p.variable.name for p in ports_of(description).values()
                         if p.size > 1 and p.causality in CONNECTOR_KINDS})
        if arrays:
            notes.append(f"{name}: SSP 1.0 has no arrays; {', '.join(arrays)} are exported element by element "
                         "(connectors q[1], q[2], ...), which armcosim reads back but FMI variable-name lookups "
                         "(libcosim, Ecos) do not find")
        left_out = sorted({v.name for v in description.modelVariables
                           if v.causality in CONNECTOR_KINDS and v.type not in SSP_TYPES})
        if left_out:
            notes.append(f"{name}: no SSP 1.0 type holds {', '.join(left_out)}; they have no connector")
    return notes


def fmi3_warning(descriptions: dict[str, object]) -> str | None:
    """What a tool that runs SSP packages gets wrong about these FMUs' FMI 3.0 components, or None when
    there is none (docs/other-tools.md, "Ecos and FMI 3.0"): said before the package is written."""
    fmi3 = sorted(name for name, description in descriptions.items() if description.fmiVersion.startswith("3"))
    if not fmi3:
        return None
    return (f"{', '.join(fmi3)} {'is an FMI 3.0 FMU' if len(fmi3) == 1 else 'are FMI 3.0 FMUs'}: Ecos 0.7.2 cannot "
            "run this package (its SSP loader refuses the element connectors such as plant::q[1], and it passes "
            "nValues = 1 for FMI 3.0 arrays and runs on past the FMUs' fmi3Error); armcosim and fmpy run it. For "
            "Ecos, export the FMI 2.0 FMUs (docs/other-tools.md)")


def ssd_text(scenario: Scenario, descriptions: dict[str, object]) -> bytes:
    root = system_structure(scenario, descriptions)
    for element in root.iter():            # names from the scenario and the FMUs: XML must hold them
        for key, value in element.attrib.items():
            xml_text(value, f"{scenario.name}: {element.tag.rpartition('}')[2]} {key}")
    indent(root)
    return tostring(root, encoding="utf-8", xml_declaration=True)


def export_ssp(scenario: Scenario, descriptions: dict[str, object], path: Path | str) -> Path:
    """Write the SSP package of a checked scenario: SystemStructure.ssd and resources/*.fmu."""
    path = Path(path)
    own = sorted(name for name, spec in scenario.instances.items() if spec.step is not None)
    if own:                         # SSP 1.0 has one step for all: the package would run them single-rate
        raise ScenarioError(f"instance(s) {', '.join(own)} have a step of their own (multi-rate), which an SSP 1.0 "
                            "package cannot carry: export the scenario without [instances.NAME] step")
    if path.exists() and not _written_by_armcosim(path):
        raise ScenarioError(f"{path} exists and is not an SSP package armcosim wrote: it is left alone "
                            "(give another file with -o, or remove it yourself)")
    path.parent.mkdir(parents=True, exist_ok=True)
    text = ssd_text(scenario, descriptions)
    sources = resource_names(scenario)
    # Written beside the target and moved over it whole: an interrupted export leaves no half package.
    handle, partial = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".partial", dir=path.parent)
    os.close(handle)
    try:
        with zipfile.ZipFile(partial, "w", compression=zipfile.ZIP_DEFLATED) as archive:
            archive.writestr(SSD_NAME, text)
            for resource, instance in {resource: instance for instance, resource in sources.items()}.items():
                archive.write(scenario.instances[instance].fmu, resource)
        os.replace(partial, path)
    finally:
        if os.path.exists(partial):
            os.remove(partial)
    return path


def _written_by_armcosim(path: Path) -> bool:
    """Whether an existing file is an SSP package of ours (its SystemStructure.ssd has our annotation),
    the only kind export_ssp replaces."""
    try:
        with zipfile.ZipFile(path) as archive:
            return ARMCOSIM_ANNOTATION.encode() in archive.read(SSD_NAME)
    except (OSError, KeyError, zipfile.BadZipFile):
        return False
