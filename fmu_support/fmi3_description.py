"""The FMI 3.0 description of an armcosim FMU, derived from its FMI 2.0 one (XML only, no FMI calls).

The FMI 2.0 description written by the pythonfmu slave stays the source of truth. Its joint
signals, the scalars q[1], q[2] of one type, causality, unit and range, become one Float64 (Integer:
Int32) array q whose size is the structural parameter n_joints; every other variable stays a
scalar. An array takes the value reference of its first element, so the FMI 2.0 value references
keep addressing the same values. Used by the FMI 3.0 Python slave (fmu_support/fmi3_slave.py) and
the FMI 3.0 native build (orchestrator/builder/native_fmi3.py), so both kinds of FMI 3.0 FMU declare
the same variables.
"""
from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

JOINTS = "n_joints"
_ELEMENT = re.compile(r"^(?P<base>[A-Za-z_]\w*)\[(?P<index>\d+)\]$")
_TYPES = {"Real": "Float64", "Integer": "Int32"}


@dataclass
class Fmi3Variable:
    """One variable of the FMI 3.0 description: a scalar, or the array of the FMI 2.0 elements base[1..n]."""

    name: str
    type: str                   # Float64 or Int32
    attributes: dict[str, str]  # causality, variability, initial, description
    typed: dict[str, str]       # unit, min, max
    starts: list[str] = field(default_factory=list)
    vrs: list[int] = field(default_factory=list)          # the FMI 2.0 value references of the elements
    joint_names: list[str | None] = field(default_factory=list)     # a robot's: each element's joint
    array: bool = False

    @property
    def vr(self) -> int:
        return self.vrs[0]


def fmi3_variables(root: ET.Element) -> list[Fmi3Variable]:
    """The FMI 2.0 variables grouped into FMI 3.0 ones, in declaration order."""
    found: dict[str, Fmi3Variable] = {}
    for node in root.find("ModelVariables"):
        typed = node[0]
        if typed.tag not in _TYPES:
            raise ValueError(f"variable {node.get('name')} is a {typed.tag}; the FMI 3.0 glue has Real and "
                                   "Integer variables only")
        element = _ELEMENT.match(node.get("name"))
        name = element.group("base") if element else node.get("name")
        attributes = {key: node.get(key) for key in ("causality", "variability", "initial") if node.get(key)}
        description = node.get("description") or ""
        joint_name = None
        if element:
            # "(joint 2)", a robot's "(joint 2, elbow_joint)": the array's description names its joints once
            label = re.search(rf" \(joint {element.group('index')}(?:, (?P<name>[^)]*))?\)", description)
            if label is not None:
                joint_name = label.group("name")
                description = description[:label.start()] + description[label.end():]
        attributes["description"] = description
        typed_attributes = {key: typed.get(key) for key in ("unit", "min", "max") if typed.get(key) is not None}
        variable = found.get(name)
        if variable is None:
            variable = found[name] = Fmi3Variable(name, _TYPES[typed.tag], attributes, typed_attributes,
                                                  array=element is not None)
        elif (_without_range(variable.attributes), variable.typed.get("unit"), variable.type) != (
                _without_range(attributes), typed_attributes.get("unit"), _TYPES[typed.tag]):
            raise ValueError(f"the elements of {name} differ in type, causality or unit: they cannot "
                                   "be one FMI 3.0 array")
        elif variable.typed != typed_attributes:          # per-element ranges (a robot's joint limits)
            _widen(variable.typed, typed_attributes, variable.type)
            variable.attributes = _without_range(variable.attributes)
        if element and int(element.group("index")) != len(variable.vrs) + 1:
            raise ValueError(f"{node.get('name')} is not the next element of {name}")
        variable.vrs.append(int(node.get("valueReference")))
        variable.joint_names.append(joint_name)
        if typed.get("start") is not None:
            variable.starts.append(typed.get("start"))
    for variable in found.values():
        if variable.array and all(variable.joint_names):
            variable.attributes["description"] += f" (joints: {', '.join(variable.joint_names)})"
    return list(found.values())


