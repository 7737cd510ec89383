"""How fast the co-simulation runs, what the master costs, and how it compares (docs/performance.md).

Plain script (`python benchmarks/bench_cosim.py`, about 5 minutes on the 2-core reference machine).
It builds the FMUs into a temporary directory and prints, as medians over repeats of one run:

- the wall time of the paper scenario (10 s at h = 1 ms, all three FMUs, controller 1) from
  Master(...).run() (set-up, stepping and release), its step loop alone, and the real-time factor;
- the master's own overhead: the share of the step loop's wall time spent outside FMI calls.
  Every FMI call of the loop is timed (perf_counter around the raw call, its own cost subtracted);
  the master loop's wall time minus the time inside those calls is the master's. The same clock
  gives the time inside each FMU's calls per step (the cost of each kind of FMU);
- libcosim (libcosimpy) running the same FMUs, parameters, connections and step (its fixed-step
  algorithm is Jacobi, so our Jacobi run is compared too, and the end states are checked to agree);
- peak RSS of a process that runs the long scenario (measured in a subprocess);
and the speed targets, each a ratio of two timings taken in this run, interleaved:
1. a whole `armcosim run` (result.csv, run.json, table, four figures) against a process that runs
   the same scenario through the API (Master(scenario).run()) and writes nothing, both fresh
   processes, the FMUs built;
2. our master against Ecos (ecospy, if installed) on the same FMUs, both in one process pinned to
   one CPU, alternately (Ecos steps FMUs from several threads: pinned, it runs faster);
3. the co-simulation against the same math in a plain in-process Python loop (no FMI), split in
   two by a third loop that drives the three slave classes' Python directly, in-process, with the
   master's plan but without FMI or pythonfmu's wrapper: slaves direct / plain is what our slaves
   add to the math, co-simulation / slaves direct what pythonfmu's wrapper and the master add. All
   three interleaved; both loops must record bit-identical results to the co-simulation (checked).
   `--only 3` measures this target alone (about a minute);
4. (benchmarks/bench_sweep.py: 2 sweep workers against 1);
5. the cost per step of a 300 s run against a 10 s run, result.csv written in both.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from collections.abc import Callable

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from armcosim.master import adapter as master_module  # noqa: E402
from armcosim.builder.pythonfmu_build import ensure_built  # noqa: E402
from armcosim.master.cosimulation import Master  # noqa: E402
from armcosim.master.scenario import Scenario, split_reference  # noqa: E402
from armcosim.application.scenario_files import load_scenario  # noqa: E402

PAPER = ROOT / "scenarios" / "paper.toml"


# ----- 1, 2, 5: the master, with its step loop and its FMI calls timed ---------------------------
class CallClock:
    """Accumulates the time spent inside the FMI functions the master's step loop calls.

    The master takes its function pointers from master.adapter.raw_function; while a TimedMaster runs,
    that returns them wrapped in a timer. Only the calls made in the step loop are counted.
    """

    def __init__(self) -> None:
        self.inside = 0.0
        self.calls = 0
        self.by_instance: dict[str, list[float]] = {}     # instance -> [time inside, calls]

    def reset(self) -> None:
        self.inside, self.calls = 0.0, 0
        for totals in self.by_instance.values():
            totals[:] = [0.0, 0]

    def wrap(self, raw, instance: str = ""):
        """A stand-in for the ctypes function `raw` that times each call (per instance too)."""
        clock = time.perf_counter
        totals = self.by_instance.setdefault(instance, [0.0, 0])

        def timed(*args):
            start = clock()
            status = raw(*args)
            spent = clock() - start
            self.inside += spent
            self.calls += 1
            totals[0] += spent
            totals[1] += 1
            return status

        return timed

    def raw_function(self, original):
        return lambda fmu, name: self.wrap(original(fmu, name), fmu.instanceName)


class TimedMaster(Master):
    """The master unchanged, plus timestamps around the step loop and, optionally, every FMI call.

    The loop starts when the last FMU is instantiated and ends when release begins (it includes
    the initial exchange, a few calls); the call clock counts only calls made in that span.
    """

    def __init__(self, scenario: Scenario, clock: CallClock | None = None) -> None:
        super().__init__(scenario)
        self.clock = clock
        self.loop_start = self.loop_end = 0.0

    def _instantiate(self, instance, *arguments) -> None:
        super()._instantiate(instance, *arguments)
        if self.clock is not None:
            self.clock.reset()
        self.loop_start = time.perf_counter()

    def _release(self) -> None:
        self.loop_end = time.perf_counter()
        super()._release()

    def run(self, progress=None):
        if self.clock is None:
            return super().run(progress)
        original = master_module.raw_function
        master_module.raw_function = self.clock.raw_function(original)
        try:
            return super().run(progress)
        finally:
            master_module.raw_function = original

    @property
    def loop_time(self) -> float:
        return self.loop_end - self.loop_start


def c_no_op():
    """A C function that returns at once, called like the master's FMI function pointers.

    Py_IsInitialized ignores its arguments and returns 1 (fmi2Warning, which the master accepts).
    """
    import ctypes
    function = ctypes.pythonapi._FuncPtr(ctypes.cast(ctypes.pythonapi.Py_IsInitialized, ctypes.c_void_p).value)
    function.restype = ctypes.c_int
    return function


def no_op_arguments() -> tuple:
    import ctypes
    return (ctypes.c_void_p(1), (ctypes.c_uint * 6)(), ctypes.c_size_t(6), (ctypes.c_double * 6)())


def timing_bias() -> tuple[float, float, float]:
    """(what CallClock adds to the loop per call, what it adds to the time inside, the raw call).

    Calibrated on c_no_op() called with 4 ctypes arguments as the master calls an FMI function:
    raw, wrapped, and the time the wrapper counts inside. Medians of many.
    """
    raw, arguments = c_no_op(), no_op_arguments()
    clock = CallClock()
    wrapped = clock.wrap(raw)
    added, inside, bare_calls = [], [], []
    for _ in range(50):
        start = time.perf_counter()
        for _ in range(2000):
            raw(*arguments)
        bare = time.perf_counter() - start
        clock.inside = 0.0
        start = time.perf_counter()
        for _ in range(2000):
            wrapped(*arguments)
        timed = time.perf_counter() - start
        added.append((timed - bare) / 2000)
        inside.append((clock.inside - bare) / 2000)
        bare_calls.append(bare / 2000)
    return statistics.median(added), statistics.median(inside), statistics.median(bare_calls)


class NoOpMaster(TimedMaster):
    """The master's step loop with every FMI call of the loop replaced by c_no_op (a cross-check)."""

    def run(self, progress=None):
        original = master_module.raw_function
        no_op = c_no_op()
        master_module.raw_function = lambda fmu, name: no_op
        try:
            return Master.run(self, progress)
        finally:
            master_module.raw_function = original


