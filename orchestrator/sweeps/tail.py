"""What a sweep writes after its last run, besides runs.csv: runs.parquet, the Monte Carlo tables
(percentiles.csv, sensitivity.csv), the figures and index.html.

The finished runs are made into columns once (sweeps.columns) and every statistic is taken from them
once (sweeps.montecarlo.SweepStatistics: the ranks and Spearman rho of each input and metric shared
by the tables, the summary and the figures). The figures are drawn in processes of their own
meanwhile (sweeps.tail_figures), sent the columns and each metric's most influential input first;
the page, which shows them, is made last. While the runs go (from the first finished one), the
figures' processes lay their figures out and a thread imports the libraries the tail needs (scipy's
statistics, SALib, Bokeh, pyarrow: seconds of a core at the end otherwise), with SweepTail.
"""
from __future__ import annotations

import importlib
import threading
from collections.abc import Callable
from pathlib import Path

from armcosim.master.scenario import Scenario
from armcosim.sweeps.columns import RunColumns
from armcosim.sweeps.montecarlo import SweepStatistics
from armcosim.sweeps.outcome import RunOutcome
from armcosim.sweeps.spec import SweepSpec
from armcosim.sweeps.tail_figures import FigureProcess


#: The libraries of every sweep's tail, and those of a Monte Carlo sweep's statistics (sweeps.statistics).
TAIL_MODULES = ("pyarrow.csv", "pyarrow.parquet", "bokeh.plotting", "bokeh.models", "bokeh.embed", "bokeh.resources",
                "armcosim.pages.sweep_page")
STATISTICS_MODULES = ("scipy.stats", "scipy.signal", "scipy.fft", "SALib.analyze.rbd_fast")


class SweepTail:
    """A sweep's tail: prepared while its runs go (prepare(), once the first run finished: the figures'
    processes laying out, the tail's libraries imported in a thread), written after the last (start(), in a
    thread of its own, then wait()). Used as a context manager, which stops the figures' processes."""

    def __init__(self, spec: SweepSpec, joints: tuple[int, ...]) -> None:
        self.spec = spec
        self.figures = FigureProcess(spec, joints)
        self._imports: threading.Thread | None = None
        self._writing: _Job | None = None

    def prepare(self) -> None:
        if self._imports is not None:
            return
        self.figures.start()
        modules = (*TAIL_MODULES, *(STATISTICS_MODULES if self.spec.error_bound is not None else ()))
        self._imports = threading.Thread(target=_import_all, args=(modules,), name="armcosim-tail-imports", daemon=True)
        self._imports.start()

    def start(self, folder, base: Scenario, outcomes: list[RunOutcome], runs_csv: Path, joints: tuple[int, ...],
              command: list[str] | None) -> None:
        """write_tail begun in a thread, once the imports begun by prepare() are done, while the caller's
        thread stops the cluster (seconds of waiting for its processes); wait() waits for it."""
        def write() -> None:
            if self._imports is not None:
                self._imports.join()             # one thread imports a module at a time
            write_tail(folder, self.spec, base, outcomes, runs_csv, joints, self.figures, command)

        self._writing = _Job("armcosim-sweep-tail", write)

    def wait(self) -> None:
        """The tail written: raises what writing it raised."""
        if self._writing is not None:
            self._writing.wait()

    def __enter__(self) -> SweepTail:
        self.figures.__enter__()
        self.figures.launch()                    # named and waiting: its layout comes with prepare()
        return self

    def __exit__(self, *exc) -> None:
        if self._writing is not None:            # never the sweep's folder closed under the tail's writing
            self._writing.join()
        self.figures.__exit__(*exc)


def _import_all(modules: tuple[str, ...]) -> None:
    for module in modules:
        try:
            importlib.import_module(module)
        except ImportError:              # an optional library missing (Bokeh): the tail does without it
            pass


