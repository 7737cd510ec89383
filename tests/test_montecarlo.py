"""The Monte Carlo study: its statistics on known numbers, the shipped montecarlo sweep checked against
the FMUs and reproducible, and a sweep on the native FMUs giving the Python FMUs' runs.csv byte for byte."""
from __future__ import annotations

import dataclasses
import logging
import math

import numpy as np
import pytest

from armcosim.cli.main import main
from armcosim.locations import resolve_scenario
from armcosim.application.scenario_files import load_scenario
from armcosim.sweeps.montecarlo import (exceedance, montecarlo_table, most_influential, percentiles,
                                        sensitivity_rows, wilson_interval)
from armcosim.sweeps.statistics import clopper_pearson_upper, first_order_sobol, median, spearman_rho
from armcosim.sweeps.outcome import RunOutcome
from armcosim.sweeps.runner import FmuFiles, check_keys, run_one, write_runs_csv
from armcosim.sweeps.spec import SweepError, SweepRun, load_sweep

from helpers import ROOT


@pytest.mark.parametrize("exceeding, runs, low, high", [
    # Wilson score intervals at z = 1.96, from the closed form (Agresti & Coull 1998, table 1 style):
    (0, 10, 0.0, 0.2775),          # 0 of 10: upper z^2 / (n + z^2) = 3.8415 / 13.8415
    (5, 10, 0.2366, 0.7634),       # symmetric about 1/2
    (10, 10, 0.7225, 1.0),         # the mirror of 0 of 10
    # 1 of 2500 by hand: centre (0.0004 + 3.8415 / 5000) / 1.0015366 = 0.0011665, half-width
    # 1.95699 sqrt(1.59936e-7 + 1.53660e-7) = 0.0010959
    (1, 2500, 0.0000706, 0.0022624),
])
def test_wilson_interval_of_known_cases(exceeding, runs, low, high):
    found = wilson_interval(exceeding, runs)
    assert found == pytest.approx((low, high), abs=5e-5 if runs < 100 else 1e-7)   # the digits given


def test_wilson_interval_refuses_counts_outside_the_runs():
    with pytest.raises(ValueError, match="0 <= exceeding <= runs"):
        wilson_interval(3, 2)


def test_percentiles_are_values_of_the_runs_and_keep_infinite_settling_times():
    values = np.array([4.0, 1.0, 3.0, 2.0, math.inf, math.nan])     # NaN: no sample after the transient
    # The empirical distribution of the 5 values: p50 is the 3rd smallest, p95 the largest (inf).
    found = dict(zip((5, 25, 50, 75, 95, 99), percentiles(values)))
    assert found == {5: 1.0, 25: 2.0, 50: 3.0, 75: 4.0, 95: math.inf, 99: math.inf}
    assert all(math.isnan(v) for v in percentiles(np.array([math.nan])))


def test_spearman_rho_of_monotone_and_tied_data():
    x = np.arange(10.0)
    assert spearman_rho(x, x ** 3) == pytest.approx(1.0)
    assert spearman_rho(x, -np.exp(x)) == pytest.approx(-1.0)
    # Ties take their mean rank: Spearman's rho of these is that of ranks (1, 2.5, 2.5, 4) and (1, 2, 3, 4).
    assert spearman_rho(np.array([1.0, 2, 2, 3]), np.arange(4.0)) == pytest.approx(0.9486833, abs=1e-7)
    assert math.isnan(spearman_rho(np.ones(4), x[:4]))


@pytest.mark.parametrize("exceeding, runs, upper", [
    # 0 of n: the exact one-sided bound solves (1 - p)^n = 0.05, p = 1 - 0.05^(1/n) (the "rule of 3": ~3/n)
    (0, 10, 1 - 0.05 ** (1 / 10)), (0, 2500, 1 - 0.05 ** (1 / 2500)),
    # n of n: the bound is 1; 1 of 1: 1 as well (no run below the bound to say otherwise)
    (10, 10, 1.0),
    # 5 of 10, 3 of 400: the p at which P(X <= k) = 0.05 for X ~ Binomial(n, p), by bisection below
    (5, 10, None), (3, 400, None),
])
def test_clopper_pearson_upper_bound_of_known_cases(exceeding, runs, upper):
    if upper is None:               # the definition, from the binomial sums themselves
        low, high = 0.0, 1.0
        for _ in range(60):
            p = (low + high) / 2
            below = sum(math.comb(runs, i) * p ** i * (1 - p) ** (runs - i) for i in range(exceeding + 1))
            low, high = (p, high) if below > 0.05 else (low, p)
        upper = low
    assert clopper_pearson_upper(exceeding, runs) == pytest.approx(upper, abs=1e-9)
    assert clopper_pearson_upper(exceeding, runs) >= wilson_interval(exceeding, runs)[0]


