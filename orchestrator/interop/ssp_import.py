"""Read an SSP 1.0 package (`armcosim run FILE.ssp`) as a scenario: components, connections,
parameter values, the default experiment.

What is read, from SystemStructure.ssd at the root of the zip (element names matched by namespace
URI, so any prefixes do):
- each `ssd:Component` of the top-level System with an FMU `source` (a path inside the package,
  e.g. resources/X.fmu) becomes an instance named as the component;
- `ssd:Connection`s between two components become connections (input = output);
- `ssd:ParameterBindings` of a component or of the System, inline (`ssd:ParameterValues`) or in an
  .ssv file of the package (`source`), give parameter values; a binding on the System names
  parameters "component.parameter";
- `ssd:DefaultExperiment` gives the start and stop time; the step size comes from libcosim's
  `com.opensimulationplatform` annotation, else from armcosim's, else from the FMUs'
  DefaultExperiment (the smallest stepSize), else the package is refused;
- the algorithm, step order, instance order, recorded variables and tracked signals come from
  armcosim's annotation when the package
  was written by `armcosim export-ssp`, so that running it gives the results of the scenario it came
  from bit for bit. Without it the algorithm is Jacobi (every FMU from the outputs of t_k, as
  libcosim runs an SSP) and the order is the components' order in the file.
Refused with a message naming the element: nested systems, system-level connectors, parameter
mappings, components that are not FMUs. The package never reaches outside itself: a `source` that
is absolute or climbs out with `..` is refused, and so is a package whose members do, or that
unpacks to more than the limit of armcosim.master.archive. The FMUs are extracted once into FMU_DIR/ssp/NAME-DIGEST/ (NAME: the
package's file name, made safe), each written atomically and reused only when its size and CRC-32
match the package's.
"""
from __future__ import annotations

import hashlib
import math
import zipfile
import zlib
from pathlib import Path
from urllib.parse import unquote, urlparse
from xml.etree.ElementTree import Element, ParseError, fromstring

from armcosim.interop.ssp import ARMCOSIM_ANNOTATION, NAMESPACES, OSP_ANNOTATION, SSD_NAME
from armcosim.locations import safe_folder_name
from armcosim.master.archive import (check_archive, checked_members, extract_member, remove_dead_partials,
                                     safe_member_name)
from armcosim.master.scenario import InstanceSpec, Scenario, ScenarioError

_FMU_TYPES = ("application/x-fmu-sharedlibrary", None)


def _q(prefix: str, name: str) -> str:
    return f"{{{NAMESPACES[prefix]}}}{name}"


