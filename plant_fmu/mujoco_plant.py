"""A robot's plant stepped by the MuJoCo physics engine, behind the plant interface (docs/robots.md).

The model is the MJCF text the FMU carries (robot_model.mujoco_model.robot_mjcf: the description as
MuJoCo's compiler read it, one motor per actuated joint). The parameters are the Newton-Euler
plant's (robot_plant_parameters), with the same meaning, but for the nominal bodies and g (the
bodies are the MJCF's and gravity the description's), plus what the controller does not model,
each off by default: rotor inertia (MuJoCo's armature), dry friction (frictionloss, a constraint),
the joint-limit constraints at the description's limits and a payload at the tool picked up at a
stated time; `integrator` picks MuJoCo's integrator.

How each parameter reaches MuJoCo: model_error scales every body's mass and inertia by
1 / (1 - model_error) (the true arm is the nominal one over 1 - model_error, as for the Newton-Euler
plant), and so the rotor inertia (armature); damping is MuJoCo's joint damping; the torque input drives the motors, clamped by their
forcerange = +-effort when limit_torque = 1; the external disturbance and the Coulomb friction
-friction sign(dq) enter as applied joint forces, held over each MuJoCo step (as MuJoCo holds every
applied force): the disturbance as its mean over the step by Simpson's rule (the weights RK4 gives
its stages), the friction at the velocity at the step's start.
Contacts are off (the model has no geometry) and gravity is the description's, along -z of the base.

The lumped disturbance d = ddq - M0^-1 (tau - C0 dq - G0) (eq. 7) is taken against the controller's
nominal model: the description's Newton-Euler M0, C0 dq + G0 (robot_model.dynamics).
"""
from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence

from ..parameter_table.parameter_spec import ParameterSpec, vector_specs, vector_value
from ..robot_model.description import RobotDescription, RobotDescriptionError
from ..robot_model.dynamics import NotPositiveDefinite, cholesky_solve, inertia_and_bias
from ..robot_model.mujoco_model import MUJOCO_MAJOR, opengl_off_when_embedded
from ..robot_model.parameters import inertial_parameters
from .plant_model import State
from .robot_parameters import robot_plant_parameters
from .robot_plant import STICKING_TIME, damping_stiffness, stiff_substeps

#: The payload's centre and principal inertias (in the last joint's frame).
PAYLOAD_CENTRE = ("payload_com_x", "payload_com_y", "payload_com_z")
PAYLOAD_INERTIA = ("payload_ixx", "payload_iyy", "payload_izz")
#: MuJoCo's integrators by the `integrator` parameter's value.
INTEGRATORS = ("RK4", "Euler", "implicitfast")


def mujoco_extra_parameters(robot: RobotDescription) -> tuple[ParameterSpec, ...]:
    """The MuJoCo plant's parameters beyond the Newton-Euler plant's, each off by default."""
    n = robot.n
    return (
        ParameterSpec("integrator", 0, "MuJoCo's integrator: 0 RK4, 1 Euler (semi-implicit), 2 implicitfast "
                      "(damping implicit)", minimum=0, maximum=len(INTEGRATORS) - 1, integer=True),
        *vector_specs("armature", n, robot.armature or [0.0] * n, "Rotor inertia of the true arm reflected to "
                      "the joint (MuJoCo armature) before the model error, added to M's diagonal (default: the "
                      "description's)", unit="kg.m2", minimum=0.0),
        *vector_specs("frictionloss", n, [0.0] * n, "Dry friction of the true arm as MuJoCo's frictionloss "
                      "constraint (sticks below it)", unit="N.m", minimum=0.0),
        ParameterSpec("joint_limits", 0, "1: MuJoCo's joint-limit constraints at the description's lower and "
                      "upper limits; 0: none", minimum=0, maximum=1, integer=True),
        ParameterSpec("payload_mass", 0.0, "Payload rigidly attached to the last link (0: none)", unit="kg",
                      minimum=0.0),
        # scalars, not 3-vectors: the FMI 3.0 version sizes every array by the joints
        *[ParameterSpec(name, 0.0, f"Payload centre of mass, {name[-1]} in the last joint's frame", unit="m")
          for name in PAYLOAD_CENTRE],
        *[ParameterSpec(name, 0.0, f"Payload principal inertia about its centre along the last joint's "
                        f"{name[-2]} axis", unit="kg.m2", minimum=0.0) for name in PAYLOAD_INERTIA],
        ParameterSpec("payload_time", 0.0, "When the payload is picked up (before it the arm carries none)",
                      unit="s", minimum=0.0),
    )