def test_median_is_the_50th_percentile_a_value_of_a_run():
    # one definition everywhere: of 1, 2, 3, 4 the median is 2 (at least half at or below), not 2.5
    assert median([4.0, 1.0, 3.0, 2.0]) == 2.0 == percentiles(np.array([4.0, 1.0, 3.0, 2.0]))[2]
    assert median([1.0, math.inf, math.inf]) == math.inf


def test_first_order_sobol_index_of_a_known_function():
    # Y = a^2 + 0.3 b, a, b, c ~ U(0, 1): Var(a^2) = 4/45, Var(0.3 b) = 0.0075, so S1 = 0.922, 0.078, 0.
    # RBD-FAST on 2,000 draws is within 0.05 of these (its bias and noise at this sample size).
    rng = np.random.default_rng(3)
    draws = {name: rng.uniform(0, 1, 2000) for name in "abc"}
    found = first_order_sobol(draws, draws["a"] ** 2 + 0.3 * draws["b"])
    exact = {"a": (4 / 45) / (4 / 45 + 0.0075), "b": 0.0075 / (4 / 45 + 0.0075), "c": 0.0}
    assert {name: s1 for name, (s1, _) in found.items()} == pytest.approx(exact, abs=0.05)
    assert first_order_sobol(draws, draws["a"] ** 2) == first_order_sobol(draws, draws["a"] ** 2)   # seeded
    assert all(math.isnan(s1) for s1, _ in first_order_sobol({"a": np.arange(6.0)}, np.arange(6.0)).values())


def _outcome(index: int, variant: int, values: dict, errors: tuple[float, float] | None) -> RunOutcome:
    run = SweepRun(index, index, {"controller.variant": variant, **values})
    if errors is None:
        return RunOutcome(run, error="diverged")
    metrics = {f"rmse_after_transient[{j}]": e for j, e in zip((1, 2), errors)}
    return RunOutcome(run, metrics=metrics)


def test_exceedance_counts_either_joint_and_failed_runs(tmp_path):
    outcomes = [_outcome(0, 1, {}, (0.001, 0.002)), _outcome(1, 1, {}, (0.001, 0.02)),
                _outcome(2, 1, {}, (0.02, 0.001)), _outcome(3, 1, {}, None), _outcome(4, 1, {}, (0.01, 0.01))]
    found = exceedance(outcomes, 0.01)             # a run at exactly the bound does not exceed it
    assert (found.runs, found.exceeding) == (5, 3)
    assert (found.low, found.high) == wilson_interval(3, 5)


def test_most_influential_parameter_is_found_within_controllers(tmp_path):
    # The metric follows a within each controller (in opposite directions) and ignores b; the
    # controllers' own levels differ by far more than a moves it, which must not matter.
    path = tmp_path / "s.toml"
    path.write_text('[sweep]\nscenario = "x.toml"\nseed = 1\nsamples = 20\n[grid]\n"controller.variant" = [1, 2]\n'
                    '[random]\n"plant.a" = "uniform(0, 1)"\n"plant.b" = "uniform(0, 1)"\n')
    spec = load_sweep(path)
    outcomes = []
    for run in spec.runs():
        a, variant = run.values["plant.a"], run.values["controller.variant"]
        level = 1.0 if variant == 1 else 1000.0
        outcomes.append(RunOutcome(run, metrics={"m": level + (a if variant == 1 else -a)}))
    key, rho = most_influential(spec, outcomes, "m")
    assert key == "plant.a" and rho == pytest.approx(1.0)
    # sensitivity.csv's rows: within each controller, rho -1 or +1 and S1 near 1 for a, near 0 for b
    rows = {(group, key): (rho, s1) for group, _, key, runs, rho, s1, _ in sensitivity_rows(spec, outcomes, ["m"])}
    assert rows[(1, "plant.a")][0] == pytest.approx(1.0) and rows[(2, "plant.a")][0] == pytest.approx(-1.0)
    assert rows[(1, "plant.a")][1] > 0.8 and rows[(2, "plant.a")][1] > 0.8
    assert abs(rows[(1, "plant.b")][1]) < 0.3 and abs(rows[(2, "plant.b")][1]) < 0.3


