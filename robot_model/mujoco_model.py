"""A robot description's model for the MuJoCo physics engine, as the MJCF text a MuJoCo plant FMU
carries (docs/robots.md).

A URDF file goes through MuJoCo's own URDF compiler (an independent reader of the same file): its
visual and collision elements dropped (the plant needs no geometry: contacts are off), the movable
joints that are not actuated made fixed (locked at 0, as load_urdf locks them), static bodies kept
apart (fusestatic off) and inertias taken from the <inertial> elements only. An MJCF file is read by
MuJoCo as it is (inertias from geometry where it says so), the joints not chosen deleted (their
bodies then ride on their parents at the model's reference pose). The compiled model is written back as MJCF at full
precision (compiled_mjcf), with one motor actuator per actuated joint to take the torque (gear 1;
its forcerange is the plant's torque limit): that is what the FMU carries.

Needs the `mujoco` package (pip install 'armcosim[mujoco]'): imported when called.
"""
from __future__ import annotations

import math
import os
import re
import sys
import xml.etree.ElementTree as ElementTree
from pathlib import Path
from collections.abc import Sequence

from .description import RobotDescription, RobotDescriptionError
from .urdf_reader import MOVABLE_URDF_TYPES

#: The oldest MuJoCo major version armcosim takes (before it, its URDF import is 1e-9 off; pyproject.toml).
MUJOCO_MAJOR = 4
#: The robot's MJCF in a MuJoCo plant FMU's resources folder.
MJCF_FILE = "robot.xml"
#: The compiler settings the URDF is read with (a <mujoco> extension element of the URDF).
URDF_COMPILER = {"discardvisual": "true", "fusestatic": "false", "inertiafromgeom": "false", "angle": "radian"}


class MujocoMissing(RuntimeError):
    """The mujoco package is not installed."""


def opengl_off_when_embedded() -> None:
    """Before `import mujoco`: in Python embedded in a native FMI host (the ecos command line, a C
    master), which has no sys.executable, MUJOCO_GL = disable unless the host's environment sets it.
    There `import mujoco` imports its renderer, whose glfw runs sys.executable to check its library's
    version and fails (PermissionError: ''); the plant draws nothing."""
    if not sys.executable and "MUJOCO_GL" not in os.environ:
        os.environ["MUJOCO_GL"] = "disable"


def import_mujoco():
    """The mujoco module, or MujocoMissing saying how to install it."""
    opengl_off_when_embedded()
    try:
        import mujoco
    except ImportError:
        raise MujocoMissing("the MuJoCo plant needs the mujoco package: pip install 'armcosim[mujoco]' "
                            "(or pip install mujoco)") from None
    if int(mujoco.__version__.split(".")[0]) < MUJOCO_MAJOR:
        raise MujocoMissing(f"mujoco {mujoco.__version__} is installed; armcosim needs {MUJOCO_MAJOR}.0 or later "
                            "(pip install 'armcosim[mujoco]')")
    return mujoco


def is_mjcf(path: Path) -> bool:
    """Whether the file's root element is <mujoco> (its first element after the XML declaration,
    comments and a document type declaration, in the first 64 KiB)."""
    try:
        with open(path, "rb") as file:
            head = file.read(65536)
    except OSError:
        return False
    head = re.sub(rb"<\?.*?\?>|<!--.*?-->|<!DOCTYPE[^>]*>", b"", head, flags=re.S)
    match = re.search(rb"<([A-Za-z_][\w.:-]*)", head)
    return match is not None and match.group(1) == b"mujoco"


