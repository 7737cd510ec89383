"""Every run and sweep folder's index.html, opened in a real headless browser (tests/browser.py:
Chromium driven by Playwright): it loads offline with no console error and no page error, every
image renders (naturalWidth > 0), a name from an input file shows as text and runs nothing, and the
interactive figures draw and answer a choice. The reproduction's page is checked in
tests/test_reproduce.py, on the reproduction those tests share."""
from __future__ import annotations

import json
import shutil

import DyMat
import numpy as np
import pandas as pd
from scipy.io import loadmat

from armcosim.cli.main import EXIT_BAD_INPUT, main
from armcosim.master.cosimulation import Master
from armcosim.master.result import read_csv

from browser import open_page
from helpers import PAPER, fmu_arguments

#: A scenario file name that would run script in a page that did not escape it.
HOSTILE = "<script>alert(2);<img src=x onerror=alert(1)>"
RUN_FIGURES = ("tracking.png", "tracking_error.png", "control_torque.png", "disturbance_estimate.png")


def test_run_page_shows_the_run_and_runs_no_input_text(tmp_path, fmu_dir, capsys):
    scenario = tmp_path / f"{HOSTILE}.toml"
    shutil.copy(PAPER, scenario)
    out = tmp_path / "out"
    assert main(["run", str(scenario), *fmu_arguments(fmu_dir),
                 "--stop", "0.3", "--out", str(out)]) == 0
    assert f"page: {out / 'index.html'}" in capsys.readouterr().out
    record = json.loads((out / "run.json").read_text())
    assert "index.html" in record["files"]                       # armcosim's file: the next run replaces it
    html = (out / "index.html").read_text()
    assert "<img src=x" not in html and "&lt;img src=x onerror=alert(1)&gt;" in html
    page = open_page(out / "index.html")
    assert page.console_errors == [] and page.page_errors == [] and page.dialogs == []
    assert page.requests == []                                   # self-contained: nothing fetched
    assert page.image_widths.keys() == set(RUN_FIGURES) and all(w > 0 for w in page.image_widths.values())
    assert f"armcosim run: {HOSTILE}" in page.text               # shown as text, not markup
    assert "complete" in page.text and "RMSE (rad)" in page.text
    assert f"--set simulation.stop_time=0.3 --out {out}" in page.text     # the command that makes it again
    # The next run there replaces the page it wrote ...
    assert main(["run", str(scenario), *fmu_arguments(fmu_dir),
                 "--stop", "0.2", "--figures", "none", "--out", str(out)]) == 0
    assert "0.2" in (out / "index.html").read_text() and not (out / "tracking.png").exists()


def test_a_users_index_html_is_never_overwritten(tmp_path, fmu_dir, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "index.html").write_text("my notes")
    assert main(["run", "--fmu-dir", str(fmu_dir), "--no-build", "--stop", "0.1", "--out", str(out)]) == EXIT_BAD_INPUT
    assert f"{out / 'index.html'} is not a file of an earlier armcosim run" in capsys.readouterr().err
    assert (out / "index.html").read_text() == "my notes" and not (out / "result.csv").exists()


