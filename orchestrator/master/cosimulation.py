"""A fixed-step co-simulation master on fmpy for any FMI 2.0 and 3.0 co-simulation FMUs a scenario names.

The loop here knows no FMI version: each FMU is driven through its version's adapter
(master.fmi2_adapter, master.fmi3_adapter; what they share in master.adapter). Semantics
(docs/master.md says it in full, docs/fmi3.md what differs in FMI 3.0):
- Set-up: every FMU is extracted, instantiated with logging on, given its scenario parameters, and
  initialised (FMI 2.0: setupExperiment, enterInitializationMode, exitInitializationMode).
- Exchange plans (master.dependencies), computed once before the loop from the connections and each
  FMU's ModelStructure: the initial exchange reads every output and gives every input its value in
  dependency order, reading again the outputs that feed through; a Gauss-Seidel step steps the FMUs
  in the scenario's order, each with its inputs from the latest outputs, then re-reads the outputs
  that a later FMU's new values made stale. Jacobi: all inputs set from t_k, all step, all read.
  A loop through declared direct feedthrough is refused before anything runs.
- Values of every type move with one get/set call per operation and type, through value
  references resolved once and preallocated buffers; String (and Binary) values are interned and
  held as codes in the exchange vector (master.strings). Every value has a port name: an FMI 3.0
  array `q` is the ports q[1], q[2], ..., and a connection of two arrays connects their elements.
- doStep: a warning is logged; a terminate request (the adapter raises TerminationRequest) ends the
  run cleanly at the last communication point, or at the FMU's last successful time beyond it
  (Result.ended_by); any other discard, an error or a fatal status fails it.
- Rows go to the run's sinks in blocks as the run goes (a ResultWriter streams result.csv), or
  into a Result in memory. Between steps two flags are read: a stop signal (SIGINT/SIGTERM, see
  master.interrupt; they never raise inside an FMU call) ends the run after the row just recorded
  (RunInterrupted), and an FMU that logged an error from a call that returned OK (pythonfmu's getters
  and setters can say so no other way) fails it before the row of that step.
- Every instance is terminated and freed at the end, also after an error; a failure raises
  CoSimulationError naming the FMU, the time and the cause, with the rows recorded so far. An FMU
  that logs an error during exitInitializationMode fails the run there, before any step.
"""
from __future__ import annotations

import ctypes
import logging
import math
import os
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from collections.abc import Callable, Collection, Sequence

import numpy as np
from fmpy.fmi1 import FMICallException

from armcosim.master import adapter as fmi
from armcosim.master.adapter import (PROBLEMS, WARNINGS_SHOWN, Channel, Port, RefusedInitialisation,
                                     TerminationRequest, connectable)
from armcosim.master.c_step_loop import GET as _FLAT_GET, STEP as _FLAT_STEP, FlatOperation, loop_name, step_loop
from armcosim.master.descriptions import model_description
from armcosim.master.dependencies import (DependencyGraph, Operation, assumed_cycle, feedthrough_cycle,
                                          plan_gauss_seidel_step, plan_initial_exchange)
from armcosim.master.archive import ExtractionFailed, ExtractionInterrupted, extract_archive
from armcosim.master.interrupt import STOP_REQUEST, signal_name, stop_on_signals
from armcosim.master.names import did_you_mean, is_pattern, matching
from armcosim.master.result import EveryNth, Result, RowSink, RunSummary
from armcosim.master.scenario import Scenario, ScenarioError, split_reference
from armcosim.master.fmi2_adapter import Fmi2Adapter
from armcosim.master.fmi_call_log import FmiCallLog
from armcosim.master.fmi3_adapter import Fmi3Adapter
from armcosim.master.strings import StringTable
from armcosim.master.values import check_value

LOG = logging.getLogger("armcosim.fmu")
BLOCK_ROWS = 1024           # rows handed to the sinks at once: 1024 x 27 doubles = 216 KiB
ADAPTERS = {"2.0": Fmi2Adapter, "3.0": Fmi3Adapter}     # fmiVersion -> the adapter that drives such an FMU
_GET, _SET, _STEP = "get", "set", "step"


@dataclass
class _Layout:
    """What a run's exchange is built of that depends only on the recorded and connected names, the
    algorithm and the run's length: the exchange vector, the row buffer, and (a master that keeps its
    FMUs loaded) the channels, plans and C loop built into them. A run of another scenario over the
    same FMUs and names takes them as they are: only the values differ, and fmi2Reset keeps each
    instance's component. Freeing the instances drops the channels."""

    key: tuple
    exchanged: list[str]
    padding: list[str]
    current: np.ndarray
    block: np.ndarray
    record_positions: np.ndarray
    channels: dict[str, tuple[list[Channel], list[Channel]]] = field(default_factory=dict)
    operations: tuple | None = None           # (initial, plan, C loop or None, the loop's name)


class CoSimulationError(RuntimeError):
    """A run that failed: which FMU, when, why, and the result rows recorded until then."""

    def __init__(self, message: str, instance: str | None, time: float | None, result, stage: str = "doStep") -> None:
        super().__init__(message)
        self.instance = instance
        self.time = time
        self.result = result
        self.stage = stage          # "set-up", "initialisation" (the FMU refused it), "initial exchange", "doStep",
                                    # "the value exchange after doStep" (a get/set logged an error),
                                    # "output" (the results could not be written), "interrupted" (RunInterrupted),
                                    # "unpacking" (an FMU could not be unpacked: the disk, not the FMU)


