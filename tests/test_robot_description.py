"""Reading a robot description: what load_urdf keeps, folds and refuses."""
from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest
from robot_urdfs import MIXED_ARM, panda_with_hand

from armcosim.robot_model import dynamics
from armcosim.robot_model.description import RobotDescription, RobotDescriptionError
from armcosim.robot_model.urdf_reader import load_urdf
from armcosim.robots import SHIPPED, shipped_robot


def test_shipped_robots_load_with_their_joints_and_sources():
    expected = {"two_link_paper": (2, 9.8, "Liu Jinkun"), "ur5e": (6, 9.81, "Universal Robots"),
                "panda": (7, 9.81, "Gaz et al.")}
    for name in SHIPPED:
        robot = load_urdf(shipped_robot(name))
        count, gravity, source = expected[name]
        assert (robot.n, robot.gravity) == (count, gravity)
        assert source in robot.source
        assert all(m > 0.0 for m in robot.mass)
    panda = load_urdf(shipped_robot("panda"))
    assert panda.joint_names == tuple(f"panda_joint{i}" for i in range(1, 8))
    assert panda.effort == (87.0,) * 4 + (12.0,) * 3
    assert (panda.lower[3], panda.upper[3]) == (-3.0718, -0.0698)
    paper = load_urdf(shipped_robot("two_link_paper"))
    assert paper.lower == (-math.inf, -math.inf) and paper.effort == (math.inf, math.inf)   # continuous


def test_the_mixed_arm_folds_fixed_links_and_keeps_joint_data():
    robot = load_urdf(MIXED_ARM)
    assert robot.joint_names == ("j1", "j2", "j3")
    assert robot.joint_types == ("revolute", "prismatic", "revolute")      # continuous is revolute
    assert robot.mass == (2.5, 1.5, pytest.approx(1.2))                    # tool (0.4 kg) rides on c
    assert robot.axis[1] == (0.6, 0.0, 0.8)
    assert robot.axis[2] == pytest.approx((1 / 3, 2 / 3, 2 / 3))              # normalised
    assert (robot.lower[1], robot.upper[1], robot.effort[1], robot.velocity[1]) == (-0.2, 0.3, 200.0, 0.5)
    assert (robot.damping[0], robot.friction[0], robot.damping[1]) == (0.5, 0.1, 0.0)
    # joint j1's origin: the base's fixed placement in the world, then j1's own origin
    assert robot.origin_translation[0] == pytest.approx((0.1, 0.2, 0.7))


