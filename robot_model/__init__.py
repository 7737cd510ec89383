"""Any serial manipulator: its description and its rigid-body dynamics, plain Python.

The model and its readers stand apart, as Pinocchio keeps its parsers apart from its Model:
    description.py       RobotDescription, the model every reader builds and every algorithm reads
    urdf_reader.py       load_urdf: a URDF file (or text) into a RobotDescription
    mjcf_reader.py       load_mjcf: an MJCF file, compiled by MuJoCo, into a RobotDescription
    xacro_reader.py      expand_xacro: a xacro file expanded to URDF text (then read by load_urdf)
    description_file.py  bounded reading and the DTD-refusing XML parser the readers share
    rotations.py         3x3 rotations and inertia tensors, as reading and checking need them
    dynamics.py          RNEA, CRBA, forward dynamics; kinematics.py: frames, Jacobian, inverse kinematics
    straight_line.py     a function of floats recorded and written out as straight-line Python (same bits)
    compiled_dynamics.py dynamics.py's per-step functions written out for one description (the FMUs')
    parameters.py        the robot's FMU parameters; joint_labels.py: joint-named variables
    default_motion.py    the default reference and disturbance of any arm, fitted to its motion
    mujoco_model.py      the MJCF a MuJoCo plant loads
No import goes round in a circle (tests/test_layout.py checks it).
"""
