"""The one interface of a joint reference, which the trajectory FMUs evaluate: the sine
(sine.SineReference, the paper's and a robot's default) and the table of a lab's motion
(table.TableReference). The C twins: sine_trajectory/sine.c and table_trajectory/table.c behind
TRAJECTORY_EVALUATE of the one model.c."""
from __future__ import annotations

from typing import Protocol

Vector = tuple[float, ...]


class JointReference(Protocol):
    def evaluate(self, t: float) -> tuple[Vector, Vector, Vector]:
        """(q_ref, dq_ref, ddq_ref) at time t, one value per joint each."""
        ...