def test_locked_joints_ride_on_their_parent():
    """--joints: the reduced arm's M and C dq + G are the full arm's at the locked joints' zero."""
    full = load_urdf(shipped_robot("ur5e"))
    chosen = ["wrist_2_joint", "shoulder_lift_joint", "elbow_joint"]        # any order: root to tip
    reduced = load_urdf(shipped_robot("ur5e"), joints=chosen)
    assert reduced.joint_names == ("shoulder_lift_joint", "elbow_joint", "wrist_2_joint")
    index = [full.joint_names.index(name) for name in reduced.joint_names]
    rng = np.random.default_rng(1)
    for _ in range(10):
        q_small, dq_small = rng.uniform(-3, 3, 3), rng.uniform(-2, 2, 3)
        q, dq = np.zeros(full.n), np.zeros(full.n)
        q[index], dq[index] = q_small, dq_small
        full_matrix = np.array(dynamics.inertia_matrix(full, list(q)))
        # the locked links ride on other bodies: a different sum, equal up to rounding
        np.testing.assert_allclose(dynamics.inertia_matrix(reduced, list(q_small)),
                                   full_matrix[np.ix_(index, index)], rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(dynamics.bias_forces(reduced, list(q_small), list(dq_small)),
                                   np.array(dynamics.bias_forces(full, list(q), list(dq)))[index],
                                   rtol=1e-12, atol=1e-12)


def test_to_dict_round_trip_is_exact_and_json():
    for robot in (load_urdf(MIXED_ARM), load_urdf(shipped_robot("two_link_paper"))):
        text = json.dumps(robot.to_dict(), allow_nan=False)              # strict JSON: no inf
        again = RobotDescription.from_dict(json.loads(text))
        assert again == robot
        assert dynamics.inertia_matrix(again, [0.3] * robot.n) == dynamics.inertia_matrix(robot, [0.3] * robot.n)


def test_scaled_scales_every_term():
    robot = load_urdf(shipped_robot("panda"))
    heavier = robot.scaled(1.0 / 0.9)                    # the plant's true arm at model_error = 0.1
    assert heavier.com == robot.com
    q, dq, ddq = [0.1 * i for i in range(7)], [0.3] * 7, [-0.2 * i for i in range(7)]
    np.testing.assert_allclose(dynamics.inverse_dynamics(heavier, q, dq, ddq),
                               np.array(dynamics.inverse_dynamics(robot, q, dq, ddq)) / 0.9, rtol=1e-12)
    with pytest.raises(RobotDescriptionError, match="scale factor"):
        robot.scaled(0.0)


def test_a_description_built_from_bad_numbers_is_refused_naming_the_joint():
    robot = load_urdf(MIXED_ARM)
    cases = {
        "mass": (dict(mass=(2.5, -1.0, 1.2)), "joint j2: mass = -1.0"),
        "inertia": (dict(inertia=(robot.inertia[0], (1.0, 2.0, 0.0, 1.0, 0.0, 1.0), robot.inertia[2])),
                    "joint j2: inertia"),
        "axis": (dict(axis=((0.0, 0.0, 2.0), robot.axis[1], robot.axis[2])), "joint j1: axis"),
        "limits": (dict(lower=(3.0, -0.2, -math.inf)), "joint j1: lower limit 3.0 exceeds"),
        "damping": (dict(damping=(0.5, -0.1, 0.0)), "joint j2: damping"),
        "count": (dict(mass=(1.0, 2.0)), "mass has 2 entries for 3 joints"),
        "type": (dict(joint_types=("revolute", "ball", "revolute")), "joint j2: type 'ball'"),
    }
    for change, message in cases.values():
        with pytest.raises(RobotDescriptionError, match=message.replace("(", r"\(")):
            replace(robot, **change)
    point_mass = replace(robot, inertia=(robot.inertia[0], robot.inertia[1], (0.0,) * 6))   # accepted
    assert point_mass.inertia[2] == (0.0,) * 6


def _bend(old: str, new: str, text: str = MIXED_ARM) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


J1 = '<joint name="j1" type="revolute">'
J3_AXIS = '<axis xyz="1 2 2"/>'
LINK_B_MASS = '<origin xyz="0.01 0.15 -0.03"/>\n      <mass value="1.5"/>'
LINK_C_INERTIA = '<inertia ixx="0.003" ixy="0" ixz="0.0002" iyy="0.012" iyz="0" izz="0.011"/>'
BRANCH = ('<link name="d"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/>'
          '</inertial></link>\n  <joint name="j4" type="revolute"><parent link="a"/><child link="d"/>'
          '<axis xyz="0 0 1"/></joint>\n</robot>')

#: a tip joint whose child link has no <inertial>: M is singular
EMPTY_TIP = """<robot name="empty_tip"><link name="base"/>
  <link name="a"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <link name="b"/>
  <joint name="j1" type="continuous"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/></joint>
  <joint name="j2" type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 1 0"/></joint>
</robot>"""

#: (description, --joints, words the message must hold: the element and the reason)
REFUSED = {
    "floating base": (_bend('<joint name="anchor" type="fixed">', '<joint name="anchor" type="floating">'), None,
                      ["joint anchor", "floating"]),
    "planar joint": (_bend(J1, '<joint name="j1" type="planar">'), None, ["joint j1", "planar"]),
    "unknown type": (_bend(J1, '<joint name="j1" type="spherical">'), None, ["joint j1", "unknown joint type"]),
    "mimic": (_bend(J3_AXIS, J3_AXIS + '<mimic joint="j1" multiplier="2"/>'), None, ["joint j3", "mimic"]),
    "mimic of an actuated joint, locked": (_bend(J3_AXIS, J3_AXIS + '<mimic joint="j1"/>'), ["j1", "j2"],
                                           ["joint j3", "mimics the actuated joint j1"]),
    "zero mass": (_bend(LINK_B_MASS, '<origin xyz="0.01 0.15 -0.03"/>\n      <mass value="0"/>'), None,
                  ["link b", "mass = 0.0"]),
    "negative mass": (_bend(LINK_B_MASS, '<origin xyz="0.01 0.15 -0.03"/>\n      <mass value="-1.5"/>'), None,
                      ["link b", "mass = -1.5"]),
    "negative moment": (_bend(LINK_C_INERTIA, LINK_C_INERTIA.replace('ixx="0.003"', 'ixx="-0.003"')), None,
                        ["link c", "not positive definite"]),
    "indefinite tensor": (_bend(LINK_C_INERTIA, LINK_C_INERTIA.replace('ixy="0"', 'ixy="0.01"')), None,
                          ["link c", "not positive definite"]),
    "branching movable joints": (_bend("</robot>", BRANCH), None, ["joint j4", "not a serial chain"]),
    "two root links": (_bend("</robot>", '<link name="orphan"/>\n</robot>'), None, ["orphan", "root links"]),
    "link with two parents": (_bend("</robot>", '<joint name="again" type="fixed"><parent link="base"/>'
                                                '<child link="c"/></joint>\n</robot>'), None,
                              ["link c", "not a tree"]),
    "loop of joints": (_bend("</robot>", '<link name="x"/><link name="y"/><joint name="xy" type="fixed">'
                                         '<parent link="x"/><child link="y"/></joint><joint name="yx" type="fixed">'
                                         '<parent link="y"/><child link="x"/></joint>\n</robot>'), None,
                       ["link x", "not connected", "loop"]),
    "unknown --joints name": (MIXED_ARM, ["j1", "elbow"], ["joint elbow", "--joints", "j1, j2, j3"]),
    "fixed joint in --joints": (MIXED_ARM, ["j1", "tool_mount"], ["joint tool_mount", "fixed"]),
    "repeated --joints name": (MIXED_ARM, ["j1", "j1"], ["joint j1", "more than once"]),
    "undefined link": (_bend('<child link="b"/>', '<child link="bee"/>'), None, ["joint j2", "'bee'"]),
    "zero axis": (_bend(J3_AXIS, '<axis xyz="0 0 0"/>'), None, ["joint j3", "no direction"]),
    "bad number": (_bend('effort="50"', 'effort="fifty"'), None, ["joint j1", "effort"]),
    "limits crossed": (_bend('lower="-2" upper="2"', 'lower="2" upper="-2"'), None, ["joint j1", "exceeds"]),
    "joint that moves nothing": (EMPTY_TIP, None, ["joint j2", "no inertia"]),
    "doctype with entities": ('<?xml version="1.0"?>\n<!DOCTYPE robot [<!ENTITY a "aaaaaaaaaa">'
                              '<!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;">]>\n'
                              + MIXED_ARM.split("\n", 1)[1].replace('name="mixed"', 'name="&b;"'), None,
                              ["entities are refused"]),
    "external entity": ('<?xml version="1.0"?>\n<!DOCTYPE robot SYSTEM "file:///etc/passwd">\n<robot name="x"/>',
                        None, ["entities are refused"]),
    "mimic finger of a published arm": (panda_with_hand(shipped_robot("panda").read_text()), None,
                                        ["joint panda_finger_joint2", "mimic", "panda_finger_joint1"]),
    "no link": ('<robot name="empty"/>', None, ["robot empty has no <link>"]),
    "not XML": ("<robot name='x'><link name='a'></robot>", None, ["not well-formed"]),
    "not a robot": ("<sdf version='1.6'/>", None, ["<sdf>", "not <robot>"]),
}


@pytest.mark.parametrize("case", sorted(REFUSED))
def test_a_bad_description_is_refused_naming_the_element(case):
    text, joints, words = REFUSED[case]
    with pytest.raises(RobotDescriptionError) as refusal:
        load_urdf(text, joints=joints)
    for word in words:
        assert word in str(refusal.value), (case, str(refusal.value))


def test_a_missing_file_is_refused_with_its_path(tmp_path):
    missing = tmp_path / "nowhere.urdf"
    with pytest.raises(RobotDescriptionError, match="nowhere.urdf: cannot read"):
        load_urdf(missing)


def test_shipped_bodies_are_physical():
    """Every body of the shipped robots could exist: principal moments obey I1 + I2 >= I3 (the triangle inequality)."""
    for name in SHIPPED:
        robot = load_urdf(shipped_robot(name))
        for joint, (ixx, ixy, ixz, iyy, iyz, izz) in zip(robot.joint_names, robot.inertia):
            moments = np.linalg.eigvalsh([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
            assert moments[0] > 0.0 and moments[0] + moments[1] >= moments[2], (name, joint, moments)


def test_from_dict_refuses_what_to_dict_does_not_write():
    data = load_urdf(MIXED_ARM).to_dict()
    with pytest.raises(RobotDescriptionError, match="mass = 'heavy'"):
        RobotDescription.from_dict({**data, "mass": "heavy"})
    with pytest.raises(RobotDescriptionError, match="unknown \\['colour'\\]"):
        RobotDescription.from_dict({**data, "colour": "red"})


def test_a_file_in_its_own_encoding_with_xacro_namespaces_is_read(tmp_path):
    """Exporters write ISO-8859-1 files and leave xmlns:xacro on <robot>; neither changes the robot."""
    text = MIXED_ARM.replace('<?xml version="1.0"?>', '<?xml version="1.0" encoding="ISO-8859-1"?>').replace(
        '<robot name="mixed">', '<robot name="mixed" xmlns:xacro="http://www.ros.org/wiki/xacro">').replace(
        '<link name="camera"/>', '<link name="caméra"/>').replace('<child link="camera"/>', '<child link="caméra"/>')
    path = tmp_path / "latin1.urdf"
    path.write_bytes(text.encode("iso-8859-1"))
    assert load_urdf(path) == load_urdf(MIXED_ARM)


def test_a_description_over_the_size_limit_is_refused_before_it_is_read(tmp_path, monkeypatch):
    import armcosim.robot_model.description_file as description_file

    monkeypatch.setattr(description_file, "MAX_DESCRIPTION_BYTES", 1000)   # the limit's logic, on a small file
    path = tmp_path / "big.urdf"
    path.write_text("<robot name='r'>" + " " * 2000 + "</robot>")
    with pytest.raises(RobotDescriptionError, match=r"big\.urdf: 2024 bytes, over the 1000 bytes"):
        load_urdf(path)
    with pytest.raises(RobotDescriptionError, match="URDF text: 2024 characters, over the 1000"):
        load_urdf(path.read_text())