def run_master(scenario: Scenario, clock: CallClock | None = None, progress=None) -> tuple[float, TimedMaster, object]:
    master = TimedMaster(scenario, clock)
    start, cpu = time.perf_counter(), time.process_time()
    result = master.run(progress)
    master.cpu_time = time.process_time() - cpu
    return time.perf_counter() - start, master, result


# ----- 3: the same math in a plain Python loop ---------------------------------------------------
def plain_python_loop(scenario: Scenario):
    """Controller, plant and trajectory math of the FMUs, stepped in the same Gauss-Seidel order.

    Builds the models from the scenario's parameters the way the slaves do, and computes every
    output the master records (including the plant's feedthrough ddq and d), into a preallocated
    array with the master's column order.
    """

    from armcosim.controller_fmu.control_law import FoNftsmLaw, initial_output
    from armcosim.controller_fmu.gains import CONTROLLER_PARAMETERS, JointGains, LawSettings
    from armcosim.plant_fmu.integrator import integrate_two_joints
    from armcosim.plant_fmu.parameters import ARM_PARAMETERS, PLANT_PARAMETERS, arm_from_values, manipulator_from_values
    from armcosim.trajectory_fmu.sine import SineReference
    from armcosim.trajectory_fmu.sine_trajectory_slave import TRAJECTORY_PARAMETERS
    from armcosim.parameter_table.parameter_spec import vector_value

    def values_of(instance: str, specs) -> dict:
        values = {spec.name: spec.default for spec in specs}
        values.update(scenario.instances[instance].parameters)
        return values

    plant_values = values_of("plant", PLANT_PARAMETERS)
    controller_values = values_of("controller", CONTROLLER_PARAMETERS + ARM_PARAMETERS)
    trajectory_values = values_of("trajectory", TRAJECTORY_PARAMETERS)
    model = manipulator_from_values(plant_values)
    substeps = int(plant_values["substeps"])
    joints = (JointGains.from_values(controller_values),) * 2
    law = FoNftsmLaw(LawSettings.from_values(controller_values), arm_from_values(controller_values), joints)
    reference = SineReference(**{name: vector_value(trajectory_values, name, 2)
                                 for name in ("amplitude", "angular_frequency", "phase", "offset")})

    steps, h, t0 = scenario.step_count, scenario.step_size, scenario.start_time
    rows = np.empty((steps + 1, 30))
    state = (plant_values["q0[1]"], plant_values["q0[2]"], plant_values["dq0[1]"], plant_values["dq0[2]"])
    output = initial_output(joints)
    ref = reference.evaluate(t0)

    def record(k: int, t: float) -> None:
        q, dq = state[:2], state[2:]
        ddq = model.acceleration(t, q, dq, output.torque)
        d = model.lumped_disturbance(t, q, dq, ddq)
        rows[k] = (*output.torque, *output.tracking_error, *output.sliding_variable,
                   *output.disturbance_estimate, *output.k1_hat, *output.k3_hat, *output.b3_hat,
                   *output.observer_sliding_variable,
                   *q, *dq, *ddq, *d, *ref[0], *ref[1], *ref[2])

    record(0, t0)
    for k in range(steps):
        t = t0 + k * h
        output = law.step(h, state[:2], state[2:], ref[0], ref[1], ref[2])
        state = integrate_two_joints(model.held_torque_acceleration(output.torque), t, state, h, substeps)
        ref = reference.evaluate(t + h)          # the slaves keep time as t_k + h, not t_0 + (k + 1) h
        record(k + 1, t + h)
    return rows


