"""What goes into each armcosim FMU: the slave class and the model packages it bundles, by name.

Nothing here imports the model packages: the builder finds their folders on disk (they are
installed with armcosim as armcosim.plant_fmu, armcosim.controller_fmu, ...) and copies them.
"""
from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class FmuRecipe:
    """One FMU: its file name, the slave class (module:Class inside the bundled packages), the packages."""

    file_name: str
    slave: str                         # e.g. "plant_fmu.two_link_arm_slave:TwoLinkArm"
    packages: tuple[str, ...]          # model packages copied into the FMU, e.g. ("plant_fmu", "arm_model")
    options: dict[str, bool] = field(default_factory=dict)

    @property
    def model_identifier(self) -> str:
        return self.slave.partition(":")[2]


#: Every slave saves and restores its whole internal state, as JSON (ArmcosimSlave._get_fmu_state).
STATE_OPTIONS = {"canGetAndSetFMUstate": True, "canSerializeFMUstate": True}

RECIPES: dict[str, FmuRecipe] = {recipe.file_name: recipe for recipe in (
    FmuRecipe("TwoLinkArm.fmu", "plant_fmu.two_link_arm_slave:TwoLinkArm",
              ("plant_fmu", "arm_model", "fmu_support"), dict(STATE_OPTIONS)),
    FmuRecipe("FoNftsmController.fmu", "controller_fmu.fo_nftsm_controller_slave:FoNftsmController",
              ("controller_fmu", "arm_model", "fmu_support"),
              {"canHandleVariableCommunicationStepSize": False, **STATE_OPTIONS}),
    FmuRecipe("SineTrajectory.fmu", "trajectory_fmu.sine_trajectory_slave:SineTrajectory",
              ("trajectory_fmu", "fmu_support"), dict(STATE_OPTIONS)),
)}
