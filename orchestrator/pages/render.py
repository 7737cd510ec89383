"""The one way a page is made: a Jinja2 template of armcosim.pages/templates, every value through
Jinja2's HTML autoescape (a scenario, robot or sweep name from an input file is data, shown as
text: `<script>` is written as &lt;script&gt;), written under a hidden name and renamed, as a file
the command claimed in its OutputFolder (so the next command there replaces it, and never a
user's file of that name).

Only two things go into a page unescaped, both made here and not from input text: figures as
data: URIs (base64 of the PNG or SVG bytes) and the interactive figures' HTML and JavaScript from
Bokeh's own embedding (armcosim.pages.interactive), marked with Markup where they are made.
"""
from __future__ import annotations

import base64
import os
from pathlib import Path

from jinja2 import Environment, PackageLoader, StrictUndefined, select_autoescape

PAGE = "index.html"
_MEDIA_TYPES = {".png": "image/png", ".svg": "image/svg+xml", ".jpg": "image/jpeg"}


def environment() -> Environment:
    return Environment(loader=PackageLoader("armcosim.pages", "templates"), undefined=StrictUndefined,
                       autoescape=select_autoescape(default=True, default_for_string=True),
                       trim_blocks=True, lstrip_blocks=True, keep_trailing_newline=True)


def data_uri(path: Path | str) -> str:
    """The file's bytes as a data: URI (its media type from the suffix)."""
    path = Path(path)
    media = _MEDIA_TYPES.get(path.suffix.lower())
    if media is None:
        raise ValueError(f"{path}: no page figure of this kind (PNG, SVG or JPEG)")
    return f"data:{media};base64,{base64.b64encode(path.read_bytes()).decode('ascii')}"


def figure_entries(paths_and_captions) -> list[dict[str, str]]:
    """[{name, caption, uri}] of the figures that exist (a figure not drawn is left out)."""
    return [{"name": Path(path).name, "caption": caption, "uri": data_uri(path)}
            for path, caption in paths_and_captions if Path(path).is_file()]


def render(template: str, **context) -> str:
    return environment().get_template(template).render(**context)


def write_page(folder, template: str, **context) -> Path:
    """Render `template` into the folder's index.html, claimed in its OutputFolder first."""
    from armcosim.master.result import partial_path

    path = folder.claim(PAGE)
    text = render(template, **context)
    hidden = partial_path(path)
    try:
        hidden.write_text(text, encoding="utf-8")
        os.replace(hidden, path)
    except BaseException:
        hidden.unlink(missing_ok=True)
        raise
    return path