def write_tail(folder, spec: SweepSpec, base: Scenario, outcomes: list[RunOutcome], runs_csv: Path,
               joints: tuple[int, ...], figures: FigureProcess, command: list[str] | None) -> None:
    """runs.parquet (from runs.csv), the tables of a Monte Carlo sweep, the figures (drawn by `figures`)
    and index.html, each claimed in the sweep's OutputFolder. runs.parquet is written in a thread of its
    own meanwhile (pyarrow reads and writes without Python's lock), done before the page lists it."""
    from armcosim.sweeps.columnar import RUNS_FILE, write_runs_parquet
    from armcosim.sweeps.ledger import metric_names
    from armcosim.sweeps.summary import GROUP_KEY

    parquet = _Job("armcosim-runs-parquet", write_runs_parquet, runs_csv, folder.claim(RUNS_FILE))
    metrics = metric_names(joints)
    columns = RunColumns.of(outcomes, metrics, label_keys=(GROUP_KEY,))
    statistics = SweepStatistics(spec, columns)
    influence = ({metric: statistics.most_influential(metric) for metric in metrics}
                 if spec.error_bound is not None else None)
    drawn = figures.draw(spec, columns, folder.path, joints, influence)
    if spec.error_bound is not None:
        from armcosim.sweeps.montecarlo import write_tables

        write_tables(statistics, folder, metrics)
    parquet.wait()
    write_page(folder, spec, base, outcomes, statistics, drawn, command, joints)


class _Job:
    """function(*arguments) run in a thread named `name`; wait() waits for it and raises what it raised."""

    def __init__(self, name: str, function: Callable, *arguments) -> None:
        self._failed: list[BaseException] = []

        def run() -> None:
            try:
                function(*arguments)
            except BaseException as error:  # noqa: BLE001 - raised by wait()
                self._failed.append(error)

        self._thread = threading.Thread(target=run, name=name)
        self._thread.start()

    def join(self) -> None:
        self._thread.join()

    def wait(self) -> None:
        self.join()
        if self._failed:
            raise self._failed.pop()


def write_page(folder, spec: SweepSpec, base: Scenario, outcomes: list[RunOutcome], statistics: SweepStatistics,
               figures: Callable[[], list[Path]], command: list[str] | None, joints: tuple[int, ...]) -> Path:
    """index.html of the sweep folder (armcosim.pages.sweep_page); `figures` gives the PNGs drawn, waited
    for once the rest of the page is made (sweeps.tail_figures)."""
    from armcosim.pages.interactive import interactive_figures
    from armcosim.pages.sweep_page import write_sweep_page
    from armcosim.sweeps.ledger import metric_names
    from armcosim.sweeps.summary import GROUP_KEY, METRIC, summary_table

    montecarlo = None
    if spec.error_bound is not None:
        from armcosim.sweeps.montecarlo import montecarlo_table

        montecarlo = montecarlo_table(spec, statistics, joints)
    failed = sum(not outcome.ok for outcome in outcomes)
    facts = [("sweep", spec.name), ("sweep file", str(spec.source)), ("base scenario", base.name),
             ("runs", f"{len(outcomes)}: {len(outcomes) - failed} ok, {failed} failed"),
             ("each run", f"{base.stop_time - base.start_time:g} s at {base.step_size:g} s, {base.algorithm}"),
             ("varied", ", ".join(spec.varied_keys) or "nothing"),
             ("random draws", ", ".join(f"{key} ~ {law}" for key, law in spec.random.items()) or "none"),
             ("seed", "none" if spec.seed is None else str(spec.seed))]
    if spec.error_bound is not None:
        facts.append(("error bound (rad)", f"{spec.error_bound:g}"))
    inputs = list(spec.random) or [key for key in spec.varied_keys if key != GROUP_KEY]
    columns, groups = statistics.columns, {}
    for group, positions in statistics.groups.items():           # the finished runs' columns per controller
        done = positions[columns.ok[positions]]
        groups[group] = {"run": columns.index[done], **{key: columns.values[key][done] for key in inputs},
                         **{metric: values[done] for metric, values in columns.metrics.items()}}
    interactive = interactive_figures(groups, inputs, metric_names(joints), spec.error_bound,
                                      [f"{METRIC}[{joint}]" for joint in joints])
    return write_sweep_page(folder, f"armcosim sweep: {spec.name}", facts, summary_table(spec, outcomes, joints), montecarlo,
                            interactive, [(o.run.index, o.error) for o in outcomes if not o.ok], figures(),
                            command or ["armcosim", "sweep", str(spec.source)])
