"""A serial manipulator from an MJCF (MuJoCo XML) model, read by MuJoCo's own compiler (docs/robot-model.md).

MuJoCo compiles the file (its <include>s, defaults, frames, inertias from geometry where the file
asks for them: its meshes must be where the file says), and the RobotDescription that load_urdf
builds for a URDF comes from the compiled model: per actuated joint the transform from the previous
joint's frame, the axis, and the rigid body it moves (its body with every body without an actuated
joint below it), the joint's range, damping, frictionloss (read as Coulomb friction) and armature
(rotor inertia), the motor's force range as the effort limit, and gravity from <option>. The joint
frames are MuJoCo's at qpos = 0: a body's frame moved to the joint's anchor.

Refused, naming the element: a free or ball joint among the actuated ones, a body with more than one
actuated joint, tendons and equality constraints that couple the actuated joints (a serial chain's
dynamics cannot take them), joint springs, and a tree whose actuated joints are not on one chain
from the world. The joints not chosen are deleted before compiling, so their bodies ride on their
parents at the model's reference pose, with the tendons and equalities that couple only them (a
gripper's fingers and their linkage: mujoco_model.off_the_arm).

Needs the `mujoco` package (pip install 'armcosim[mujoco]').
"""
from __future__ import annotations

import math
from pathlib import Path
from collections.abc import Sequence

import numpy as np

from .description import RobotDescription, RobotDescriptionError
from .description_file import checked_file_size
from .mujoco_model import delete_other_joints, import_mujoco

Vector = tuple[float, float, float]


def load_mjcf(path: Path, joints: Sequence[str] | None = None) -> RobotDescription:
    """The serial manipulator of an MJCF file; joints names the actuated ones (default: every hinge
    and slide joint)."""
    mujoco = import_mujoco()
    path = Path(path)
    where = str(path)
    checked_file_size(path, where)            # MuJoCo reads the file itself
    try:
        spec = mujoco.MjSpec.from_file(str(path))
        full = spec.compile()
    except (ValueError, mujoco.FatalError) as error:
        raise RobotDescriptionError(f"{where}: MuJoCo cannot compile the model: {error}") from None
    kinds = {int(mujoco.mjtJoint.mjJNT_HINGE): "revolute", int(mujoco.mjtJoint.mjJNT_SLIDE): "prismatic"}
    names = [full.joint(j).name for j in range(full.njnt)]
    if joints is None:
        chosen = [name for j, name in enumerate(names) if int(full.jnt_type[j]) in kinds]
    else:
        chosen = list(joints)
        for name in chosen:
            if name not in names:
                movable = [n for j, n in enumerate(names) if int(full.jnt_type[j]) in kinds]
                raise RobotDescriptionError(f"joint {name}: named in --joints but not in the model (its hinge "
                                            f"and slide joints: {', '.join(movable) or 'none'})")
        repeated = sorted({name for name in chosen if chosen.count(name) > 1})
        if repeated:
            raise RobotDescriptionError(f"joint {repeated[0]}: named more than once in --joints")
    if not chosen:
        raise RobotDescriptionError(f"{where}: no hinge or slide joint to actuate")
    for name in chosen:
        j = names.index(name)
        if int(full.jnt_type[j]) not in kinds:
            kind = {int(mujoco.mjtJoint.mjJNT_FREE): "free", int(mujoco.mjtJoint.mjJNT_BALL): "ball"}.get(
                int(full.jnt_type[j]), str(full.jnt_type[j]))
            raise RobotDescriptionError(f"joint {name}: a {kind} joint; an arm's actuated joints are hinge or "
                                        "slide joints (leave it out of --joints to fix its body)")
        if full.jnt_stiffness[j] != 0.0:
            raise RobotDescriptionError(f"joint {name}: stiffness {float(full.jnt_stiffness[j])!r} (a joint spring) is not "
                                        "modelled by the controller's dynamics; set it to 0 (or leave the joint out of "
                                        "--joints: a gripper's spring link is then locked)")
    delete_other_joints(spec, chosen)
    model = spec.compile()
    return _description(mujoco, model, chosen, path, kinds, spec.modelname)


