"""A sweep's tail over columns: the statistics taken once from arrays give the numbers the libraries
give (scipy's periodogram and spearmanr, SALib's RBD-FAST) and those of the former per-outcome loops
bit for bit, so percentiles.csv and sensitivity.csv keep their bytes; the columns hold what the
outcomes hold; the figures' processes draw into the figures they laid out ahead the same PNG bytes
as the sweep's own process draws in one go, and a process that died or failed is told apart."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from armcosim.sweeps.columns import RunColumns
from armcosim.sweeps.montecarlo import SweepStatistics, percentiles
from armcosim.sweeps.outcome import MetricsTable, RunOutcome
from armcosim.sweeps.spec import load_sweep
from armcosim.sweeps.statistics import (first_order_sobol, periodograms, ranks, spearman_of_ranks,
                                        spearman_rho)


@pytest.mark.parametrize("shape", [(100, 1250), (7, 1249), (3, 17), (1, 2500)])
def test_periodograms_are_scipys_bit_for_bit(shape):
    from scipy.signal import periodogram

    rows = np.random.default_rng(len(shape) + shape[-1]).lognormal(size=shape) * 1e-4
    assert np.array_equal(periodograms(rows), periodogram(rows, axis=-1)[1])      # even and odd lengths


def test_first_order_sobol_is_salibs_rbd_fast_bit_for_bit():
    from SALib.analyze import rbd_fast

    rng = np.random.default_rng(4)
    for runs in (41, 300):
        draws = {name: rng.uniform(0, 1, runs) for name in "abc"}
        output = draws["a"] ** 2 + 0.3 * draws["b"] + 0.01 * rng.normal(size=runs)
        found = first_order_sobol(draws, output)
        problem = {"num_vars": 3, "names": list(draws), "bounds": [[0, 1]] * 3}
        salib = rbd_fast.analyze(problem, np.column_stack(list(draws.values())), output,
                                 M=min(10, (runs - 1) // 4, (runs // 2 - 1) // 2), num_resamples=100,
                                 conf_level=0.95, seed=0)
        assert [found[name][0] for name in draws] == [float(v) for v in salib["S1"]]
        assert [found[name][1] for name in draws] == [float(v) for v in salib["S1_conf"]]


def test_spearman_from_ranks_taken_once_is_spearman_rho_bit_for_bit():
    rng = np.random.default_rng(7)
    for trial in range(300):
        runs = int(rng.integers(1, 300))
        x, y = rng.uniform(0, 1, runs), rng.lognormal(size=runs)
        if trial % 3 == 0:
            y = np.round(y, 1)                                 # ties
        if trial % 5 == 0:
            y[: runs // 4] = math.inf                          # never settled: ranks as the largest
        if trial % 11 == 0:
            x = np.ones(runs)                                  # no spread: NaN
        expected, found = spearman_rho(x, y), spearman_of_ranks(ranks(x), ranks(y))
        assert found == expected or (math.isnan(found) and math.isnan(expected)), (trial, found, expected)


def _sweep(tmp_path, samples: int = 30):
    """A Monte Carlo sweep over two controllers and two draws, with made-up outcomes: failed runs, a
    metric with NaN (not taken) and one with inf (never settled) in some runs."""
    path = tmp_path / "s.toml"
    path.write_text(f'[sweep]\nscenario = "x.toml"\nseed = 3\nsamples = {samples}\nerror_bound = 0.05\n'
                    '[grid]\n"controller.variant" = [1, 2]\n'
                    '[random]\n"plant.a" = "uniform(0, 1)"\n"plant.b" = "uniform(0, 1)"\n')
    spec = load_sweep(path)
    names = ["rmse_after_transient[1]", "rmse_after_transient[2]", "settling_time[1]", "m"]
    table = MetricsTable()                   # the rows the sweep's runner keeps its outcomes' metrics in
    outcomes = []
    for run in spec.runs():
        a, b = run.values["plant.a"], run.values["plant.b"]
        if run.index % 13 == 5:
            outcomes.append(RunOutcome(run, error="diverged"))
            continue
        metrics = {"rmse_after_transient[1]": 0.01 * a + 0.001 * b * run.values["controller.variant"],
                   "rmse_after_transient[2]": 0.1 * b if run.index % 7 else math.nan,
                   "settling_time[1]": math.inf if a > 0.8 else 1.0 + a,
                   "m": float(run.index % 4)}
        outcomes.append(RunOutcome(run, metrics=table.add(names, [metrics[name] for name in names])))
    return spec, outcomes, names


def _former_rows(spec, outcomes, metrics):
    """sensitivity.csv's rows and each metric's most influential input as the per-outcome loops took them."""
    groups: dict = {}
    for outcome in outcomes:
        groups.setdefault(outcome.run.values["controller.variant"], []).append(outcome)
    rows = []
    for group, members in groups.items():
        for metric in metrics:
            done = [o for o in members if o.ok and math.isfinite(o.metrics[metric])]
            output = np.array([o.metrics[metric] for o in done], dtype=float)
            draws = {key: np.array([o.run.values[key] for o in done], dtype=float) for key in spec.random}
            sobol = first_order_sobol(draws, output)
            for key in spec.random:
                rows.append([group, metric, key, len(done), spearman_rho(draws[key], output), *sobol[key]])
    influence = {}
    for metric in metrics:
        best = (None, math.nan)
        members = [[o for o in group if o.ok and not math.isnan(o.metrics[metric])] for group in groups.values()]
        for key in spec.random:
            found = [abs(spearman_rho(np.array([o.run.values[key] for o in group]),
                                      np.array([o.metrics[metric] for o in group]))) for group in members if len(group) > 2]
            found = [c for c in found if not math.isnan(c)]
            if found and not (np.mean(found) <= best[1]):
                best = (key, float(np.mean(found)))
        influence[metric] = best
    return rows, influence


def test_the_statistics_over_columns_are_the_per_outcome_ones_bit_for_bit(tmp_path):
    spec, outcomes, metrics = _sweep(tmp_path)
    statistics = SweepStatistics.of(spec, outcomes)
    rows, influence = _former_rows(spec, outcomes, metrics)
    same = lambda a, b: a == b or (isinstance(a, float) and math.isnan(a) and math.isnan(b))  # noqa: E731
    found = statistics.sensitivity_rows(metrics)
    assert len(found) == len(rows) == 2 * 4 * 2
    assert all(same(a, b) for got, want in zip(found, rows) for a, b in zip(got, want)), (found, rows)
    assert {metric: statistics.most_influential(metric) for metric in metrics} == influence
    # the runs each statistic is taken on: finished ones, NaN left out, inf kept for percentiles
    runs = statistics.groups[1]
    finished = [o for o in outcomes if o.ok and o.run.values["controller.variant"] == 1]
    assert percentiles(statistics.finished(runs, "settling_time[1]")) == \
        percentiles(np.array([o.metrics["settling_time[1]"] for o in finished]))
    assert statistics.exceedance(runs, 0.005).exceeding == sum(
        1 for o in outcomes if o.run.values["controller.variant"] == 1 and (
            not o.ok or not (o.metrics["rmse_after_transient[1]"] <= 0.005 and o.metrics["rmse_after_transient[2]"] <= 0.005)))


def test_columns_hold_the_outcomes_values_in_their_order(tmp_path):
    spec, outcomes, metrics = _sweep(tmp_path, samples=5)
    columns = RunColumns.of(outcomes, metrics, label_keys=("controller.variant",))
    assert list(columns.index) == [o.run.index for o in outcomes]
    assert list(columns.ok) == [o.ok for o in outcomes]
    assert list(columns.values["plant.a"]) == [o.run.values["plant.a"] for o in outcomes]
    for metric in metrics:
        assert all(math.isnan(found) if not o.ok or math.isnan(o.metrics[metric]) else found == o.metrics[metric]
                   for found, o in zip(columns.metrics[metric], outcomes))
    assert columns.errors == tuple((o.run.index, o.error) for o in outcomes if not o.ok)
    groups = columns.groups("controller.variant", "base", finished_only=True)
    assert list(groups) == [1, 2]                               # the labels as given: 1, not 1.0
    assert [list(positions) for positions in groups.values()] == [
        [i for i, o in enumerate(outcomes) if o.ok and o.run.values["controller.variant"] == v] for v in (1, 2)]


def _with_every_metric(outcomes: list[RunOutcome]) -> list[RunOutcome]:
    """The outcomes with runs.csv's metrics of two joints, made up from the draws (for the figures)."""
    return [o if not o.ok else RunOutcome(o.run, metrics={
        f"{name}[{joint}]": value for joint in (1, 2) for name, value in (
            ("rmse", 0.01 + o.run.values["plant.a"]), ("rmse_after_transient", 1e-5 * 10 ** (4 * o.run.values["plant.b"])),
            ("settling_time", 1.4 + o.run.values["plant.a"]), ("peak_torque", 200.0), ("observer_error_rms", 0.02),
            ("reaching_time", 1.1), ("observer_settling_time", 0.9))}) for o in outcomes]


