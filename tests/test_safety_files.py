"""Adversarial: output goes only where the user said, and armcosim deletes or overwrites
only files it wrote. Packages that name paths, folders holding a user's files, lock files that are
not ours, reproduce's and an SSP run's own folders. Every run is 0.05 s of the paper scenario: the
checks are about files, not about tracking."""
from __future__ import annotations

import os

from pathlib import Path

import pytest

from armcosim.cli.main import build_parser, main
from armcosim.cli.reproduce import output_folder
from armcosim.application.output_folder import LOCK_FILE, OutputFolder
from armcosim.master.result import read_csv
from armcosim.master.scenario import ScenarioError
from safety_helpers import common, hostile_ssp, paper_ssp, system_named, tree  # noqa: F401 - paper_ssp: a fixture
from helpers import fmu_arguments

USER_FILES = {"photo.png": b"\x89PNG my photo", "thesis.pdf": b"%PDF- my thesis", "logo.svg": b"<svg/>",
              "notes.txt": b"mine"}


@pytest.mark.parametrize("name", ["../../x", pytest.param("..", marks=pytest.mark.slow),
                                  pytest.param("/tmp/armcosim-safety-absolute", marks=pytest.mark.slow)])
def test_a_package_never_chooses_where_results_go(tmp_path, fmu_dir, paper_ssp, monkeypatch, capsys, name):
    # The trial: name="../../x" or ".." wrote outside results/ and the second run deleted the figures
    # and result.csv found there. Now the folder comes from the file's name, never from inside it.
    work = tmp_path / "a" / "b" / "work"
    work.mkdir(parents=True)
    for folder in (tmp_path, tmp_path / "a", tmp_path / "a" / "b"):
        for file, data in USER_FILES.items():
            (folder / file).write_bytes(data)
        (folder / "result.csv").write_bytes(b"someone's result")
    hostile_ssp(paper_ssp, work / "pkg.ssp", system_named(name))
    before = tree(tmp_path)
    monkeypatch.chdir(work)
    for _ in range(2):
        # The package's own stop time is STOP (paper_ssp): no override, so the folder is pkg-ssp.
        assert main(["run", "pkg.ssp", *common(fmu_dir, stop=False), "--figures", "none"]) == 0, \
            capsys.readouterr().err
    after = tree(tmp_path)
    new = {path for path in after if path not in before}
    assert new == {"a/b/work/results/pkg-ssp/result.csv", "a/b/work/results/pkg-ssp/run.json",
                   "a/b/work/results/pkg-ssp/index.html", f"a/b/work/results/pkg-ssp/{LOCK_FILE}",
                   f"a/b/work/results/{LOCK_FILE}"}         # results/ lists its link, results/latest
    assert os.readlink(work / "results" / "latest") == "pkg-ssp"
    assert all(after[path] == data for path, data in before.items())       # nothing else changed
    assert not Path("/tmp/armcosim-safety-absolute").exists()
    assert read_csv(work / "results" / "pkg-ssp" / "result.csv").rows == 51      # t_0 .. t_50 at 1 ms


def test_run_x_ssp_and_run_x_get_folders_of_their_own(tmp_path, paper_ssp):
    from armcosim.application.run_options import RunOptions

    toml = tmp_path / "paper.toml"
    toml.write_text("")
    assert RunOptions(scenario=paper_ssp).folder_name() == "paper-ssp"
    assert RunOptions(scenario=toml).folder_name() == "paper"


def test_reproduce_names_its_folder_from_its_inputs():
    parser = build_parser()
    assert output_folder(parser.parse_args(["reproduce"])) == Path("results/reproduction")
    assert output_folder(parser.parse_args(["reproduce", "--stop", "3"])) == Path("results/reproduction__stop_time-3.0")
    assert output_folder(parser.parse_args(["reproduce", "--set", "plant.q0[2]=1"])) == \
        Path("results/reproduction__plant.q0_2-1")
    assert output_folder(parser.parse_args(["reproduce", "--controllers", "4,1"])) == \
        Path("results/reproduction__controllers-1+4")
    assert output_folder(parser.parse_args(["reproduce", "--out", "mine"])) == Path("mine")


def test_a_rerun_deletes_exactly_the_files_of_the_run_before(tmp_path, fmu_dir, monkeypatch, capsys):
    # The trial: a second `run --out DIR` deleted every *.png, *.pdf and *.svg in DIR.
    out = tmp_path / "out"
    out.mkdir()
    for file, data in USER_FILES.items():
        (out / file).write_bytes(data)
    monkeypatch.chdir(tmp_path)
    assert main(["run", *common(fmu_dir), "--out", "out", "--figures", "png"]) == 0
    record = (out / "run.json").read_text()
    figures = sorted(path.name for path in out.glob("*.png") if path.name != "photo.png")
    assert len(figures) == 4 and all(f'"{name}"' in record for name in figures)    # run.json lists them
    capsys.readouterr()
    assert main(["run", *common(fmu_dir), "--out", "out", "--figures", "none"]) == 0
    said = capsys.readouterr().err
    assert all(name in said for name in figures) and "photo.png" not in said
    assert sorted(path.name for path in out.iterdir()) == sorted([LOCK_FILE, "index.html", "result.csv", "run.json",
                                                                  *USER_FILES])
    assert all((out / file).read_bytes() == data for file, data in USER_FILES.items())
    # Without the lock file (its stamps), run.json's list proves nothing: anyone could have written it.
    (out / LOCK_FILE).unlink()
    assert main(["run", *common(fmu_dir), "--out", "out", "--figures", "none"]) == 2
    assert "out/result.csv is not a file of an earlier armcosim run here" in capsys.readouterr().err
    assert all((out / file).read_bytes() == data for file, data in USER_FILES.items())


