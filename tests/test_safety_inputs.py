"""Adversarial: hostile inputs are refused with exit 2, a message and no traceback, in
bounded time and memory; SSP packages and FMUs never reach outside themselves nor fill the disk."""
from __future__ import annotations

import os
import subprocess
import time
import tracemalloc
import zipfile
from pathlib import Path

import pytest

from armcosim.cli.main import main
from armcosim.master.scenario import ScenarioError, load_scenario
from safety_helpers import common, hostile_ssp, paper_ssp  # noqa: F401 - paper_ssp: a fixture
from helpers import CLI, fmu_arguments

ZEROS = 3 << 20            # bytes of a member that compresses to almost nothing


def refused(capsys, words: list[str], *expected: str) -> str:
    """main(words) exits 2 with one error line holding every `expected` text, and no traceback."""
    code = main(words)
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.startswith("error: ") and "Traceback" not in err
    for text in expected:
        assert text in err
    return err


HOSTILE_TOML = {
    "utf16": ("x = 1\n".encode("utf-16"), "is UTF-16 text"),
    "latin1": ('[simulation]\n# caf\xe9\nstop_time = 1.0\n'.encode("latin-1"), "line 2: byte 0xe9 is not UTF-8"),
    "binary": (bytes(range(256)) * 4, "is a binary file"),
    "nested_arrays": (("x = " + "[" * 999 + "]" * 999 + "\n").encode(), "999 levels of nested arrays"),
    "dotted_keys": (("a" + ".a" * 16_000 + " = 1\n").encode(), "16001 parts in one dotted key"),
    "many_keys": ("".join(f"k{i}=1\n" for i in range(11_000)).encode(), "11000 keys"),
    "inline_tables": (("x = " + "{a = " * 40 + "1" + "}" * 40 + "\n").encode(), "40 levels of nested"),
    "oversized": (b"# " + b"x" * (300 * 1024) + b"\n", "more than the 262144 bytes"),
}


@pytest.mark.parametrize("kind", HOSTILE_TOML)
def test_malformed_scenario_and_sweep_files_are_refused_quickly_in_little_memory(tmp_path, capsys, kind):
    data, message = HOSTILE_TOML[kind]
    path = tmp_path / f"{kind}.toml"
    path.write_bytes(data)
    tracemalloc.start()
    started = time.perf_counter()
    try:
        with pytest.raises(ScenarioError, match="^" + str(path).replace(".", r"\.") + ": ") as error:
            load_scenario(path)
        elapsed = time.perf_counter() - started
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert message in str(error.value)
    # The trial: 16,000 dotted keys took 7 s and 1.5 GB. One linear scan of at most 256 KiB stays far
    # below a second and a few MB, even under tracemalloc on a loaded machine (limits 2 s, 16 MB).
    assert elapsed < 2.0 and peak < 16 << 20, (elapsed, peak)
    refused(capsys, ["run", str(path)], message)
    refused(capsys, ["sweep", str(path)], message)


def test_a_hostile_set_value_is_refused(capsys):
    refused(capsys, ["run", "--set", "plant.q0[1]=" + "[" * 999], "999 levels of nested arrays")


def test_an_overlong_file_name_is_refused(tmp_path, fmu_dir, capsys):
    refused(capsys, ["run", "a" * 300 + ".toml"], "File name too long")
    refused(capsys, ["run", *common(fmu_dir), "--out", str(tmp_path / ("b" * 300))],
            "cannot create the output folder: File name too long")


@pytest.mark.slow
def test_an_unencodable_output_path_does_not_crash_the_output(tmp_path, fmu_dir):
    # PYTHONIOENCODING=ascii and a folder name that ascii cannot show: escaped, the run completes.
    completed = subprocess.run([*CLI, "run", *common(fmu_dir), "--figures",
                                "none", "--out", "r\u00e9sultats"], cwd=tmp_path, capture_output=True, text=True,
                               env={**os.environ, "PYTHONIOENCODING": "ascii"}, timeout=300)
    assert completed.returncode == 0 and "Traceback" not in completed.stderr, completed.stderr
    assert "r\\xe9sultats/result.csv" in completed.stdout
    assert (tmp_path / "r\u00e9sultats" / "result.csv").is_file()