def load_ssp(path: Path | str, fmu_dir: Path | str = "fmus", step_size: float | None = None,
             check: bool = True) -> Scenario:
    """The scenario an SSP 1.0 package describes, its FMUs extracted under fmu_dir/ssp/.
    step_size: the step when the package gives none (--step); check=False: the caller checks the
    scenario once its own values are set over it (Scenario.check)."""
    path = Path(path)
    try:
        archive = zipfile.ZipFile(path)
    except FileNotFoundError:
        raise ScenarioError(f"SSP file {str(path)!r} not found") from None
    except (zipfile.BadZipFile, OSError, ValueError) as error:
        raise ScenarioError(f"{path}: not an SSP package (not a readable zip file: {error})") from None
    with archive:
        members = {member.filename: member for member in checked_members(path, archive, "SSP package")}
        names = set(members)
        if SSD_NAME not in names:
            raise ScenarioError(f"{path}: no {SSD_NAME} at the root of the package")
        root = _parse(_read_small(path, archive, members[SSD_NAME]), f"{path}!{SSD_NAME}")
        system = root.find(_q("ssd", "System"))
        if system is None:
            raise ScenarioError(f"{path}: {SSD_NAME} has no ssd:System")
        where = f"{path}: system {system.get('name')!r}"
        if system.find(_q("ssd", "Connectors")) is not None and len(system.find(_q("ssd", "Connectors"))):
            raise ScenarioError(f"{where}: system-level connectors are not supported (connect components directly)")
        sources = _components(system, names, where)
        target = Path(fmu_dir) / "ssp" / f"{safe_folder_name(path.stem)[:60]}-{_digest(path)}"
        remove_dead_partials(target)
        fmus = {component: _cached(path, archive, members[member], target) for component, member in sources.items()}
        parameters = {name: {} for name in sources}
        for owner, binding in _bindings(system, sources):
            _read_binding(binding, owner, parameters, archive, names, where)
    connections = _connections(system, sources, where)
    start, stop, step = _experiment(root, fmus, where, step_size)
    algorithm, order, tracking, record = "jacobi", list(sources), [], None
    ours = _annotation(root.find(_q("ssd", "DefaultExperiment")), ARMCOSIM_ANNOTATION)
    if ours is not None:
        master = ours.find(f"{{{NAMESPACES['armcosim']}}}Master")
        if master is not None:
            algorithm = master.get("algorithm", algorithm)
            order = master.get("order", " ".join(order)).split()
            listed = master.get("instances", "").split()
            if sorted(listed) == sorted(sources):
                sources = {name: sources[name] for name in listed}
            record = [entry.get("variable") for entry in master.iter(f"{{{NAMESPACES['armcosim']}}}Record")] or None
        tracking = [dict(joint.attrib) for joint in ours.iter(f"{{{NAMESPACES['armcosim']}}}Joint")]
    instances = {name: InstanceSpec(name, fmus[name], _typed(parameters[name], fmus[name], where))
                 for name in sources}
    scenario = Scenario(name=root.get("name") or path.stem, start_time=start, stop_time=stop, step_size=step,
                        algorithm=algorithm, order=order, instances=instances, connections=connections,
                        record=record, source=path, tracking=tracking)
    if check:
        scenario.check()
    return scenario


def _parse(text: bytes, where: str) -> Element:
    try:
        return fromstring(text)
    except ParseError as error:
        raise ScenarioError(f"{where}: not valid XML: {error}") from None
    except RecursionError:
        raise ScenarioError(f"{where}: nested too deeply to read; refused") from None


#: The most an SSD or SSV file of a package may hold (an armcosim SSD is about 20 KiB).
MAX_XML_BYTES = 16 << 20


def _read_small(path: Path, archive: zipfile.ZipFile, member: zipfile.ZipInfo) -> bytes:
    if member.file_size > MAX_XML_BYTES:
        raise ScenarioError(f"{path}: {member.filename} unpacks to {member.file_size} bytes, more than the "
                            f"{MAX_XML_BYTES} an SSP description may have; refused")
    try:
        with archive.open(member) as handle:
            return handle.read(MAX_XML_BYTES + 1)[:MAX_XML_BYTES]
    except (zipfile.BadZipFile, OSError) as error:
        raise ScenarioError(f"{path}: {member.filename} cannot be read: {error}") from None


def _digest(path: Path) -> str:
    """The first 12 hex digits of the package's SHA-256, read in chunks."""
    digest = hashlib.sha256()
    with path.open("rb") as handle:
        while chunk := handle.read(1 << 20):
            digest.update(chunk)
    return digest.hexdigest()[:12]


def _cached(path: Path, archive: zipfile.ZipFile, member: zipfile.ZipInfo, target: Path) -> Path:
    """The member's file in the cache folder `target`: reused only when its size and CRC-32 are the
    package's (a file cut short by a full disk or a killed run is written again), else written
    atomically (armcosim.master.archive.extract_member)."""
    cached = target / safe_member_name(member.filename)
    if cached.is_file() and not cached.is_symlink() and _matches(cached, member):
        return cached
    try:
        extract_member(path, archive, member, cached)
    except (OSError, zipfile.BadZipFile) as error:
        raise ScenarioError(f"{path}: unpacking {member.filename} into {cached.parent} failed: "
                            f"{getattr(error, 'strerror', None) or error}") from None
    check_archive(cached)                # an FMU inside the package is bounded as any FMU is
    return cached


def _matches(cached: Path, member: zipfile.ZipInfo) -> bool:
    if cached.stat().st_size != member.file_size:
        return False
    crc = 0
    with cached.open("rb") as handle:
        while chunk := handle.read(1 << 20):
            crc = zlib.crc32(chunk, crc)
    return crc == member.CRC