def test_the_shipped_montecarlo_sweep_is_checked_and_reproducible(paper_scenario):
    path = resolve_scenario("montecarlo", "sweep")
    spec = load_sweep(path)
    assert (spec.samples, len(spec.runs()), spec.error_bound, spec.seed) == (2500, 10_000, 0.01, 2025)
    check_keys(spec, paper_scenario)           # every varied key is a parameter of the paper's FMUs
    # --samples N: the first N draws whatever N, the same for all four controllers (common random numbers).
    few, more = spec.with_samples(3).runs(), spec.with_samples(5).runs()
    draws = lambda runs, variant: [r.values for r in runs if r.values["controller.variant"] == variant]  # noqa: E731
    assert draws(few, 1) == draws(more, 1)[:3]
    assert [{k: v for k, v in d.items() if k != "controller.variant"} for d in draws(few, 4)] == \
           [{k: v for k, v in d.items() if k != "controller.variant"} for d in draws(few, 1)]
    with pytest.raises(SweepError, match=r"--samples = 0 must be an integer >= 1"):
        spec.with_samples(0)
    with pytest.raises(SweepError, match=r"4 x 30000 samples = 120000 runs"):
        spec.with_samples(30_000)


def test_samples_option_is_refused_before_running(capsys):
    assert main(["sweep", "montecarlo", "--samples", "-1"]) == 2
    assert "--samples = -1 must be an integer >= 1" in capsys.readouterr().err


def test_native_sweep_runs_give_the_python_runs_csv_byte_for_byte(fmu_dir, native_fmu_dir, tmp_path, monkeypatch):
    # run_one silences the FMUs' logger as a worker does (their messages go into the outcome); this
    # process is the test session's, so the logger's state is given back afterwards.
    monkeypatch.setattr(logging.getLogger("armcosim.fmu"), "disabled", False)
    # One Monte Carlo sample per controller, 2.5 s (0.5 s after the transient): each run on the
    # pythonfmu FMUs and on their native twins, as a worker runs it; runs.csv and the summary equal.
    spec = load_sweep(resolve_scenario("montecarlo", "sweep")).with_samples(1)
    written = {}
    for kind in ("python", "native"):
        name = "paper.toml" if kind == "python" else "paper-native.toml"
        base = load_scenario(ROOT / "scenarios" / name, fmu_dir=fmu_dir).with_overrides(["simulation.stop_time=2.5"])
        outcomes = [run_one(base, FmuFiles.of(base), run, spec.band, False) for run in spec.runs()]
        assert all(outcome.ok for outcome in outcomes), [outcome.error for outcome in outcomes]
        written[kind] = (write_runs_csv(tmp_path / kind / "runs.csv", spec, outcomes).read_bytes(),
                         montecarlo_table(spec, outcomes))
    assert written["native"] == written["python"]
    assert len(written["python"][0].splitlines()) == 5


def test_native_twin_swaps_our_fmus_and_refuses_others(paper_scenario, fmu_dir, tmp_path):
    import dataclasses

    from armcosim.builder.native_twin import native_twin
    from armcosim.master.scenario import ScenarioError

    twin = native_twin(paper_scenario, fmu_dir)
    assert {name: spec.fmu for name, spec in twin.instances.items()} == \
        {name: fmu_dir / "native" / spec.fmu.name for name, spec in paper_scenario.instances.items()}
    assert {name: spec.parameters for name, spec in twin.instances.items()} == \
        {name: spec.parameters for name, spec in paper_scenario.instances.items()}
    assert native_twin(twin, fmu_dir) == twin                     # already native: unchanged
    foreign = dataclasses.replace(paper_scenario, instances={
        **paper_scenario.instances,
        "plant": dataclasses.replace(paper_scenario.instances["plant"], fmu=tmp_path / "TwoLinkArm.fmu")})
    with pytest.raises(ScenarioError, match=r"--native: instance 'plant' runs .*TwoLinkArm.fmu, which has no native twin"):
        native_twin(foreign, fmu_dir)


