"""The options of a scenario run, shared by the Python API (armcosim.run), the command line, reproduce
and tune.

Each face turns its arguments into RunOptions once: the scenario (a file or a shipped name), the
overrides as typed values (master.scenario.Override: a --set assignment is read as TOML once, where
the command line parses it; the API's and a sweep's values stay Python values), the simulation
options (--stop, ...), where the FMUs live and whether to build them. RunOptions.check() makes them
the CheckedRun (armcosim.application.checked_run) that every face runs. Below the faces:
armcosim.api and armcosim.cli import this module, and it imports neither.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from armcosim.application.overrides import override
from armcosim.master.scenario import Override, ScenarioError

if TYPE_CHECKING:
    from armcosim.application.checked_run import CheckedRun


@dataclass(frozen=True)
class RunOptions:
    """What a run is asked for, before anything is loaded (None: the scenario's own value)."""

    scenario: str | Path | None = None
    overrides: tuple[Override, ...] = ()       # INSTANCE.PARAMETER or simulation.KEY, typed values
    stop: float | None = None
    step: float | None = None
    algorithm: str | None = None
    record: tuple[str, ...] | None = None      # names or * ? patterns
    output_interval: float | None = None
    fmu_dir: Path | None = None
    build: bool = True                         # build missing or outdated armcosim FMUs first
    native: bool = False                       # our FMUs' native twins instead (armcosim.builder.native_twin)
    # run --robot FILE.urdf [--joints ...] [--name PREFIX]: the robot's default scenario (docs/robots.md)
    robot: Path | None = None
    joints: tuple[str, ...] | None = None
    robot_name: str | None = None
    plant: str | None = None                   # --plant: newton-euler (default) or mujoco
    xacro_args: tuple[tuple[str, str], ...] = ()   # --xacro-arg NAME:=VALUE
    packages: tuple[tuple[str, Path], ...] = ()    # --package NAME=DIR
    # --reference MOTION [--tool LINK] [--limits KEY=VALUE,...]: the robot on a motion (docs/tasks.md)
    reference: Path | None = None
    tool: str | None = None
    limits: tuple[tuple[str, float], ...] = ()
    sensor: tuple[tuple[str, float], ...] | None = None    # --sensor KEY=VALUE,...: the robot's joint sensors

    def reference_table(self) -> dict:
        """The [robot] keys of --reference, --tool, --limits and --sensor (the motion file relative to
        the working directory)."""
        table: dict = {}
        if self.reference is not None:
            table["reference"] = str(Path(self.reference).resolve())
        if self.tool is not None:
            table["tool"] = self.tool
        if self.limits:
            table["limits"] = dict(self.limits)
        if self.sensor is not None:
            table["sensor"] = dict(self.sensor)
        return table

    def all_overrides(self) -> tuple[Override, ...]:
        """The overrides, then stop, step, output_interval, algorithm and record as simulation.KEY."""
        overrides = list(self.overrides)
        for key, value in (("stop_time", self.stop), ("step_size", self.step),
                           ("output_interval", self.output_interval)):
            if value is not None:
                overrides.append(override(f"simulation.{key}", float(value)))
        if self.algorithm:
            overrides.append(override("simulation.algorithm", self.algorithm))
        if self.record:
            overrides.append(override("simulation.record", list(self.record)))
        return tuple(overrides)

    def fmu_directory(self) -> Path:
        """fmu_dir, or the default: fmus/ in an armcosim checkout, else the per-user cache."""
        from armcosim.locations import default_fmu_dir

        return self.fmu_dir if self.fmu_dir is not None else default_fmu_dir()

    def check(self) -> CheckedRun:
        """Load the scenario (resolved once), apply the overrides, check it (once), build our FMUs and
        check their archives: the CheckedRun every face runs."""
        from armcosim.application.checked_run import CheckedRun
        from armcosim.application.scenario_files import load_scenario, scenario_from_data, with_armcosim_settings
        from armcosim.builder.pythonfmu_build import ensure_built
        from armcosim.builder.recipes import RECIPES
        from armcosim.locations import resolve_scenario
        from armcosim.master.toml_input import files_read
        from armcosim.notes import note
        from armcosim.robot_scenario import RobotBases, robot_fmus_placed, robot_run_data

        directory = self.fmu_directory()
        read: list[Path] | None = None      # the scenario files read, for a scenario file (not --robot, not SSP)
        robots = RobotBases()               # base = "robot": a robot's default scenario, its FMUs built below
        if self.native:                     # a plant with no C twin, MuJoCo without libmujoco: exit 2 saying so
            from armcosim.builder.native import NativeBuildError
            from armcosim.builder.robot_native import check_native_plant
            try:
                check_native_plant(self.plant)
            except NativeBuildError as error:
                raise ScenarioError(str(error)) from None
        if self.robot is not None:          # run --robot FILE.urdf: that base alone, named after the file
            if self.scenario is not None:
                raise ScenarioError(f"--robot {str(self.robot)!r} runs the robot's default scenario: give no "
                                    f"SCENARIO ({self.scenario!r}); a scenario file of your own says "
                                    "base = \"robot\" instead")
            named = Path.cwd() / f"{Path(self.robot).stem}.toml"      # names the run; no such file exists
            try:
                scenario = scenario_from_data(robot_run_data(self.robot, self.joints, self.robot_name,
                                                             self.reference_table(), self.plant,
                                                             dict(self.xacro_args), dict(self.packages)),
                                              named, directory, robots.generated, check=False)
            except ScenarioError as error:    # a message names the option, never the file that is not there
                raise ScenarioError(str(error).replace(f"{named}: ", f"--robot {self.robot}: ")) from None
            folder_name = self._folder_name(None)
        elif (path := resolve_scenario(self.scenario)).suffix.lower() == ".ssp":   # an SSP 1.0 package
            from armcosim.interop.ssp_import import load_ssp

            scenario = with_armcosim_settings(load_ssp(path, fmu_dir=directory, step_size=self.step))
            folder_name = self._folder_name(path)
        else:
            with files_read() as read:        # the scenario file and its bases
                scenario = load_scenario(path, fmu_dir=directory, generated=robots.generated, check=False)
            folder_name = self._folder_name(path)
        overrides = self.all_overrides()
        scenario = scenario.with_values(overrides)
        if robots.motions:                  # a robot on a motion: the run reports the task's metrics too
            description, _prefix, motion = robots.motions[-1]
            scenario.task = (description, motion)
        for description, prefix, motion in robots.default_motions:   # the default sine, checked against the efforts
            scenario.default_motion = motion.report(description)
            if motion.sentence(description):
                note(f"{prefix}: {motion.sentence(description)}")
        if self.native:
            from armcosim.builder.native_twin import generated_twins, native_twin

            scenario = native_twin(scenario, directory, generated_twins(robots))
        scenario = robot_fmus_placed(scenario, robots, directory)
        try:
            scenario.check()
        except ScenarioError as error:      # --robot: the message names the option, not a file
            if self.robot is None:
                raise
            raise ScenarioError(str(error).replace(f"{named}: ", f"--robot {self.robot}: ")) from None
        if self.build:
            self._build_robots(robots, scenario, directory)
            from armcosim.builder.native import RECIPES as NATIVE_RECIPES, ensure_native_built
            from armcosim.builder.native_fmi3 import ensure_native_fmi3_built
            from armcosim.builder.fmu_folders import FMI3_FOLDER, FMI3_NATIVE_FOLDER, NATIVE_FOLDER

            for folder, fmi3 in ((directory, False), (directory / FMI3_FOLDER, True)):   # pythonfmu, pythonfmu3
                ours = sorted({spec.fmu.name for spec in scenario.instances.values()
                               if spec.fmu.name in RECIPES and spec.fmu.parent == folder})
                for built, rebuilt in ensure_built(directory, ours, fmi3=fmi3) if ours or not fmi3 else ():
                    if rebuilt:
                        note(f"built: {built}")
            for folder, ensure in ((NATIVE_FOLDER, ensure_native_built), (FMI3_NATIVE_FOLDER, ensure_native_fmi3_built)):
                native = sorted({spec.fmu.name for spec in scenario.instances.values()
                                 if spec.fmu.name in NATIVE_RECIPES and spec.fmu.parent == directory / folder})
                if native:
                    for built, rebuilt in ensure(directory, names=native):
                        if rebuilt:
                            note(f"built: {built}")
        from armcosim.master.archive import check_archive

        for fmu in sorted({spec.fmu for spec in scenario.instances.values() if spec.fmu.is_file()}):
            check_archive(fmu)          # unsafe member names or too big unpacked: refused before any run
        # What the outcome was made of, when that is the scenario files and the FMU files alone (not a
        # robot's description files, meshes and xacro, nor an SSP package's contents).
        inputs = None if read is None or robots.robots else \
            (*read, *sorted({spec.fmu for spec in scenario.instances.values()}))
        return CheckedRun(scenario, folder_name, overrides, inputs)

    def folder_name(self) -> str:
        """The results folder's name before the overrides: the scenario file's name (`X-ssp` for a
        package X.ssp, so that it never shares a folder with X.toml; the description's file name for
        --robot), never a name from inside a file."""
        from armcosim.locations import resolve_scenario

        return self._folder_name(None if self.robot is not None else resolve_scenario(self.scenario))

    def _folder_name(self, path: Path | None) -> str:
        """folder_name() of the resolved scenario file (None: --robot)."""
        from armcosim.locations import safe_folder_name

        native = "-native" if self.native else ""   # on the C twins: beside the Python FMUs' run, not over it
        if self.robot is not None:                  # on another plant (-mujoco): beside the default plant's run
            from armcosim.builder.robot_fmus import DEFAULT_PLANT

            plant = f"-{self.plant}" if self.plant not in (None, DEFAULT_PLANT) else ""
            return safe_folder_name(Path(self.robot).stem.removesuffix(".urdf") + plant + native)
        return safe_folder_name((f"{path.stem}-ssp" if path.suffix.lower() == ".ssp" else path.stem) + native)

    @staticmethod
    def _build_robots(robots, scenario, directory: Path) -> None:
        """The FMUs of the robots the scenario's bases read, those it names (pythonfmu or native)."""
        from armcosim.builder.robot_fmus import ensure_robot_built, robot_file_names, robot_fmu_folder
        from armcosim.builder.fmu_folders import FMI3_FOLDER, FMI3_NATIVE_FOLDER, NATIVE_FOLDER
        from armcosim.notes import note

        named = {spec.fmu for spec in scenario.instances.values()}
        for description, prefix in robots.robots:
            built, folder = [], robot_fmu_folder(directory, description, prefix)   # this description's own
            plant, _ = robots.plants[prefix]
            try:
                for sub, fmi3 in ((".", False), (FMI3_FOLDER, True)):
                    if any(folder / sub / name in named for name in robot_file_names(prefix, plant)):
                        built += ensure_robot_built(folder, description, prefix, hold=True, plant=plant,  # until
                                                    source=robots.source(prefix, directory), fmi3=fmi3)  # the run ends
                for sub, fmi3 in ((NATIVE_FOLDER, False), (FMI3_NATIVE_FOLDER, True)):
                    if any(folder / sub / name in named for name in robot_file_names(prefix, plant)):
                        from armcosim.builder.robot_native import ensure_robot_native_built   # the C twins
                        built += ensure_robot_native_built(folder, description, prefix, hold=True, fmi3=fmi3,
                                                           plant=plant, source=robots.source(prefix, directory))
            except ValueError as error:          # an FMI 3.0 FMU of a robot that cannot have one
                raise ScenarioError(f"{scenario.name}: {error}") from None
            for path, rebuilt in built:
                if rebuilt:
                    note(f"built: {path}")
        for description, prefix in robots.sensors:             # [robot] sensor: its sensor FMU
            from armcosim.builder.robot_fmus import ensure_sensor_built, sensor_file_name

            folder = robot_fmu_folder(directory, description, prefix)
            python = folder / sensor_file_name(prefix)
            natives = ((NATIVE_FOLDER, False), (FMI3_NATIVE_FOLDER, True))   # from the FMI 2.0 pythonfmu FMU
            if python in named or any(folder / sub / python.name in named for sub, _ in natives):
                path, rebuilt = ensure_sensor_built(folder, description, prefix, hold=True)
                if rebuilt:
                    note(f"built: {path}")
            if folder / FMI3_FOLDER / python.name in named:
                path, rebuilt = ensure_sensor_built(folder, description, prefix, hold=True, fmi3=True)
                if rebuilt:
                    note(f"built: {path}")
            for sub, fmi3 in natives:
                if folder / sub / python.name in named:
                    from armcosim.builder.robot_native import sensor_native_built

                    path, rebuilt = sensor_native_built(description, python, folder / sub, hold=True, fmi3=fmi3)
                    if rebuilt:
                        note(f"built: {path}")
        for description, prefix, motion in robots.motions:     # [robot] reference: its trajectory FMU
            from armcosim.builder.robot_fmus import ensure_motion_built, motion_file_name

            folder = robot_fmu_folder(directory, description, prefix)
            python = folder / motion_file_name(prefix, motion.name)
            natives = ((NATIVE_FOLDER, False), (FMI3_NATIVE_FOLDER, True))   # from the FMI 2.0 pythonfmu FMU
            if python in named or any(folder / sub / python.name in named for sub, _ in natives):
                path, rebuilt = ensure_motion_built(folder, description, prefix, motion, hold=True)
                if rebuilt:
                    note(f"built: {path}")
            if folder / FMI3_FOLDER / python.name in named:
                path, rebuilt = ensure_motion_built(folder, description, prefix, motion, hold=True, fmi3=True)
                if rebuilt:
                    note(f"built: {path}")
            for sub, fmi3 in natives:
                if folder / sub / python.name in named:
                    from armcosim.builder.robot_native import motion_native_built

                    path, rebuilt = motion_native_built(motion, python, folder / sub, hold=True, fmi3=fmi3)
                    if rebuilt:
                        note(f"built: {path}")

