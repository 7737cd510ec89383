"""Where armcosim finds things and puts them, from whatever directory it is started.

- Scenarios: a path to a TOML file, or the name of one shipped with the package (armcosim.scenarios:
  `paper`, `robustness`), so that `armcosim run paper` works anywhere.
- Built FMUs: `fmus/` of an armcosim checkout when started inside one (as `armcosim build` always
  did), else a per-user cache, $XDG_CACHE_HOME/armcosim/fmus/<version> (~/.cache when unset;
  %LOCALAPPDATA% on Windows). One folder per release, so two installed releases never rebuild
  each other's FMUs. `--fmu-dir` overrides both.
- Results: results/<run name>/ in the current directory; the run name is the scenario file's name
  (`X-ssp` for a package X.ssp) and, when there are overrides, every overridden key and value
  (`paper__algorithm-jacobi__stop_time-0.1`), so two runs that differ in an input never share a
  folder. A run name holds only letters, digits and `. _ + -`: a shell takes it without quotes.
  A name is reduced to a safe folder name (safe_folder_name): it is never a path, and a
  name from inside a file (an SSP package's system name) is never used for it.
"""
from __future__ import annotations

import hashlib
import os
import re
import sys
import tomllib
from importlib import resources
from pathlib import Path
from collections.abc import Iterable

from armcosim import __version__
from armcosim.master.names import did_you_mean
from armcosim.master.scenario import Override, ScenarioError

SCENARIO_PACKAGE = "armcosim.scenarios"
DEFAULT_SCENARIO = "paper"
RESULTS_DIR = Path("results")
_SAFE = re.compile(r"[^A-Za-z0-9._+-]")      # what a shell takes unquoted, in any word
_MAX_NAME = 100


def shipped_scenario_folder() -> Path:
    """The folder of the scenario and sweep files shipped with armcosim (package data)."""
    return Path(str(resources.files(SCENARIO_PACKAGE)))


def shipped_scenarios() -> dict[str, Path]:
    """Name -> file of every scenario and sweep file shipped with armcosim, sorted by name."""
    return {path.stem: path for path in sorted(shipped_scenario_folder().glob("*.toml"))}


def without_shipped_paths(text: str) -> str:
    """A message with every shipped scenario's file path (deep in site-packages when installed) replaced by
    its name: "shipped scenario 'paper'"."""
    for name, path in shipped_scenarios().items():
        text = text.replace(str(path), f"shipped scenario {name!r}")
    return text


def is_scenario_word(word: str) -> bool:
    """Whether a word names a scenario rather than a signal pattern (INSTANCE.VARIABLE): a shipped
    scenario's name, or a .toml or .ssp file."""
    return word in shipped_scenarios() or Path(word).suffix.lower() in (".toml", ".ssp")


def scenario_summary(path: Path) -> tuple[str, str]:
    """(kind, its leading comment as one paragraph) of a shipped file: kind is 'sweep' for a [sweep] file,
    'tune' for a space file of `armcosim tune` ([gains]), else 'scenario'. The whole comment, not a cut: the
    paper scenarios share their first sentences."""
    text = path.read_text()
    try:
        data = tomllib.loads(text)
        kind = "sweep" if "sweep" in data else "tune" if "gains" in data else "scenario"
    except tomllib.TOMLDecodeError:
        kind = "invalid TOML"
    lines = text.splitlines()
    leading = " ".join(line.lstrip("# ").strip() for line in lines[:next(
        (i for i, line in enumerate(lines) if not line.startswith("#")), len(lines))])
    return kind, leading


def resolve_scenario(given: str | Path | None, what: str = "scenario") -> Path:
    """The file of a scenario given as a path or as the name of a shipped one (None: the paper's)."""
    if given is None:
        given = DEFAULT_SCENARIO
    path = Path(given)
    try:
        if path.is_file():
            return path
    except OSError as error:             # a name too long for the file system, say
        raise ScenarioError(f"{what} {str(given)[:80]!r}: {error.strerror or error}") from None
    shipped = shipped_scenarios()
    name = path.stem if path.suffix == ".toml" and path.parent == Path(".") else str(given)
    if name in shipped:
        return shipped[name]
    # the names offered are those of the kind asked for: `sweep robustnes` suggests sweeps only
    offered = [key for key, file in shipped.items() if (scenario_summary(file)[0] == "sweep") == (what == "sweep")]
    raise ScenarioError(f"{what} {str(given)!r} not found: no such file, and armcosim ships no {what} of that "
                        f"name (shipped: {', '.join(offered)}; `armcosim scenarios` lists them)"
                        f"{did_you_mean(name, offered)}")


def checkout_root(start: Path | None = None) -> Path | None:
    """The armcosim source checkout that `start` (default: the current directory) is in, if any."""
    here = (start or Path.cwd()).resolve()
    for folder in (here, *here.parents):
        project = folder / "pyproject.toml"
        if project.is_file() and (folder / "orchestrator").is_dir():
            try:
                if tomllib.loads(project.read_text()).get("project", {}).get("name") == "armcosim":
                    return folder
            except (tomllib.TOMLDecodeError, OSError):
                return None
    return None


def user_fmu_cache() -> Path:
    """$XDG_CACHE_HOME/armcosim/fmus/<version> (or ~/.cache/..., %LOCALAPPDATA%\\armcosim\\... on Windows)."""
    if sys.platform == "win32" and os.environ.get("LOCALAPPDATA"):
        base = Path(os.environ["LOCALAPPDATA"])
    else:
        base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "armcosim" / "fmus" / __version__


def default_fmu_dir() -> Path:
    """fmus/ of the checkout the current directory is in, else the per-user cache."""
    root = checkout_root()
    if root is None:
        return user_fmu_cache()
    return Path("fmus") if root == Path.cwd().resolve() else root / "fmus"


def _value_text(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list):
        return "+".join(_value_text(item) for item in value)
    return repr(value) if isinstance(value, float) else str(value)


def safe_folder_name(name: str) -> str:
    """`name` reduced to a folder name that is never a path: characters other than letters, digits and
    . _ + - become -, no leading dot (never `.` or `..`, never hidden), at most 100 characters
    (then ending in a hash of the whole), never empty."""
    text = _SAFE.sub("-", str(name)).lstrip(".") or "run"
    return text if len(text) <= _MAX_NAME else f"{text[:_MAX_NAME - 9]}-{_digest(str(name))}"


def run_name(scenario_name: str, overrides: Iterable[Override]) -> str:
    """The scenario's name (as safe_folder_name makes it), then `__KEY-VALUE` per overridden key in key
    order (the last value of a key counts; `simulation.` is left out):
    paper__controller.variant-3__stop_time-5.0. Brackets of names become `_` (q0[2] -> q0_2), the
    items of a list are joined by + (controllers-1+4); a value with characters awkward in a file
    name is written as a hash of it (record-0f16b7fd), and a name longer than 100 characters ends
    in a hash of all."""
    values: dict[str, str] = {}
    for override in overrides:
        values[override.key.removeprefix("simulation.")] = _value_text(override.value)
    scenario_name = safe_folder_name(scenario_name)
    if not values:
        return scenario_name
    parts = [scenario_name]
    for key, value in sorted(values.items()):
        item = re.sub(r"\[([^\]]*)\]", r"_\1", f"{key}-{value}")
        parts.append(item if not _SAFE.search(item) else f"{_SAFE.sub('-', key)}-{_digest(value)}")
    name = "__".join(parts)
    if len(name) <= _MAX_NAME:
        return name
    return f"{name[:_MAX_NAME - 9]}-{_digest(repr(sorted(values.items())))}"


def _digest(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()[:8]