def plain_columns() -> list[str]:
    """The master's names for the plain loop's columns (controller, plant, trajectory outputs)."""
    groups = (("controller", ("tau", "e", "s", "d_hat", "k1_hat", "k3_hat", "b3_hat", "s_a")), ("plant", ("q", "dq", "ddq", "d")),
              ("trajectory", ("q_ref", "dq_ref", "ddq_ref")))
    return [f"{instance}.{name}[{i}]" for instance, names in groups for name in names for i in (1, 2)]


# ----- 3: the slaves' own Python, driven directly (no FMI, no pythonfmu wrapper) ------------------
def slave_classes() -> dict:
    """Each FMU's model identifier -> its slave class, imported from the installed armcosim."""
    from armcosim.controller_fmu.fo_nftsm_controller_slave import FoNftsmController
    from armcosim.plant_fmu.two_link_arm_slave import TwoLinkArm
    from armcosim.trajectory_fmu.sine_trajectory_slave import SineTrajectory
    return {cls.__name__: cls for cls in (FoNftsmController, TwoLinkArm, SineTrajectory)}


class SlavesDirect:
    """The master's Gauss-Seidel plan for a scenario, as Python calls on the slave classes themselves.

    What pythonfmu's C++ wrapper does around each call (converting the C arrays of value references
    and values to Python lists and back, clearing the log buffer) and what the master does (ctypes
    calls, numpy channels) are left out; everything our slaves do per call is in. The plan is the
    master's own (Master.initial_plan, Master.step_plan, read from the same model descriptions), with
    the value references of each get/set in the order the master's channels pass them: the outputs in
    the plan's order, a full set of inputs in the FMU's declared order (Master._operations). The
    exchanged values live in a Python list in the master's exchange order (Master._exchanged_names).
    """

    def __init__(self, scenario: Scenario) -> None:
        master = Master(scenario)              # reads the model descriptions and plans; loads nothing
        self.scenario = scenario
        self.names = master._exchanged_names()
        self.parameters = {}                     # instance -> [(set_real or set_integer name, vrs, values)]
        for name, instance in master.instances.items():
            by_type: dict[str, tuple[list[int], list]] = {}
            for parameter, value in scenario.instances[name].parameters.items():
                variable = instance.variable(parameter, "parameter")
                vrs, values = by_type.setdefault(variable.type, ([], []))
                vrs.append(variable.valueReference)
                values.append(float(value) if variable.type == "Real" else int(value))
            self.parameters[name] = [(f"set_{kind.lower()}", vrs, values) for kind, (vrs, values) in by_type.items()]
        self.classes = {name: instance.description.coSimulation.modelIdentifier
                        for name, instance in master.instances.items()}
        self.initial_plan = [self._operation(master, *operation) for operation in master.initial_plan]
        self.step_plan = [self._operation(master, *operation) for operation in master.step_plan]

    def _operation(self, master: Master, kind: str, name: str, ports: tuple[str, ...]) -> tuple:
        """(kind, instance, value references, where the values are in the exchange list): a slice for
        a get (an FMU's outputs are adjacent there), a list of positions for a set."""
        if kind == "step":
            return kind, name, None, None
        instance = master.instances[name]
        full = master.graph.outputs[name] if kind == "get" else master.graph.inputs[name]
        if kind == "set" and sorted(ports) == sorted(full):
            ports = tuple(full)                  # the FMU's own input channels, in declared order
        variables = [instance.variable(split_reference(port)[1], port) for port in ports]
        if any(variable.type != "Real" for variable in variables):
            raise ValueError(f"{name}: this driver exchanges Real variables only")
        vrs = [variable.valueReference for variable in variables]
        if kind == "set":
            return kind, name, vrs, [self.names.index(self.scenario.connections[port]) for port in ports]
        positions = [self.names.index(port) for port in ports]
        if positions != list(range(positions[0], positions[0] + len(positions))):
            raise ValueError(f"{name}: outputs {ports} are not adjacent in the exchange order")
        return kind, name, vrs, slice(positions[0], positions[0] + len(positions))

    def run(self) -> tuple[np.ndarray, float]:
        """Instantiate, initialise and step the slaves; (every exchanged value per row, step-loop seconds)."""
        scenario = self.scenario
        classes = slave_classes()
        slaves = {}
        for name in scenario.order:
            slave = classes[self.classes[name]](instance_name=name, resources=None, visible=False)
            for setter, vrs, values in self.parameters[name]:
                getattr(slave, setter)(vrs, values)
            slave.setup_experiment(scenario.start_time, scenario.stop_time, None)
            slave.enter_initialization_mode()
            slave.exit_initialization_mode()
            slaves[name] = slave
        steps, h, start = scenario.step_count, scenario.step_size, scenario.start_time
        current = [0.0] * len(self.names)
        rows = np.empty((steps + 1, len(self.names)))
        for call in [_plan_call(slaves[name], kind, vrs, where, current) for kind, name, vrs, where in self.initial_plan]:
            call(start, h)
        rows[0] = current
        calls = [_plan_call(slaves[name], kind, vrs, where, current) for kind, name, vrs, where in self.step_plan]
        loop = time.perf_counter()
        for k in range(steps):
            t = start + k * h
            for call in calls:
                call(t, h)
            rows[k + 1] = current
        loop = time.perf_counter() - loop
        failed = [slave.instance_name for slave in slaves.values() if slave.failed]
        if failed:                               # a get/set failure is contained, logged and NaN
            raise RuntimeError(f"slaves {failed} failed: {[slaves[n].log_queue for n in failed]}")
        for slave in slaves.values():
            slave.terminate()
        return rows, loop



