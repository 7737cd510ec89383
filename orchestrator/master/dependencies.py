"""Which output depends on which input, and the order of the exchanges that this imposes.

FMI 2.0 (section 2.2.8, ModelStructure): an `<Outputs>` entry lists in `dependencies` the inputs
its value depends on directly (direct feedthrough); `dependencies=""` means none; no `dependencies`
attribute means the output may depend on every input. This module turns that, with the scenario's
connections, into a graph of ports ("instance.variable"): an edge from each connected output to the
input it feeds, and from each input to the outputs of its FMU that depend on it.

From the graph it plans, once before the run, the calls that make every recorded value consistent:
`plan_initial_exchange` (after initialisation) and `plan_gauss_seidel_step` (one step). A plan is a
list of operations ("get", instance, outputs), ("set", instance, inputs), ("step", instance, ()).
The planner replays the exchange on version numbers: an output is stale when one of the inputs it
depends on was set after the output was read, holds an older value than its source output has now,
or has a source that is itself stale;
a stale output is brought up to date by setting those inputs and getting it again. Plans are
computed before the loop, so the step loop itself only replays a list.

A cycle of connections and declared feedthrough is an algebraic loop that a fixed-step master
cannot solve: `feedthrough_cycle` finds it and the master refuses the scenario, naming the ports.
A cycle that exists only because some FMU declares no dependencies (every output assumed to depend
on every input) is not refused: FMUs without that information are common and usually do not feed
through. The planner breaks such a loop where it meets it again (the input keeps the value of the
previous exchange), deterministically, and `assumed_cycle` lets the master warn about it.
"""
from __future__ import annotations

from dataclasses import dataclass, field

Operation = tuple[str, str, tuple[str, ...]]      # (kind, instance, ports); kind: "get", "set", "step"


@dataclass
class DependencyGraph:
    """Ports of the scenario and their direct dependencies."""

    order: list[str]                                   # instances, in the scenario's step order
    outputs: dict[str, list[str]]                      # instance -> its exchanged outputs, in exchange order
    inputs: dict[str, list[str]]                       # instance -> its connected inputs
    sources: dict[str, str]                            # connected input -> the output that feeds it
    depends: dict[str, list[str]] = field(default_factory=dict)    # output -> connected inputs it depends on
    declared: dict[str, bool] = field(default_factory=dict)        # output -> its dependencies were declared

    @classmethod
    def build(cls, order: list[str], exchanged: list[str], connections: dict[str, str],
              dependencies: dict[str, dict[str, list[str] | None]]) -> DependencyGraph:
        """dependencies: instance -> output name -> the input names it depends on (None: undeclared)."""
        outputs = {name: [] for name in order}
        inputs = {name: [] for name in order}
        for ref in exchanged:
            outputs[ref.partition(".")[0]].append(ref)
        for target in connections:
            inputs[target.partition(".")[0]].append(target)
        graph = cls(order, outputs, inputs, dict(connections))
        for instance, refs in outputs.items():
            connected = set(inputs[instance])
            for ref in refs:
                declared = dependencies.get(instance, {}).get(ref.partition(".")[2])
                graph.declared[ref] = declared is not None
                if declared is None:
                    graph.depends[ref] = list(inputs[instance])
                else:
                    graph.depends[ref] = [f"{instance}.{name}" for name in declared
                                          if f"{instance}.{name}" in connected]
        return graph

    def successors(self, port: str, declared_only: bool) -> list[str]:
        if port in self.sources:          # an input: the outputs of its FMU that depend on it
            instance = port.partition(".")[0]
            return [o for o in self.outputs[instance] if port in self.depends[o]
                    and (self.declared[o] or not declared_only)]
        return [target for target, source in self.sources.items() if source == port]


def _cycle(graph: DependencyGraph, declared_only: bool) -> list[str] | None:
    """A cycle of ports (first port repeated at the end), or None; depth-first, deterministic."""
    state: dict[str, int] = {}                    # 1: on the current path, 2: done
    path: list[str] = []

    def visit(port: str) -> list[str] | None:
        state[port] = 1
        path.append(port)
        for successor in graph.successors(port, declared_only):
            if state.get(successor) == 1:
                return path[path.index(successor):] + [successor]
            if successor not in state:
                found = visit(successor)
                if found:
                    return found
        path.pop()
        state[port] = 2
        return None

    for instance in graph.order:
        for port in graph.outputs[instance]:
            if port not in state:
                found = visit(port)
                if found:
                    return found
    return None


