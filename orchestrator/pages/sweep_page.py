"""index.html of `armcosim sweep`: the summary tables, the PNG figures inline, the interactive figures
(armcosim.pages.interactive), the failed runs and the command that runs the sweep again."""
from __future__ import annotations

import shlex
from pathlib import Path

from armcosim import __version__
from armcosim.pages.render import figure_entries, write_page


def write_sweep_page(folder, title: str, facts: list[tuple[str, str]], summary: str, montecarlo: str | None,
                     interactive: dict | None, failed: list[tuple[int, str]], figures: list[Path],
                     command: list[str]) -> Path:
    """index.html of a sweep folder (claimed in `folder`, the sweep's OutputFolder); interactive: from
    armcosim.pages.interactive.interactive_figures; failed: (run, error) of each failed run."""
    return write_page(
        folder, "sweep.html", title=title, facts=facts, summary=summary, montecarlo=montecarlo,
        interactive=interactive, failed=failed, figures=figure_entries((path, "") for path in figures),
        files=sorted({*folder.present(), "index.html"}), commands=[shlex.join(command)], version=__version__)