def _plan_call(slave, kind: str, vrs: list[int], where, current: list[float]) -> Callable[[float, float], None]:
    """One operation of the plan as a function of (t, h), so that the loop decides nothing per step
    (the master's own loop calls prepared ctypes functions); values go through `current`."""
    if kind == "step":
        do_step = slave.do_step

        def step(t: float, h: float) -> None:
            if not do_step(t, h):
                raise RuntimeError(f"{slave.instance_name}: doStep(t = {t!r}) refused: {slave.log_queue}")
        return step
    if kind == "get":
        get_real = slave.get_real

        def get(t: float, h: float) -> None:
            current[where] = get_real(vrs)
        return get
    set_real = slave.set_real

    def set_(t: float, h: float) -> None:
        set_real(vrs, [current[position] for position in where])
    return set_

# ----- 4: libcosim ------------------------------------------------------------------------------
def run_libcosim(scenario: Scenario) -> tuple[float, dict[str, float]]:
    """The scenario's FMUs, parameters and connections in libcosim; returns wall time and end values.

    Every output of every FMU is read every step (a last-value observer), as our master does.
    """
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    start = time.perf_counter()
    step_ns = round(scenario.step_size * 1e9)
    execution = CosimExecution.from_step_size(step_size=step_ns)
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    indices, variables = {}, {}
    for name, spec in scenario.instances.items():
        indices[name] = execution.add_local_slave(CosimLocalSlave(fmu_path=str(spec.fmu), instance_name=name))
        variables[name] = {v.name.decode(): v for v in execution.slave_variables(indices[name])}
    for name, spec in scenario.instances.items():
        for parameter, value in spec.parameters.items():
            variable = variables[name][parameter]
            setter = execution.integer_initial_value if isinstance(value, int) else execution.real_initial_value
            if not setter(indices[name], variable.reference, value):
                raise RuntimeError(f"libcosim refused {name}.{parameter} = {value!r}")
    for target, source in scenario.connections.items():
        (t_name, t_var), (s_name, s_var) = split_reference(target), split_reference(source)
        execution.connect_real_variables(indices[s_name], variables[s_name][s_var].reference,
                                         indices[t_name], variables[t_name][t_var].reference)
    stop_ns = round((scenario.stop_time - scenario.start_time) * 1e9)
    if not execution.simulate_until(target_time=stop_ns):
        raise RuntimeError("libcosim run failed")
    elapsed = time.perf_counter() - start
    wanted = ("q[1]", "q[2]", "dq[1]", "dq[2]")
    ends = dict(zip(wanted, observer.last_real_values(indices["plant"],
                                                      [variables["plant"][n].reference for n in wanted])))
    del execution
    return elapsed, ends


# ----- 6: peak memory of a 100 s run ------------------------------------------------------------
CHILD = """
import json, sys
sys.path.insert(0, {root!r})
from armcosim.master.cosimulation import Master
from armcosim.application.scenario_files import load_scenario

def high_water_kib():     # VmHWM: peak RSS of this process image (ru_maxrss would include the parent's)
    for line in open("/proc/self/status"):
        if line.startswith("VmHWM:"):
            return int(line.split()[1])

scenario = load_scenario({paper!r}, fmu_dir={fmu_dir!r}).with_overrides(["simulation.stop_time={stop!r}"])
before = high_water_kib()
result = Master(scenario).run()
print(json.dumps({{"before_run_kib": before, "peak_kib": high_water_kib(),
                   "result_bytes": result.values.nbytes + result.time.nbytes}}))
from armcosim.application.process_exit import exit_process
exit_process(0)     # pythonfmu's library finalizers can abort a normal exit
"""


def peak_rss(fmu_dir: Path, stop: float) -> dict:
    """Peak RSS of a fresh process that loads the scenario and runs it for `stop` seconds."""
    code = CHILD.format(root=str(ROOT), paper=str(PAPER), fmu_dir=str(fmu_dir), stop=stop)
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


# ----- target 1: a whole `armcosim run` against the same run through the API, fresh processes -------
API_RUN = """
import sys
from armcosim.master.cosimulation import Master
from armcosim.application.scenario_files import load_scenario
Master(load_scenario(sys.argv[1], fmu_dir=sys.argv[2])).run()
from armcosim.application.process_exit import exit_process
exit_process(0)
"""