def test_a_file_of_the_user_under_a_name_armcosim_writes_is_refused_not_overwritten(tmp_path, fmu_dir,
                                                                                     monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    theirs = tmp_path / "theirs"
    theirs.mkdir()
    (theirs / "result.csv").write_bytes(b"someone else's result")
    assert main(["run", *common(fmu_dir), "--out", "theirs", "--figures", "none"]) == 2
    assert f"{theirs.name}/result.csv is not a file of an earlier armcosim run here" in capsys.readouterr().err
    assert sorted(path.name for path in theirs.iterdir()) == ["result.csv"]      # not even a lock file left
    assert (theirs / "result.csv").read_bytes() == b"someone else's result"
    # A file armcosim wrote and the user changed afterwards is the user's now.
    assert main(["run", *common(fmu_dir), "--out", "ours", "--figures", "none"]) == 0
    with (tmp_path / "ours" / "result.csv").open("a") as handle:
        handle.write("my own line\n")
    edited = (tmp_path / "ours" / "result.csv").read_bytes()
    assert main(["run", *common(fmu_dir), "--out", "ours", "--figures", "none"]) == 2
    assert (tmp_path / "ours" / "result.csv").read_bytes() == edited
    # The user's own figure name: refused when this run would draw it, used when it draws none.
    assert main(["run", *common(fmu_dir), "--out", "fig", "--figures", "none"]) == 0
    (tmp_path / "fig" / "tracking.png").write_bytes(b"my tracking figure")
    assert main(["run", *common(fmu_dir), "--out", "fig", "--figures", "png"]) == 2
    assert "fig/tracking.png is not a file of an earlier armcosim run here" in capsys.readouterr().err
    assert main(["run", *common(fmu_dir), "--out", "fig", "--figures", "none"]) == 0
    assert (tmp_path / "fig" / "tracking.png").read_bytes() == b"my tracking figure"


def test_a_lock_file_that_is_not_ours_is_refused(tmp_path):
    (tmp_path / LOCK_FILE).write_text("my own notes, not JSON\n")
    with pytest.raises(ScenarioError, match="is not armcosim's lock file"):
        with OutputFolder(tmp_path, 0, ["runs.csv"]):
            pass
    assert (tmp_path / LOCK_FILE).read_text() == "my own notes, not JSON\n"


def test_a_sweep_folder_keeps_the_users_files_in_runs(tmp_path):
    # The trial: `sweep --out DIR` deleted DIR/runs/ with everything in it. A sweep's folder is an
    # OutputFolder whose names include runs/run_N/result.csv (armcosim.sweeps.runner.run_sweep).
    writes = ["runs.csv", "runs/run_0/result.csv", "runs/run_1/result.csv"]
    (tmp_path / "runs").mkdir()
    (tmp_path / "runs" / "mine.txt").write_text("mine")
    with OutputFolder(tmp_path, 0, writes) as folder:
        for name in writes:
            folder.claim(name).parent.mkdir(parents=True, exist_ok=True)
            (tmp_path / name).write_text("ours")
    with OutputFolder(tmp_path, 0, writes) as folder:
        assert sorted(str(path.relative_to(tmp_path)) for path in folder.removed) == sorted(writes)
    assert sorted(str(path.relative_to(tmp_path)) for path in tmp_path.rglob("*")) == \
        [LOCK_FILE, "runs", "runs/mine.txt"]
    (tmp_path / "runs" / "run_1").mkdir()
    (tmp_path / "runs" / "run_1" / "result.csv").write_text("the user's")
    with pytest.raises(ScenarioError, match="run_1/result.csv is not a file of an earlier armcosim run"):
        with OutputFolder(tmp_path, 0, writes):
            pass
    assert (tmp_path / "runs" / "run_1" / "result.csv").read_text() == "the user's"


@pytest.mark.slow
def test_reproduce_refuses_a_folder_with_a_users_table_before_running(tmp_path, fmu_dir, capsys):
    (tmp_path / "table1.md").write_text("my table")
    assert main(["reproduce", "--stop", "2.5", *fmu_arguments(fmu_dir),
                 "--out", str(tmp_path)]) == 2
    assert "table1.md is not a file of an earlier armcosim run here" in capsys.readouterr().err
    assert sorted(path.name for path in tmp_path.iterdir()) == ["table1.md"]


def test_a_file_named_only_during_the_command_is_refused_when_it_is_not_ours(tmp_path):
    # reproduce names its figures only after its runs: each claim refuses a file armcosim did not write.
    (tmp_path / "fig2_tracking.png").write_bytes(b"my figure")
    with OutputFolder(tmp_path, 0, ["table1.md"]) as folder:
        with pytest.raises(ScenarioError, match="fig2_tracking.png is not a file of an earlier armcosim run"):
            folder.claim("fig2_tracking.png")
        assert folder.claim("table1.md") == tmp_path / "table1.md"
    assert (tmp_path / "fig2_tracking.png").read_bytes() == b"my figure"


def test_export_ssp_replaces_only_a_package_of_its_own(tmp_path, fmu_dir, paper_ssp, capsys):
    """export-ssp over a user's file of the same name exits 2 naming it and leaves it as it was; over
    a package it wrote before it writes the new one (whole: no partial file is left beside it)."""
    users = tmp_path / "paper.ssp"
    users.write_bytes(b"the user's own file, not a zip")
    assert main(["export-ssp", *common(fmu_dir), "-o", str(users)]) == 2
    assert str(users) in capsys.readouterr().err
    assert users.read_bytes() == b"the user's own file, not a zip"

    ours = tmp_path / "again.ssp"
    ours.write_bytes(paper_ssp.read_bytes())
    assert main(["export-ssp", *common(fmu_dir), "-o", str(ours)]) == 0
    assert ours.read_bytes()[:2] == b"PK" and sorted(tmp_path.iterdir()) == [ours, users]


def _forged_lock(folder: Path, names: list[str], stamps: dict | None = None) -> None:
    import json

    (folder / LOCK_FILE).write_text(json.dumps({"pid": 1, "files": names, **({"stamps": stamps} if stamps else {})}))


def test_a_listed_file_behind_a_linked_sub_folder_is_never_deleted(tmp_path):
    # The trial: --out D holding data -> elsewhere and a lock file listing data/photo.png deleted
    # elsewhere/photo.png; with the stamp copied from the real file it must not go either.
    elsewhere, out = tmp_path / "elsewhere", tmp_path / "out"
    elsewhere.mkdir()
    out.mkdir()
    (elsewhere / "photo.png").write_bytes(b"my photo")
    (out / "data").symlink_to(elsewhere, target_is_directory=True)
    status = (elsewhere / "photo.png").stat()
    _forged_lock(out, ["data/photo.png"], {"data/photo.png": [status.st_size, status.st_mtime_ns, status.st_ino]})
    with OutputFolder(out, 0, ["runs.csv"]) as folder:
        assert folder.removed == [] and folder.left_alone == ["data/photo.png"]
        assert "data/photo.png" in folder.left_alone_notice()
    assert (elsewhere / "photo.png").read_bytes() == b"my photo"


def test_a_listed_file_without_the_stamp_armcosim_recorded_is_the_users(tmp_path):
    # A record anyone could have written (no stamps, or wrong ones) proves nothing.
    (tmp_path / "thesis.pdf").write_bytes(b"%PDF- my thesis")
    (tmp_path / "notes.txt").write_bytes(b"mine")
    _forged_lock(tmp_path, ["thesis.pdf", "notes.txt"], {"notes.txt": [4, 0, 0]})
    with OutputFolder(tmp_path, 0, ["runs.csv"]) as folder:
        assert folder.removed == [] and sorted(folder.left_alone) == ["notes.txt", "thesis.pdf"]
    assert (tmp_path / "thesis.pdf").read_bytes() == b"%PDF- my thesis" and (tmp_path / "notes.txt").exists()
    # What armcosim wrote and stamped goes on the next entry, and only that.
    with OutputFolder(tmp_path, 0, ["runs.csv"]) as folder:
        folder.claim("runs.csv").write_text("index\n")
    with OutputFolder(tmp_path, 0, ["runs.csv"]) as folder:
        assert folder.removed == [tmp_path / "runs.csv"]
    assert (tmp_path / "thesis.pdf").exists() and (tmp_path / "notes.txt").exists()


def test_nothing_is_written_through_a_linked_sub_folder(tmp_path):
    # sweep --save-results with a `runs` link: runs/run_0/result.csv would land in the link's target.
    elsewhere, out = tmp_path / "elsewhere", tmp_path / "out"
    elsewhere.mkdir()
    out.mkdir()
    (out / "runs").symlink_to(elsewhere, target_is_directory=True)
    with pytest.raises(ScenarioError, match="runs is a symbolic link"):
        with OutputFolder(out, 0, ["runs.csv", "runs/run_0/result.csv"]):
            pass
    with OutputFolder(out, 0, ["runs.csv"]) as folder:
        with pytest.raises(ScenarioError, match="never through a link"):
            folder.claim("runs/run_1/result.csv")
    assert list(elsewhere.iterdir()) == []