def test_mat_result_is_the_modelica_layout_that_dymat_reads(tmp_path, fmu_dir):
    common = ["run", *fmu_arguments(fmu_dir), "--stop", "0.2", "--figures", "none"]
    assert main([*common, "--out", str(tmp_path / "csv")]) == 0
    assert main([*common, "--format", "mat", "--out", str(tmp_path / "mat")]) == 0
    expected = read_csv(tmp_path / "csv" / "result.csv")
    mat = DyMat.DyMatFile(str(tmp_path / "mat" / "result.mat"))      # the reader BuildingsPy uses too
    assert set(expected.names) <= set(mat.names())
    for name in expected.names:                 # every digit: MATLAB 4 doubles hold what the CSV's repr holds
        assert np.array_equal(mat.data(name), expected.column(name)), name
        assert np.array_equal(mat.abscissa(name, valuesOnly=True), expected.times), name
    # The parameters the FMUs reported, constant over the run (data_1), as a Modelica tool writes them.
    used = json.loads((tmp_path / "mat" / "run.json").read_text())["scenario"]["instances"]
    assert mat.data("controller.variant").tolist() == [float(used["controller"]["parameters_used"]["variant"])] * 2
    assert mat.description("controller.variant") == "parameter"
    stored = loadmat(tmp_path / "mat" / "result.mat", chars_as_strings=True)   # MATLAB 4, as the Modelica tools write
    assert {"Aclass", "name", "description", "dataInfo", "data_1", "data_2"} <= set(stored)
    assert [text.rstrip() for text in stored["Aclass"]] == ["Atrajectory", "1.1", "", "binTrans"]


MONTE_CARLO = """
[sweep]
scenario = "{paper}"
samples = 3
seed = 7
error_bound = 0.05

[set]
"simulation.stop_time" = 2.2

[grid]
"controller.variant" = [1, 4]

[random]
"plant.q0[1]" = "uniform(-0.3, 0.3)"
"plant.model_error" = "uniform(0.0, 0.3)"
"""


def test_sweep_page_parquet_and_interactive_figures(tmp_path, fmu_dir, paper_scenario, capsys):
    sweep = tmp_path / f"{HOSTILE}.toml"
    sweep.write_text(MONTE_CARLO.format(paper=PAPER.as_posix()))
    out = tmp_path / "out"
    assert main(["sweep", str(sweep), "--fmu-dir", str(fmu_dir), "--no-build", "--out", str(out),
                 "--workers", "2", "--save-results", "--no-progress"]) == 0
    err = capsys.readouterr().err
    assert "Dask dashboard: http://" in err                     # bokeh (the sweep extra) serves it
    runs = pd.read_parquet(out / "runs.parquet")
    # runs.csv's table with its types: the same numbers (inf for never settled), an empty error as ""
    pd.testing.assert_frame_equal(runs.drop(columns="error"), pd.read_csv(out / "runs.csv").drop(columns="error"))
    assert (runs["error"] == "").all()
    assert list(runs["run"]) == list(range(6)) and (runs["outcome"] == "ok").all()
    # results.parquet: every run's rows in one table; a run read alone equals the same run made here.
    row = runs.iloc[5]
    saved = pd.read_parquet(out / "results.parquet", filters=[("run", "==", 5)])
    scenario = paper_scenario.with_overrides(["simulation.stop_time=2.2", f"controller.variant={row['controller.variant']}",
                                              f"plant.q0[1]={float(row['plant.q0[1]'])!r}",
                                              f"plant.model_error={float(row['plant.model_error'])!r}"])
    result = Master(scenario).run()
    assert list(saved.columns) == ["run", "time", *result.names]
    assert np.array_equal(saved["time"].to_numpy(), result.times)
    assert np.array_equal(saved[result.names].to_numpy(), result.values)
    assert len(pd.read_parquet(out / "results.parquet", columns=["run"])) == 6 * 2201

    def choose(page) -> None:             # the scatter plot's lists: another uncertainty, another metric
        page.locator("select").nth(0).select_option("plant.model_error")
        page.locator("select").nth(1).select_option("settling_time[2]")
        page.wait_for_timeout(300)

    page = open_page(out / "index.html", wait_for_bokeh=3, then=choose)
    assert page.console_errors == [] and page.page_errors == [] and page.dialogs == [] and page.requests == []
    assert len(page.image_widths) == 4 and all(width > 0 for width in page.image_widths.values())
    assert page.bokeh_canvases >= 3                 # two ECDFs and the scatter plot drawn
    assert f"armcosim sweep: {HOSTILE}" in page.text and "Probabilistic robustness" in page.text
    assert "6: 6 ok, 0 failed" in page.text
