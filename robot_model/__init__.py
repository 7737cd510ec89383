"""Any serial manipulator: its description read from URDF and its rigid-body dynamics, plain Python."""
