"""Test helpers: paths, and driving one FMU alone through fmpy's FMI 2.0 calls."""
from __future__ import annotations

import ctypes
import os
import shutil
import sys
from pathlib import Path

import pytest

from fmpy import extract, read_model_description
from fmpy import calloc, free
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, printLogMessage)
from fmpy.logging import addLoggerProxy

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenarios" / "paper.toml"
#: The command line in a fresh interpreter: [*CLI, "run", ...] for subprocess.
CLI = (sys.executable, "-m", "armcosim.cli.main")

#: Fresh processes per bad case of the crash tests (marker `repeated`): 3 in CI, the full count 50 by hand.
REPEATS = int(os.environ.get("ARMCOSIM_REPEATS", "3"))
#: Those processes as two cases of each crash test: the first process in the default run, the other
#: REPEATS - 1 in the slow set (which CI runs too). Each bad case still meets REPEATS fresh processes
#: in CI; the default run pays for one.
FRESH_PROCESSES = [pytest.param(1, id="first-process"),
                   *([pytest.param(REPEATS - 1, id="more-processes", marks=pytest.mark.slow)] if REPEATS > 1 else [])]

#: fmpy's printer, alive for the process (the logger proxy keeps a pointer to it).
_FMPY_PRINTER = fmi2CallbackLoggerTYPE(printLogMessage)


def use_fmpy_printer() -> None:
    """Point fmpy's logger proxy back at fmpy's printer (stdout). The proxy formats an FMI 2.0
    message in C and passes it to the one logger registered last in the process, fmpy's own default
    callbacks included: a test host of ours, or a Master's router, may have been the last."""
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = _FMPY_PRINTER
    addLoggerProxy(ctypes.byref(callbacks))


def fmu_arguments(fmu_dir: Path) -> list[str]:
    """The command line's options for FMUs already built in fmu_dir, run without a progress bar."""
    return ["--fmu-dir", str(fmu_dir), "--no-build", "--no-progress"]


def recording_callbacks(record) -> fmi2CallbackFunctions:
    """FMI 2.0 callbacks whose logger calls record(status, category, text) for every message (text
    already formatted by fmpy's logger proxy, with which they are registered); memory from calloc
    and free. Keep the returned structure alive as long as the instance: it holds the logger."""
    def log(environment, instance, status, category, message) -> None:
        record(status, category.decode("utf-8", "replace"), message.decode("utf-8", "replace"))

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(log)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    addLoggerProxy(ctypes.byref(callbacks))
    return callbacks


class SingleFmu:
    """Instantiate, set parameters, initialise; then set inputs, step and read outputs by name."""

    def __init__(self, path: Path, parameters: dict | None = None, start_time: float = 0.0) -> None:
        self.description = read_model_description(str(path))
        self.variables = {v.name: v for v in self.description.modelVariables}
        self.unzip_dir = extract(str(path))
        self.fmu = FMU2Slave(guid=self.description.guid, unzipDirectory=self.unzip_dir,
                             modelIdentifier=self.description.coSimulation.modelIdentifier,
                             instanceName="under_test")
        self.fmu.instantiate(loggingOn=True)
        for name, value in (parameters or {}).items():
            variable = self.variables[name]
            if variable.type == "Integer":
                self.fmu.setInteger([variable.valueReference], [value])
            else:
                self.fmu.setReal([variable.valueReference], [value])
        self.fmu.setupExperiment(startTime=start_time)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def set(self, **values: float) -> None:
        self.set_values(values)

    def set_values(self, values: dict[str, float]) -> None:
        names = list(values)
        self.fmu.setReal([self.variables[n].valueReference for n in names], [values[n] for n in names])

    def get(self, *names: str) -> list[float]:
        return self.fmu.getReal([self.variables[n].valueReference for n in names])

    def step(self, t: float, h: float) -> None:
        self.fmu.doStep(t, h)

    def close(self) -> None:
        try:
            self.fmu.terminate()
        finally:
            self.fmu.freeInstance()
            shutil.rmtree(self.unzip_dir, ignore_errors=True)

    def __enter__(self) -> SingleFmu:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def user_cache_with(fmu_dir: Path, cache: Path) -> Path:
    """An $XDG_CACHE_HOME whose armcosim FMU folder links to the session's built FMUs, so that a
    command run outside the checkout finds them up to date instead of building into ~/.cache."""
    from armcosim import __version__

    folder = cache / "armcosim" / "fmus" / __version__
    folder.mkdir(parents=True, exist_ok=True)
    for fmu in fmu_dir.glob("*.fmu"):
        if not (folder / fmu.name).exists():
            (folder / fmu.name).symlink_to(fmu)
    return cache


def settings_and_gains(**values):
    """(LawSettings, JointGains) from parameter names as the paper's FMU takes them (variant, a, m1, ...)."""
    from dataclasses import fields

    from armcosim.controller_fmu.gains import JointGains, LawSettings

    settings = {f.name for f in fields(LawSettings)}
    unknown = set(values) - settings - {f.name for f in fields(JointGains)}
    assert not unknown, f"no controller parameter {sorted(unknown)}"
    return (LawSettings(**{k: v for k, v in values.items() if k in settings}),
            JointGains(**{k: v for k, v in values.items() if k not in settings}))


def paper_law(arm, **values):
    """The paper's control law for its two joints, each with the same gains (as its FMU has them)."""
    from armcosim.controller_fmu.control_law import FoNftsmLaw

    settings, gains = settings_and_gains(**values)
    return FoNftsmLaw(settings, arm, (gains, gains))