def _components(system: Element, names: set[str], where: str) -> dict[str, str]:
    """component name -> the zip member of its FMU, in document order."""
    elements = system.find(_q("ssd", "Elements"))
    found: dict[str, str] = {}
    for element in list(elements) if elements is not None else []:
        name = element.get("name")
        if element.tag != _q("ssd", "Component"):
            raise ScenarioError(f"{where}: element {name!r} is a {element.tag.rpartition('}')[2]}; only components "
                                "(no nested systems or signal dictionaries) are supported")
        if element.get("type") not in _FMU_TYPES:
            raise ScenarioError(f"{where}: component {name!r} has type {element.get('type')!r}, not an FMU")
        member = _member(element.get("source", ""), f"{where}: component {name!r}")
        if member not in names:
            raise ScenarioError(f"{where}: component {name!r}: source {element.get('source')!r} is not in the package")
        found[name] = member
    if not found:
        raise ScenarioError(f"{where}: no components")
    return found


def _member(source: str, where: str) -> str:
    """A source URI relative to the package root (resources/X.fmu, ./resources/X.fmu, file:...) as a zip
    member; a source that is absolute, climbs out with .. or names another scheme is refused."""
    parsed = urlparse(source)
    if parsed.scheme not in ("", "file") or parsed.netloc:
        raise ScenarioError(f"{where}: source {source!r} is not a path inside the package; refused")
    text = unquote(parsed.path)
    member = safe_member_name(text) if not text.startswith("/") else None
    if member is None:
        raise ScenarioError(f"{where}: source {source!r} points outside the package (an absolute path or ..); "
                            "refused")
    return member


def _connections(system: Element, sources: dict[str, str], where: str) -> dict[str, str]:
    connections = {}
    listed = system.find(_q("ssd", "Connections"))
    for connection in list(listed) if listed is not None else []:
        start, end = connection.get("startElement"), connection.get("endElement")
        text = (f"connection {start}.{connection.get('startConnector')} -> "
                f"{end}.{connection.get('endConnector')}")
        if start is None or end is None:
            raise ScenarioError(f"{where}: {text}: system-level connectors are not supported")
        if start not in sources or end not in sources:
            raise ScenarioError(f"{where}: {text} names an unknown component")
        if connection.find(_q("ssc", "LinearTransformation")) is not None or \
                connection.find(_q("ssd", "LinearTransformation")) is not None:
            raise ScenarioError(f"{where}: {text}: transformations are not supported")
        target = f"{end}.{connection.get('endConnector')}"
        if target in connections:
            raise ScenarioError(f"{where}: input {target} is connected twice")
        connections[target] = f"{start}.{connection.get('startConnector')}"
    return connections


def _bindings(system: Element, sources: dict[str, str]):
    """(owner, ParameterBinding): owner is a component name, or None for the System's bindings."""
    for binding in system.findall(f"{_q('ssd', 'ParameterBindings')}/{_q('ssd', 'ParameterBinding')}"):
        yield None, binding
    elements = system.find(_q("ssd", "Elements"))
    for component in elements if elements is not None else []:
        for binding in component.findall(f"{_q('ssd', 'ParameterBindings')}/{_q('ssd', 'ParameterBinding')}"):
            yield component.get("name"), binding


def _read_binding(binding: Element, owner: str | None, parameters: dict[str, dict], archive: zipfile.ZipFile,
                  names: set[str], where: str) -> None:
    if binding.find(_q("ssd", "ParameterMapping")) is not None:
        raise ScenarioError(f"{where}: parameter mappings are not supported")
    prefix = binding.get("prefix", "")
    if binding.get("source"):
        member = _member(binding.get("source"), f"{where}: parameter values")
        if member not in names:
            raise ScenarioError(f"{where}: parameter values {binding.get('source')!r} are not in the package")
        parameter_set = _parse(_read_small(Path(archive.filename), archive, archive.getinfo(member)),
                               f"{where}: {member}")
    else:
        parameter_set = binding.find(f"{_q('ssd', 'ParameterValues')}/{_q('ssv', 'ParameterSet')}")
        if parameter_set is None:
            return
    for parameter in parameter_set.iter(_q("ssv", "Parameter")):
        name = prefix + parameter.get("name", "")
        typed = next(iter(parameter), None)
        if typed is None:
            raise ScenarioError(f"{where}: parameter {name!r} has no value")
        component = owner
        if component is None:
            component, _, name = name.partition(".")
            if component not in parameters:
                raise ScenarioError(f"{where}: system parameter {parameter.get('name')!r} names no component")
        parameters[component][name] = (typed.tag.rpartition("}")[2], typed.get("value"))


