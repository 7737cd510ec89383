"""armcosim: co-simulation of a robust robot controller and a manipulator as FMI 2.0 FMUs.

Subpackages, each importing only those listed before it:
    armcosim.master    the general FMI 2.0 co-simulation master: scenarios, stepping, results (knows no robot)
    armcosim.build     builds the armcosim FMUs from the model packages' folders
    armcosim.study     the paper's study: metrics, Table 1, figures, report
    armcosim.sweeps    parameter and Monte Carlo sweeps on Dask
    armcosim.interop   SSP export, describing FMUs for other tools
    armcosim.cli       the `armcosim` command line
The model packages bundled into the FMUs (plain Python, no FMI in their math):
    armcosim.arm_model, armcosim.plant_fmu, armcosim.controller_fmu, armcosim.trajectory_fmu, armcosim.fmu_support
"""
__version__ = "0.2.0"