@pytest.mark.slow                 # the figures drawn twice, once in two spawned processes: about 8 s
def test_the_figures_process_draws_the_same_figures_as_this_process(tmp_path):
    # The figures' two processes (the sweep's figures, the Monte Carlo ones) get the columns and each
    # metric's most influential input and draw into figures they laid out ahead; the figures they draw
    # must be the bytes this one process draws from the outcomes (Agg draws the same data to the same
    # bytes in any process).
    from armcosim.sweeps import montecarlo
    from armcosim.sweeps.tail_figures import FigureProcess, draw_figures

    spec, outcomes, _ = _sweep(tmp_path, samples=40)
    outcomes = _with_every_metric(outcomes)
    here, there = tmp_path / "here", tmp_path / "there"
    here.mkdir()
    there.mkdir()
    drawn_here = draw_figures(spec, outcomes, here, (1, 2))
    statistics = SweepStatistics.of(spec, outcomes)
    from armcosim.sweeps.ledger import metric_names

    influence = {metric: statistics.most_influential(metric) for metric in metric_names((1, 2))}
    with FigureProcess(spec, (1, 2)) as figures:
        figures.start()
        drawn_there = figures.draw(spec, statistics.columns, there, (1, 2), influence)()
    names = ["rmse_distribution.png", *montecarlo.FIGURE_FILES]
    assert [path.name for path in drawn_here] == [path.name for path in drawn_there] == names
    for name in names:
        assert (here / name).read_bytes() == (there / name).read_bytes(), name