class RunInterrupted(CoSimulationError):
    """SIGINT or SIGTERM stopped the run at a communication point; `signal` says which."""

    def __init__(self, message: str, signum: int, result) -> None:
        super().__init__(message, None, result.last_time, result, "interrupted")
        self.signal = signum


class _Stop(Exception):
    """Inside run(): a stop signal was received."""


class _LoggedError(Exception):
    """Inside run(): an FMU logged an error from a call that returned OK (pythonfmu's getters and
    setters can only report a contained exception that way)."""


class _OutputFailure(Exception):
    """Inside run(): a sink could not take the rows (e.g. a full disk)."""

    def __init__(self, cause: OSError, time: float) -> None:
        super().__init__(str(cause))
        self.cause, self.time = cause, float(time)


@dataclass
class _Instance:
    name: str
    path: Path
    description: object
    unzip_dir: str | None = None
    adapter: Fmi2Adapter | Fmi3Adapter | None = None    # the FMU through its FMI version's calls
    messages: list[tuple[str, str]] = field(default_factory=list)
    outputs: list[Channel] = field(default_factory=list)
    inputs: list[Channel] = field(default_factory=list)
    instantiated: bool = False
    parameter_values: dict[str, object] = field(default_factory=dict)   # read back after initialisation
    warnings: int = 0                    # calls that returned a warning status
    refused: bool = False                # logged a refused doStep (in one of refused_step_categories)
    refused_step_categories: frozenset[str] = frozenset()   # the scenario's (Scenario.refused_step_categories)

    def variable(self, name: str, where: str) -> Port:
        """The port `name` (a scalar variable, or an element of an array: q[1])."""
        port = self.adapter.ports.get(name)
        if port is None:
            names = list(dict.fromkeys([*self.adapter.ports, *(v.name for v in self.description.modelVariables)]))
            raise ScenarioError(f"{where}: FMU {self.path.name} of instance {self.name!r} has no variable {name!r}"
                                f"{did_you_mean(name, names)}")
        return port

    def array(self, name: str) -> list[Port] | None:
        """The element ports of the array variable `name`, None when no array has that name."""
        if name in self.adapter.ports:
            return None
        for variable in self.description.modelVariables:
            if variable.name == name:
                return [p for p in self.adapter.ports.values() if p.variable is variable]
        return None

    def logged(self, label: str, text: str, category: str) -> None:
        """adapter.InstanceReport: the FMU's message kept (the latest 200)."""
        self.messages.append((label, text))
        self.refused = self.refused or category in self.refused_step_categories
        del self.messages[:-200]

    def warned(self) -> int:
        """adapter.InstanceReport: a warning status counted."""
        self.warnings += 1
        return self.warnings

    def failed_step(self) -> bool:
        """adapter.InstanceReport: an error or a refused step logged."""
        return self.logged_error() or self.refused

    def errors(self) -> str:
        found = [text for status, text in self.messages if status in PROBLEMS]
        return " | ".join(found[-3:]) if found else "no message from the FMU"

    def logged_error(self) -> bool:
        return any(status in ("error", "fatal") for status, _ in self.messages)

    def logged_problem(self) -> bool:
        return any(status in PROBLEMS for status, _ in self.messages)


