"""Small robot descriptions for the robot_model tests, written out so each test can bend one element."""
from __future__ import annotations

#: A 3-joint arm with every feature load_urdf folds: a rotated, offset origin, a skewed revolute axis,
#: a prismatic joint, an inertial frame turned by rpy, a link fixed onto a moving one (tool), a
#: massless frame link and a fixed side branch on the base.
MIXED_ARM = """<?xml version="1.0"?>
<robot name="mixed">
  <link name="world"/>
  <link name="base"><inertial><mass value="5"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <link name="camera"/>
  <link name="a">
    <inertial>
      <origin xyz="0.05 -0.02 0.2" rpy="0.3 -0.2 0.7"/>
      <mass value="2.5"/>
      <inertia ixx="0.04" ixy="0.002" ixz="-0.001" iyy="0.05" iyz="0.003" izz="0.02"/>
    </inertial>
  </link>
  <link name="b">
    <inertial>
      <origin xyz="0.01 0.15 -0.03"/>
      <mass value="1.5"/>
      <inertia ixx="0.02" ixy="-0.001" ixz="0.0005" iyy="0.01" iyz="0.001" izz="0.025"/>
    </inertial>
  </link>
  <link name="c">
    <inertial>
      <origin xyz="0.2 0.01 0.02" rpy="0 0.4 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.003" ixy="0" ixz="0.0002" iyy="0.012" iyz="0" izz="0.011"/>
    </inertial>
  </link>
  <link name="tool">
    <inertial>
      <origin xyz="0 0 0.05"/>
      <mass value="0.4"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.0005"/>
    </inertial>
  </link>
  <link name="tip"/>
  <joint name="anchor" type="fixed">
    <parent link="world"/><child link="base"/><origin xyz="0.1 0.2 0.3" rpy="0 0 0.5"/>
  </joint>
  <joint name="camera_mount" type="fixed">
    <parent link="base"/><child link="camera"/><origin xyz="0 0.3 0.1"/>
  </joint>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="a"/>
    <origin xyz="0 0 0.4" rpy="0.1 0.2 -0.3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="50" velocity="2"/>
    <dynamics damping="0.5" friction="0.1"/>
  </joint>
  <joint name="j2" type="prismatic">
    <parent link="a"/><child link="b"/>
    <origin xyz="0.1 0 0.3" rpy="-0.5 0 0.2"/>
    <axis xyz="0.6 0 0.8"/>
    <limit lower="-0.2" upper="0.3" effort="200" velocity="0.5"/>
  </joint>
  <joint name="j3" type="continuous">
    <parent link="b"/><child link="c"/>
    <origin xyz="0 0.25 0" rpy="1.2 0.3 0"/>
    <axis xyz="1 2 2"/>
  </joint>
  <joint name="tool_mount" type="fixed">
    <parent link="c"/><child link="tool"/><origin xyz="0.4 0 0" rpy="0 1.5707963267948966 0"/>
  </joint>
  <joint name="tip_frame" type="fixed">
    <parent link="tool"/><child link="tip"/><origin xyz="0 0 0.1"/>
  </joint>
</robot>
"""


#: What published arm descriptions add to the bare arm (the shape of the Panda with its hand in
#: Franka's and Pinocchio's descriptions): a flange frame written as an <inertial> of mass 0 and a
#: zero tensor, a hand fixed to it, two prismatic fingers on two branches, the second a mimic of
#: the first, and a point-mass tool centre (a zero tensor). Appended to robots/panda.urdf.
PANDA_HAND = """
  <link name="panda_hand">
    <inertial>
      <origin xyz="-0.01 0 0.03" rpy="0 0 0"/>
      <mass value="0.73"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.0025" iyz="0" izz="0.0017"/>
    </inertial>
  </link>
  <link name="panda_leftfinger">
    <inertial>
      <origin xyz="0 0.01 0.02"/><mass value="0.015"/>
      <inertia ixx="2.375e-06" ixy="0" ixz="0" iyy="2.375e-06" iyz="0" izz="7.5e-07"/>
    </inertial>
  </link>
  <link name="panda_rightfinger">
    <inertial>
      <origin xyz="0 -0.01 0.02"/><mass value="0.015"/>
      <inertia ixx="2.375e-06" ixy="0" ixz="0" iyy="2.375e-06" iyz="0" izz="7.5e-07"/>
    </inertial>
  </link>
  <link name="panda_tcp">
    <inertial><mass value="0.05"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
  </link>
  <joint name="panda_hand_joint" type="fixed">
    <parent link="panda_link8"/><child link="panda_hand"/><origin xyz="0 0 0" rpy="0 0 -0.7853981633974483"/>
  </joint>
  <joint name="panda_finger_joint1" type="prismatic">
    <parent link="panda_hand"/><child link="panda_leftfinger"/><origin xyz="0 0 0.0584"/>
    <axis xyz="0 1 0"/><limit effort="20" lower="0.0" upper="0.04" velocity="0.2"/>
  </joint>
  <joint name="panda_finger_joint2" type="prismatic">
    <parent link="panda_hand"/><child link="panda_rightfinger"/><origin xyz="0 0 0.0584"/>
    <axis xyz="0 -1 0"/><limit effort="20" lower="0.0" upper="0.04" velocity="0.2"/>
    <mimic joint="panda_finger_joint1"/>
  </joint>
  <joint name="panda_tcp_joint" type="fixed">
    <parent link="panda_hand"/><child link="panda_tcp"/><origin xyz="0 0 0.1034"/>
  </joint>
</robot>
"""