def test_figures_are_drawn_here_when_no_process_can_be_started(tmp_path, monkeypatch):
    # A process limit (the spawn refused): the sweep goes on and its figures are drawn in its own process.
    import multiprocessing.context

    from armcosim.sweeps.tail_figures import FigureProcess

    def refused(*args, **kwargs):
        raise OSError("Resource temporarily unavailable")

    spec, outcomes, _ = _sweep(tmp_path, samples=5)
    monkeypatch.setattr(multiprocessing.context.SpawnProcess, "start", refused)
    columns = RunColumns.of(_with_every_metric(outcomes), label_keys=("controller.variant",))
    spec = dataclasses.replace(spec, error_bound=None)
    with FigureProcess(spec, (1, 2)) as figures:
        figures.start()                                       # refused: no exception, no process
        drawn = figures.draw(spec, columns, tmp_path, (1, 2), None)()
    assert [path.name for path in drawn] == ["rmse_distribution.png"] and drawn[0].stat().st_size > 0

def _influence(spec, outcomes):
    from armcosim.sweeps.ledger import metric_names

    statistics = SweepStatistics.of(spec, outcomes)
    return statistics, {metric: statistics.most_influential(metric) for metric in metric_names((1, 2))}


@pytest.mark.slow                 # the figures drawn twice: about 4 s
def test_figures_laid_out_ahead_are_the_figures_made_in_one_go_bit_for_bit(tmp_path, monkeypatch):
    # The figures' processes lay the figures out while the runs go: ticks made ahead and each figure
    # drawn once empty (sweeps.figures.prepared). Drawn into with the data, they must be the bytes of
    # figures made and drawn in one go, as before the layout was split off (prepared a no-op).
    from armcosim.sweeps import figures, montecarlo_figures
    from armcosim.sweeps.tail_figures import draw_figures

    spec, outcomes, _ = _sweep(tmp_path, samples=60)
    outcomes = _with_every_metric(outcomes)
    statistics, influence = _influence(spec, outcomes)
    ahead, in_one_go = tmp_path / "ahead", tmp_path / "in_one_go"
    ahead.mkdir()
    in_one_go.mkdir()
    drawn = draw_figures(spec, statistics.columns, ahead, (1, 2), influence)
    monkeypatch.setattr(figures, "prepared", lambda *args: None)
    monkeypatch.setattr(montecarlo_figures, "prepared", lambda *args: None)
    draw_figures(spec, statistics.columns, in_one_go, (1, 2), influence)
    assert len(drawn) == 3
    for path in drawn:
        assert path.read_bytes() == (in_one_go / path.name).read_bytes(), path.name