def _description(mujoco, model, chosen: list[str], path: Path, kinds: dict, spec_name: str) -> RobotDescription:
    where = str(path)
    data = mujoco.MjData(model)
    data.qpos[:] = 0.0
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    joint_ids = [int(model.joint(name).id) for name in chosen]
    bodies = [int(model.jnt_bodyid[j]) for j in joint_ids]
    for body in set(bodies):
        if bodies.count(body) > 1:
            raise RobotDescriptionError(f"body {model.body(body).name}: more than one actuated joint; give each "
                                        "its own body (or leave all but one out of --joints)")

    def ancestors(body: int) -> list[int]:
        chain = []
        while body != 0:
            chain.append(body)
            body = int(model.body_parentid[body])
        return chain

    order = sorted(range(len(chosen)), key=lambda i: len(ancestors(bodies[i])))
    for before, after in zip(order, order[1:]):
        if bodies[before] not in ancestors(bodies[after]):
            raise RobotDescriptionError(f"body {model.body(bodies[after]).name}: its joint {chosen[after]} is not "
                                        f"below joint {chosen[before]}: the actuated joints are not one chain")
    chosen = [chosen[i] for i in order]
    joint_ids = [joint_ids[i] for i in order]
    bodies = [bodies[i] for i in order]
    # Each body's owner: the nearest actuated joint at or above it (none: fixed to the world).
    owner = {}
    for body in range(1, model.nbody):
        owner[body] = next((bodies.index(b) for b in ancestors(body) if b in bodies), None)
    frames = []
    for j, body in zip(joint_ids, bodies):
        frames.append((data.xmat[body].reshape(3, 3).copy(), data.xanchor[j].copy()))
    rotations, translations, axes, masses, coms, inertias = [], [], [], [], [], []
    previous = (np.eye(3), np.zeros(3))
    for i, (j, (rotation, origin)) in enumerate(zip(joint_ids, frames)):
        rotations.append(tuple(float(x) for x in (previous[0].T @ rotation).flatten()))
        translations.append(tuple(float(x) for x in previous[0].T @ (origin - previous[1])))
        axis = rotation.T @ data.xaxis[j]
        axes.append(tuple(float(x) for x in axis / np.linalg.norm(axis)))
        mass, com, inertia = _rigid_body(model, data, [b for b, k in owner.items() if k == i], rotation, origin)
        masses.append(mass)
        coms.append(com)
        inertias.append(inertia)
        previous = (rotation, origin)
    gravity = np.asarray(model.opt.gravity, dtype=float)
    if gravity[0] != 0.0 or gravity[1] != 0.0 or gravity[2] > 0.0:
        raise RobotDescriptionError(f"{where}: <option gravity=\"{' '.join(repr(float(x)) for x in gravity)}\"> is not along -z "
                                    "of the world, which the robot's dynamics take gravity along")
    lower, upper, effort = [], [], []
    for j in joint_ids:
        limited = bool(model.jnt_limited[j])
        lower.append(float(model.jnt_range[j][0]) if limited else -math.inf)
        upper.append(float(model.jnt_range[j][1]) if limited else math.inf)
        effort.append(_effort(mujoco, model, j))
    dofs = [int(model.jnt_dofadr[j]) for j in joint_ids]
    armature = tuple(float(model.dof_armature[d]) for d in dofs)
    return RobotDescription(
        name=spec_name or path.stem,
        joint_names=tuple(chosen), joint_types=tuple(kinds[int(model.jnt_type[j])] for j in joint_ids),
        origin_rotation=tuple(rotations), origin_translation=tuple(translations), axis=tuple(axes),
        mass=tuple(masses), com=tuple(coms), inertia=tuple(inertias),
        lower=tuple(lower), upper=tuple(upper), effort=tuple(effort), velocity=(math.inf,) * len(chosen),
        damping=tuple(float(model.dof_damping[d]) for d in dofs),
        friction=tuple(float(model.dof_frictionloss[d]) for d in dofs),
        gravity=float(-gravity[2]), armature=armature if any(armature) else ())


def _effort(mujoco, model, joint: int) -> float:
    """The torque limit of a joint: its actuators' force range, else its actuatorfrcrange, else none."""
    limits = [max(abs(model.actuator_forcerange[a][0]), abs(model.actuator_forcerange[a][1]))
              for a in range(model.nu) if model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT
              and model.actuator_trnid[a][0] == joint and model.actuator_forcelimited[a]]
    if limits:
        return float(min(limits))
    if model.jnt_actfrclimited[joint]:
        return float(max(abs(model.jnt_actfrcrange[joint][0]), abs(model.jnt_actfrcrange[joint][1])))
    return math.inf


def _rigid_body(model, data, members: list[int], rotation: np.ndarray, origin: np.ndarray):
    """Mass, centre and inertia about the centre (ixx ixy ixz iyy iyz izz) of the bodies `members`,
    rigidly joined, in the joint frame (rotation, origin)."""
    mass = sum(float(model.body_mass[b]) for b in members)
    if mass == 0.0:
        return 0.0, (0.0, 0.0, 0.0), (0.0,) * 6
    centre = sum(float(model.body_mass[b]) * data.xipos[b] for b in members) / mass
    total = np.zeros((3, 3))
    for b in members:
        frame = data.ximat[b].reshape(3, 3)
        r = data.xipos[b] - centre
        m = float(model.body_mass[b])
        total += frame @ np.diag(model.body_inertia[b]) @ frame.T + m * (np.dot(r, r) * np.eye(3) - np.outer(r, r))
    local = rotation.T @ total @ rotation
    com = rotation.T @ (centre - origin)
    return (mass, tuple(float(x) for x in com),
            (float(local[0, 0]), float(local[0, 1]), float(local[0, 2]), float(local[1, 1]), float(local[1, 2]),
             float(local[2, 2])))
