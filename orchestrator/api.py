"""The Python API: `armcosim.run(...)` runs a scenario, `armcosim.load(...)` reads a result file.

    import armcosim
    result = armcosim.run("paper", set={"controller.variant": 3}, stop=5)
    result["plant.q[1]"]            # numpy array, the column of result.csv
    result.time                     # the communication points (s)
    result.metrics()                # per joint: RMSE, settling time, peak torque, observer error
    result.write()                  # results/<run name>/result.csv and run.json
    result.plot(["plant.q*"], file="q.png")

Each co-simulation runs in a child process (armcosim.application.child_run), so the caller's process
never loads an FMU library. See docs/api.md.
"""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING
from collections.abc import Iterable, Mapping

if TYPE_CHECKING:
    import numpy as np

    from armcosim.master.result import Result
    from armcosim.master.scenario import Scenario
    from armcosim.study.metrics import JointMetrics


class RunResult:
    """A recorded result: time, one numpy array per signal, and what produced it (for a run)."""

    def __init__(self, result: Result, scenario: Scenario | bytes | None = None, run_name: str | None = None,
                 parameters_used: dict | None = None, source: Path | None = None) -> None:
        """scenario: the run's Scenario, or it pickled (unpickled, a copy of this result's own, when
        first asked for)."""
        self.result = result
        self._scenario, self._pickled_scenario = (None, scenario) if isinstance(scenario, bytes) else (scenario, None)
        self.run_name = run_name
        self.parameters_used = parameters_used or {}
        self.source = source

    @property
    def scenario(self) -> Scenario | None:
        """The checked Scenario of the run (None for a loaded result)."""
        if self._pickled_scenario is not None:
            import pickle

            self._scenario, self._pickled_scenario = pickle.loads(self._pickled_scenario), None
        return self._scenario

    @scenario.setter
    def scenario(self, scenario: Scenario | None) -> None:
        self._scenario, self._pickled_scenario = scenario, None

    @property
    def names(self) -> list[str]:
        """Every recorded signal, INSTANCE.VARIABLE, in the result file's column order."""
        return list(self.result.names)

    @property
    def time(self) -> np.ndarray:
        return self.result.times

    def __getitem__(self, name: str) -> np.ndarray:
        from armcosim.master.names import did_you_mean

        if name not in self.result.names:
            raise KeyError(f"{name!r} was not recorded{did_you_mean(name, self.result.names)}")
        return self.result.column(name)

    def __contains__(self, name: object) -> bool:
        return name in self.result.names

    def __len__(self) -> int:
        return self.result.rows

    def __repr__(self) -> str:
        what = f"run {self.run_name!r}" if self.run_name else f"{self.source}"
        span = f"t = {self.time[0]:g}..{self.time[-1]:g} s" if len(self) else "no rows"
        return f"<armcosim result of {what}: {len(self.names)} signals, {len(self)} rows, {span}>"

    def metrics(self, band: float = 0.02) -> list[JointMetrics]:
        """Per joint the scenario's [tracking] names (a loaded result: the paper scenario's signals): RMSE,
        RMSE after 2 s, settling time into `band` (inf: not settled, i.e. not inside the band from some
        time to the end for at least SETTLING_DWELL = 1.1 s), peak |tau|, and the observer's error RMS
        after 1 s. NaN where the run has no sample after 2 s (or 1 s): see
        metrics_table(), which says so."""
        from armcosim.study.metrics import PAPER_JOINTS, joint_metrics, tracked_joints
        from armcosim.study.settling_band import check_band

        check_band(band)
        joints = tracked_joints(self.scenario) if self.scenario is not None else PAPER_JOINTS
        if not joints:
            raise KeyError("no tracking metrics: the scenario names no tracked signals ([tracking] joints)")
        try:
            return joint_metrics(self.result, band=band, joints=joints)
        except KeyError as missing:
            raise KeyError(f"no tracking metrics: {missing.args[0]}") from None

    def metrics_table(self, band: float = 0.02) -> str:
        """The table `armcosim run` prints, with a note for every measure that cannot be taken."""
        from armcosim.study.metrics import metrics_table

        return metrics_table(self.metrics(band), float(self.time[-1]), band)

    def write(self, folder: Path | str | None = None, format: str = "csv") -> Path:
        """Write result.csv (or result.mat) and, for a run, run.json into `folder` (default:
        results/<run name>/), replacing a previous run's files there; returns the result file.
        The folder is checked, locked and cleared as `armcosim run` does it (OutputFolder)."""
        from armcosim.application.output_folder import OutputFolder
        from armcosim.application.recorded_run import record_run
        from armcosim.interop.result_files import result_file_name, write_result
        from armcosim.locations import RESULTS_DIR
        from armcosim.master.result import csv_size

        folder = Path(folder) if folder is not None else RESULTS_DIR / (self.run_name or "result")
        name = result_file_name(format)
        with OutputFolder(folder, csv_size(self.result.rows, len(self.result.names)), (name, "run.json"),
                          option="folder") as claimed:
            path = write_result(self.result, claimed.claim(name))
            if self.scenario is not None:
                written, said = record_run(claimed.claim("run.json"), self.scenario, self.parameters_used,
                                           self.result, None, name)
                if not written:
                    raise OSError(said)
        return path

    def plot(self, signals: Iterable[str] | None = None, file: Path | str | None = None):
        """A figure of the signals (names or * ? patterns; default all), one axis per vector; written to
        `file` if given. Returns the matplotlib Figure."""
        from armcosim.interop.result_plot import select_signals, signal_figure

        chosen = select_signals(self.names, [signals] if isinstance(signals, str) else list(signals or []))
        figure = signal_figure([(self.run_name or str(self.source), self.result)], chosen,
                               title=self.run_name or str(self.source or ""))
        if file is not None:
            Path(file).parent.mkdir(parents=True, exist_ok=True)
            figure.savefig(file, dpi=120)
        return figure