def prepared_urdf(text: str | bytes, actuated: Sequence[str]) -> str:
    """The URDF text as MuJoCo's URDF compiler should read it: no visual or collision elements, the
    movable joints not in `actuated` fixed, URDF_COMPILER as a <mujoco> extension element, and no
    <inertial> that no real body has on a link fixed to the world (load_urdf ignores it with a
    warning: no joint moves it, so it enters no dynamics; MuJoCo would refuse to compile it). The
    text was read and checked by load_urdf before (no document type declarations, no entities)."""
    root = ElementTree.fromstring(text)
    for link in root.iter("link"):
        for tag in ("visual", "collision"):
            for element in link.findall(tag):
                link.remove(element)
    for joint in root.iter("joint"):
        if joint.get("type") in MOVABLE_URDF_TYPES and joint.get("name") not in actuated:
            joint.set("type", "fixed")
    parents = {}
    for joint in root.iter("joint"):
        parent, child = joint.find("parent"), joint.find("child")
        if parent is not None and child is not None:
            parents[child.get("link")] = (parent.get("link"), joint.get("type"))

    def on_the_world(link: str) -> bool:
        seen = set()
        while link in parents and link not in seen:
            seen.add(link)
            link, kind = parents[link]
            if kind != "fixed":
                return False
        return True

    for link in root.iter("link"):
        inertial = link.find("inertial")
        if inertial is None or _physical(inertial):
            continue
        if not on_the_world(link.get("name")):
            raise RobotDescriptionError(f"link {link.get('name')}: its <inertial> is no rigid body MuJoCo takes (mass "
                                        "> 0 and principal moments A, B, C > 0 with A + B >= C, or a point mass; "
                                        f"{_moments(inertial)}): the MuJoCo plant cannot step it; correct the "
                                        "description's <inertia>, or run the Newton-Euler plant")
        link.remove(inertial)
    for extension in root.findall("mujoco"):
        root.remove(extension)
    ElementTree.SubElement(ElementTree.SubElement(root, "mujoco"), "compiler", URDF_COMPILER)
    return ElementTree.tostring(root, encoding="unicode")


def _physical(inertial: ElementTree.Element) -> bool:
    """Whether a URDF <inertial> is a body MuJoCo takes: mass > 0 and a positive definite tensor whose
    principal moments satisfy the triangle inequality A + B >= C, or a zero tensor (a frame link of
    mass 0, or a point mass: load_urdf takes both)."""
    import numpy as np

    try:
        mass = float(inertial.find("mass").get("value"))
        tensor = inertial.find("inertia")
        ixx, ixy, ixz, iyy, iyz, izz = (float(tensor.get(name)) for name in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"))
    except (AttributeError, TypeError, ValueError):
        return False
    if mass >= 0.0 and not any((ixx, ixy, ixz, iyy, iyz, izz)):
        return True
    moments = np.linalg.eigvalsh(np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]))
    # 1e-9: a flat plate's C = A + B exactly, which the eigenvalues give to a few ulps
    return mass > 0.0 and moments[0] > 0.0 and moments[2] <= (moments[0] + moments[1]) * (1.0 + 1e-9)


def _moments(inertial: ElementTree.Element) -> str:
    """The principal moments of a URDF <inertial>'s tensor, as a message shows them."""
    import numpy as np

    tensor = inertial.find("inertia")
    ixx, ixy, ixz, iyy, iyz, izz = (float(tensor.get(name)) for name in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"))
    moments = np.linalg.eigvalsh(np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]))
    return "principal moments " + ", ".join(f"{float(m):.6g}" for m in moments)


def delete_other_joints(spec, chosen: Sequence[str]) -> None:
    """Delete the joints of an MjSpec that are not chosen (their bodies then ride on their parents),
    with the actuators that drive them, every sensor (none is used; a sensor may name a joint), and
    the tendons and equality constraints that couple only what those joints moved (a gripper's
    fingers: off_the_arm; one that couples the chosen joints is refused, naming it)."""
    tendons, equalities = off_the_arm(spec.compile(), chosen)
    for index in sorted(equalities, reverse=True):
        spec.delete(spec.equalities[index])
    for actuator in list(spec.actuators):
        if actuator.target not in chosen:
            spec.delete(actuator)
    for sensor in list(spec.sensors):
        spec.delete(sensor)
    for index in sorted(tendons, reverse=True):
        spec.delete(spec.tendons[index])
    for joint in list(spec.joints):
        if joint.name not in chosen:
            spec.delete(joint)