def feedthrough_cycle(graph: DependencyGraph) -> list[str] | None:
    """A loop through connections and declared direct feedthrough (an algebraic loop), or None."""
    return _cycle(graph, declared_only=True)


def assumed_cycle(graph: DependencyGraph) -> list[str] | None:
    """A loop that exists only if undeclared dependencies are taken as feedthrough, or None."""
    return _cycle(graph, declared_only=False)


class _Replay:
    """Replays exchanges on version numbers and writes down the calls, merging neighbours."""

    def __init__(self, graph: DependencyGraph) -> None:
        self.graph = graph
        self.clock = 0
        self.output_version = {o: 0 for refs in graph.outputs.values() for o in refs}
        self.input_version: dict[str, int | None] = {i: None for i in graph.sources}   # its source's version
        self.input_set_at: dict[str, int] = {i: -1 for i in graph.sources}             # clock of its last set
        self.operations: list[list] = []

    def _emit(self, kind: str, instance: str, ports: list[str]) -> None:
        last = self.operations[-1] if self.operations else None
        if last is not None and last[0] == kind == "get" and last[1] == instance:
            last[2].extend(p for p in ports if p not in last[2])
        elif last is not None and last[0] == kind == "set" and last[1] == instance:
            last[2].extend(p for p in ports if p not in last[2])
        else:
            self.operations.append([kind, instance, list(ports)])

    def get(self, instance: str, outputs: list[str]) -> None:
        if outputs:
            self.clock += 1
            for o in outputs:
                self.output_version[o] = self.clock
            self._emit("get", instance, outputs)

    def set(self, instance: str, inputs: list[str]) -> None:
        if inputs:
            self.clock += 1
            for i in inputs:
                self.input_version[i] = self.output_version[self.graph.sources[i]]
                self.input_set_at[i] = self.clock
            self._emit("set", instance, inputs)

    def step(self, instance: str) -> None:
        self.operations.append(["step", instance, []])

    def stale(self, output: str, visiting: frozenset = frozenset()) -> bool:
        if output in visiting:              # an assumed loop: broken here
            return False
        visiting = visiting | {output}
        for i in self.graph.depends[output]:
            source = self.graph.sources[i]
            if (self.input_set_at[i] > self.output_version[output]            # read before that input was set
                    or self.input_version[i] != self.output_version[source]  # the input holds an older value
                    or self.stale(source, visiting)):
                return True
        return False

    def refresh_output(self, output: str, visiting: frozenset = frozenset()) -> None:
        if output in visiting or not self.stale(output):
            return
        visiting = visiting | {output}
        for i in self.graph.depends[output]:
            self.refresh_input(i, visiting)
        self.get(output.partition(".")[0], [output])

    def refresh_input(self, port: str, visiting: frozenset = frozenset()) -> None:
        source = self.graph.sources[port]
        self.refresh_output(source, visiting)
        if self.input_version[port] != self.output_version[source]:
            self.set(port.partition(".")[0], [port])

    def refresh_all(self) -> None:
        for instance in self.graph.order:
            for output in self.graph.outputs[instance]:
                self.refresh_output(output)

    def plan(self) -> list[Operation]:
        return [(kind, instance, tuple(ports)) for kind, instance, ports in self.operations]


def plan_initial_exchange(graph: DependencyGraph) -> list[Operation]:
    """After initialisation: read every output, then give every connected input its value in
    dependency order, reading again each output that depends on an input just set."""
    replay = _Replay(graph)
    for instance in graph.order:
        replay.get(instance, graph.outputs[instance])
    for instance in graph.order:
        for port in graph.inputs[instance]:
            replay.refresh_input(port)
    replay.refresh_all()
    return replay.plan()


def plan_gauss_seidel_step(graph: DependencyGraph) -> list[Operation]:
    """One Gauss-Seidel step from a consistent exchange: in the step order, each FMU gets its inputs
    from the latest outputs (first bringing up to date any feedthrough output of an FMU that already
    stepped), steps and is read; then every output left stale by a later FMU's new values is read
    again after its inputs are set, so that the row of t_(k+1) is consistent."""
    replay = _Replay(graph)
    for instance in graph.order:              # the state after a consistent exchange
        replay.get(instance, graph.outputs[instance])
    for instance in graph.order:
        replay.set(instance, graph.inputs[instance])
    replay.operations.clear()
    for instance in graph.order:
        for port in graph.inputs[instance]:
            replay.refresh_output(graph.sources[port])
        replay.set(instance, graph.inputs[instance])
        replay.step(instance)
        replay.get(instance, graph.outputs[instance])
    replay.refresh_all()
    return replay.plan()