def panda_with_hand(panda_urdf: str) -> str:
    """robots/panda.urdf with PANDA_HAND, its flange frame written as a zero <inertial>."""
    flange = '<link name="panda_link8"><inertial><origin xyz="0 0 0"/><mass value="0"/>' \
             '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>'
    assert '<link name="panda_link8"/>' in panda_urdf and panda_urdf.rstrip().endswith("</robot>")
    text = panda_urdf.replace('<link name="panda_link8"/>', flange)
    return text.rstrip()[:-len("</robot>")] + PANDA_HAND


def random_chain_urdf(rng, joints: int) -> str:
    """A serial chain of `joints` movable joints of random kinds, origins, axes and bodies, with a
    fixed link (with or without mass) after some of them: a description nobody chose by hand.

    rng is a numpy Generator; each body's principal moments obey the triangle inequality and are
    turned by a random rpy, so every tensor is a physical one.
    """
    def numbers(values) -> str:
        return " ".join(repr(float(x)) for x in values)

    def inertial() -> str:
        a, b = rng.uniform(0.01, 0.1, 2)
        moments = (float(a), float(b), float(rng.uniform(abs(a - b) + 1e-3, a + b)))
        return (f'<inertial><origin xyz="{numbers(rng.uniform(-0.2, 0.2, 3))}" '
                f'rpy="{numbers(rng.uniform(-3.0, 3.0, 3))}"/><mass value="{float(rng.uniform(0.2, 5.0))!r}"/>'
                f'<inertia ixx="{moments[0]!r}" ixy="0" ixz="0" iyy="{moments[1]!r}" iyz="0" '
                f'izz="{moments[2]!r}"/></inertial>')

    parts = ['<robot name="random">', '<link name="l0"/>']
    parent = "l0"
    for i in range(1, joints + 1):
        kind = rng.choice(["revolute", "continuous", "prismatic"])
        limit = '<limit lower="-1" upper="1" effort="10" velocity="1"/>' if kind != "continuous" else ""
        parts.append(f'<link name="l{i}">{inertial()}</link>')
        parts.append(f'<joint name="j{i}" type="{kind}"><parent link="{parent}"/><child link="l{i}"/>'
                     f'<origin xyz="{numbers(rng.uniform(-0.5, 0.5, 3))}" rpy="{numbers(rng.uniform(-3.0, 3.0, 3))}"/>'
                     f'<axis xyz="{numbers(rng.normal(size=3))}"/>{limit}</joint>')
        parent = f"l{i}"
        if rng.random() < 0.4:
            body = inertial() if rng.random() < 0.5 else ""
            parts.append(f'<link name="f{i}">{body}</link>')
            parts.append(f'<joint name="fixed{i}" type="fixed"><parent link="{parent}"/><child link="f{i}"/>'
                         f'<origin xyz="{numbers(rng.uniform(-0.3, 0.3, 3))}" '
                         f'rpy="{numbers(rng.uniform(-3.0, 3.0, 3))}"/></joint>')
            parent = f"f{i}"
    parts.append("</robot>")
    return "\n".join(parts)


#: example-robot-data's arms that are one serial chain over their chosen joints, as their URDF files
#: come (tests/data/example_robot_data, BSD licence, source in SOURCE.md): name -> (file under robots/,
#: the actuated joints or None for every movable one). A whole robot (Baxter, Tiago, TALOS) gives one
#: arm; the Panda's fingers (one a mimic of the other) and the Z1's gripper stay locked where named.
EXAMPLE_ROBOT_ARMS = {
    "ur3": ("ur_description/urdf/ur3_robot.urdf", None),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", None),
    "ur10": ("ur_description/urdf/ur10_robot.urdf", None),
    "kinova": ("kinova_description/robots/kinova.urdf", None),
    "panda": ("panda_description/urdf/panda.urdf", tuple(f"panda_joint{i}" for i in range(1, 8))),
    "z1": ("z1_description/urdf/z1.urdf", tuple(f"joint{i}" for i in range(1, 7))),
    "z1_gripper": ("z1_description/urdf/z1.urdf", None),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", None),
    "so100": ("so_arm_description/urdf/so100.urdf", None),
    "baxter_left": ("baxter_description/urdf/baxter.urdf",
                    ("left_s0", "left_s1", "left_e0", "left_e1", "left_w0", "left_w1", "left_w2")),
    "tiago_arm": ("tiago_description/robots/tiago.urdf", tuple(f"arm_{i}_joint" for i in range(1, 8))),
    "talos_left_arm": ("talos_data/robots/talos_left_arm.urdf", tuple(f"arm_left_{i}_joint" for i in range(2, 8))),
    "double_pendulum": ("double_pendulum_description/urdf/double_pendulum.urdf", None),
    "double_pendulum_continuous": ("double_pendulum_description/urdf/double_pendulum_continuous.urdf", None),
    "double_pendulum_simple": ("double_pendulum_description/urdf/double_pendulum_simple.urdf", None),
}
#: The arms whose URDF states joint damping and friction (xArm7, Z1, Tiago, TALOS: the plant's stiff
#: damping and the controller's nominal friction matter for them).
DAMPED_ARMS = ("z1", "z1_gripper", "xarm7", "tiago_arm", "talos_left_arm")


def example_robot_file(name: str):
    """The URDF file of EXAMPLE_ROBOT_ARMS[name] and its actuated joints."""
    from pathlib import Path

    file, joints = EXAMPLE_ROBOT_ARMS[name]
    return Path(__file__).parent / "data" / "example_robot_data" / "robots" / file, joints
