"""What a user meets first: any directory, run names, the Python API, plot, compare, result formats,
describe, validation and suggestions. Every run here is short (0.2 s of the paper scenario)."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import armcosim
from armcosim.cli.main import main
from armcosim.interop.result_files import read_result
from armcosim.locations import run_name, shipped_scenarios
from armcosim.master.result import read_csv
from helpers import CLI, fmu_arguments

STOP = 0.2          # s: 200 steps; every check here is about files and names, not about tracking


def _named(scenario: str, assignments: list[str]) -> str:
    """The run name of --set assignments (each read as `armcosim run` reads it)."""
    from armcosim.master.scenario import Override

    return run_name(scenario, [Override.parse(assignment) for assignment in assignments])


def run_cli(*words: str, cwd: Path, env: dict | None = None) -> subprocess.CompletedProcess:
    """`armcosim WORDS` as a user types it, in cwd (a process of its own, as from a shell)."""
    return subprocess.run([*CLI, *words], cwd=cwd, capture_output=True,
                          text=True, env={**os.environ, "MPLBACKEND": "Agg", **(env or {})}, timeout=300)


def test_shipped_scenarios_run_by_name_from_any_directory(tmp_path, fmu_dir):
    assert {"paper", "robustness"} <= set(shipped_scenarios())
    listed = run_cli("scenarios", cwd=tmp_path)
    assert listed.returncode == 0 and "paper" in listed.stdout and "sweep" in listed.stdout
    done = run_cli("run", "paper", "--stop", str(STOP), "--fmu-dir", str(fmu_dir), "--no-build", "--figures", "none",
                   cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    folder = tmp_path / "results" / "paper__stop_time-0.2"
    assert read_csv(folder / "result.csv").rows == 201            # t_0 .. t_200 at 1 ms
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results"]   # no fmus/ in the user's directory


def test_fmus_go_to_the_user_cache_outside_a_checkout(tmp_path):
    cache = tmp_path / "cache"
    built = run_cli("build", cwd=tmp_path, env={"XDG_CACHE_HOME": str(cache)})
    assert built.returncode == 0, built.stderr
    folder = cache / "armcosim" / "fmus" / armcosim.__version__
    assert sorted(p.name for p in folder.iterdir()) == [      # and each one's build lock
        ".FoNftsmController.fmu.lock", ".SineTrajectory.fmu.lock", ".TwoLinkArm.fmu.lock",
        "FoNftsmController.fmu", "SineTrajectory.fmu", "TwoLinkArm.fmu"]
    assert f"built: {folder}" in built.stdout and not (tmp_path / "fmus").exists()


def test_run_names_tell_overrides_apart_and_a_folder_never_mixes_two_runs(tmp_path, fmu_dir, monkeypatch):
    assert _named("paper", []) == "paper"
    assert _named("paper", ["simulation.stop_time=5.0", 'simulation.algorithm="jacobi"']) == \
        _named("paper", ['simulation.algorithm="jacobi"', "simulation.stop_time=5.0"]) == \
        "paper__algorithm-jacobi__stop_time-5.0"
    assert _named("paper", ["plant.q0[2]=0.5"]) == "paper__plant.q0_2-0.5"
    assert _named("paper", ['simulation.record=["plant.*"]']) != _named("paper", ['simulation.record=["x.*"]'])
    monkeypatch.chdir(tmp_path)
    common = ["--stop", str(STOP), *fmu_arguments(fmu_dir)]
    assert main(["run", *common, "--out", "mine", "--figures", "pdf,png"]) == 0
    assert len(list((tmp_path / "mine").glob("*.png"))) == 4 and len(list((tmp_path / "mine").glob("*.pdf"))) == 4
    (tmp_path / "mine" / "notes.txt").write_text("mine")
    # The second run in the same folder records no tracking signals, so it draws no figures:
    # the first run's figures must be gone, the user's own file stays.
    assert main(["run", *common, "--out", "mine", "--record", "plant.q*", "--format", "mat"]) == 0
    assert sorted(p.name for p in (tmp_path / "mine").iterdir()) == [".armcosim.lock", "index.html", "notes.txt", "result.mat",
                                                                    "run.json"]
    assert json.loads((tmp_path / "mine" / "run.json").read_text())["outcome"]["result_file"] == "result.mat"


FIGURE_NAMES = ["control_torque", "disturbance_estimate", "tracking", "tracking_error"]


def test_figures_option_chooses_the_formats_and_none_runs_without_matplotlib(tmp_path, fmu_dir):
    common = ["run", "--stop", str(STOP), *fmu_arguments(fmu_dir)]
    pdf = run_cli(*common, "--out", "pdf", "--figures", "pdf", cwd=tmp_path)
    assert pdf.returncode == 0, pdf.stderr
    assert sorted(p.name for p in (tmp_path / "pdf").glob("*.p*")) == [f"{name}.pdf" for name in FIGURE_NAMES]
    assert all((tmp_path / "pdf" / f"{name}.pdf").read_bytes()[:5] == b"%PDF-" for name in FIGURE_NAMES)
    # No figures: the table still printed, no figure file, and matplotlib never imported (the run's own
    # process never imports it; with no figure process nothing else does).
    probe = ("import sys; from armcosim.cli.main import main; code = main(sys.argv[1:]); "
             "print('matplotlib imported:', 'matplotlib' in sys.modules); raise SystemExit(code)")
    none = subprocess.run([sys.executable, "-c", probe, *common, "--out", "none", "--figures", "none"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=300)
    assert none.returncode == 0, none.stderr
    assert "RMSE" in none.stdout and "matplotlib imported: False" in none.stdout and "figure:" not in none.stdout
    assert sorted(p.name for p in (tmp_path / "none").iterdir()) == [".armcosim.lock", "index.html", "result.csv", "run.json"]
    # The default draws PNG in a figure process: still nothing of matplotlib in the run's process.
    png = subprocess.run([sys.executable, "-c", probe, *common, "--out", "png"], cwd=tmp_path, capture_output=True,
                         text=True, timeout=300)
    assert png.returncode == 0, png.stderr
    assert "matplotlib imported: False" in png.stdout and png.stdout.count("figure: ") == 4
    bad = run_cli(*common, "--out", "bad", "--figures", "png,svg", cwd=tmp_path)
    assert bad.returncode == 2 and "--figures" in bad.stderr and "'png,svg'" in bad.stderr
    assert "png, pdf, png,pdf or none" in bad.stderr and not (tmp_path / "bad").exists()


def test_record_patterns_output_interval_and_mat_equal_the_csv(tmp_path, fmu_dir, monkeypatch):
    monkeypatch.chdir(tmp_path)
    common = ["--stop", str(STOP), *fmu_arguments(fmu_dir),
              "--record", "plant.q*", "controller.tau[?]", "--output-interval", "0.01", "--figures", "none"]
    assert main(["run", *common, "--out", "csv"]) == 0
    assert main(["run", *common, "--out", "mat", "--format", "mat"]) == 0
    csv_result, mat_result = read_result("csv"), read_result("mat")
    assert csv_result.names == ["plant.q[1]", "plant.q[2]", "controller.tau[1]", "controller.tau[2]"]
    assert np.array_equal(csv_result.times, np.arange(21) * 0.01)    # 0.2 s / 0.01 s + 1 rows, t = k * 0.01
    assert mat_result.names == csv_result.names
    assert np.array_equal(mat_result.times, csv_result.times) and np.array_equal(mat_result.values, csv_result.values)


def test_python_api_result_equals_the_csv_it_writes(tmp_path, fmu_dir, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = armcosim.run("paper", set={"controller.variant": 3}, stop=STOP, fmu_dir=fmu_dir, build=False)
    assert result.run_name == "paper__controller.variant-3__stop_time-0.2"
    path = result.write()
    assert path == Path("results") / result.run_name / "result.csv" and (path.parent / "run.json").is_file()
    table = np.loadtxt(path, delimiter=",", skiprows=1)
    assert np.array_equal(result["plant.q[1]"], table[:, 1 + result.names.index("plant.q[1]")])
    assert np.array_equal(result.time, table[:, 0])
    loaded = armcosim.load(path.parent)
    assert np.array_equal(loaded["controller.tau[2]"], result["controller.tau[2]"])
    metrics = result.metrics()
    assert [m.joint for m in metrics] == [1, 2] and np.isnan(metrics[0].rmse_after_transient)   # no t > 2 s
    assert "n/a: RMSE t>2s: needs samples after t = 2 s; the run ends at t = 0.2 s" in result.metrics_table()
    assert result.plot(["plant.q*"], file=tmp_path / "q.png") is not None and (tmp_path / "q.png").stat().st_size
    with pytest.raises(KeyError, match="did you mean 'plant.q.1.'"):
        result["plant.qq[1]"]
    with pytest.raises(armcosim.ScenarioError, match=r"allowed range \(-1, 1\)"):
        armcosim.run(set={"plant.model_error": 2.0}, stop=STOP, fmu_dir=fmu_dir, build=False)


def test_import_armcosim_is_light():
    loaded = subprocess.run([sys.executable, "-c", "import sys, armcosim; print(sorted(m for m in sys.modules "
                             "if m.split('.')[0] in ('numpy', 'fmpy', 'matplotlib')))"],
                            capture_output=True, text=True, check=True)
    assert loaded.stdout.strip() == "[]"


def test_compare_and_plot_our_runs_and_an_fmpy_csv(tmp_path, fmu_dir):
    # No figures of the runs (their own test is below): compare and plot read result.csv.
    common = ["--stop", str(STOP), "--fmu-dir", str(fmu_dir), "--no-build", "--figures", "none"]
    assert run_cli("run", *common, cwd=tmp_path).returncode == 0
    assert run_cli("run", *common, "--algorithm", "jacobi", cwd=tmp_path).returncode == 0
    a, b = "results/paper__stop_time-0.2", "results/paper__algorithm-jacobi__stop_time-0.2"
    same = run_cli("compare", a, f"{a}/result.csv", cwd=tmp_path)
    assert same.returncode == 0 and "every common signal agrees within 0" in same.stdout
    differ = run_cli("compare", a, b, "--tol", "1e-3", "-o", "overlay.png", cwd=tmp_path)
    assert differ.returncode == 1 and "signals differ by more than 0.001" in differ.stdout
    assert (tmp_path / "overlay.png").read_bytes()[:4] == b"\x89PNG"
    # Jacobi feeds the controller's torque of t_k to the plant one step later: the torques differ.
    assert float(differ.stdout.split("controller.tau[1]")[1].split()[0]) > 1.0
    fmpy_csv = tmp_path / "fmpy.csv"
    script = ("import os, sys; from fmpy import simulate_fmu; from fmpy.util import write_csv; "
              f"write_csv({str(fmpy_csv)!r}, simulate_fmu({str(fmu_dir / 'SineTrajectory.fmu')!r}, "
              "stop_time=0.2, step_size=0.001, output_interval=0.01)); sys.stdout.flush(); os._exit(0)")
    subprocess.run([sys.executable, "-c", script], check=True, timeout=120)
    against = run_cli("compare", str(fmpy_csv), a, "--tol", "1e-12", cwd=tmp_path)
    # The same sine evaluated at the same instants; fmpy's times k * 0.01 and ours k * 0.001 differ in
    # the last bit, which moves the interpolated value by ~1e-15, far below 1e-12.
    assert against.returncode == 0, against.stdout + against.stderr
    assert "6 common signals" in against.stdout and "names paired by variable" in against.stdout
    plotted = run_cli("plot", a, "plant.q*", "controller.tau*", cwd=tmp_path)
    assert plotted.returncode == 0 and "no display" in plotted.stdout
    assert (tmp_path / "paper__stop_time-0.2-plot.png").read_bytes()[:4] == b"\x89PNG"
    assert run_cli("plot", str(fmpy_csv), "-o", "f.svg", cwd=tmp_path).returncode == 0
    missing = run_cli("plot", a, "plant.qq", cwd=tmp_path)
    assert missing.returncode == 2 and "did you mean 'plant.q" in missing.stderr


def test_describe_fits_100_columns_with_numbers_as_people_write_them(fmu_dir, capsys):
    assert main(["describe", str(fmu_dir / "TwoLinkArm.fmu")]) == 0
    text = capsys.readouterr().out
    assert max(len(line) for line in text.splitlines()) <= 100
    assert "5e-324" not in text and "9.800000000000001" not in text and "0.9999999999999999" not in text
    g = next(line for line in text.splitlines() if line.split()[:1] == ["g"])
    assert g.split()[-3:] == ["9.8", "[0,", "inf)"]
    p1 = next(line for line in text.splitlines() if line.split()[:1] == ["p1"])
    assert p1.split()[-2:] == ["(0,", "inf)"]        # declared min 5e-324: the open bound 0


@pytest.mark.parametrize("words, message", [
    (["run", "--band", "-1"], "--band -1.0: the settling band must be a finite number > 0 rad"),
    (["run", "--band", "nan"], "--band nan: the settling band must be a finite number > 0 rad"),
    (["run", "--output-interval", "0.0015"], "must be a whole number of communication steps"),
    (["run", "papr"], "did you mean 'paper'?"),
    (["run", "--set", "plnt.q0[2]=1"], "did you mean 'plant'?"),
    (["run", "--set", "plant.q00[2]=1"], "did you mean 'q0[2]'"),
    (["run", "--record", "plant.zz*"], "record entry 'plant.zz*' matches no output"),
    (["compare", "a", "b", "--tol", "-1"], "--tol -1.0: the tolerance must be a finite number >= 0"),
])
def test_bad_input_is_refused_with_a_suggestion(words, message, fmu_dir, capsys):
    assert main([*words, "--fmu-dir", str(fmu_dir), "--no-build"] if words[0] == "run" else words) == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize("words, message", [
    (["rn"], "did you mean 'run'?"),
    (["run", "--stpo", "1"], "did you mean '--stop'"),
    (["run", "--algorithm", "jacobbi"], "did you mean 'jacobi'?"),
])
def test_mistyped_commands_and_options_get_suggestions(words, message, capsys):
    with pytest.raises(SystemExit) as stop:
        main(words)
    assert stop.value.code == 2 and message in capsys.readouterr().err


def test_fmu_folder_is_the_checkouts_inside_it_and_the_user_cache_elsewhere(tmp_path, monkeypatch):
    from armcosim.locations import default_fmu_dir

    from helpers import ROOT

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    monkeypatch.chdir(ROOT)
    assert default_fmu_dir() == Path("fmus")                      # `armcosim build` in the checkout, as before
    monkeypatch.chdir(ROOT / "docs")
    assert default_fmu_dir() == ROOT / "fmus"
    monkeypatch.chdir(tmp_path)
    assert default_fmu_dir() == tmp_path / "cache" / "armcosim" / "fmus" / armcosim.__version__


def test_a_failed_run_replaces_the_previous_run_and_keeps_its_last_good_point(tmp_path, fmu_dir, monkeypatch):
    monkeypatch.chdir(tmp_path)
    common = ["--stop", str(STOP), *fmu_arguments(fmu_dir), "--out", "run"]     # the second run ends before 0.01 s
    assert main(["run", *common]) == 0
    # A 1e5 N.m offset makes the plant's state diverge within a few steps (tests/test_sweep.py).
    assert main(["run", *common, "--set", "plant.disturbance_offset[2]=1e5", "--output-interval", "0.01"]) == 1
    assert sorted(p.name for p in (tmp_path / "run").iterdir()) == [".armcosim.lock", "index.html", "result.csv", "run.json"]   # no old figures
    partial = read_csv(tmp_path / "run" / "result.csv")
    outcome = json.loads((tmp_path / "run" / "run.json").read_text())["outcome"]
    assert outcome["status"] == "partial" and 0 < outcome["last_time"] < 0.01
    # Row 0 of the 0.01 s grid, then the last good communication point, which lies between two rows.
    assert partial.times.tolist() == [0.0, outcome["last_time"]]