def run(scenario: str | Path | None = None, *, set: Mapping[str, object] | Iterable[str] | None = None,
        stop: float | None = None, step: float | None = None, algorithm: str | None = None,
        record: Iterable[str] | None = None, output_interval: float | None = None,
        fmu_dir: Path | str | None = None, build: bool = True) -> RunResult:
    """Run a scenario (a TOML file or a shipped name; default: paper) and return its result.

    set: {"controller.variant": 3, "plant.q0[2]": 0.5} or ["controller.variant=3"], as --set.
    stop, step, algorithm, record, output_interval: as the options of `armcosim run`.
    fmu_dir: where the FMUs live and are built (default as the command line: fmus/ in a checkout,
    else the per-user cache). Bad input raises armcosim.ScenarioError before anything runs (an FMU
    that refuses its parameters at initialisation, l1 <= l2 say, too); a run
    that fails raises armcosim.CoSimulationError, whose .result is the RunResult of the rows recorded
    until then (result["plant.q[1]"], .time, .write() as for a run that finished).
    """
    from armcosim.application.child_run import run_in_child
    from armcosim.application.kept_checks import checked_call
    from armcosim.application.overrides import override
    from armcosim.application.run_options import RunOptions
    from armcosim.builder.fmu_files import release_held
    from armcosim.master.cosimulation import CoSimulationError
    from armcosim.master.scenario import Override, ScenarioError

    if set is None:
        overrides = ()
    elif isinstance(set, Mapping):                      # typed values: set as they are, never as text
        overrides = tuple(override(key, value) for key, value in set.items())
    elif isinstance(set, str):
        overrides = (Override.parse(set),)
    else:
        overrides = tuple(Override.parse(assignment) for assignment in set)
    options = RunOptions(
        scenario=scenario, overrides=overrides, stop=stop, step=step, algorithm=algorithm,
        record=(record,) if isinstance(record, str) else tuple(record) if record is not None else None,
        output_interval=output_interval, fmu_dir=Path(fmu_dir) if fmu_dir is not None else None, build=build)
    try:
        # Every check in this process (a robot's FMUs held, shared lock, until the run ends), kept for
        # the next call of the same arguments while their files are unchanged (application.kept_checks).
        kept = checked_call(options)
        name = kept.checked.run_name                    # the file's name, not the package's
        result, parameters_used = run_in_child(kept.pickled, kept.checked.scenario.name)
    except CoSimulationError as error:                  # its rows as the RunResult a run returns
        if error.stage == "initialisation":             # an FMU refused its inputs before the first step
            raise ScenarioError(str(error)) from None
        error.result = RunResult(error.result, kept.pickled, name)
        raise
    finally:
        release_held()
    return RunResult(result, kept.pickled, name, parameters_used)


def load(path: Path | str) -> RunResult:
    """Read a result file (result.csv, result.mat, any CSV with a time column) or a run folder."""
    from armcosim.interop.result_files import find_result_file, read_result

    return RunResult(read_result(path), source=find_result_file(path))