def off_the_arm(model, chosen: Sequence[str]) -> tuple[list[int], list[int]]:
    """The tendons and equality constraints of a compiled model that no chosen joint's motion enters
    (ids): a fixed tendon of joints not chosen, a spatial tendon whose every site and geom rides on
    one rigid part (no chosen joint between them), an equality of joints not chosen, of such
    tendons, or of two bodies on one rigid part. Locked with their joints, they couple nothing.
    Any other is refused (RobotDescriptionError naming it): it couples the arm's joints, which a
    serial chain's dynamics cannot take."""
    mujoco = import_mujoco()
    moving = {int(model.jnt_bodyid[j]) for j in range(model.njnt) if model.joint(j).name in chosen}

    def part(body: int) -> int:
        """The nearest body at or above `body` that a chosen joint moves (0: the world's)."""
        while body != 0 and body not in moving:
            body = int(model.body_parentid[body])
        return body

    tendons = []
    for t in range(model.ntendon):
        wraps = range(int(model.tendon_adr[t]), int(model.tendon_adr[t]) + int(model.tendon_num[t]))
        joints = [model.joint(int(model.wrap_objid[w])).name for w in wraps
                  if model.wrap_type[w] == mujoco.mjtWrap.mjWRAP_JOINT]
        bodies = [int(model.site_bodyid[model.wrap_objid[w]]) if model.wrap_type[w] == mujoco.mjtWrap.mjWRAP_SITE
                  else int(model.geom_bodyid[model.wrap_objid[w]]) for w in wraps
                  if model.wrap_type[w] in (mujoco.mjtWrap.mjWRAP_SITE, mujoco.mjtWrap.mjWRAP_SPHERE,
                                            mujoco.mjtWrap.mjWRAP_CYLINDER)]
        on_arm = [name for name in joints if name in chosen]
        if on_arm or len({part(body) for body in bodies}) > 1:
            what = f"its joint {on_arm[0]}" if on_arm else "the bodies it spans move with the chosen joints"
            raise RobotDescriptionError(f"tendon {model.tendon(t).name or t}: it couples the arm's joints ({what}); a "
                                        "serial chain's dynamics cannot take a tendon (leave its joints out of "
                                        "--joints, or remove it)")
        tendons.append(t)
    equalities = []
    for e in range(model.neq):
        kind, first, second = int(model.eq_type[e]), int(model.eq_obj1id[e]), int(model.eq_obj2id[e])
        if kind == mujoco.mjtEq.mjEQ_JOINT:
            off = all(model.joint(j).name not in chosen for j in (first, second) if j >= 0)
        elif kind == mujoco.mjtEq.mjEQ_TENDON:
            off = True                       # its tendons are off the arm, or refused above
        elif kind in (mujoco.mjtEq.mjEQ_CONNECT, mujoco.mjtEq.mjEQ_WELD):
            if int(model.eq_objtype[e]) == mujoco.mjtObj.mjOBJ_SITE:
                first, second = int(model.site_bodyid[first]), int(model.site_bodyid[second])
            off = part(first) == part(max(second, 0))
        else:
            off = False
        if not off:
            objects = {mujoco.mjtEq.mjEQ_JOINT: mujoco.mjtObj.mjOBJ_JOINT, mujoco.mjtEq.mjEQ_TENDON: mujoco.mjtObj.mjOBJ_TENDON}
            kind_of = objects.get(kind, mujoco.mjtObj(int(model.eq_objtype[e])))
            names = [mujoco.mj_id2name(model, kind_of, int(i)) or str(int(i))
                     for i in (model.eq_obj1id[e], model.eq_obj2id[e]) if i >= 0]
            label = model.eq(e).name or f"{e} (of {' and '.join(names)})"
            raise RobotDescriptionError(f"equality {label}: it couples the arm's bodies or joints; a "
                                        "serial chain's dynamics cannot take an equality constraint (leave its "
                                        "joints out of --joints, or remove it)")
        equalities.append(e)
    return tendons, equalities


def mujoco_spec(file: Path, robot: RobotDescription):
    """The MjSpec of the robot's description file (URDF or MJCF) with only its actuated joints
    movable (a URDF's geometry dropped; an MJCF's kept for its compiler, which may take inertias
    from it, and left out by compiled_mjcf)."""
    mujoco = import_mujoco()
    try:
        urdf = None if is_mjcf(Path(file)) else prepared_urdf(Path(file).read_bytes(), robot.joint_names)
    except RobotDescriptionError as error:
        raise RobotDescriptionError(f"{file}: {error}") from None
    try:
        if urdf is not None:                  # a URDF, which load_urdf read and checked before
            spec = mujoco.MjSpec.from_string(urdf)
            spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
        else:
            spec = mujoco.MjSpec.from_file(str(file))
            delete_other_joints(spec, robot.joint_names)
        spec.compile()
    except (ValueError, mujoco.FatalError) as error:
        raise RobotDescriptionError(f"{file}: MuJoCo cannot compile the robot: {error}") from None
    return spec