def test_montecarlo_figure_tick_labels_never_overlap(tmp_path):
    # 14 panels side by side: every axis's tick labels, as drawn, must not overlap each other (the
    # log axes spanning one decade or less drew 0.3125 0.315 0.3175 ... into one another).
    from armcosim.sweeps import montecarlo_figures

    path = tmp_path / "s.toml"
    path.write_text('[sweep]\nscenario = "x.toml"\nseed = 1\nsamples = 30\nerror_bound = 0.05\n'
                    '[grid]\n"controller.variant" = [1, 2]\n[random]\n"plant.a" = "uniform(0, 1)"\n')
    spec = load_sweep(path)
    outcomes = []
    for run in spec.runs():
        a = run.values["plant.a"]
        metrics = {f"{name}[{joint}]": value for joint in (1, 2) for name, value in (
            ("rmse", 0.31 + 0.02 * a), ("rmse_after_transient", 1e-5 * 10 ** (4 * a)),
            ("settling_time", 1.399 + 0.001 * a), ("peak_torque", 200 + 150 * a),
            ("observer_error_rms", 0.01 + 0.03 * a), ("reaching_time", 1.124 + 0.006 * a),
            ("observer_settling_time", 0.9 * a))}
        outcomes.append(RunOutcome(run, metrics=metrics))
    drawn = []
    real_savefig = montecarlo_figures.Figure.savefig

    def keep(figure, *args, **options):
        drawn.append(figure)
        return real_savefig(figure, *args, **options)

    montecarlo_figures.Figure.savefig = keep
    try:
        montecarlo_figures.write_montecarlo_figures(spec, outcomes, tmp_path)
    finally:
        montecarlo_figures.Figure.savefig = real_savefig
    assert len(drawn) == 2
    for figure in drawn:
        renderer = figure.canvas.get_renderer()
        for axis in figure.axes:
            for scale in (axis.xaxis, axis.yaxis):
                boxes = [label.get_window_extent(renderer) for label in scale.get_ticklabels()
                         if label.get_visible() and label.get_text()]
                assert len(boxes) >= 2, axis.get_title()
                for first, second in zip(boxes, boxes[1:]):
                    assert not first.overlaps(second), (axis.get_title(), [t.get_text() for t in scale.get_ticklabels()])


def _drawn_outcomes(tmp_path, samples: int):
    """A Monte Carlo sweep file over plant.model_error (drawn) and its outcomes with made-up metrics
    that follow the draw (no co-simulation: these tests are about the figures)."""
    path = tmp_path / "s.toml"
    path.write_text(f'[sweep]\nscenario = "x.toml"\nseed = 1\nsamples = {samples}\nerror_bound = 0.05\n'
                    '[grid]\n"controller.variant" = [1, 2]\n[random]\n"plant.model_error" = "uniform(0, 0.3)"\n')
    spec = load_sweep(path)
    outcomes = []
    for run in spec.runs():
        a = run.values["plant.model_error"]
        metrics = {f"{name}[{joint}]": value for joint in (1, 2) for name, value in (
            ("rmse", 0.01 + a * run.values["controller.variant"]), ("rmse_after_transient", 1e-5 * 10 ** (4 * a)),
            ("settling_time", 1.4 + a), ("peak_torque", 200 + 150 * a), ("observer_error_rms", 0.01 + 0.03 * a),
            ("reaching_time", 1.1 + a), ("observer_settling_time", 0.9 + a))}
        outcomes.append(RunOutcome(run, metrics=metrics))
    return spec, outcomes


def test_a_drawn_model_errors_runs_are_points_and_a_grids_a_median_band(tmp_path):
    # rmse_vs_model_error.png: a model error drawn per sample gives every run its own x, drawn as a point;
    # a model error on a grid keeps its median line and min-max band.
    from matplotlib.collections import PathCollection, PolyCollection

    from armcosim.sweeps import figures

    spec, outcomes = _drawn_outcomes(tmp_path, 12)
    drawn = []
    real_savefig = figures.Figure.savefig

    def keep(figure, *args, **options):
        drawn.append(figure)
        return real_savefig(figure, *args, **options)

    figures.Figure.savefig = keep
    try:
        figures.write_sweep_figures(outcomes, tmp_path, (1, 2))
        gridded = [RunOutcome(dataclasses.replace(o.run, values={**o.run.values, "plant.model_error": 0.1 * (i % 3)}),
                              metrics=o.metrics) for i, o in enumerate(outcomes)]
        figures.write_sweep_figures(gridded, tmp_path, (1, 2))
    finally:
        figures.Figure.savefig = real_savefig
    points, band = drawn[1], drawn[3]                          # each call draws the distribution, then this
    assert "each run a point" in points._suptitle.get_text()
    for axis in points.axes:
        assert sorted(len(c.get_offsets()) for c in axis.collections if isinstance(c, PathCollection)) == [12, 12]
    assert "median, band = min to max" in band._suptitle.get_text()
    for axis in band.axes:
        assert [len(line.get_xdata()) for line in axis.lines] == [3, 3]           # one median per grid value
        assert sum(isinstance(c, PolyCollection) for c in axis.collections) == 2
