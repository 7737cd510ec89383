"""The fenced blocks of README.md and docs/*.md, and the rules by which tests/test_docs_commands.py
runs them (docs/testing.md, "Docs that run as written").

A block's info string is its language and then marks:

    ```sh              commands a reader pastes: run as written, from a fresh directory
    ```sh slow         the same, in the slow test run (a page with one slow block runs whole there)
    ```sh placeholder  commands with names the reader replaces (FILE.urdf, SWEEP.toml, HOST):
                       checked by `bash -n` only, never run
    ```sh checkout     a developer's commands or code of the repository (tools/..., tests/...),
                       run from a clone of it: checked by `bash -n` (compile()) and for the
                       repository's files they name
    ```sh setup        installs armcosim or an extra (`pip install '.[tune]'`): CI's own step
                       (.ci/run installs the test extra, which holds every extra's libraries);
                       checked for the extras it names
    ```python          the same marks for Python (`python -c`, compile() for a placeholder)
    ```output          what the runnable block before it prints: every line of it, in order, is a
                       line of the output (`...` stands for any lines; a pointer 0x... matches any)

Any other block (no language, text, toml) is shown, not run.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from helpers import ROOT

FENCE = re.compile(r"^```(?P<info>[^\n`]*)\n(?P<body>.*?)^```[ \t]*$", re.S | re.M)
LANGUAGES = {"sh": "sh", "bash": "sh", "python": "python"}
MARKS = {"slow", "placeholder", "checkout", "setup"}
PAGES = (ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")))


@dataclass(frozen=True)
class Block:
    page: Path
    line: int                  # of the opening fence
    language: str              # sh, python, output, or what the info string says ("" for none)
    marks: frozenset[str]
    body: str

    @property
    def where(self) -> str:
        return f"{self.page.relative_to(ROOT)}:{self.line}"

    @property
    def runnable(self) -> bool:
        return self.language in ("sh", "python") and not self.marks & {"placeholder", "checkout", "setup"}


def blocks(page: Path) -> list[Block]:
    text = page.read_text()
    found = []
    for match in FENCE.finditer(text):
        language, *marks = match.group("info").split() or [""]
        found.append(Block(page, text.count("\n", 0, match.start()) + 1, LANGUAGES.get(language, language),
                           frozenset(marks), match.group("body")))
    return found


def outputs_of(page_blocks: list[Block]) -> dict[int, list[Block]]:
    """Index of a runnable block -> the output blocks that follow it before the next runnable one."""
    owner, found = None, {}
    for index, block in enumerate(page_blocks):
        if block.runnable:
            owner = index
        elif block.language == "output":
            assert owner is not None, f"{block.where}: an output block before any command"
            found.setdefault(owner, []).append(block)
    return found


ADDRESS = re.compile(r"\b0x[0-9a-f]+\b")      # a pointer printed (an FMU instance's): another in every run


def _compared(line: str) -> str:
    return ADDRESS.sub("0x...", line.rstrip())


def missing_lines(expected: str, printed: str) -> list[str]:
    """The lines of an output block that the printed text does not have in that order (trailing
    blanks ignored, any address 0x... equal to any other; `...` skips any lines)."""
    lines = [_compared(line) for line in printed.splitlines()]
    position, missing = 0, []
    for want in (_compared(line) for line in expected.splitlines()):
        if not want or want == "...":
            continue
        try:
            position = lines.index(want, position) + 1
        except ValueError:
            missing.append(want)
    return missing