def compiled_mjcf(model, robot: RobotDescription) -> str:
    """The compiled MuJoCo model of the robot as MJCF with every number at full precision (repr of
    the double): bodies with their frames and inertias, joints with the description's effort limits
    as actuatorfrcrange, motors, gravity from the description, no geometry. MuJoCo's own writer
    (MjSpec.to_xml, mj_saveLastXML) rounds to six digits, which moves masses by 1e-6."""
    mujoco = import_mujoco()
    root = ElementTree.Element("mujoco", model=robot.name)
    ElementTree.SubElement(root, "compiler", angle="radian", inertiafromgeom="false", autolimits="true")
    ElementTree.SubElement(root, "option", gravity=_numbers((0.0, 0.0, -robot.gravity)))
    bodies = {0: ElementTree.SubElement(root, "worldbody")}
    kinds = {mujoco.mjtJoint.mjJNT_HINGE: "hinge", mujoco.mjtJoint.mjJNT_SLIDE: "slide"}
    for body in range(1, model.nbody):
        element = ElementTree.SubElement(bodies[model.body_parentid[body]], "body", name=model.body(body).name,
                                         pos=_numbers(model.body_pos[body]), quat=_numbers(model.body_quat[body]))
        bodies[body] = element
        if model.body_mass[body] > 0.0:
            ElementTree.SubElement(element, "inertial", pos=_numbers(model.body_ipos[body]),
                                   quat=_numbers(model.body_iquat[body]), mass=repr(float(model.body_mass[body])),
                                   diaginertia=_numbers(model.body_inertia[body]))
        for joint in range(model.body_jntadr[body], model.body_jntadr[body] + model.body_jntnum[body]):
            kind = kinds.get(int(model.jnt_type[joint]))
            if kind is None:
                raise RobotDescriptionError(f"joint {model.joint(joint).name}: MuJoCo type {model.jnt_type[joint]} "
                                            "is neither hinge nor slide")
            dof = model.jnt_dofadr[joint]
            attributes = dict(name=model.joint(joint).name, type=kind, pos=_numbers(model.jnt_pos[joint]),
                              axis=_numbers(model.jnt_axis[joint]), ref=repr(float(model.qpos0[model.jnt_qposadr[joint]])),
                              damping=repr(float(model.dof_damping[dof])),
                              armature=repr(float(model.dof_armature[dof])),
                              frictionloss=repr(float(model.dof_frictionloss[dof])))
            if model.jnt_limited[joint]:
                attributes["range"] = _numbers(model.jnt_range[joint])
            name = model.joint(joint).name
            effort = robot.effort[robot.joint_names.index(name)] if name in robot.joint_names else math.inf
            if math.isfinite(effort):
                attributes["actuatorfrcrange"] = _numbers((-effort, effort))
            ElementTree.SubElement(element, "joint", attributes)
    actuators = ElementTree.SubElement(root, "actuator")
    for joint in range(model.njnt):
        ElementTree.SubElement(actuators, "motor", name=f"armcosim_motor_{model.joint(joint).name}",
                               joint=model.joint(joint).name, gear="1")
    ElementTree.indent(root)
    return ElementTree.tostring(root, encoding="unicode") + "\n"


def _numbers(values) -> str:
    return " ".join(repr(float(x)) for x in values)


def robot_mjcf(file: Path, robot: RobotDescription) -> str:
    """The MJCF text of the robot for MuJoCo (see the module's docstring), checked: MuJoCo's model
    moves exactly the robot's actuated joints, as single degrees of freedom."""
    spec = mujoco_spec(file, robot)
    compiled = spec.compile()
    names = tuple(compiled.joint(i).name for i in range(compiled.njnt))
    if sorted(names) != sorted(robot.joint_names) or compiled.nv != robot.n:
        raise RobotDescriptionError(f"{file}: MuJoCo moves the joints {', '.join(names)}, not the actuated "
                                    f"joints {', '.join(robot.joint_names)}")
    return compiled_mjcf(compiled, robot)