SOURCES = {"../../etc/passwd": "points outside the package", "/etc/passwd": "points outside the package",
           "file:///etc/passwd": "points outside the package", "http://example.com/X.fmu": "not a path inside"}


@pytest.mark.parametrize("source", SOURCES)
def test_an_ssp_source_never_points_outside_the_package(tmp_path, fmu_dir, paper_ssp, capsys, source):
    package = hostile_ssp(paper_ssp, tmp_path / "evil.ssp", lambda text: text.replace(
        'source="resources/TwoLinkArm.fmu"', f'source="{source}"'))
    refused(capsys, ["run", str(package), *common(fmu_dir)], f"source {source!r}", SOURCES[source])


def test_ssp_members_with_parent_or_absolute_names_are_refused(tmp_path, fmu_dir, paper_ssp, capsys):
    for name in ("../evil.txt", "/abs/evil.txt"):
        package = hostile_ssp(paper_ssp, tmp_path / "evil.ssp", extra={name: b"x"})
        refused(capsys, ["run", str(package), *common(fmu_dir)], "points outside it")


def test_ssp_attributes_that_are_not_numbers_are_refused(tmp_path, fmu_dir, paper_ssp, capsys):
    package = hostile_ssp(paper_ssp, tmp_path / "half.ssp", lambda text: text.replace(
        'stopTime="0.05"', 'stopTime="half"'))
    refused(capsys, ["run", str(package), "--fmu-dir", str(fmu_dir), "--no-build"],
            "DefaultExperiment stopTime = 'half' is not a finite number")


def test_zip_bombs_are_refused_before_anything_is_written(tmp_path, fmu_dir, paper_ssp, capsys, monkeypatch):
    # The trial's FMU unpacked to 3.2 GiB into TMPDIR. Here the limit is lowered to 3 MiB, above the
    # 2.1 MiB the paper's package unpacks to (0.7 MiB per FMU), and each bomb adds 3 MiB of zeros:
    # both an SSP package and an FMU of a scenario.
    cache = tmp_path / "cache"
    temporary = tmp_path / "tmp"
    temporary.mkdir()
    monkeypatch.setenv("TMPDIR", str(temporary))
    package = hostile_ssp(paper_ssp, tmp_path / "bomb.ssp", extra={"resources/bomb.bin": bytes(ZEROS)})
    refused(capsys, ["run", str(package), "--fmu-dir", str(cache), "--no-build", "--max-unpacked", "3"],
            "unpacks to", "more than the limit of 3.0 MiB", "--max-unpacked")
    bomb = tmp_path / "TwoLinkArm.fmu"
    with zipfile.ZipFile(fmu_dir / "TwoLinkArm.fmu") as source, zipfile.ZipFile(bomb, "w", zipfile.ZIP_DEFLATED) as out:
        for name in source.namelist():
            out.writestr(name, source.read(name))
        out.writestr("resources/bomb.bin", bytes(ZEROS))
    scenario = tmp_path / "bomb.toml"
    scenario.write_text(Path(__file__).resolve().parents[1].joinpath("scenarios", "paper.toml").read_text()
                        .replace('fmu = "TwoLinkArm.fmu"', f'fmu = "{bomb}"'))
    refused(capsys, ["run", str(scenario), *common(fmu_dir), "--max-unpacked", "3"], f"{bomb}: the FMU unpacks to")
    assert not cache.exists() and list(temporary.iterdir()) == []


