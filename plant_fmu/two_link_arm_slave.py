"""TwoLinkArm: the paper's true manipulator as an FMI 2.0 co-simulation slave (thin adapter): the
plant slave over the closed-form arm (closed_form_plant), two joints."""
from __future__ import annotations

from .closed_form_plant import ClosedFormKind
from .plant_slave import PlantSlave


class TwoLinkArm(PlantSlave):
    description = ("Two-link manipulator of the FO-NFTSM/AFSMDO paper: true model = nominal textbook "
                   "arm with relative model error, external disturbance, RK4 with torque held")
    position_description = "Joint angle"
    disturbance_description = "True lumped disturbance M0^-1 F_d (diagnostic for the observer)"

    def plant_kind(self) -> ClosedFormKind:
        return ClosedFormKind()
