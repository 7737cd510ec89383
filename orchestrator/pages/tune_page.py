"""index.html of `armcosim tune`: the tune's facts, the gains and the held-out comparison as tables,
the figures inline, the folder's files and the command that runs the tune again (which resumes the
study of the folder's tune.db)."""
from __future__ import annotations

from pathlib import Path

from armcosim import __version__
from armcosim.pages.render import figure_entries, write_page


def write_tune_page(folder, title: str, facts: list[tuple[str, str]], tables: list[dict], notes: list[str],
                    figures: list[tuple[Path, str]], command: str) -> Path:
    """index.html of a tune folder (claimed in `folder`, its OutputFolder); tables: [{title, headers,
    rows}]; figures: (PNG, caption)."""
    return write_page(folder, "tune.html", title=title, facts=facts, tables=tables, notes=notes,
                      figures=figure_entries(figures), files=sorted({*folder.present(), "index.html"}),
                      commands=[command], version=__version__)