def whole_run_pairs(fmu_dir: Path, repeats: int) -> list[tuple[float, float, float, float]]:
    """(wall, CPU time) of `armcosim run`, then of the API run without outputs, per pair; fresh processes.

    `armcosim run` writes result.csv, run.json, the metrics table and the four figures; the API
    process loads the scenario and calls Master(scenario).run(), nothing else. Both start Python,
    import what they need and build nothing (the FMUs are built). Interleaved, so that load on the
    machine weighs on both alike. The CPU time is that of the process and of those it waited for
    (the figure process), user and system: on a loaded machine the wall time follows it, since
    nothing runs beside the co-simulation any more.
    """
    pairs = []
    out = fmu_dir / "whole_run"
    command = [sys.executable, "-m", "armcosim.cli.main", "run", str(PAPER), "--fmu-dir", str(fmu_dir),
               "--no-build", "--no-progress", "--out", str(out)]
    api = [sys.executable, "-c", API_RUN, str(PAPER), str(fmu_dir)]
    for _ in range(repeats):
        pairs.append((*_wall(command), *_wall(api)))
    shutil.rmtree(out, ignore_errors=True)
    return pairs


def _wall(command: list[str]) -> tuple[float, float]:
    """(wall time, CPU time of the process tree) of running `command`."""
    import resource

    before, start = resource.getrusage(resource.RUSAGE_CHILDREN), time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    wall, after = time.perf_counter() - start, resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


# ----- target 2: Ecos (ecospy) on the same FMUs, in-process, one CPU ---------------------------
def load_ecospy():
    """ecospy, with its libtbb loaded from this environment (else LD_LIBRARY_PATH must name it)."""
    import ctypes
    import glob

    for library in sorted(glob.glob(os.path.join(sys.prefix, "lib", "libtbb.so.*")))[:1]:
        ctypes.CDLL(library, mode=ctypes.RTLD_GLOBAL)
    import ecospy
    return ecospy


def run_ecos(ecospy, scenario: Scenario) -> tuple[float, float, dict[str, float]]:
    """The scenario's FMUs, parameters and connections in Ecos: (whole wall time, stepping alone, end q).

    Ecos steps every FMU from the outputs of t_k (Jacobi) and moves only connected values.
    """
    start = time.perf_counter()
    structure = ecospy.EcosSimulationStructure()
    for name, spec in scenario.instances.items():
        structure.add_model(name, str(spec.fmu))
    structure.add_parameter_set("scenario", {f"{name}::{parameter}": value
                                              for name, spec in scenario.instances.items()
                                              for parameter, value in spec.parameters.items()})
    for target, source in scenario.connections.items():
        structure.make_real_connection(source.replace(".", "::", 1), target.replace(".", "::", 1))
    simulation = ecospy.EcosSimulation(structure=structure, step_size=scenario.step_size)
    simulation.init(start_time=scenario.start_time, parameter_set="scenario")
    loop = time.perf_counter()
    simulation.step_until(scenario.stop_time)
    loop = time.perf_counter() - loop
    ends = {n: simulation.get_real(f"plant::{n}") for n in ("q[1]", "q[2]")}
    simulation.terminate()
    simulation.free()
    structure.free()
    return time.perf_counter() - start, loop, ends


def ecos_child(fmu_dir: Path, repeats: int) -> None:
    """In this process, pinned to one CPU: ours and Ecos alternately; prints the timings as JSON."""
    os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    ecospy = load_ecospy()
    paper = load_scenario(PAPER, fmu_dir=fmu_dir)
    jacobi = paper.with_overrides(['simulation.algorithm="jacobi"'])
    run_master(paper.with_overrides(["simulation.stop_time=0.5"]))             # warm the imports
    samples = []
    for _ in range(repeats):
        ours, master, result = run_master(paper)
        ecos, ecos_loop, ends = run_ecos(ecospy, paper)
        ours_jacobi, jacobi_master, jacobi_result = run_master(jacobi)
        difference = max(abs(ends[n] - jacobi_result.column(f"plant.{n}")[-1]) for n in ends)
        samples.append({"ours": ours, "ours_loop": master.loop_time, "ecos": ecos, "ecos_loop": ecos_loop,
                        "jacobi": ours_jacobi, "jacobi_loop": jacobi_master.loop_time,
                        "end_difference": difference})
    print(json.dumps(samples))


