"""index.html of `armcosim reproduce`: Table 1, the figures inline with their captions, the report's
text, the folder's files and the command that makes the folder again."""
from __future__ import annotations

from pathlib import Path

from armcosim import __version__
from armcosim.pages.render import figure_entries, write_page


def write_reproduce_page(folder, scenario, table, report: Path, figures: list[tuple[Path, str]],
                         command: str) -> Path:
    """index.html of a reproduction folder (claimed in `folder`, its OutputFolder); figures: (PNG, caption)."""
    facts = [("scenario", scenario.name), ("scenario file", str(scenario.source) if scenario.source else "(built in)"),
             ("controllers", ", ".join(str(row) for row in sorted({row.controller for row in table.rows}))),
             ("start, stop, step (s)", f"{scenario.start_time!r}, {scenario.stop_time!r}, {scenario.step_size!r}"),
             ("master algorithm", f"{scenario.algorithm}, order {', '.join(scenario.order)}"),
             ("settling band (rad)", f"{table.band:g}")]
    return write_page(
        folder, "reproduce.html", title=f"armcosim reproduce: {scenario.name}", facts=facts,
        table_headers=table.headers(), table_rows=table.cells(), table_notes=table.notes(),
        report=Path(report).read_text(encoding="utf-8"), figures=figure_entries(figures),
        files=sorted({*folder.present(), "index.html"}), commands=[command], version=__version__)