def _without_range(attributes: dict[str, str]) -> dict[str, str]:
    """The attributes with the description's "; allowed [a, b]" (each element's own range) left out."""
    return {**attributes, "description": re.sub(r"; allowed [\[(].*$", "", attributes["description"])}


def _widen(typed: dict[str, str], element: dict[str, str], kind: str) -> None:
    """The array's min and max as the loosest of its elements' (a robot's q0[i] lie within each joint's
    own limits): the FMU still checks each element against its own range (the FMI 2.0 tables)."""
    for key, pick in (("min", min), ("max", max)):
        if key not in typed or key not in element:
            typed.pop(key, None)
        elif typed[key] != element[key]:
            value = pick(float(typed[key]), float(element[key]))
            typed[key] = repr(value) if kind == "Float64" else str(int(value))


def joint_count(variables: list[Fmi3Variable]) -> int:
    sizes = {len(v.vrs) for v in variables if v.array}
    if len(sizes) > 1:
        raise ValueError(f"the joint arrays have different sizes {sorted(sizes)}: one n_joints cannot size them")
    return sizes.pop() if sizes else 0


def fmi3_model_description(python_root: ET.Element, variables: list[Fmi3Variable], guid: str,
                           generation_tool: str, capabilities: dict[str, str]) -> ET.Element:
    """The FMI 3.0 modelDescription.xml: capabilities are the CoSimulation attributes of the FMU's code."""
    identifier = python_root.find("CoSimulation").get("modelIdentifier")
    root = ET.Element("fmiModelDescription", fmiVersion="3.0", modelName=python_root.get("modelName"),
                      instantiationToken=guid, description=python_root.get("description") or "",
                      author=python_root.get("author") or "", version=python_root.get("version") or "",
                      generationTool=generation_tool,
                      variableNamingConvention="structured")
    ET.SubElement(root, "CoSimulation", modelIdentifier=identifier,
                  canHandleVariableCommunicationStepSize=python_root.find("CoSimulation").get(
                      "canHandleVariableCommunicationStepSize", "false"),
                  **capabilities)
    for tag in ("UnitDefinitions", "LogCategories", "DefaultExperiment"):
        element = python_root.find(tag)
        if element is not None:
            root.append(element)
    models = ET.SubElement(root, "ModelVariables")
    top = max(vr for v in variables for vr in v.vrs)
    joints_vr, time_vr = top + 1, top + 2
    ET.SubElement(models, "Float64", name="time", valueReference=str(time_vr), causality="independent",
                  variability="continuous", description="simulation time")
    count = joint_count(variables)
    if count:
        ET.SubElement(models, "UInt64", name=JOINTS, valueReference=str(joints_vr), causality="structuralParameter",
                      variability="fixed", start=str(count), description="number of joints (the size of every joint "
                                                                          "array; fixed in this build)")
    for variable in variables:
        node = ET.SubElement(models, variable.type, name=variable.name, valueReference=str(variable.vr),
                             **variable.attributes, **variable.typed)
        if variable.starts:
            node.set("start", " ".join(variable.starts))
        if variable.array:
            ET.SubElement(node, "Dimension", valueReference=str(joints_vr))
    structure = ET.SubElement(root, "ModelStructure")
    by_index = {index: node.get("name") for index, node in enumerate(python_root.find("ModelVariables"), start=1)}
    owner = {vr: v for v in variables for vr in v.vrs}
    names_vr = {node.get("name"): int(node.get("valueReference")) for node in python_root.find("ModelVariables")}
    dependencies: dict[int, list[int]] = {}
    for unknown in python_root.find("ModelStructure/Outputs"):
        output = owner[names_vr[by_index[int(unknown.get("index"))]]]
        listed = dependencies.setdefault(output.vr, [])
        for index in (unknown.get("dependencies") or "").split():
            source = owner[names_vr[by_index[int(index)]]].vr
            if source not in listed:
                listed.append(source)
    for tag in ("Output", "InitialUnknown"):
        for vr, sources in dependencies.items():
            ET.SubElement(structure, tag, valueReference=str(vr), dependencies=" ".join(map(str, sources)))
    return root