class Master:
    """Prepare with the scenario, then run(). Every check happens here: the scenario's own (a
    CheckedScenario is taken as checked, any other Scenario is checked once here) and everything
    against the FMUs (their variables against its parameters, connections and record).

    With keep_loaded, the FMUs stay extracted and instantiated after a successful run, and the next
    run() (of the same scenario, or of another one over the same FMU files given with reuse_for())
    starts each instance again with fmi2Reset instead of loading it; close() frees them. A failed
    run always frees every instance.
    """

    def __init__(self, scenario: Scenario, keep_loaded: bool = False) -> None:
        self.scenario = scenario.check()     # a CheckedScenario as it is; any other checked here, once
        self.keep_loaded = keep_loaded
        #: an FmiCallLog (master.fmi_call_log) to write every FMI call of the next run to; None: not logged
        self.call_log: FmiCallLog | None = None
        self._kept_layout: _Layout | None = None
        self.instances: dict[str, _Instance] = {}
        for name, spec in scenario.instances.items():
            if not spec.fmu.is_file():
                raise ScenarioError(f"instance {name!r}: FMU file {str(spec.fmu)!r} not found")
            try:
                description = model_description(spec.fmu)
            except Exception as error:  # noqa: BLE001 - any unreadable FMU is a scenario problem
                raise ScenarioError(f"instance {name!r}: {spec.fmu} is not a readable FMU: {error}") from None
            if description.fmiVersion not in ADAPTERS or description.coSimulation is None:
                raise ScenarioError(f"instance {name!r}: {spec.fmu.name} is not an FMI 2.0 or 3.0 co-simulation FMU "
                                    f"(fmiVersion {description.fmiVersion}, co-simulation: "
                                    f"{'yes' if description.coSimulation is not None else 'no'})")
            instance = self.instances[name] = _Instance(name, spec.fmu, description)
            instance.adapter = ADAPTERS[description.fmiVersion](instance, description)
        self._check_parameters()
        self.record_names = self._record_names()
        self.connections = self._checked_connections()
        self.graph = DependencyGraph.build(scenario.order, self._exchanged_names(), self.connections,
                                           {name: instance.adapter.output_dependencies()
                                            for name, instance in self.instances.items()})
        _check_feedthrough(self.graph, self.instances)
        self.initial_plan = plan_initial_exchange(self.graph)
        self.step_plan = plan_gauss_seidel_step(self.graph)

    # ----- checks before anything runs -------------------------------------------------------
    def _check_parameters(self, only: dict[str, Collection[str]] | None = None) -> None:
        """Check the scenario's parameters against the FMUs: all, or `only` these (instance -> names)."""
        for name, spec in self.scenario.instances.items():
            if only is not None and name not in only:
                continue
            instance = self.instances[name]
            for parameter, value in (spec.parameters.items() if only is None else
                                     ((parameter, spec.parameters[parameter]) for parameter in only[name])):
                where = f"instance {name!r}, parameter {parameter!r}"
                variable = instance.variable(parameter, where)
                if variable.causality not in ("parameter", "input") or variable.variability == "constant":
                    raise ScenarioError(f"{where}: {parameter} is a {variable.variability} {variable.causality}, "
                                        "not a parameter that can be set")
                check_value(variable, value, f"{where} of {instance.path.name}")

    def _record_names(self) -> list[str]:
        """The recorded variables: every output, or the record entries; a name is recorded once, in the
        order of the entries, and a pattern (* ?) adds the outputs it matches in declaration order."""
        outputs = [f"{name}.{port.name}" for name, instance in self.instances.items()
                   for port in instance.adapter.ports.values()
                   if port.causality == "output" and port.type in instance.adapter.types]   # no Clock
        if self.scenario.record is None:
            return outputs
        names: dict[str, None] = {}
        for ref in self.scenario.record:               # every type the adapters exchange can be recorded
            if is_pattern(ref):
                found = matching(ref, outputs)
                if not found:
                    raise ScenarioError(f"record entry {ref!r} matches no output (outputs: {', '.join(outputs)})")
                names.update(dict.fromkeys(found))
                continue
            instance, variable = split_reference(ref)
            elements = self.instances[instance].array(variable)      # an array: all its elements
            if elements is not None:
                names.update(dict.fromkeys(f"{instance}.{port.name}" for port in elements))
                continue
            self._exchangeable(self.instances[instance], variable, f"record entry {ref!r}")
            names[ref] = None
        return list(names)

    def _checked_connections(self) -> dict[str, str]:
        """The scenario's connections, checked, one per scalar port: a connection of two arrays (or of
        an array and as many scalars, FMI 3.0) connects their elements in order, sizes agreeing."""
        connections: dict[str, str] = {}
        for target, source in self.scenario.connections.items():
            where = f"connection {target!r} = {source!r}"
            targets, sources = self._ports(target, where), self._ports(source, where)
            if len(targets) != len(sources):
                raise ScenarioError(f"{where}: {target} has {len(targets)} element(s), {source} has {len(sources)}")
            for (t_ref, t_var), (s_ref, s_var) in zip(targets, sources):
                if t_var.causality != "input":
                    raise ScenarioError(f"{where}: {t_ref} is a {t_var.causality}, not an input")
                if s_var.causality != "output":
                    raise ScenarioError(f"{where}: {s_ref} is a {s_var.causality}, not an output")
                if not connectable(s_var.type, t_var.type):
                    raise ScenarioError(f"{where}: cannot connect a {s_var.type} output to a {t_var.type} input "
                                        "(floats connect to floats, integers to integer types that hold all their "
                                        "values, others to their own type)")
                connections[t_ref] = s_ref
        return connections

    def _ports(self, ref: str, where: str) -> list[tuple[str, Port]]:
        """The ports a connection's side names: one port, or every element of an array."""
        name, variable = split_reference(ref)
        instance = self.instances[name]
        elements = instance.array(variable)
        if elements is not None:
            return [(f"{name}.{port.name}", self._exchangeable(instance, port.name, where)) for port in elements]
        return [(ref, self._exchangeable(instance, variable, where))]

    @staticmethod
    def _exchangeable(instance: _Instance, name: str, where: str) -> Port:
        """The port `name`, refused when it has a type this master cannot exchange (an FMI 3.0 Clock)."""
        port = instance.variable(name, where)
        if port.type not in instance.adapter.types:
            raise ScenarioError(f"{where}: {name} is a {port.type} variable, which this master cannot exchange "
                                "or record (FMI 3.0 clocks are not supported, docs/fmi3.md)")
        if getattr(port.variable, "clocks", None):
            LOG.warning("%s: %s is clocked (by the clocks of value references %s); this master has no clocks and "
                        "reads it at every communication point as if it were continuous", where, name,
                        " ".join(str(getattr(clock, "valueReference", clock)) for clock in port.variable.clocks))
        return port

    def reuse_for(self, scenario: Scenario, changed: dict[str, Collection[str]] | None = None) -> None:
        """Take `scenario` for the next run: the same instances of the same FMU files, any parameters,
        times and step. Checked as in the constructor (ScenarioError), without reading the FMUs again.

        With `changed` (instance -> parameter names), `scenario` is the current one but for the values
        of those parameters (a sweep's run of its checked base scenario): only they are checked."""
        if changed is not None:
            previous = self.scenario
            self.scenario = scenario.check()     # a CheckedScenario as it is
            try:
                self._check_parameters(changed)
            except ScenarioError:
                self.scenario = previous
                raise
            return
        scenario = scenario.check()          # a CheckedScenario as it is
        same_fmus = {name: spec.fmu for name, spec in scenario.instances.items()} == \
            {name: instance.path for name, instance in self.instances.items()}
        if not same_fmus:
            raise ValueError("reuse_for needs the same instances of the same FMU files")
        previous = self.scenario
        self.scenario = scenario
        try:
            self._check_parameters()
            self.record_names = self._record_names()
            self.connections = self._checked_connections()
        except ScenarioError:
            self.scenario = previous
            raise

    def close(self) -> None:
        """Free every instance kept loaded (keep_loaded); a Master closed so loads again if run."""
        self._release()

    def parameters_used(self) -> dict[str, dict[str, object]]:
        """Per instance initialised in the last run, every parameter value the FMU reported."""
        return {name: dict(instance.parameter_values) for name, instance in self.instances.items()
                if instance.parameter_values}

    # ----- running --------------------------------------------------------------------------
    def run(self, progress: Callable[[int], None] | None = None, sinks: Sequence[RowSink] | None = None,
            allocate: Callable[[list[str], int, frozenset[str]], Result] = Result.empty):
        """Run the scenario once; progress(steps_done_since_last_call) is called about 100 times.

        Without sinks, every row is kept in memory and the Result is returned (refused up front if
        it cannot fit), its room made by allocate(names, rows, text names) (the API's child: in a
        memory file that its caller maps, master.shared_result). With sinks (e.g. a ResultWriter), the rows go to each sink in blocks as the
        run goes (with output_interval, every n-th row: EveryNth), memory stays bounded whatever the run length, and a RunSummary is returned.
        SIGINT/SIGTERM stop the run at the next communication point (RunInterrupted); any failure
        raises CoSimulationError; either way the sinks hold every row recorded until then. An FMU
        that asks to terminate (doStep: fmi2Discard, then fmi2Terminated true) ends the run with the
        rows up to then: the result has `ended_by` set."""
        every = self.scenario.output_every          # output_interval: every n-th row is kept
        if sinks is None:
            memory = self.memory_result(allocate)
            try:
                self._run(progress, [memory], memory, memory)
            except CoSimulationError as error:
                _blank_unfilled(memory, self.scenario)
                error.result = error.result.every(every)
                raise
            _blank_unfilled(memory, self.scenario)
            return memory.every(every)
        summary = RunSummary(self.record_names, self.scenario.step_count + 1)
        if every == 1:
            self._run(progress, list(sinks), summary, summary)
            return summary
        thinned = EveryNth(sinks, every)
        try:
            self._run(progress, [thinned], summary, summary)
        finally:
            # The errors carry `summary`: it counts the rows the sinks got, as a Result.every would.
            if not summary.complete:
                try:
                    thinned.finish()
                except OSError:                     # the output failed: the rows up to then stay whole
                    pass
            summary.rows, summary.last_time = thinned.rows, thinned.last_time
            summary.expected_rows = len(range(0, self.scenario.step_count + 1, every))
        return summary

    def memory_result(self, allocate: Callable[[list[str], int, frozenset[str]], Result] = Result.empty) -> Result:
        """An empty Result with room for every row of the run (a sink), refused up front
        (ScenarioError) if it cannot fit in the memory available."""
        return allocate(self.record_names, _memory_capacity(self.scenario, self.record_names), self.text_names)

    @property
    def text_names(self) -> frozenset[str]:
        """The recorded String and Binary columns (Binary as hexadecimal text)."""
        return frozenset(name for name in self.record_names if self._type_of(name) in ("String", "Binary"))

    def _run(self, progress, sinks: list[RowSink], summary: Result | RunSummary, reported) -> None:
        """Run into the sinks; `summary` counts the rows handed to them (a Result in memory is its own
        summary), `reported` is what errors carry."""
        scenario = self.scenario
        steps = scenario.step_count
        start, h = scenario.start_time, scenario.step_size
        strings = StringTable()
        for sink in sinks:
            if hasattr(sink, "texts"):          # String codes in the rows point into this table
                sink.texts = strings.texts
        layout = self._layout(min(BLOCK_ROWS, steps + 1))
        exchanged, padding, current, block = layout.exchanged, layout.padding, layout.current, layout.block
        record_positions = layout.record_positions
        current.fill(0.0)
        self._fill_padding(padding, current, len(exchanged), strings)
        order = [self.instances[name] for name in scenario.order]
        filled = 0                       # rows of `block` not yet handed to the sinks
        written = 0                      # rows handed to the sinks

        def flush() -> None:
            nonlocal filled, written
            if filled:
                times = start + np.arange(written, written + filled) * h     # t_k = t_0 + k h, as the steps
                _write(sinks, times, block[:filled])
                written += filled
                filled = 0
                if not isinstance(summary, Result):         # a Result in memory counts its own rows
                    summary.rows, summary.last_time = written, float(times[-1])

        # What failed is told by `what`, `instance` and `t` as they stand when an exception leaves
        # the try block: the loops below keep them current without any bookkeeping per step.
        what, instance, t = "set-up", order[0], start
        request = STOP_REQUEST           # SIGINT/SIGTERM set request.signal (armcosim.master.interrupt)
        logged = fmi.ERROR_LOGGED        # an FMU logging an error sets logged.raised
        completed = False
        with stop_on_signals():
            try:
                for instance in order:
                    if request.signal is not None:
                        raise _Stop()
                    self._instantiate(instance, layout, strings)
                what = "initial exchange"
                logged.raised = False
                kept = layout.operations
                if kept is not None:
                    initial, plan = kept[0], kept[1]
                else:
                    initial = self._operations(self.initial_plan, exchanged, strings, current)
                    if scenario.algorithm == "gauss-seidel":
                        plan = self._operations(self.step_plan, exchanged, strings, current)
                    else:          # Jacobi: every FMU from the outputs of t_k
                        plan = ([(_SET, i, i.inputs) for i in order] + [(_STEP, i, None) for i in order]
                                + [(_GET, i, i.outputs) for i in order])
                multiples = scenario.step_multiples()
                plans = MultiRatePlans(plan, multiples, h) if max(multiples.values()) > 1 else None
                for operation, instance, channels in initial:
                    (_get if operation == _GET else _set)(instance, channels, current)
                if logged.raised:
                    raise _LoggedError()
                block[0] = current[record_positions]
                filled = 1
                if request.signal is not None:
                    raise _Stop()
                step_size = ctypes.c_double(h)
                chunk = max(1, steps // 100)
                rows = len(block)
                what = "doStep"
                # Every output recorded, in the exchange order (the default): a row is a plain copy.
                recorded = (slice(0, len(exchanged)) if np.array_equal(record_positions, np.arange(len(exchanged)))
                            else record_positions)
                # Multi-rate plans (the C loop knows one step size) and logged runs (their calls are
                # wrapped in Python) run in the Python loop below.
                if plans is None and self.call_log is None:
                    fast = kept[2] if kept is not None else step_loop(plan, current, block, record_positions,
                                                                      logged.flag, (_GET, _SET, _STEP))
                    summary.step_loop = kept[3] if kept is not None else loop_name()
                else:
                    fast = None
                    summary.step_loop = "Python (multi-rate)" if plans is not None else "Python (FMI call log)"
                if kept is None and self._keeps_layout(layout) and plans is None:
                    layout.operations = (initial, plan, fast, summary.step_loop)
                k = 0
                # Without progress to report, a call steps to the block's end: 10 returns to Python in a
                # 10,000-step run instead of 100 (a stop signal is still seen within 1024 steps).
                per_call = chunk if progress is not None else steps
                while fast is not None and k < steps:        # the same calls in C (master.c_step_loop)
                    end = fast.run(start, h, k, min(steps - k, rows - filled, per_call - k % per_call), filled)
                    filled, k = filled + end.steps_done, k + end.steps_done
                    if end.stopped:                          # step k stopped: finished as the loop below would
                        t = start + k * h
                        for index, operation in enumerate(fast.flat[end.operation:] if end.operation >= 0 else []):
                            instance = operation.instance
                            _resume(operation, index == 0, end.status, t, step_size, current)
                        if logged.raised:
                            raise _LoggedError()
                        block[filled] = current[recorded]
                        filled, k = filled + 1, k + 1
                    if filled == rows:
                        flush()
                    if request.signal is not None:
                        raise _Stop()
                    if progress is not None and k % chunk == 0:
                        progress(chunk)
                for k in range(k, steps):  # noqa: B020 - the loop goes on from the step the C loop reached
                    t = start + k * h
                    for operation, instance, channels in (plan if plans is None else plans.at(k)):
                        if operation is _STEP:
                            instance.adapter.do_step(t, step_size if plans is None else plans.step[instance.name])
                        elif operation is _GET:
                            _get(instance, channels, current)
                        else:
                            _set(instance, channels, current)
                    if logged.raised:                # e.g. a getter that failed inside the FMU
                        raise _LoggedError()
                    block[filled] = current[recorded]
                    filled += 1
                    if filled == rows:
                        flush()
                    if request.signal is not None:
                        raise _Stop()
                    if progress is not None and (k + 1) % chunk == 0:
                        progress(chunk)
                flush()
                completed = True
            except TerminationRequest:
                flush()
                end = _record_last_successful_time(instance, sinks, current, exchanged, self.record_names, t)
                if end > t:
                    written += 1
                    if not isinstance(summary, Result):
                        summary.rows, summary.last_time = written, end
                summary.ended_by = f"terminated by FMU {instance.name!r} at t = {end:.9g} s"
                LOG.warning("%s (%s asked to end the simulation in doStep(t = %.9g s, h = %g s)); results up to "
                            "t = %.9g s kept", summary.ended_by, instance.path.name, t, scenario.step_size, end)
            except Exception as error:  # noqa: BLE001 - every failure is reported with its context
                if not isinstance(error, _OutputFailure):
                    try:
                        flush()                      # the whole rows computed so far
                    except _OutputFailure:
                        pass
                raise self._failure(error, what, instance, t, reported) from error
            finally:
                if not (completed and self.keep_loaded):   # keep_loaded: a sweep worker's next run resets them
                    self._release()

    def _failure(self, error: Exception, what: str, instance: _Instance, t: float, reported) -> CoSimulationError:
        if isinstance(error, (_Stop, ExtractionInterrupted)):
            signum = STOP_REQUEST.signal
            when = f"at t = {reported.last_time:.9g} s" if reported.rows else f"in {what}, before the first row"
            return RunInterrupted(f"interrupted by {signal_name(signum)} {when}", signum, reported)
        if isinstance(error, ExtractionFailed):          # the disk, not the FMU: no blame on the instance
            return CoSimulationError(str(error), instance.name, t, reported, "unpacking")
        if isinstance(error, _OutputFailure):
            return CoSimulationError(f"writing the results failed at t = {error.time:.9g} s: {error.cause}",
                                     None, error.time, reported, "output")
        if isinstance(error, RefusedInitialisation):
            what = "initialisation"
        if isinstance(error, _LoggedError):
            instance = next((i for i in self.instances.values() if i.logged_error()), instance)
            what = "the value exchange after doStep" if what == "doStep" else what
        elif isinstance(error, FMICallException) and what == "doStep" and error.function[4:7] in ("Get", "Set"):
            what = "the value exchange after doStep"     # a get or set that returned an error status
        cause = instance.errors() if instance.logged_problem() else str(error)
        return CoSimulationError(
            f"FMU {instance.name!r} ({instance.path.name}) failed in {what} at t = {t:.9g} s: {cause}",
            instance.name, t, reported, what)

    def _type_of(self, ref: str) -> str:
        instance, name = split_reference(ref)
        return self.instances[instance].variable(name, ref).type

    def _operations(self, plan: list[Operation], exchanged: list[str], strings: StringTable,
                    current: np.ndarray) -> list[tuple]:
        """The plan's operations with their channels; an operation on all of an FMU's exchanged
        ports uses the FMU's own channels (their order is the one the fast paths of the slaves know)."""
        operations = []
        for operation, name, ports in plan:
            instance = self.instances[name]
            if operation == _STEP:
                operations.append((_STEP, instance, None))
                continue
            full = self.graph.outputs[name] if operation == _GET else self.graph.inputs[name]
            if (list(ports) == full) if operation == _GET else (sorted(ports) == sorted(full)):
                channels = instance.outputs if operation == _GET else instance.inputs
            else:
                channels = self._channels(instance, list(ports), exchanged, operation == _GET, strings, current)
            operations.append((_GET if operation == _GET else _SET, instance, channels))
        return operations

    def _exchanged_names(self) -> list[str]:
        names = list(dict.fromkeys(self.record_names + list(self.connections.values())))
        return names

    def _padding(self, exchanged: list[str]) -> list[str]:
        """The elements of exchanged arrays that the scenario neither records, reads for a connection
        nor connects: an array is read and set whole, so they get places of their own in the exchange
        vector, after the exchanged values (none in FMI 2.0, which has no arrays)."""
        layout = self._kept_layout
        if layout is not None and layout.exchanged == exchanged and layout.key[1] == tuple(self.connections.items()):
            return layout.padding
        covered = set(exchanged) | set(self.connections)
        padding: dict[str, None] = {}
        for name, instance in self.instances.items():
            for ref in self.graph.outputs[name] + self.graph.inputs[name]:
                port = instance.variable(split_reference(ref)[1], ref)
                padding.update(dict.fromkeys(f"{name}.{element.name}" for element in instance.adapter.element_ports(port)
                                             if f"{name}.{element.name}" not in covered))
        return list(padding)

    def _fill_padding(self, padding: list[str], current: np.ndarray, offset: int, strings: StringTable) -> None:
        """The padding of inputs holds what they are set to: the scenario's value, else the start value."""
        for position, ref in enumerate(padding, start=offset):
            name, element = split_reference(ref)
            port = self.instances[name].variable(element, ref)
            if port.causality != "input":
                continue
            value = self.scenario.instances[name].parameters.get(element, port.start_value)
            if port.type in ("String", "Binary"):
                current[position] = strings.encode(value or "")
            elif value is not None:
                current[position] = float(value in ("true", "1", True)) if port.type == "Boolean" else float(value)

    def _instantiate(self, instance: _Instance, layout: _Layout, strings: StringTable) -> None:
        instance.messages.clear()
        instance.refused = False
        instance.refused_step_categories = self.scenario.refused_step_categories
        adapter = instance.adapter
        if instance.instantiated:          # kept loaded from the last run: back to the instantiated state
            instance.warnings = 0
            adapter.reset()
        else:
            instance.unzip_dir = str(extract_archive(instance.path))     # bounded, removed in _release
            adapter.call_logger = self.call_log.logger(instance.name) if self.call_log is not None else None
            here = os.getcwd()
            try:
                adapter.load(instance.unzip_dir)
            finally:                     # fmpy enters the binaries folder to load and stays there on a failure
                os.chdir(here)
            instance.instantiated = True
        parameters = self.scenario.instances[instance.name].parameters
        adapter.set_start_values([(instance.variable(name, "parameter"), value) for name, value in parameters.items()])
        try:
            adapter.initialise(self.scenario.start_time, self.scenario.stop_time)
        except FMICallException:
            # An FMU that refuses its parameters as the standard asks, with an error status (the native FMUs do).
            if instance.logged_error():
                raise RefusedInitialisation(instance.errors()) from None
            raise
        # pythonfmu 0.7.0 ignores what exit_initialization_mode returns and turns an exception into
        # fmi2Fatal with a double free (docs/fmi-notes.md), so an armcosim FMU refuses its parameters by
        # logging an error and returning OK. Any FMU that logged an error here is taken at its word.
        if instance.logged_error():
            raise RefusedInitialisation(instance.errors())
        instance.parameter_values = adapter.parameter_values()
        kept = layout.channels.get(instance.name)
        if kept is not None:               # the same component after fmi2Reset: the same calls
            instance.outputs, instance.inputs = kept
            return
        exchanged, current = layout.exchanged, layout.current
        instance.outputs = self._channels(instance, self.graph.outputs[instance.name], exchanged, True, strings,
                                          current)
        instance.inputs = self._channels(instance, self.graph.inputs[instance.name], exchanged, False, strings,
                                         current)
        if self._keeps_layout(layout):
            layout.channels[instance.name] = (instance.outputs, instance.inputs)

    def _layout(self, block_rows: int) -> _Layout:
        """The exchange layout of the next run: the one kept from the last run when its names, algorithm
        and block size are the same, else a new one."""
        key = (tuple(self.record_names), tuple(self.connections.items()), self.scenario.algorithm,
               tuple(self.scenario.order), block_rows)
        if self._kept_layout is not None and self._kept_layout.key == key:
            return self._kept_layout
        exchanged = self._exchanged_names()
        padding = self._padding(exchanged)
        layout = _Layout(key, exchanged, padding, np.zeros(len(exchanged) + len(padding)),
                         np.empty((block_rows, len(self.record_names))),
                         np.array([exchanged.index(name) for name in self.record_names], dtype=int))
        self._kept_layout = layout if self.keep_loaded else None
        return layout

    def _keeps_layout(self, layout: _Layout) -> bool:
        """Whether the channels built into `layout` may serve the next run: FMUs kept loaded, calls not
        logged, and no String or Binary values (their codes belong to each run's string table)."""
        return (layout is self._kept_layout and self.call_log is None
                and all(channel.codec is None for instance in self.instances.values()
                        for channel in (*instance.outputs, *instance.inputs)))

    def _channels(self, instance: _Instance, refs: list[str], exchanged: list[str], getter: bool,
                  strings: StringTable, current: np.ndarray) -> list[Channel]:
        """The FMU's calls for `refs` (master.adapter.build_channels); each value at its place in the
        exchange vector `current`: an output's own, an input's source's, else its padding's."""
        places = {name: position for position, name in enumerate(exchanged)}
        padding = self._padding(exchanged)
        places.update((name, len(exchanged) + position) for position, name in enumerate(padding))

        def position_of(port: Port) -> int:
            ref = f"{instance.name}.{port.name}"
            return places[ref if getter or ref not in self.connections else self.connections[ref]]

        ports = [instance.variable(split_reference(ref)[1], ref) for ref in refs]
        return instance.adapter.channels(ports, position_of, getter, strings, current)

    def _release(self) -> None:
        self._kept_layout = None           # its channels call the instances freed here
        for instance in self.instances.values():
            if instance.instantiated:
                instance.adapter.release()
                instance.instantiated = False
            if instance.warnings > WARNINGS_SHOWN:
                LOG.warning("[%s] %d calls returned fmi%sWarning in all (the first %d are shown above)",
                            instance.name, instance.warnings, instance.description.fmiVersion[0], WARNINGS_SHOWN)
            instance.warnings = 0
            if instance.unzip_dir:
                shutil.rmtree(instance.unzip_dir, ignore_errors=True)
                instance.unzip_dir = None


class MultiRatePlans:
    """The step plan of a multi-rate run at each base step k (docs/master.md): an instance whose step is
    m base steps acts only at the steps k with k % m == 0, with every operation of the single-rate plan
    (set its inputs, doStep(t_k, m h), read its outputs, in the same order); at the other steps it is
    left alone and its outputs hold the values of its last step. The plan of each set of acting
    instances is made once."""

    def __init__(self, plan: list[tuple], multiples: dict[str, int], h: float) -> None:
        self.plan, self.multiples = plan, multiples
        self.step = {name: ctypes.c_double(m * h) for name, m in multiples.items()}
        self._plans: dict[frozenset, list[tuple]] = {}

    def at(self, k: int) -> list[tuple]:
        acting = frozenset(name for name, m in self.multiples.items() if k % m == 0)
        found = self._plans.get(acting)
        if found is None:
            found = self._plans[acting] = [operation for operation in self.plan if operation[1].name in acting]
        return found


def _get(instance: _Instance, channels: list[Channel], current: np.ndarray) -> None:
    for channel in channels:
        status = channel.call(*channel.arguments)
        if status:
            fmi.call_status(instance, channel.function, status)
        if channel.in_place:
            continue
        if channel.codec is None:
            current[channel.positions] = channel.view
        else:
            current[channel.positions] = channel.codec.read(channel)


def _set(instance: _Instance, channels: list[Channel], current: np.ndarray) -> None:
    for channel in channels:
        if channel.in_place:
            pass
        elif channel.codec is None:
            channel.view[:] = current[channel.positions]
        else:
            channel.codec.write(channel, current[channel.positions])
        status = channel.call(*channel.arguments)
        if status:
            fmi.call_status(instance, channel.function, status)


def _resume(operation: FlatOperation, made: bool, status: int, t: float, h: ctypes.c_double,
            current: np.ndarray) -> None:
    """A call of step t after the C loop returned: the call it returned at (`made`, with its status)
    handled as the Python loop handles that status or doStep's flags, or a later call made here."""
    instance, channel = operation.instance, operation.channel
    if operation.kind == _FLAT_STEP:
        if made:
            instance.adapter.step_status(status, t, h.value)
        else:
            instance.adapter.do_step(t, h)
    elif not made:
        (_get if operation.kind == _FLAT_GET else _set)(instance, [channel], current)
    else:
        fmi.call_status(instance, channel.function, status)
        if operation.kind == _FLAT_GET and not channel.in_place:
            current[channel.positions] = channel.view


def _record_last_successful_time(instance: _Instance, sinks: list, current: np.ndarray, exchanged: list[str],
                                 names: list[str], t: float) -> float:
    """After a terminate request in doStep(t, h): when the FMU got past t (its last successful time),
    hand the sinks a last row at that time with its outputs read there, as fmpy does for a single
    FMU. The other FMUs were not advanced to that time, so their columns in that row are missing
    (NaN); the row always has room, as the request came in a step before the last row. Returns the
    time the run ended at."""
    last = instance.adapter.last_successful_time()
    if last is None or not math.isfinite(last) or last <= t:     # an FMU that cannot tell ended at t
        return t
    try:
        _get(instance, instance.outputs, current)
    except FMICallException:
        return t
    row = np.full((1, len(names)), np.nan)
    for column, name in enumerate(names):
        if name.startswith(instance.name + "."):
            row[0, column] = current[exchanged.index(name)]
    _write(sinks, np.array([last]), row)   # in (t, t + h]: the time axis stays increasing
    return last


def _blank_unfilled(result: Result, scenario: Scenario) -> None:
    """A run that stopped early: the rows it never reached read NaN at their grid times (t_0 + k h),
    as a result preallocated for the whole run does; touched only then."""
    if result.rows < len(result.time):
        result.time[result.rows:] = scenario.start_time + np.arange(result.rows, len(result.time)) * scenario.step_size
        result.values[result.rows:] = np.nan


def _write(sinks: list, times: np.ndarray, rows: np.ndarray) -> None:
    try:
        for sink in sinks:
            sink.write(times, rows)
    except OSError as error:
        raise _OutputFailure(error, times[0]) from error


def _memory_capacity(scenario: Scenario, names: list[str]) -> int:
    """The rows of an in-memory Result of the whole run, refused up front if they cannot fit in memory."""
    rows = scenario.step_count + 1
    needed = rows * (len(names) + 1) * 8
    available = available_memory()
    if available is not None and needed > available:
        raise ScenarioError(
            f"{scenario.source or scenario.name}: {rows} communication points x {len(names) + 1} columns need "
            f"{needed / 2**30:.3g} GiB in memory, {available / 2**30:.3g} GiB available: give Master.run a "
            "ResultWriter sink to stream the rows to disk (armcosim run does), or shorten the run")
    return rows


def available_memory() -> int | None:
    """Bytes of memory available to new allocations (Linux MemAvailable), None where unknown."""
    try:
        with open("/proc/meminfo") as handle:
            for line in handle:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return None


def _check_feedthrough(graph: DependencyGraph, instances: dict[str, _Instance]) -> None:
    """Refuse an algebraic loop of declared feedthrough; warn about one that undeclared dependencies imply."""
    cycle = feedthrough_cycle(graph)
    if cycle is not None:
        names = list(dict.fromkeys(port.partition(".")[0] for port in cycle))
        raise ScenarioError(
            f"direct-feedthrough loop through instances {', '.join(names)}: {' -> '.join(cycle)}. Each of these "
            "outputs depends directly on the input before it (ModelStructure/Outputs dependencies), an algebraic "
            "loop that this fixed-step master does not solve; break it with a connection to an FMU that does not "
            "feed through")
    cycle = assumed_cycle(graph)
    if cycle is not None:
        silent = sorted({port.partition(".")[0] for port in cycle if port in graph.declared
                         and not graph.declared[port]})
        LOG.warning("possible feedthrough loop %s: %s declare%s no output dependencies, so every output is taken "
                    "to depend on every input (FMI 2.0); the loop is broken where it closes, that input keeping "
                    "the value of the previous exchange", " -> ".join(cycle),
                    ", ".join(f"{name} ({instances[name].path.name})" for name in silent),
                    "s" if len(silent) == 1 else "")


