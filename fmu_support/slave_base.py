"""A thin base for the armcosim pythonfmu slaves: declared units and ranges, guarded callbacks.

pythonfmu 0.7.0 writes only `start` for a variable and no UnitDefinitions or InitialUnknowns
(FMI-NOTES). This base records unit/min/max per variable and completes the model description in
`to_xml`. It also keeps Python exceptions from escaping an FMI callback (an escaping exception
becomes fmi2Fatal and later crashes the host, FMI-NOTES): `guarded_step` logs the cause with status
error and returns False, which pythonfmu reports as fmi2Discard.
"""
from __future__ import annotations

import math
import traceback
from typing import Callable, Iterable, Sequence
from xml.etree.ElementTree import Element, SubElement

from pythonfmu import Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.enums import Fmi2Status
from pythonfmu._version import __version__ as PYTHONFMU_VERSION

from fmu_support import __version__ as ARMCOSIM_VERSION
from fmu_support.parameter_spec import ParameterSpec

AUTHOR = "armcosim developers"
GENERATION_TOOL = f"armcosim {ARMCOSIM_VERSION} (PythonFMU {PYTHONFMU_VERSION})"


class ArmcosimSlave(Fmi2Slave):
    """Common FMI glue: typed registration, parameter tables, XML completion, error containment."""

    author = AUTHOR
    version = ARMCOSIM_VERSION

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self._attributes: dict[str, dict[str, str]] = {}
        self.parameter_values: dict[str, float] = {}
        self.failed = False          # set once a fatal problem was logged; every later step refuses
        self.start_time = 0.0

    # ----- registration -------------------------------------------------------------------
    def register_parameters(self, specs: Iterable[ParameterSpec]) -> None:
        """Declare each spec as a fixed parameter whose value lands in self.parameter_values."""
        for spec in specs:
            self.parameter_values[spec.name] = spec.default
            kind = Integer if spec.integer else Real
            self.register_variable(kind(
                spec.name,
                causality=Fmi2Causality.parameter,
                variability=Fmi2Variability.fixed,
                description=f"{spec.description}; allowed {spec.range_text()}",
                getter=lambda name=spec.name: self.parameter_values[name],
                setter=lambda value, name=spec.name: self._set_parameter(name, value),
            ))
            attributes = {}
            if spec.unit:
                attributes["unit"] = spec.unit
            if math.isfinite(spec.minimum):
                attributes["min"] = _format(spec.minimum, spec.integer)
            if math.isfinite(spec.maximum):
                attributes["max"] = _format(spec.maximum, spec.integer)
            self._attributes[spec.name] = attributes

    def register_inputs(self, base: str, values: list[float], unit: str, description: str) -> None:
        """Declare base[1] .. base[n] as continuous Real inputs stored in the list `values`."""
        for index in range(len(values)):
            self._register_element(unit=unit, variable=Real(
                f"{base}[{index + 1}]", causality=Fmi2Causality.input,
                variability=Fmi2Variability.continuous, description=f"{description} (joint {index + 1})",
                getter=lambda i=index: values[i],
                setter=lambda value, i=index: self._set_input(values, i, value)))

    def register_outputs(self, base: str, count: int, unit: str, description: str,
                         getter: Callable[[int], float]) -> None:
        """Declare base[1] .. base[count] as continuous Real outputs read through getter(index)."""
        for index in range(count):
            self._register_element(unit=unit, variable=Real(
                f"{base}[{index + 1}]", causality=Fmi2Causality.output,
                variability=Fmi2Variability.continuous, initial=Fmi2Initial.calculated,
                description=f"{description} (joint {index + 1})", getter=lambda i=index: getter(i)))

    def _register_element(self, variable: Real, unit: str) -> None:
        self.register_variable(variable)
        self._attributes[variable.name] = {"unit": unit} if unit else {}

    def _set_parameter(self, name: str, value: float) -> None:
        if self.initialized:
            # FMI-NOTES: nothing stops a master from setting a fixed parameter after initialisation.
            self.log(f"parameter {name} is fixed after initialisation; the new value {value!r} is "
                     f"ignored (it keeps {self.parameter_values[name]!r})", Fmi2Status.warning)
            return
        self.parameter_values[name] = value

    def _set_input(self, values: list[float], index: int, value: float) -> None:
        values[index] = value
        self.inputs_changed()

    def inputs_changed(self) -> None:
        """Hook for slaves whose outputs depend directly on inputs."""

    @property
    def initialized(self) -> bool:
        return getattr(self, "_initialized", False)

    # ----- lifecycle ------------------------------------------------------------------------
    def setup_experiment(self, start_time: float, stop_time=None, tolerance=None) -> None:
        self.start_time = float(start_time)

    def exit_initialization_mode(self) -> None:
        try:
            problems = self.initialize()
        except Exception:  # noqa: BLE001 - nothing may escape into the FMI wrapper
            problems = [f"initialisation failed: {traceback.format_exc(limit=3)}"]
        self._initialized = True
        if problems:
            self.fail(f"refusing to run: {'; '.join(problems)}")

    def initialize(self) -> list[str]:
        """Build the model from the parameters; return the problems that prevent running."""
        return []

    def do_step(self, current_time: float, step_size: float) -> bool:
        if self.failed:
            self.log(f"step at t = {current_time!r} refused: an earlier error stopped this instance",
                     Fmi2Status.error)
            return False
        try:
            problem = self.step(current_time, step_size)
        except Exception:  # noqa: BLE001 - nothing may escape into the FMI wrapper
            problem = f"unexpected failure: {traceback.format_exc(limit=3)}"
        if problem:
            self.fail(f"step at t = {current_time!r}, h = {step_size!r} refused: {problem}")
            return False
        return True

    def step(self, current_time: float, step_size: float) -> str | None:
        """Advance over [current_time, current_time + step_size]; return a problem or None."""
        raise NotImplementedError

    def fail(self, message: str) -> None:
        self.failed = True
        self.log(message, Fmi2Status.error)

    # ----- model description ----------------------------------------------------------------
    def to_xml(self, model_options: dict[str, str] = dict()) -> Element:
        root = super().to_xml(model_options)
        root.set("generationTool", GENERATION_TOOL)
        variables = root.find("ModelVariables")
        units = set()
        for node in variables:
            attributes = self._attributes.get(node.get("name"), {})
            typed = node[0]
            for key, value in attributes.items():
                typed.set(key, value)
            if "unit" in attributes:
                units.add(attributes["unit"])
        if units:
            definitions = Element("UnitDefinitions")
            for unit in sorted(units):
                SubElement(definitions, "Unit", {"name": unit})
            root.insert(list(root).index(root.find("CoSimulation")) + 1, definitions)
        structure = root.find("ModelStructure")
        outputs = structure.find("Outputs")
        if outputs is not None:
            initial = SubElement(structure, "InitialUnknowns")
            for unknown in outputs:
                SubElement(initial, "Unknown", {"index": unknown.get("index")})
        return root


def _format(value: float, integer: bool) -> str:
    return str(int(value)) if integer else f"{value:.16g}"


def all_finite(values: Sequence[float]) -> bool:
    return all(math.isfinite(v) for v in values)
