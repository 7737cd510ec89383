"""`armcosim tune` and `armcosim.tune(...)`: check everything, run the trials on Dask, write the files.

Everything that can be refused is refused before the first trial (TuneError, a ScenarioError: exit 2):
the robot or scenario, the space and its ranges against the controller FMU, the draws, K, the trial
count, the output folder (locked while the tune runs: a second tune into it is refused) and the
storage (locked, unreadable, or made for another problem).
"""
from __future__ import annotations

import shlex
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from armcosim.tuning.space import TuneError

if TYPE_CHECKING:           # numpy loads only when a tune runs
    from armcosim.tuning.report import HeldOut

DEFAULT_SPACE = "tune-space"          # scenarios/tune-space.toml
DEFAULT_TRIALS = 100
DEFAULT_SAMPLES = 20
DEFAULT_HELD_OUT = 100
MAX_TRIALS = 100_000


class TuneInterrupted(Exception):
    """A stop signal ended the tune; every finished trial is in the storage (and trials.csv)."""

    def __init__(self, signum: int, finished: int, out_dir: Path) -> None:
        from armcosim.master.interrupt import signal_name

        super().__init__(f"interrupted by {signal_name(signum)}; the {finished} finished trials are kept in the "
                         f"storage (trials.csv in {out_dir}); the same command resumes")
        self.signal = signum


class TuneFailed(RuntimeError):
    """The storage or the Dask scheduler failed during the tune; the trials finished before are in the storage."""


@dataclass
class TuneResult:
    """What a tune found: the best trial's gains and value, and the held-out comparison."""

    best_params: dict[str, float]
    best_value: float
    best_trial: int
    trials: int                          # trials counted in the study (complete or failed)
    added: int                           # of which this call ran
    default: HeldOut                    # the scenario's own gains on the held-out draws
    tuned: HeldOut
    out_dir: Path
    storage: str
    seconds: float

    @property
    def tuned_scenario(self) -> Path:
        return self.out_dir / "tuned.toml"


def robot_options(robot: str | Path, native: bool, stop: float | None, step: float | None,
                  fmu_dir: Path | None, build: bool, joints=None, name: str | None = None,
                  reference: str | Path | None = None, plant: str | None = None):
    """--robot as RunOptions: a robot description (FILE.urdf or a shipped robot that is no scenario)
    runs that robot's default scenario, on --reference MOTION and --plant KIND as `armcosim run --robot`
    does; anything else is a scenario (file or shipped name), which sets its own ([robot] reference, plant)."""
    from armcosim.locations import resolve_scenario, shipped_scenarios
    from armcosim.master.scenario import ScenarioError
    from armcosim.robots import SHIPPED
    from armcosim.application.run_options import RunOptions

    text = str(robot)
    # a shipped robot whose name is also a shipped scenario's (panda: its default scenario) is that
    # scenario, unless --reference or --plant asks for the description on a motion or other physics
    description = text.lower().endswith(".urdf") or (
        text in SHIPPED and not Path(text).is_file()
        and (text not in shipped_scenarios() or reference is not None or plant is not None))
    common = dict(native=native, stop=stop, step=step, fmu_dir=fmu_dir, build=build)
    from armcosim.builder.robot_fmus import PLANTS

    if plant is not None and plant not in PLANTS:
        raise TuneError(f"--plant {plant!r}: choose one of {', '.join(PLANTS)}")
    if description:
        return RunOptions(robot=Path(text), joints=tuple(joints) if joints else None, robot_name=name,
                          reference=Path(reference) if reference is not None else None, plant=plant, **common)
    for option, value in (("--joints", joints), ("--name", name), ("--reference", reference), ("--plant", plant)):
        if value:
            raise TuneError(f"{option} goes with --robot FILE.urdf (a robot description), not a scenario "
                            f"({text!r}); a scenario sets its own in [robot] (docs/tasks.md, docs/robots.md)")
    try:
        resolve_scenario(text)
    except TuneError:
        raise
    except ScenarioError as error:
        raise TuneError(f"--robot {text!r}: not a robot description (FILE.urdf, or a shipped robot: "
                        f"{', '.join(SHIPPED)}) and {error}") from None
    return RunOptions(scenario=text, **common)