def test_a_truncated_fmu_in_the_ssp_cache_is_unpacked_again(tmp_path, fmu_dir, paper_ssp, capsys):
    # The trial: an FMU cut short in the cache broke every later run of that SSP.
    cache = tmp_path / "cache"
    words = ["run", str(paper_ssp), *fmu_arguments(cache), "--figures", "none",
             "--out", str(tmp_path / "out")]
    assert main(words) == 0, capsys.readouterr().err
    (cached,) = cache.glob("ssp/paper-*/resources/TwoLinkArm.fmu")
    whole = cached.read_bytes()
    cached.write_bytes(whole[: len(whole) // 2])
    assert main(words) == 0, capsys.readouterr().err
    assert cached.read_bytes() == whole
    assert not [path for path in cache.rglob("*") if path.name.endswith(".part")]


@pytest.mark.slow
def test_a_stop_signal_during_unpacking_leaves_nothing_behind(tmp_path, fmu_dir, paper_ssp):
    # A package whose plant FMU member is 256 MiB of zeros: unpacking it into the cache takes long
    # enough to be interrupted. SIGTERM then ends the command at once (143), with no partial file.
    package = hostile_ssp(paper_ssp, tmp_path / "big.ssp", replace={"resources/TwoLinkArm.fmu": bytes(256 << 20)})
    cache = tmp_path / "cache"
    process = subprocess.Popen([*CLI, "run", str(package), "--fmu-dir",
                                str(cache), "--no-build", "--out", str(tmp_path / "out")],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               env={**os.environ, "TMPDIR": str(tmp_path)})
    deadline = time.monotonic() + 120
    while not list(cache.rglob(".TwoLinkArm.fmu.*.part")) and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.005)
    process.send_signal(15)
    out, err = process.communicate(timeout=120)
    assert process.returncode == 143, err
    assert err.strip() == "interrupted by SIGTERM"
    # No partial file; an FMU unpacked whole before the signal stays, equal to the package's member.
    assert not list(cache.rglob("*.part"))
    with zipfile.ZipFile(package) as archive:
        for path in (path for path in cache.rglob("*") if path.is_file()):
            assert path.read_bytes() == archive.read(f"resources/{path.name}")
    assert not (tmp_path / "out").exists()
    assert [path.name for path in tmp_path.iterdir() if path.name.startswith("armcosim-session-")] == []


def test_a_failed_unpacking_names_the_file_and_the_disk_and_leaves_no_temporary_folder(tmp_path, fmu_dir, capsys,
                                                                                       monkeypatch):
    # The trial: a failed write of an FMU's binary blamed the controller "in set-up", and the
    # temporary folder of the failed extraction stayed. Here the disk says it has 1000 bytes free.
    import shutil
    import tempfile
    import types

    import armcosim.master.archive as archive

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    full = types.SimpleNamespace(rmtree=shutil.rmtree, disk_usage=lambda folder: shutil.disk_usage(folder)._replace(
        free=1000))
    monkeypatch.setattr(archive, "shutil", full)           # the disk of the unpacking only
    assert main(["run", *common(fmu_dir), "--figures", "none", "--out", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    import zipfile

    with zipfile.ZipFile(fmu_dir / "FoNftsmController.fmu") as fmu:       # what unpacking it writes
        needed = sum(member.file_size for member in fmu.infolist()) / (1 << 20)
    assert f"error: unpacking {fmu_dir / 'FoNftsmController.fmu'} needs {needed:.1f} MiB, only 0.0 MiB free in " in err
    assert "failed in set-up" not in err and "Traceback" not in err
    assert list((tmp_path / "tmp").iterdir()) == []


def test_a_failed_mat_write_names_the_file_and_run_json_names_no_missing_file(tmp_path, fmu_dir, capsys,
                                                                               monkeypatch):
    # The trial: a MAT write failure left run.json naming a result.mat that does not exist.
    import json

    import armcosim.interop.result_files as result_files

    def full_disk(result, path, parameters=None):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(result_files, "write_mat", full_disk)
    out = tmp_path / "out"
    assert main(["run", *common(fmu_dir), "--format", "mat", "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert f"error: writing {out / 'result.mat'} failed: No space left on device" in err and "Traceback" not in err
    record = json.loads((out / "run.json").read_text())
    assert record["outcome"]["result_file"] is None and record["outcome"]["status"] == "partial"
    assert "result.mat" not in record["files"] and all((out / name).is_file() for name in record["files"])
