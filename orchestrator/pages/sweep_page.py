"""index.html of `armcosim sweep`: the summary tables, the PNG figures inline, the interactive figures
(armcosim.pages.interactive), the failed runs and the command that runs the sweep again."""
from __future__ import annotations

import shlex
from pathlib import Path

from armcosim import __version__
from armcosim.pages.render import figure_entries, write_page
from armcosim.sweeps.outcome import RunOutcome
from armcosim.sweeps.spec import SweepSpec


def write_sweep_page(folder, spec: SweepSpec, outcomes: list[RunOutcome], facts: list[tuple[str, str]],
                     summary: str, montecarlo: str | None, metrics: list[str], figures: list[Path],
                     command: list[str]) -> Path:
    """index.html of a sweep folder (claimed in `folder`, the sweep's OutputFolder)."""
    from armcosim.pages.interactive import interactive_figures

    failed = [(outcome.run.index, outcome.error) for outcome in outcomes if not outcome.ok]
    return write_page(
        folder, "sweep.html", title=f"armcosim sweep: {spec.name}", facts=facts, summary=summary,
        montecarlo=montecarlo, interactive=interactive_figures(spec, outcomes, metrics), failed=failed,
        figures=figure_entries((path, "") for path in figures), files=sorted({*folder.present(), "index.html"}),
        commands=[shlex.join(command)], version=__version__)