def tune(robot: str | Path = "paper", *, native: bool = False, trials: int = DEFAULT_TRIALS,
         samples: int = DEFAULT_SAMPLES, space: str | Path | None = None, workers: int | None = None,
         scheduler: str | None = None, storage: str | None = None, out: str | Path | None = None,
         seed: int = 0, sampler: str = "cmaes", held_out: int = DEFAULT_HELD_OUT, stop: float | None = None,
         step: float | None = None, fmu_dir: str | Path | None = None, build: bool = True,
         show_progress: bool | None = None, reference: str | None = None, plant: str | None = None,
         joints=None, name: str | None = None) -> TuneResult:
    """Tune the controller's gains for `robot` (a scenario, or a robot description); see docs/tuning.md.

    Bad input raises TuneError (an armcosim.ScenarioError) before any trial; a stop signal or Ctrl-C
    raises TuneInterrupted after keeping every finished trial; a storage or scheduler failing during
    the tune raises TuneFailed."""
    arguments = dict(locals())
    from armcosim.builder.fmu_files import release_held

    try:                               # a robot's FMUs are held (a shared lock) until the tune ends
        return _tune(**arguments)
    finally:
        release_held()


def _tune(robot, native, trials, samples, space, workers, scheduler, storage, out, seed, sampler, held_out, stop,
          step, fmu_dir, build, show_progress, reference, plant, joints, name) -> TuneResult:
    from armcosim.locations import RESULTS_DIR, resolve_scenario, safe_folder_name
    from armcosim.master.interrupt import stop_on_signals
    from armcosim.application.output_folder import OutputFolder
    from armcosim.sweeps.runner import SchedulerLost, SweepInterrupted, dask_client, refuse_no_workers
    from armcosim.tuning import report
    from armcosim.tuning.draws import HELD_OUT_FIRST
    from armcosim.tuning.problem import build_problem
    from armcosim.tuning.runner import evaluate_on, run_trials, shared_inputs
    from armcosim.tuning.space import load_space
    from armcosim.tuning.stored_study import StorageDiverged
    from armcosim.tuning.study import SAMPLERS, STORAGE_FILE, default_storage, open_study

    started = time.monotonic()
    for option, value, low, high in (("--trials", trials, 1, MAX_TRIALS), ("--held-out", held_out, 1, 100_000)):
        if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
            raise TuneError(f"{option} {value!r}: must be an integer from {low} to {high}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise TuneError(f"--seed {seed!r}: must be an integer >= 0")
    if sampler not in SAMPLERS:
        raise TuneError(f"--sampler {sampler!r}: choose one of {', '.join(SAMPLERS)}")
    refuse_no_workers(workers)                         # before the storage and the folder are made
    _require_packages()
    from sqlalchemy.exc import SQLAlchemyError       # optuna's storage layer

    options = robot_options(robot, native, stop, step, Path(fmu_dir) if fmu_dir is not None else None, build,
                            joints, name, reference, plant)
    checked = options.check()
    scenario = checked.scenario
    space_file = resolve_scenario(space if space is not None else DEFAULT_SPACE, "tune space file")
    problem = build_problem(str(robot), scenario, load_space(space_file), samples)
    problem.simulation_overrides = {key: float(value) for key, value in (("stop_time", stop), ("step_size", step))
                                    if value is not None}
    if options.robot is not None:
        problem.robot_options = options
    out_dir = Path(out) if out is not None else RESULTS_DIR / f"tune-{safe_folder_name(checked.folder_name)}"
    if storage is None:
        storage = default_storage(out_dir)
        try:
            out_dir.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise TuneError(f"--out {out_dir}: cannot create the output folder: {error.strerror or error}") from None
        database = out_dir / STORAGE_FILE
        if database.is_symlink() or (database.exists() and not database.is_file()):
            raise TuneError(f"--out {out_dir}: {database} is a link or not a file; the study is written only into "
                            "a file of the folder itself (or give --storage URL)")
    # The storage first: one made for another problem is refused before the folder's files are touched.
    stored = open_study(problem, storage, sampler, seed)
    study = stored.study                                # in memory, written through to the storage
    with OutputFolder(out_dir, 1 << 22, report.FILES) as folder:
        if folder.left_alone:
            print(folder.left_alone_notice(), file=sys.stderr)
        with stop_on_signals(), dask_client(workers, scheduler) as client:
            try:
                inputs = shared_inputs(client, problem)       # for the trials and the held-out comparison
                done = run_trials(client, problem, stored, trials, show_progress, inputs)
            except SweepInterrupted as stop_signal:
                _write_trials(folder, study, problem, native)
                raise TuneInterrupted(stop_signal.signal, _counted(study), out_dir) from None
            except (SQLAlchemyError, SchedulerLost, StorageDiverged, OSError) as error:
                raise TuneFailed(f"{problem.source}: the tune stopped: {type(error).__name__}: {error}; the trials "
                                 f"finished before are in {storage} (the same command resumes)") from None
            try:
                best = study.best_trial
            except ValueError:
                _write_trials(folder, study, problem, native)
                raise TuneFailed(f"{problem.source}: no trial succeeded (every one failed: see trials.csv in "
                                f"{out_dir}); narrow the space or check the scenario") from None
            params = dict(best.params)
            draws = problem.draws.held_out(held_out)
            try:
                default = report.held_out(evaluate_on(client, problem, problem.defaults, draws, HELD_OUT_FIRST,
                                                      inputs), held_out, problem)
                tuned = report.held_out(evaluate_on(client, problem, params, draws, HELD_OUT_FIRST, inputs), held_out,
                                        problem)
            except SweepInterrupted as stop_signal:        # the trials are all done: only the report is lost
                _write_trials(folder, study, problem, native)
                raise TuneInterrupted(stop_signal.signal, _counted(study), out_dir) from None
        seconds = time.monotonic() - started
        _write_trials(folder, study, problem, native)
        for figure in report.FIGURES:
            folder.claim(figure)
        report.write_figures(out_dir, study, problem)
        folder.claim("report.md").write_text(report.report_text(problem, study, default, tuned, params, seconds,
                                                                native))
        report.write_page(folder, problem, study, default, tuned, params, seconds, native, tune_command(
            robot, native=native, trials=trials, samples=samples, space=space, seed=seed, sampler=sampler,
            held_out=held_out, stop=stop, step=step, reference=reference, plant=plant, joints=joints, name=name,
            fmu_dir=fmu_dir, storage=None if storage == default_storage(out_dir) else storage, out=out_dir))
    return TuneResult(params, best.value, best.number, done.finished, done.added, default, tuned, out_dir, storage,
                      seconds)


def tune_command(robot, *, out: Path, storage: str | None, **options) -> str:
    """The `armcosim tune` command of these arguments (options as tune()'s; None or False: not given).
    Run again it resumes the folder's study (tune.db): the trials it lacks, then the same files."""
    words = ["armcosim", "tune", str(robot)]
    for key, value in {**options, "storage": storage, "out": out}.items():
        if value is None or value is False:
            continue
        option = "--" + key.replace("_", "-")
        if value is True:
            words.append(option)
        else:
            words += [option, ",".join(map(str, value)) if isinstance(value, (list, tuple)) else str(value)]
    return shlex.join(words)


def _counted(study) -> int:
    from armcosim.tuning.runner import counted

    return counted(study)


def _write_trials(folder, study, problem, native: bool) -> None:
    """trials.csv, and tuned.toml of the best trial so far (if any)."""
    from armcosim.tuning import report

    report.write_trials_csv(folder.claim("trials.csv"), study, problem)
    try:
        best = study.best_trial
    except ValueError:
        return
    folder.claim("tuned.toml").write_text(report.tuned_scenario_text(problem, best.params, best.value, native))


def _require_packages() -> None:
    from importlib.util import find_spec

    missing = [package for module, package in (("optuna", "optuna"), ("cmaes", "cmaes"),
                                               ("distributed", "dask[distributed]"), ("scipy", "scipy"))
               if find_spec(module) is None]
    if missing:
        raise TuneError(f"armcosim tune needs {', '.join(missing)}: pip install 'armcosim[tune]'")