def ecos_samples(fmu_dir: Path, repeats: int) -> list[dict] | None:
    """ecos_child's samples from a subprocess, or None when ecospy cannot be loaded here."""
    try:
        load_ecospy()
    except (ImportError, OSError):
        return None
    out = subprocess.run([sys.executable, __file__, "--ecos-child", str(fmu_dir), "--repeats", str(repeats)],
                         check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


# ----- the report -------------------------------------------------------------------------------
def median_of(repeats: int, measure):
    samples = [measure() for _ in range(repeats)]
    return statistics.median(s if isinstance(s, float) else s[0] for s in samples), samples


def machine() -> str:
    model = "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{os.cpu_count()} CPUs, {model}, Python {platform.python_version()}, {platform.system()} {platform.machine()}"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="repeats of each 10 s measurement (default 5)")
    parser.add_argument("--long-repeats", type=int, default=3, help="repeats of the long run (default 3)")
    parser.add_argument("--long-stop", type=float, default=300.0, help="stop time of the long run (default 300)")
    parser.add_argument("--only", choices=["3"], help="measure only this target (3: about a minute)")
    parser.add_argument("--ecos-child", type=Path, metavar="FMU_DIR", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.ecos_child:
        ecos_child(args.ecos_child, args.repeats)
        from armcosim.application.process_exit import exit_process
        exit_process(0)
    began, start_load = time.perf_counter(), os.getloadavg()[0]

    fmu_dir = Path(tempfile.mkdtemp(prefix="armcosim_bench_"))
    try:
        return (report_target3 if args.only == "3" else report)(args, fmu_dir, began, start_load)
    finally:
        shutil.rmtree(fmu_dir, ignore_errors=True)


# ----- target 3 alone or in the report ----------------------------------------------------------
def measure_target3(paper: Scenario, repeats: int) -> tuple[list[tuple], list[tuple]]:
    """Target 3 from one interleaved run: each repeat runs the plain loop, the slaves driven directly
    and a co-simulation, in an order rotated from one repeat to the next (so that none always runs
    first); each ratio is the median of one repeat's ratios. Both loops must record exactly what the
    co-simulation does (checked against the first co-simulation). Returns the table's rows and the
    targets' rows."""
    direct = SlavesDirect(paper)
    outputs: dict[str, np.ndarray] = {}

    def plain() -> dict:
        wall, rows = _timed(plain_python_loop, paper)
        outputs.setdefault("plain", rows)
        return {"plain": wall}

    def slaves() -> dict:
        wall, (rows, loop) = _timed(direct.run)
        outputs.setdefault("direct", rows)
        return {"direct": wall, "direct_loop": loop}

    def cosimulation() -> dict:
        wall, master, result = run_master(paper)
        if "cosim" not in outputs:
            outputs["cosim"] = result.values[:, [result.names.index(name) for name in direct.names]]
            outputs["cosim_plain"] = result.values[:, [result.names.index(name) for name in plain_columns()]]
        return {"cosim": wall, "cosim_loop": master.loop_time}

    samples = []
    for repeat in range(repeats):
        measures = (plain, slaves, cosimulation)
        sample: dict[str, float] = {}
        for measure in measures[repeat % 3:] + measures[:repeat % 3]:
            sample.update(measure())
        samples.append(sample)
    plain_difference = float(np.max(np.abs(outputs["plain"] - outputs["cosim_plain"])))
    direct_difference = float(np.max(np.abs(outputs["direct"] - outputs["cosim"])))
    steps = paper.step_count

    def median(key: str) -> float:
        return statistics.median(sample[key] for sample in samples)

    def ratio(numerator: str, denominator: str) -> str:
        return f"{statistics.median(sample[numerator] / sample[denominator] for sample in samples):.2f}"

    def per_step(more: str, less: str) -> str:
        return f"{statistics.median(sample[more] - sample[less] for sample in samples) / steps * 1e6:.1f} us/step"

    rows = [
        ("plain Python loop of the same math", f"{median('plain'):.3f} s",
         f"{median('plain') / steps * 1e6:.1f} us/step (set-up included); max |diff| vs co-sim {plain_difference:.1e}"),
        ("slaves' Python driven directly (no FMI wrapper)", f"{median('direct'):.3f} s",
         f"step loop {median('direct_loop') / steps * 1e6:.1f} us/step; {per_step('direct', 'plain')} more than "
         f"the plain loop; max |diff| vs co-sim {direct_difference:.1e}"),
        ("co-simulation, interleaved with these two", f"{median('cosim'):.3f} s",
         f"step loop {median('cosim_loop') / steps * 1e6:.1f} us/step; {per_step('cosim', 'direct')} more than "
         "the slaves driven directly"),
    ]
    targets = [
        ("3 co-simulation / plain Python (interleaved)", ratio("cosim", "plain"),
         "<= 1.3; the two parts, measured in the same repeats:"),
        ("  slaves' Python direct / plain (our slaves)", ratio("direct", "plain"), "<= 1.3"),
        ("  co-simulation / slaves direct (pythonfmu + master)", ratio("cosim", "direct"),
         f"step loops {ratio('cosim_loop', 'direct_loop')}"),
    ]
    return rows, targets


def report_target3(args: argparse.Namespace, fmu_dir: Path, began: float, start_load: float) -> int:
    """--only 3: target 3's rows alone (about a minute)."""
    ensure_built(fmu_dir, force=True)
    paper = load_scenario(PAPER, fmu_dir=fmu_dir)
    run_master(paper.with_overrides(["simulation.stop_time=0.5"]))            # warm the imports
    rows, targets = measure_target3(paper, args.repeats)
    print_table(f"armcosim co-simulation benchmark, target 3 only: medians of {args.repeats} runs",
                start_load, rows, targets, began)
    return 0


def report(args: argparse.Namespace, fmu_dir: Path, began: float, start_load: float) -> int:
    """Run every measurement with the FMUs built into fmu_dir and print the table."""
    ensure_built(fmu_dir, force=True)
    paper = load_scenario(PAPER, fmu_dir=fmu_dir)
    jacobi = paper.with_overrides(['simulation.algorithm="jacobi"'])
    long = paper.with_overrides([f"simulation.stop_time={args.long_stop!r}"])
    simulated = paper.stop_time - paper.start_time

    run_master(paper.with_overrides(["simulation.stop_time=0.5"]))            # warm the imports
    wall, runs = median_of(args.repeats, lambda: run_master(paper))
    loop = statistics.median(m.loop_time for _, m, _ in runs)
    cpu = statistics.median(m.cpu_time for _, m, _ in runs)
    del runs

    # Every FMI call timed, in the same run as the loop it is part of; the timer's own cost is
    # taken out of both (calibrated), so that the share does not depend on load between runs.
    added, bias, no_op_call = timing_bias()
    shares, calls_per_step, per_instance = [], 0.0, {}
    for _ in range(args.repeats):
        clock = CallClock()
        _, timed_master, _ = run_master(paper, clock)
        loop_without_timer = timed_master.loop_time - clock.calls * added
        shares.append(1.0 - (clock.inside - clock.calls * bias) / loop_without_timer)
        calls_per_step = clock.calls / paper.step_count
        for name, (inside, calls) in clock.by_instance.items():
            per_instance.setdefault(name, []).append((inside - calls * bias) / paper.step_count * 1e6)
    overhead = statistics.median(shares)
    instance_cost = {name: statistics.median(values) for name, values in per_instance.items()}
    # Cross-check: the same loop with the FMUs' functions replaced by a C no-op, paired with a
    # real run; the no-op calls themselves (calibrated) are counted as FMI calls, as above.
    no_op_shares = []
    for _ in range(args.repeats):
        no_op_master = NoOpMaster(paper)
        no_op_master.run()
        _, real_master, _ = run_master(paper)
        master_cost = no_op_master.loop_time - calls_per_step * paper.step_count * no_op_call
        no_op_shares.append(master_cost / real_master.loop_time)
    no_op_overhead = statistics.median(no_op_shares)

    target3_rows, target3 = measure_target3(paper, args.repeats)

    # libcosim, against our Jacobi run (the same algorithm) and our paper (Gauss-Seidel) run.
    jacobi_wall, jacobi_runs = median_of(args.repeats, lambda: run_master(jacobi))
    cosim_wall, cosim_runs = median_of(max(3, args.repeats // 2), lambda: run_libcosim(paper))
    jacobi_end = jacobi_runs[0][2]
    libcosim_difference = max(abs(cosim_runs[0][1][n] - jacobi_end.column(f"plant.{n}")[-1])
                              for n in cosim_runs[0][1])
    del jacobi_runs

    # Target 2: Ecos and ours alternately in one process pinned to one CPU.
    ecos = ecos_samples(fmu_dir, args.repeats)

    # Target 1: whole `armcosim run` against the API run, fresh processes, interleaved.
    whole_pairs = whole_run_pairs(fmu_dir, args.repeats)
    whole_ratio = statistics.median(whole / api for whole, _, api, _ in whole_pairs)
    whole_cpu_ratio = statistics.median(whole / api for _, whole, _, api in whole_pairs)

    # Target 5: long runs with result.csv written, each paired with a 10 s run (also written) just
    # before it, so that a change of load between the two does not show up as growth. CPU time per
    # step along one long run (the master reports progress every 1%): its first and last tenth.
    stamps: list[float] = []
    csv_path = fmu_dir / "long.csv"

    def long_run(progress=None):
        start = time.perf_counter()
        _, master, result = run_master(long, progress=progress)
        result.write_csv(csv_path)
        return time.perf_counter() - start, master

    def short_run():
        start = time.perf_counter()
        _, master, result = run_master(paper)
        result.write_csv(csv_path)
        return time.perf_counter() - start, master

    pairs = [(short_run(), long_run(lambda _: stamps.append(time.process_time())))]
    pairs += [(short_run(), long_run()) for _ in range(args.long_repeats - 1)]
    per_chunk = np.diff(stamps) / (long.step_count // 100) * 1e6
    first_tenth, last_tenth = float(np.median(per_chunk[:10])), float(np.median(per_chunk[-10:]))
    long_wall = statistics.median(long_run[0] for _, long_run in pairs)
    steps_ratio = long.step_count / paper.step_count
    per_step_ratio = statistics.median(long_run[0] / short[0] / steps_ratio for short, long_run in pairs)
    loop_ratio = statistics.median(long_run[1].loop_time / short[1].loop_time / steps_ratio
                                   for short, long_run in pairs)
    del pairs

    # Memory: a 10 s run for comparison, then the long one.
    short_peak = peak_rss(fmu_dir, simulated)
    peak = peak_rss(fmu_dir, args.long_stop)

    long_name = f"{args.long_stop:g} s"
    rows = [
        ("paper scenario (10 s, h = 1 ms), Master.run()", f"{wall:.3f} s", ""),
        ("  of which the step loop", f"{loop:.3f} s", f"{loop / paper.step_count * 1e6:.1f} us/step"),
        ("real-time factor (simulated s / wall s)", f"{simulated / wall:.1f}",
         f"CPU time {cpu:.3f} s (RTF {simulated / cpu:.1f} on CPU time)"),
        ("master overhead (loop time outside FMI calls)", f"{overhead:.1%}",
         f"target <= 10%; {calls_per_step:.0f} calls/step; with the FMUs as C no-ops: {no_op_overhead:.1%}"),
        ("inside each FMU's FMI calls, per step", "", ", ".join(f"{name} {cost:.1f} us"
                                                               for name, cost in instance_cost.items())),
        *target3_rows,
        ("libcosim, same FMUs (fixed-step Jacobi)", f"{cosim_wall:.3f} s",
         f"end state vs our Jacobi {libcosim_difference:.1e}"),
        ("our Jacobi run", f"{jacobi_wall:.3f} s", f"Jacobi / libcosim {jacobi_wall / cosim_wall:.2f}, "
                                                   f"paper / libcosim {wall / cosim_wall:.2f}"),
    ]
    if ecos is not None:
        ecos_wall = statistics.median(e["ecos"] for e in ecos)
        rows.append(("Ecos, same FMUs, one CPU (Jacobi)", f"{ecos_wall:.3f} s",
                     f"stepping alone {statistics.median(e['ecos_loop'] for e in ecos):.3f} s; ours on that CPU "
                     f"{statistics.median(e['ours'] for e in ecos):.3f} s (loop "
                     f"{statistics.median(e['ours_loop'] for e in ecos):.3f}); end q vs our Jacobi "
                     f"{max(e['end_difference'] for e in ecos):.1e}"))
    rows += [
        ("whole `armcosim run` / API run (fresh processes)",
         f"{statistics.median(p[0] for p in whole_pairs):.3f} s",
         f"API run without outputs {statistics.median(p[2] for p in whole_pairs):.3f} s; CPU time "
         f"{statistics.median(p[1] for p in whole_pairs):.3f} / {statistics.median(p[3] for p in whole_pairs):.3f} s"),
        (f"{long_name} run, Master.run() + result.csv", f"{long_wall:.3f} s",
         f"CPU per step in its first / last tenth {first_tenth:.0f} / {last_tenth:.0f} us"),
        (f"peak RSS, {long_name} run (subprocess)", f"{peak['peak_kib'] / 1024:.0f} MB",
         f"target < 300 MB; {simulated:g} s run {short_peak['peak_kib'] / 1024:.0f} MB; before running "
         f"{peak['before_run_kib'] / 1024:.0f} MB; results {peak['result_bytes'] / 2**20:.0f} MiB"),
    ]
    targets = [
        ("1 whole `armcosim run` / API run without outputs", f"{whole_ratio:.2f}",
         f"<= 1.4; CPU time {whole_cpu_ratio:.2f}"),
        ("2 armcosim (paper) / Ecos, in-process, one CPU",
         "n/a" if ecos is None else f"{statistics.median(e['ours'] / e['ecos'] for e in ecos):.2f}",
         "<= 0.95" + ("; ecospy not installed" if ecos is None else
                      f"; Jacobi / Ecos {statistics.median(e['jacobi'] / e['ecos'] for e in ecos):.2f}, "
                      f"step loops {statistics.median(e['ours_loop'] / e['ecos_loop'] for e in ecos):.2f}")),
        *target3,
        ("4 sweep speed-up, 2 workers / 1", "-", "benchmarks/bench_sweep.py"),
        (f"5 cost per step, {long_name} / {simulated:g} s, result.csv included", f"{per_step_ratio:.3f}",
         f"<= 1.05; step loop alone {loop_ratio:.3f}"),
    ]
    print_table(f"armcosim co-simulation benchmark: medians of {args.repeats} runs ({args.long_repeats} for "
                f"{long_name})", start_load, rows, targets, began)
    return 0


def print_table(title: str, start_load: float, rows: list[tuple], targets: list[tuple], began: float) -> None:
    width = max(len(r[0]) for r in rows + targets)
    print(title)
    print(f"machine: {machine()}; load average at the start {start_load:.2f}, at the end "
          f"{os.getloadavg()[0]:.2f} (other processes share the CPUs: wall times grow with it)")
    for name, value, note in rows:
        print(f"{name:<{width}}  {value:>9}  {note}".rstrip())
    print("targets, each a ratio measured in this run:")
    for name, value, note in targets:
        print(f"{name:<{width}}  {value:>9}  {note}".rstrip())
    print(f"(benchmark took {time.perf_counter() - began:.0f} s)")


def _timed(function, *args):
    start = time.perf_counter()
    value = function(*args)
    return time.perf_counter() - start, value


if __name__ == "__main__":
    sys.exit(main())
