"""What goes into each armcosim FMU: the slave class and the model packages it bundles, by name.

Nothing here imports the model packages: the builder finds their folders on disk (they are
installed with armcosim as armcosim.plant_fmu, armcosim.controller_fmu, ...) and copies them.
"""
from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class FmuRecipe:
    """One FMU: its file name, the slave class (module:Class inside the bundled packages), the packages."""

    file_name: str
    slave: str                         # e.g. "plant_fmu.two_link_arm_slave:TwoLinkArm"
    packages: tuple[str, ...]          # model packages copied into the FMU, e.g. ("plant_fmu", "robot_model")
    options: dict[str, bool] = field(default_factory=dict)
    model: str = ""                    # documentation/index.html: what the model is, its equations (HTML)
    # A robot's FMU (builder.robot_fmus): the slave module gets a subclass of the slave class named
    # `identifier` (the model identifier) whose robot_json is the robot description it carries.
    identifier: str = ""
    robot_json: str = ""
    reference_json: str = ""           # a motion's trajectory FMU: its table (trajectory_fmu.table), likewise
    # Data files the FMU carries in resources/ beside its Python: (file name, text), e.g. a MuJoCo
    # plant's MJCF model.
    resources: tuple[tuple[str, str], ...] = ()

    @property
    def model_identifier(self) -> str:
        return self.identifier or self.slave.partition(":")[2]


#: Every slave saves and restores its whole internal state, as JSON (ArmcosimSlave._get_fmu_state).
STATE_OPTIONS = {"canGetAndSetFMUstate": True, "canSerializeFMUstate": True}

RECIPES: dict[str, FmuRecipe] = {recipe.file_name: recipe for recipe in (
    FmuRecipe("TwoLinkArm.fmu", "plant_fmu.two_link_arm_slave:TwoLinkArm",
              ("plant_fmu", "robot_model", "fmu_support", "parameter_table"), dict(STATE_OPTIONS), model="""
<p>The true two-link manipulator of the paper's Section V: the nominal textbook arm M0, C0, G0
(parameters p1..p5, g) with the relative model error &Delta;M = model_error M (likewise C, G),
driven by the torque input and an external disturbance, integrated by fixed-step RK4 with the torque
held over each communication step (<code>substeps</code> RK4 steps per step).</p>
<pre>M(q) ddq + C(q, dq) dq + G(q) = tau + tau_d,   M = M0 / (1 - model_error), likewise C, G
tau_d,i = disturbance_offset[i] + disturbance_amplitude[i] sin(2 pi disturbance_frequency[i] t)
d = M0^-1 F_d,   F_d = tau_d - &Delta;M ddq - &Delta;C dq - &Delta;G   (the lumped disturbance)</pre>
<p>q, dq are the state at the communication point; ddq and d depend directly on tau (direct
feedthrough, declared in ModelStructure).</p>"""),
    FmuRecipe("FoNftsmController.fmu", "controller_fmu.fo_nftsm_controller_slave:FoNftsmController",
              ("controller_fmu", "robot_model", "fmu_support", "parameter_table"),
              {"canHandleVariableCommunicationStepSize": False, **STATE_OPTIONS}, model="""
<p>The paper's controllers 1 to 4 (parameter <code>variant</code>): an adaptive fractional-order
non-singular fast terminal sliding-mode law with an adaptive fixed-time sliding-mode disturbance
observer (AFSMDO). A sampled-data controller: doStep(t, h) samples q, dq and the reference at t and
holds its outputs until t + h (variability discrete); no output depends directly on an input.</p>
<pre>e = q_d - q                                                   (eq. 8)
s = D^a e + m1 sig^l1(e) + m2 sig^l2(de)                      (eq. 10, fractional derivative Grunwald-Letnikov)
R = k1_hat |s|^1/2 sign(s) + int k2 sign(s) dt + k3_hat s + k4 sign(s)   (eq. 12, k_hat adapted by eq. 13-14)
tau = M0 (ddq_d + R + E - d_hat) + C0 dq + G0                 (eq. 29; d_hat from the observer, eq. 16-19)</pre>
<p>The communication step must stay fixed (the fractional derivative and the observer need one
sample period).</p>"""),
    FmuRecipe("SineTrajectory.fmu", "trajectory_fmu.sine_trajectory_slave:SineTrajectory",
              ("trajectory_fmu", "fmu_support", "parameter_table"), dict(STATE_OPTIONS), model="""
<p>The desired joint trajectory and its derivatives, at the end of each step (after
initialisation: at the start time).</p>
<pre>q_ref,i = offset[i] + amplitude[i] sin(angular_frequency[i] t + phase[i])
dq_ref,i = amplitude[i] angular_frequency[i] cos(angular_frequency[i] t + phase[i])
ddq_ref,i = -amplitude[i] angular_frequency[i]^2 sin(angular_frequency[i] t + phase[i])</pre>"""),
)}