class MujocoPlant:
    """MuJoCo's model and data of one FMU instance; held = the torque input."""

    def __init__(self, mujoco, robot: RobotDescription, mjcf: str, values: Mapping[str, float]) -> None:
        self.mujoco, self.robot = mujoco, robot
        n = robot.n
        model = self.model = mujoco.MjModel.from_xml_string(mjcf)
        self.qpos = [int(model.joint(name).qposadr[0]) for name in robot.joint_names]
        self.dof = [int(model.joint(name).dofadr[0]) for name in robot.joint_names]
        self.motor = [int(model.actuator(f"armcosim_motor_{name}").id) for name in robot.joint_names]
        keep = 1.0 - float(values["model_error"])
        model.body_mass[:] = model.body_mass / keep
        model.body_inertia[:] = model.body_inertia / keep
        for i, (dof, motor) in enumerate(zip(self.dof, self.motor)):
            model.dof_damping[dof] = values[f"damping[{i + 1}]"]
            model.dof_armature[dof] = values[f"armature[{i + 1}]"] / keep
            model.dof_frictionloss[dof] = values[f"frictionloss[{i + 1}]"]
            model.actuator_forcelimited[motor] = int(values["limit_torque"])
            model.actuator_forcerange[motor] = (-values[f"effort[{i + 1}]"], values[f"effort[{i + 1}]"])
            joint = int(model.joint(robot.joint_names[i]).id)
            model.jnt_range[joint] = (robot.lower[i], robot.upper[i])
            model.jnt_limited[joint] = int(math.isfinite(robot.lower[i]) or math.isfinite(robot.upper[i]))
            model.jnt_actfrclimited[joint] = 0          # the motor's forcerange is the limit (limit_torque)
        disable = mujoco.mjtDisableBit
        model.opt.disableflags |= disable.mjDSBL_CONTACT
        if not values["joint_limits"]:
            model.opt.disableflags |= disable.mjDSBL_LIMIT
        model.opt.gravity[:] = (0.0, 0.0, -robot.gravity)
        model.opt.integrator = (mujoco.mjtIntegrator.mjINT_RK4, mujoco.mjtIntegrator.mjINT_EULER,
                                mujoco.mjtIntegrator.mjINT_IMPLICITFAST)[int(values["integrator"])]
        self.tool = int(model.jnt_bodyid[model.joint(robot.joint_names[-1]).id])
        self.unloaded = (float(model.body_mass[self.tool]), tuple(model.body_ipos[self.tool]),
                         tuple(model.body_iquat[self.tool]), tuple(model.body_inertia[self.tool]))
        # the payload's centre from the last joint's frame (at its anchor) into its body's frame
        anchor = model.jnt_pos[model.joint(robot.joint_names[-1]).id]
        self.payload = (float(values["payload_mass"]),
                        tuple(float(values[name]) + float(a) for name, a in zip(PAYLOAD_CENTRE, anchor)),
                        tuple(float(values[name]) for name in PAYLOAD_INERTIA))
        self.payload_time = float(values["payload_time"])
        self.loaded = None if self.payload[0] == 0.0 else self._loaded_tool()
        self.carrying = None                     # whether the tool body now carries the payload
        mujoco.mj_setConst(model, mujoco.MjData(model))
        self.data = mujoco.MjData(model)
        self.friction = vector_value(values, "friction", n)
        self.damping, self.keep = vector_value(values, "damping", n), keep
        self.offset = vector_value(values, "disturbance_offset", n)
        self.amplitude = vector_value(values, "disturbance_amplitude", n)
        self.omega = [2.0 * math.pi * f for f in vector_value(values, "disturbance_frequency", n)]

    def _loaded_tool(self) -> tuple:
        """(mass, centre, inertial frame, principal inertia) of the tool body with the payload on it (the
        payload as given: model_error scales the arm, not what it picks up)."""
        import numpy as np
        mujoco = self.mujoco
        mass, centre, frame, principal = self.unloaded
        rotation = np.zeros(9)
        mujoco.mju_quat2Mat(rotation, np.array(frame))
        rotation = rotation.reshape(3, 3)
        body = rotation @ np.diag(principal) @ rotation.T
        payload_mass, payload_centre, payload_inertia = self.payload
        total = mass + payload_mass
        joined = (mass * np.array(centre) + payload_mass * np.array(payload_centre)) / total
        inertia = np.zeros((3, 3))
        for m, c, i in ((mass, np.array(centre), body),
                        (payload_mass, np.array(payload_centre), np.diag(payload_inertia))):
            r = c - joined
            inertia += i + m * (np.dot(r, r) * np.eye(3) - np.outer(r, r))
        principal, axes = np.linalg.eigh(inertia)
        if np.linalg.det(axes) < 0.0:
            axes[:, 0] = -axes[:, 0]
        quaternion = np.zeros(4)
        mujoco.mju_mat2Quat(quaternion, axes.flatten())
        return total, tuple(joined), tuple(quaternion), tuple(principal)

    def _carry(self, t: float) -> None:
        """The tool body with the payload from payload_time on (the model changes once, at the step there)."""
        carrying = self.loaded is not None and t >= self.payload_time
        if carrying == self.carrying:
            return
        mass, centre, frame, principal = self.loaded if carrying else self.unloaded
        model, tool = self.model, self.tool
        model.body_mass[tool], model.body_ipos[tool] = mass, centre
        model.body_iquat[tool], model.body_inertia[tool] = frame, principal
        self.mujoco.mj_setConst(model, self.data)
        self.carrying = carrying

    def hold(self, tau: Sequence[float]) -> tuple[float, ...]:
        return tuple(tau)

    def _set(self, t: float, state: State, tau: Sequence[float], h: float) -> None:
        """MuJoCo's data at (t, state) with the motors at tau and the applied joint forces: the
        disturbance's mean over [t, t + h] by Simpson's rule (its value at t for h = 0) and
        -friction sign(dq)."""
        data, n, sin = self.data, self.robot.n, math.sin
        middle, end = t + 0.5 * h, t + h
        self._carry(t)
        data.time = t
        for i in range(n):
            velocity = state[n + i]
            data.qpos[self.qpos[i]] = state[i]
            data.qvel[self.dof[i]] = velocity
            data.ctrl[self.motor[i]] = tau[i]
            omega = self.omega[i]
            mean_sine = (sin(omega * t) + 4.0 * sin(omega * middle) + sin(omega * end)) / 6.0
            data.qfrc_applied[self.dof[i]] = ((self.offset[i] + self.amplitude[i] * mean_sine)
                                              - self.friction[i] * ((velocity > 0.0) - (velocity < 0.0)))
        data.qacc_warmstart[:] = 0.0             # no memory between calls: the FMU state is (q, dq, t)

    def feedthrough(self, held: tuple[float, ...], t: float, state: State, tau: Sequence[float]
                    ) -> tuple[list[float], list[float], None]:
        mujoco = self.mujoco
        self._set(t, state, held, 0.0)
        previous, warnings = mujoco.get_mju_user_warning(), []
        mujoco.set_mju_user_warning(warnings.append)          # as in integrate
        try:
            mujoco.mj_forward(self.model, self.data)
        finally:
            mujoco.set_mju_user_warning(previous)
        if warnings:                                          # MuJoCo zeroed a huge torque: no number is true
            return [math.nan] * self.robot.n, [math.nan] * self.robot.n, None
        ddq = [float(self.data.qacc[dof]) for dof in self.dof]
        n = self.robot.n
        inertia, bias = inertia_and_bias(self.robot, state[:n], state[n:])   # the controller's M0, C0 dq + G0
        nominal = cholesky_solve(inertia, [tau[i] - bias[i] for i in range(n)])
        return ddq, [a - b for a, b in zip(ddq, nominal)], None

    def integrate(self, held: tuple[float, ...], t: float, state: State, duration: float, substeps: int,
                  first: State | None) -> State:
        """steps() MuJoCo steps of equal length (mj_step with the chosen integrator). MuJoCo
        resets its state when a position, velocity or acceleration is not finite and zeroes a motor
        whose torque is not finite or beyond 1e10 (a warning, not an error): either comes back as a
        state of NaN, which the slave refuses as divergence."""
        mujoco, model, data = self.mujoco, self.model, self.data
        substeps = self.steps(state, duration, substeps)
        h = duration / substeps
        model.opt.timestep = h
        warning = mujoco.mjtWarning
        bad = [int(w) for w in (warning.mjWARN_BADQPOS, warning.mjWARN_BADQVEL, warning.mjWARN_BADQACC,
                                warning.mjWARN_BADCTRL)]
        for w in bad:
            data.warning[w].number = 0
        current = state
        # MuJoCo's default warning handler prints and appends to MUJOCO_LOG.TXT in the working
        # directory: during the steps the warnings come here instead (the host's handler restored after).
        previous, warnings = mujoco.get_mju_user_warning(), []
        mujoco.set_mju_user_warning(warnings.append)
        try:
            for i in range(substeps):
                start = t + i * h
                self._set(start, current, held, h)
                mujoco.mj_step(model, data)
                if warnings or any(data.warning[w].number for w in bad):
                    return (math.nan,) * len(state)
                current = (*(float(data.qpos[a]) for a in self.qpos), *(float(data.qvel[a]) for a in self.dof))
        finally:
            mujoco.set_mju_user_warning(previous)
        return current

    def steps(self, state: State, duration: float, substeps: int) -> int:
        """The MuJoCo steps of a communication step from `state`: at least substeps, and as many as the
        Newton-Euler plant's RK4 sub-steps for the same damping and friction (RobotPlant.stiffness on
        the description's M0 over 1 - model_error; robot_plant.stiff_substeps), so that stiff joint
        damping, which MuJoCo's RK4 and Euler integrate explicitly, does not blow the step up."""
        n = self.robot.n
        try:
            stiffness = damping_stiffness(self.robot, state[:n], self.keep, self.damping)
        except NotPositiveDefinite:
            return substeps
        if any(self.friction):
            stiffness += 1.0 / STICKING_TIME
        return stiff_substeps(stiffness, duration, substeps)

    def divergence_cause(self, state: State, duration: float, substeps: int) -> str:
        substeps = self.steps(state, duration, substeps)
        return (f" after {substeps} MuJoCo step(s) of {duration / substeps:.3g} s; stiff joint damping needs "
                "integrator = 2 (implicitfast, damping implicit) or more substeps, a torque that grows "
                "without bound a look at the controller's gains and tau")


