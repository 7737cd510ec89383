"""FoNftsmController: the paper's controllers 1 to 4 as an FMI 2.0 co-simulation slave (thin adapter).

A sampled-data controller: each doStep(t, h) samples the inputs (q, dq and the reference at t),
runs one sample of the law and holds the outputs (tau and diagnostics) until the next step. Before
the first step the outputs are the controller's initial values (zero torque, k_hat(0)).
The nominal model M0, C0, G0 uses the same arm-dynamics code as the plant, with the parameters
p1..p5, g of this FMU.
"""
from __future__ import annotations

from dataclasses import asdict
from math import isfinite

from pythonfmu.enums import Fmi2Status

from ..robot_model.closed_form_parameters import ARM_JOINTS, ARM_PARAMETERS, arm_from_values
from ..parameter_table.parameter_spec import check_values
from ..fmu_support.slave_base import ArmcosimSlave, all_finite, all_within, time_tolerance
from .control_law import ControlOutput, FoNftsmLaw, initial_output
from .gains import CONTROLLER_PARAMETERS, JointGains, LawSettings
from .observer import stable_error_bound

_INPUTS = (("q", "rad", "Measured joint angle"), ("dq", "rad/s", "Measured joint velocity"),
           ("q_ref", "rad", "Desired joint angle"), ("dq_ref", "rad/s", "Desired joint velocity"),
           ("ddq_ref", "rad/s2", "Desired joint acceleration"))
_OUTPUTS = (("tau", "torque", "N.m", "Control torque held until the next sample"),
            ("e", "tracking_error", "rad", "Tracking error e = q_ref - q at the last sample"),
            ("s", "sliding_variable", "", "Sliding variable s at the last sample"),
            ("d_hat", "disturbance_estimate", "rad/s2", "Observer estimate of the lumped disturbance"),
            ("k1_hat", "k1_hat", "", "Adaptive gain k1_hat used at the last sample"),
            ("k3_hat", "k3_hat", "", "Adaptive gain k3_hat used at the last sample"),
            ("b3_hat", "b3_hat", "rad/s3", "Observer switching gain b3_hat (eq. 19) after the last sample"),
            ("s_a", "observer_sliding_variable", "rad/s2",
             "Observer sliding variable s_a = dz/dt (eq. 16) at the last sample"))
#: A gain or state beyond this means the loop has blown up, not that it is working hard.
DIVERGENCE_LIMIT = 1e12
#: Warn when the sampled observer is safe only for disturbance errors below this (rad/s2): with
#: Section V's gains, for communication steps above about 8 ms.
OBSERVER_WARNING_BOUND = 100.0


class FoNftsmController(ArmcosimSlave):
    description = ("Adaptive fractional-order non-singular fast terminal sliding mode controller with an "
                   "adaptive fixed-time sliding-mode disturbance observer (controllers 1-4 of the paper)")

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.declare()
        self.law: FoNftsmLaw | None = None
        self.sample_period: float | None = None
        self.output = initial_output((JointGains(),) * self.n)
        self.register_parameters(self.specs)
        #: input name -> where its n values live in self.input_values (q, dq, q_ref, dq_ref, ddq_ref)
        self.inputs = {name: self.register_inputs(name, self.n, unit, description)
                       for name, unit, description in _INPUTS}
        for name, _, unit, description in _OUTPUTS:
            self.register_outputs(name, self.n, unit, description, sampled=True)   # held between samples

    def declare(self) -> None:
        """The number of joints and the parameters (the paper's two-link arm; RobotController: a robot's)."""
        self.n = ARM_JOINTS
        self.specs = CONTROLLER_PARAMETERS + ARM_PARAMETERS

    def initialize(self) -> list[str]:
        values = self.parameter_values
        problems = check_values(self.specs, values)
        if problems:
            return problems
        settings, gains = LawSettings.from_values(values), JointGains.from_values(values)
        arm = arm_from_values(values)
        problems = settings.problems() + gains.problems() + arm.problems()
        if problems:
            return problems
        joints = (gains,) * self.n                  # the paper's arm: the same gains for both joints
        self.law = FoNftsmLaw(settings, arm, joints)
        self.output = initial_output(joints)
        return []

    def compute_outputs(self) -> list[float]:
        o = self.output                                   # the fields in the order of _OUTPUTS
        return [*o.torque, *o.tracking_error, *o.sliding_variable, *o.disturbance_estimate, *o.k1_hat, *o.k3_hat,
                *o.b3_hat, *o.observer_sliding_variable]

    def model_state(self) -> dict:
        return {"inputs": {name: self.input_values[part] for name, part in self.inputs.items()},
                "sample_period": self.sample_period, "output": asdict(self.output),
                "law": None if self.law is None else self.law.state()}

    def restore_model_state(self, state: dict) -> None:
        for name, values in state["inputs"].items():
            self.input_values[self.inputs[name]] = values     # in place: the registered getters hold this list
        self.sample_period = state["sample_period"]
        self.output = ControlOutput(**{key: tuple(value) for key, value in state["output"].items()})
        if state["law"] is not None:
            self.law.restore(state["law"])

    def observer_bound(self, step_size: float) -> float:
        """The largest observer error for which the sampled eq. 18 is stable at this step (every joint)."""
        return min(stable_error_bound(g, step_size) for g in self.law.joint_gains)

    def _warn_if_observer_is_fragile(self, step_size: float) -> None:
        bound = self.observer_bound(step_size)
        if bound < OBSERVER_WARNING_BOUND:
            self.log(f"communication step h = {step_size!r} s is long for the sampled AFSMDO: eq. 18 stays "
                     f"stable only while |d - d_hat| < {bound:.3g} rad/s2 (2 / (h b1 h1))^(1/(h1 - 1)); "
                     "the paper scenario diverges from h = 15 ms, use h <= 5 ms", Fmi2Status.warning)

    def step(self, current_time: float, step_size: float) -> str | None:
        if self.sample_period is None:
            self.sample_period = step_size
            self._warn_if_observer_is_fragile(step_size)
        # Hosts pass h_k = t_(k+1) - t_k, which carries the rounding of t: time_tolerance grows with t.
        elif not abs(step_size - self.sample_period) <= time_tolerance(current_time, self.sample_period):
            return (f"the communication step changed from {self.sample_period!r} to {step_size!r}; the "
                    "fractional derivative and the observer need a fixed sample period")
        x = self.input_values                   # q, dq, q_ref, dq_ref, ddq_ref: n values each
        if not all(map(isfinite, x)):          # all_finite(x), without a call: every step
            name, part = next((name, part) for name, part in self.inputs.items() if not all_finite(x[part]))
            return f"input {name} = {x[part]!r} is not finite"
        output = self.law.step(step_size, *[x[part] for part in self.inputs.values()])
        # What the law produced (the native twin checks the same values the same way).
        produced = (*output.torque, *output.disturbance_estimate, *output.k1_hat, *output.k3_hat, *output.b3_hat)
        if not all_within(produced, DIVERGENCE_LIMIT):
            return f"the control law diverged: tau = {output.torque!r}, d_hat = {output.disturbance_estimate!r}"
        self.output = output
        self.outputs_changed()                          # computed from it when next read
        return None
