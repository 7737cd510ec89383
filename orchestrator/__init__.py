"""armcosim: co-simulation of a robust robot controller and a manipulator as FMI 2.0 FMUs.

Subpackages, each importing only those listed before it:
    armcosim.master    the general FMI 2.0 co-simulation master: scenarios, stepping, results (knows no robot)
    armcosim.builder     builds the armcosim FMUs from the model packages' folders
    armcosim.study     the paper's study: metrics, Table 1, figures, report
    armcosim.sweeps    parameter and Monte Carlo sweeps on Dask
    armcosim.tuning    the controller's gains tuned with optuna over Monte Carlo plants (on the sweeps' Dask)
    armcosim.interop   SSP export, describing FMUs for other tools
    armcosim.cli       the `armcosim` command line
The Python API (docs/api.md), loaded on first use so that `import armcosim` stays light:
    armcosim.run(scenario=None, *, set=None, stop=None, step=None, algorithm=None, ...) -> RunResult
    armcosim.load(path) -> RunResult
    armcosim.tune(robot="paper", *, trials=100, samples=20, space=None, ...) -> TuneResult
    armcosim.ScenarioError (input refused before a run), armcosim.CoSimulationError (a run that failed)
The model packages bundled into the FMUs (plain Python, no FMI in their math):
    armcosim.robot_model, armcosim.plant_fmu, armcosim.controller_fmu,
    armcosim.trajectory_fmu, armcosim.fmu_support, armcosim.parameter_table
The shipped robot descriptions (URDF, package data): armcosim.robots
"""
from .fmu_support.release import ARMCOSIM_VERSION as __version__   # written once, where the FMUs read it

_LAZY = {
    "run": "armcosim.api", "load": "armcosim.api", "RunResult": "armcosim.api",
    "tune": "armcosim.tuning.session", "TuneResult": "armcosim.tuning.session",
    "TuneInterrupted": "armcosim.tuning.session", "TuneFailed": "armcosim.tuning.session",
    "ScenarioError": "armcosim.master.scenario", "CoSimulationError": "armcosim.master.cosimulation",
}
__all__ = ["__version__", *_LAZY]


def __getattr__(name: str):
    """The API's names, imported when first used (numpy and fmpy load only then)."""
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'armcosim' has no attribute {name!r}")