def _typed(values: dict[str, tuple[str, str]], fmu: Path, where: str) -> dict[str, object]:
    """SSV text values as Python values; an Enumeration item name as its value in the FMU."""
    typed = {}
    for name, (kind, text) in values.items():
        try:
            if kind == "Real":
                typed[name] = float(text)
            elif kind == "Integer":
                typed[name] = int(text)
            elif kind == "Boolean":
                if text not in ("true", "false", "1", "0"):
                    raise ValueError(text)
                typed[name] = text in ("true", "1")
            elif kind == "String":
                typed[name] = text or ""
            elif kind == "Enumeration":
                typed[name] = _enumeration_value(fmu, name, text)
            else:
                raise ScenarioError(f"{where}: parameter {name!r}: SSV type {kind} is not supported")
        except (TypeError, ValueError):
            raise ScenarioError(f"{where}: parameter {name!r}: {text!r} is not a {kind} value") from None
    return typed


def _enumeration_value(fmu: Path, name: str, item: str) -> int:
    from armcosim.master.descriptions import model_description

    for variable in model_description(fmu).modelVariables:
        if variable.name == name and variable.declaredType is not None:
            for entry in variable.declaredType.items:
                if entry.name == item:
                    return int(entry.value)
    return int(item)        # a number is taken as the item's value


def _annotation(parent: Element | None, kind: str) -> Element | None:
    if parent is None:
        return None
    for annotation in parent.iter(_q("ssc", "Annotation")):
        if annotation.get("type") == kind:
            return annotation
    return None


def _experiment(root: Element, fmus: dict[str, Path], where: str,
                step_size: float | None) -> tuple[float, float, float]:
    experiment = root.find(_q("ssd", "DefaultExperiment"))
    start = _number(experiment.get("startTime", 0.0), "DefaultExperiment startTime", where) \
        if experiment is not None else 0.0
    stop = experiment.get("stopTime") if experiment is not None else None
    step = step_size
    osp = _annotation(experiment, OSP_ANNOTATION)
    if osp is not None:
        fixed = next(osp.iter(f"{{{NAMESPACES['osp']}}}FixedStepAlgorithm"), None)
        step = fixed.get("baseStepSize") if fixed is not None and step is None else step
    step = _number(step, "FixedStepAlgorithm baseStepSize", where) if step is not None else None
    stop = _number(stop, "DefaultExperiment stopTime", where) if stop is not None else None
    if step is None or stop is None:
        from armcosim.master.descriptions import model_description

        defaults = [model_description(fmu).defaultExperiment for fmu in fmus.values()]
        steps = [_number(d.stepSize, "an FMU's DefaultExperiment stepSize", where) for d in defaults
                 if d is not None and d.stepSize]
        stops = [_number(d.stopTime, "an FMU's DefaultExperiment stopTime", where) for d in defaults
                 if d is not None and d.stopTime]
        step = step if step is not None else (min(steps) if steps else None)
        stop = stop if stop is not None else (max(stops) if stops else None)
    if step is None:
        raise ScenarioError(f"{where}: no step size (no FixedStepAlgorithm annotation and no FMU declares a "
                            "DefaultExperiment stepSize); give one with --step")
    if stop is None:
        raise ScenarioError(f"{where}: no stop time (DefaultExperiment stopTime); give one with --stop")
    return start, stop, step


def _number(text: object, what: str, where: str) -> float:
    """An attribute's value as a finite float, or a ScenarioError naming the attribute and the value."""
    try:
        value = float(text)
    except (TypeError, ValueError, OverflowError):
        value = math.nan
    if not math.isfinite(value):
        raise ScenarioError(f"{where}: {what} = {str(text)[:40]!r} is not a finite number (seconds)")
    return value
