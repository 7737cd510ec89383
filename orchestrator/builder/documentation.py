"""documentation/ inside each built FMU: index.html (the model, its equations, its variables) and
the licences of what the FMU bundles (FMI 2.0 section 2.3: documentation/index.html,
documentation/licenses/).

The page is written from the built FMU's own model description, so the variable table is always
the one the FMU declares; the text about the model comes from its recipe.
"""
from __future__ import annotations

import zipfile
from importlib.metadata import distribution
from pathlib import Path
from xml.etree.ElementTree import fromstring

from .. import __version__
from .generated_text import html_text
from .recipes import FmuRecipe

ARMCOSIM_LICENCE = """MIT License

Copyright (c) armcosim developers

Permission is hereby granted, free of charge, to any person obtaining a copy of this software and
associated documentation files (the "Software"), to deal in the Software without restriction,
including without limitation the rights to use, copy, modify, merge, publish, distribute,
sublicense, and/or sell copies of the Software, and to permit persons to whom the Software is
furnished to do so, subject to the following conditions:

The above copyright notice and this permission notice shall be included in all copies or
substantial portions of the Software.

THE SOFTWARE IS PROVIDED "AS IS", WITHOUT WARRANTY OF ANY KIND, EXPRESS OR IMPLIED, INCLUDING BUT
NOT LIMITED TO THE WARRANTIES OF MERCHANTABILITY, FITNESS FOR A PARTICULAR PURPOSE AND
NONINFRINGEMENT. IN NO EVENT SHALL THE AUTHORS OR COPYRIGHT HOLDERS BE LIABLE FOR ANY CLAIM, DAMAGES
OR OTHER LIABILITY, WHETHER IN AN ACTION OF CONTRACT, TORT OR OTHERWISE, ARISING FROM, OUT OF OR IN
CONNECTION WITH THE SOFTWARE OR THE USE OR OTHER DEALINGS IN THE SOFTWARE.
"""
_COLUMNS = ("name", "causality", "variability", "type", "unit", "start", "min", "max", "description")


def pythonfmu_licence(package: str = "pythonfmu") -> str:
    """The licence text pythonfmu (or pythonfmu3) ships in its installed package metadata."""
    found = distribution(package)
    for name in found.files or ():
        if name.name.upper().startswith(("LICENSE", "LICENCE", "COPYING")):
            return Path(found.locate_file(name)).read_text()
    raise FileNotFoundError(f"{package}'s installed metadata has no LICENSE file")


def index_html(recipe: FmuRecipe, model_description: bytes) -> str:
    """The documentation page: the recipe's text, then one table row per declared variable."""
    root = fromstring(model_description)
    version, exporter = root.get("fmiVersion"), _exporter(root)
    rows = []
    for variable in root.find("ModelVariables"):
        typed = variable if version == "3.0" else variable[0]     # FMI 3.0: the type is the element
        cells = {**variable.attrib, **typed.attrib, "type": typed.tag}
        rows.append("<tr>" + "".join(f"<td>{html_text(cells.get(key, ''))}</td>" for key in _COLUMNS) + "</tr>")
    experiment = root.find("DefaultExperiment")
    default = (f"<p>Default experiment: {experiment.get('startTime')} s to {experiment.get('stopTime')} s, "
               f"step {experiment.get('stepSize')} s.</p>") if experiment is not None else ""
    name = html_text(root.get("modelName"))
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{name}</title></head>
<body>
<h1>{name}</h1>
<p>{html_text(root.get("description", ""))}</p>
<p>FMI {version} co-simulation FMU built by armcosim {html_text(__version__)} with {exporter}
(a Python slave: the host needs Python with numpy). Licences: <a href="licenses/license.txt">licenses/</a>.</p>
<h2>Model</h2>
{recipe.model.strip()}
{default}
<h2>Variables</h2>
<table border="1">
<tr>{''.join(f'<th>{key}</th>' for key in _COLUMNS)}</tr>
{chr(10).join(rows)}
</table>
</body></html>
"""


def _exporter(root) -> str:
    """The package that exported the FMU: pythonfmu (FMI 2.0) or pythonfmu3 (FMI 3.0)."""
    return "pythonfmu3" if root.get("fmiVersion") == "3.0" else "pythonfmu"


def add_documentation(fmu_path: Path, recipe: FmuRecipe) -> None:
    """Append documentation/index.html and documentation/licenses/ to a built FMU."""
    with zipfile.ZipFile(fmu_path) as archive:
        description = archive.read("modelDescription.xml")
    exporter = _exporter(fromstring(description))
    with zipfile.ZipFile(fmu_path, "a", compression=zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("documentation/index.html", index_html(recipe, description))
        archive.writestr("documentation/licenses/license.txt", (
            f"{recipe.file_name} bundles:\n"
            "- the armcosim model code under resources/ (armcosim-LICENSE.txt, MIT);\n"
            f"- {exporter}'s FMI export library under binaries/ and its Python package under resources/\n"
            f"  ({exporter}-LICENSE.txt, MIT, the licence text of its installed package).\n"))
        archive.writestr("documentation/licenses/armcosim-LICENSE.txt", ARMCOSIM_LICENCE)
        archive.writestr(f"documentation/licenses/{exporter}-LICENSE.txt", pythonfmu_licence(exporter))