def test_a_figures_process_draws_into_the_figures_it_laid_out(monkeypatch):
    # The layout made while the runs go is the one drawn into (else the drawing after the last run
    # would lay the figures out again, the seconds this process is there to save), once.
    from armcosim.sweeps import tail_figures

    received = []

    class Pipe:
        requests = [("layout", ((1, 2),)), ("draw", ("spec", "columns", "out", (1, 2), None)),
                    ("draw", ("spec", "columns", "out", (1, 2), None)), None]

        def recv(self):
            return self.requests.pop(0)

        def send(self, answer):
            received.append(answer)

    def drawn(kind, spec, columns, out_dir, joints, influence, layouts=None):
        return [f"{kind} {sorted(layouts) if layouts else layouts}"]

    def exit_at_once():
        raise SystemExit(0)

    monkeypatch.setattr(tail_figures, "draw_kind", drawn)
    monkeypatch.setattr(tail_figures, "_exit_at_once", exit_at_once)
    monkeypatch.setattr(tail_figures, "_name_process", lambda name: None)
    monkeypatch.setattr(tail_figures.signal, "signal", lambda *args: None)
    with pytest.raises(SystemExit):
        tail_figures._serve(Pipe(), tail_figures.MONTECARLO)
    assert received == [("ok", ["montecarlo ['montecarlo_distributions.png', 'montecarlo_sensitivity.png']"]),
                        ("ok", ["montecarlo None"])]


@pytest.mark.slow                 # two spawned processes and the figures drawn twice: about 8 s
def test_figures_are_drawn_here_when_their_process_died(tmp_path):
    # A figures' process killed while the runs go (out of memory): its figures are drawn by the sweep's
    # own process at the end, the same bytes; the other process still draws its own.
    from armcosim.sweeps.tail_figures import MONTECARLO, FigureProcess, draw_figures

    spec, outcomes, _ = _sweep(tmp_path, samples=20)
    outcomes = _with_every_metric(outcomes)
    statistics, influence = _influence(spec, outcomes)
    here, there = tmp_path / "here", tmp_path / "there"
    here.mkdir()
    there.mkdir()
    with FigureProcess(spec, (1, 2)) as figures:
        figures.start()
        killed = figures._drawers[MONTECARLO].process
        killed.kill()
        killed.join()
        drawn = figures.draw(spec, statistics.columns, there, (1, 2), influence)()
    expected = draw_figures(spec, statistics.columns, here, (1, 2), influence)
    assert [path.name for path in drawn] == [path.name for path in expected]
    for path in expected:
        assert path.read_bytes() == (there / path.name).read_bytes(), path.name


@pytest.mark.slow                 # two spawned processes: about 4 s
def test_what_drawing_raises_in_a_figures_process_is_raised_in_the_sweeps_process(tmp_path):
    # Columns without the metrics a figure draws: the KeyError of the figures' process, not a silent
    # figure missing from the page.
    from armcosim.sweeps.tail_figures import FigureProcess

    spec, outcomes, _ = _sweep(tmp_path, samples=5)
    columns = RunColumns.of(outcomes, label_keys=("controller.variant",))      # no rmse[1]
    with FigureProcess(spec, (1, 2)) as figures:
        figures.start()
        with pytest.raises(KeyError, match=r"rmse\[1\]"):
            figures.draw(spec, columns, tmp_path, (1, 2), None)()
