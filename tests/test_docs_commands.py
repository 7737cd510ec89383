"""Every command block of README.md and docs/*.md runs as written from a fresh directory outside the
checkout, and what a page says it prints is what it prints (the marks: tests/docs_blocks.py and
docs/testing.md). A page's blocks run in order in one directory, as a reader follows the page; a
page with a block marked slow runs in the slow test run. The README's sh block and Python example
are run by tests/test_readme.py (with their own checks), its set-up blocks are CI's own steps
(.ci/run), so the README is left to it here."""
from __future__ import annotations

import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from docs_blocks import MARKS, PAGES, ROOT, Block, blocks, missing_lines, outputs_of
from helpers import user_cache_with

DOCS = [page for page in PAGES if page.name != "README.md"]
# how a line of commands starts (an output block may start with the word armcosim, as a benchmark's title)
COMMAND_LINE = re.compile(r"^(armcosim (build|scenarios|run|plot|compare|export-ssp|describe|reproduce|sweep|tune|-)"
                          r"|pip install |python3? |fmpy |dask |cc |unzip |pytest|[A-Z_]+=\S+ pytest)", re.M)


def _id(page: Path) -> str:
    return page.name


def _page_params():
    for page in DOCS:
        runnable = [block for block in blocks(page) if block.runnable]
        if runnable:
            slow = any("slow" in block.marks for block in runnable)
            yield pytest.param(page, id=_id(page), marks=[pytest.mark.slow] if slow else [])


def test_every_block_that_reads_as_commands_is_marked_as_commands():
    # An untagged block of commands would be neither run nor checked: a reader pastes it all the same.
    untagged = [block.where for page in DOCS for block in blocks(page)
                if block.language == "" and COMMAND_LINE.match(block.body)]
    assert untagged == []


def test_every_mark_is_known_and_every_output_block_follows_a_command():
    for page in PAGES:
        page_blocks = blocks(page)
        for block in page_blocks:
            assert block.marks <= MARKS, (block.where, block.marks)
            assert not block.marks or block.language in ("sh", "python"), block.where
        outputs_of(page_blocks)            # raises on an output block with no command before it


def test_placeholder_and_checkout_blocks_are_well_formed():
    for page in PAGES:
        for block in blocks(page):
            if block.runnable or block.language not in ("sh", "python"):
                continue
            if block.language == "python":
                compile(block.body, block.where, "exec")
            else:
                done = subprocess.run(["bash", "-n"], input=block.body, capture_output=True, text=True)
                assert done.returncode == 0, (block.where, done.stderr)
            if "checkout" in block.marks:              # the repository's own files it names are there
                named = re.findall(r"\b((?:tools|tests|benchmarks|scenarios)/[\w./-]+\.\w+)", block.body)
                assert [path for path in named if not (ROOT / path).exists()] == [], block.where
            if "setup" in block.marks:                 # the extras it installs are pyproject.toml's
                extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]
                named = [name for group in re.findall(r"\[([\w,-]+)\]", block.body) for name in group.split(",")]
                assert named and set(named) <= set(extras), (block.where, named)


def _run(block: Block, work: Path, env: dict[str, str]) -> str:
    command = ["bash", "-euo", "pipefail", "-c", block.body] if block.language == "sh" else \
        [sys.executable, "-c", block.body]
    done = subprocess.run(command, cwd=work, env=env, capture_output=True, text=True,
                          timeout=3600 if "slow" in block.marks else 600)
    assert done.returncode == 0, f"{block.where} failed (exit {done.returncode}):\n{block.body}\n{done.stderr[-3000:]}"
    return done.stdout + done.stderr


@pytest.mark.parametrize("page", list(_page_params()))
def test_the_commands_of_a_page_run_as_written(page, fmu_dir, tmp_path):
    work = tmp_path / "work"
    work.mkdir()
    assert ROOT not in work.parents and work != ROOT
    env = {**os.environ, "MPLBACKEND": "Agg", "VIRTUAL_ENV": sys.prefix,
           "XDG_CACHE_HOME": str(user_cache_with(fmu_dir, tmp_path / "cache")),
           "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}"}
    page_blocks = blocks(page)
    outputs = outputs_of(page_blocks)
    for index, block in enumerate(page_blocks):
        if not block.runnable:
            continue
        printed = _run(block, work, env).replace(str(work) + os.sep, "")
        for output in outputs.get(index, []):
            assert missing_lines(output.body, printed) == [], \
                f"{output.where}: printed by {block.where} differs:\n{printed}"


def test_help_describes_todays_tool():
    # `armcosim --help` is the first page a user reads: it names what the tool does today and every
    # command, and points to the quick start it links
    done = subprocess.run([sys.executable, "-m", "armcosim.cli.main", "--help"], capture_output=True, text=True)
    text = " ".join(done.stdout.split())
    assert done.returncode == 0
    for said in ("n joints", "URDF, xacro or MJCF", "FMI 2.0, or 3.0 with --fmi3", "native C with --native",
                 "MuJoCo", "--reference", "`tune`", "docs/quick-start.md"):
        assert said in text, said
    for command in ("build", "scenarios", "run", "plot", "compare", "export-ssp", "describe", "reproduce", "sweep",
                    "tune"):
        assert f" {command} " in text, command
    assert (ROOT / "docs" / "quick-start.md").is_file()
