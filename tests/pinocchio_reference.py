"""Pinocchio, a rigid-body library written elsewhere, as the reference for robot_model.

Used by tests/test_robot_dynamics.py and benchmarks/compare_pinocchio.py: the model of the same URDF
text, read by Pinocchio's own parser, with the description's gravity, and the configuration mapping
(Pinocchio keeps a continuous joint as (cos q, sin q)).
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pinocchio

from armcosim.robot_model.description import RobotDescription


def pinocchio_model(urdf_text: str, robot: RobotDescription) -> pinocchio.Model:
    """Pinocchio's model of the text, the joints not in robot locked at 0 (buildReducedModel)."""
    full = pinocchio.buildModelFromXML(urdf_text)
    movable = [full.names[j] for j in range(1, full.njoints)]
    locked = [full.getJointId(name) for name in movable if name not in robot.joint_names]
    model = pinocchio.buildReducedModel(full, locked, pinocchio.neutral(full)) if locked else full
    model.gravity.linear[:] = [0.0, 0.0, -robot.gravity]
    assert [model.names[j] for j in range(1, model.njoints)] == list(robot.joint_names)
    return model


def configuration(model: pinocchio.Model, q: Sequence[float]) -> np.ndarray:
    """Pinocchio's configuration vector for joint positions q."""
    values = []
    for j in range(1, model.njoints):
        values += [math.cos(q[j - 1]), math.sin(q[j - 1])] if model.joints[j].nq == 2 else [q[j - 1]]
    return np.array(values)


def full_mass_matrix(model: pinocchio.Model, data: pinocchio.Data, qp: np.ndarray) -> np.ndarray:
    """M by Pinocchio's CRBA, which fills the upper triangle only."""
    upper = pinocchio.crba(model, data, qp)
    return np.triu(upper) + np.triu(upper, 1).T