class MujocoPlantKind:
    """The MuJoCo plant's parameters and the MujocoPlant they describe, for the robot and its MJCF."""

    def __init__(self, robot: RobotDescription, mjcf: Callable[[], str]) -> None:
        self.robot, self.mjcf = robot, mjcf          # mjcf(): the MJCF text, read when first built
        self.n = robot.n
        bodies = {spec.name for spec in inertial_parameters(robot)}       # the MJCF's bodies are the truth
        self.specs = tuple(spec for spec in robot_plant_parameters(robot) if spec.name not in bodies) \
            + mujoco_extra_parameters(robot)

    def build(self, values: Mapping[str, float]) -> tuple[MujocoPlant | None, list[str]]:
        opengl_off_when_embedded()
        try:
            import mujoco
        except ImportError:
            return None, ["the MuJoCo plant needs the mujoco package in the host's Python (pip install mujoco)"]
        if int(mujoco.__version__.split(".")[0]) < MUJOCO_MAJOR:
            return None, [f"the MuJoCo plant needs mujoco {MUJOCO_MAJOR}.0 or later in the host's Python, not "
                          f"{mujoco.__version__}"]
        try:
            self.robot.scaled(1.0 / (1.0 - float(values["model_error"])))
        except RobotDescriptionError as error:
            return None, [f"the true robot is not physical: {error}"]
        try:
            return MujocoPlant(mujoco, self.robot, self.mjcf(), values), []
        except (OSError, ValueError, KeyError, mujoco.FatalError) as error:
            return None, [f"MuJoCo cannot load the robot's model: {error}"]
