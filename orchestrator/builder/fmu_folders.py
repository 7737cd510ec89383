"""armcosim's FMU directory: where the builder puts each kind of FMU, and which relative `fmu` paths of a
scenario file mean that directory.

    FMU_DIR/File.fmu                 the pythonfmu FMUs (`armcosim build`)
    FMU_DIR/native/File.fmu          their native C twins (`armcosim build --native`)
    FMU_DIR/fmi3/File.fmu            the FMI 3.0 pythonfmu3 FMUs (`armcosim build --fmi3`)
    FMU_DIR/fmi3/native/File.fmu     the native FMI 3.0 FMUs (`armcosim build --fmi3 --native`)

A robot's FMUs keep the same folders inside the robot's own folder of FMU_DIR (builder.robot_fmus).
The engine knows none of this: the application hands it an FmuDirectory (armcosim.master.scenario)
built from these folders (armcosim.application.scenario_files).
"""
from __future__ import annotations

from pathlib import Path

NATIVE_FOLDER = "native"
FMI3_FOLDER = "fmi3"
FMI3_NATIVE_FOLDER = f"{FMI3_FOLDER}/{NATIVE_FOLDER}"
#: Every folder of the FMU directory that holds FMUs, "." the directory itself: a scenario's relative
#: `fmu` path in one of them is a file of the FMU directory, any other one is beside the scenario file.
FMU_DIR_FOLDERS = tuple(Path(folder) for folder in (".", NATIVE_FOLDER, FMI3_FOLDER, FMI3_NATIVE_FOLDER))
