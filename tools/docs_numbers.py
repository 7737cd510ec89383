"""The numbers in docs/ that come from runs, produced by running them.

A number or block of a doc page that a run measures is written between markers,

    <!-- numbers: KEY -->0.0136 / 0.0230<!-- /numbers -->

(invisible in the rendered page), and GENERATORS below says how to compute KEY. Each generator
belongs to a group, by what it has to run:

- runs: two 10 s runs of the paper scenario (at 1 ms and 10 ms), a few seconds;
- reproduction: `armcosim reproduce` of the paper scenario (10 s, the 4 controllers and the study
  runs) and controllers 1 and 4 with the former 1000-sample D^a, a few minutes; docs/paper.md's
  Table 1 and factors, docs/usage.md's table of the four controllers;
- sweep: `armcosim sweep robustness` (96 runs of 5 s), several minutes: docs/sweeps.md's medians and
  the summary the command prints; --write also copies its two figures to docs/robustness/.

    python tools/docs_numbers.py --check                 # every group; exit 1 naming each stale number
    python tools/docs_numbers.py --write --groups runs   # rewrite the markers of one group in place

tests/test_docs_numbers.py checks the runs group in the default test run and the others as slow cases.
"""
from __future__ import annotations

import argparse
import csv
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
MARKER = re.compile(r"<!-- numbers: (?P<key>[\w.-]+) -->(?P<value>.*?)<!-- /numbers -->", re.S)
GROUPS = ("runs", "reproduction", "sweep")


def _g(value: float, digits: int = 3) -> str:
    from armcosim.study.metrics import significant

    return significant(value, digits)


def _pair(values: list[float], digits: int = 3) -> str:
    return " / ".join(_g(value, digits) for value in values)


def _factor(value: float) -> str:
    """A ratio with 2 significant digits, written out (440, not 4.4e+02)."""
    return f"{float(f'{value:.2g}'):g}" if value < 1e6 else f"{value:.2g}"


# --- runs -----------------------------------------------------------------------------------------

def _observer_rms(step: float, fmu_dir: Path | None) -> list[float]:
    """The observer error RMS for t > 1 s per joint, paper scenario, 10 s at this step."""
    import armcosim

    return [m.observer_error_rms for m in armcosim.run("paper", step=step, fmu_dir=fmu_dir).metrics()]


def runs_numbers(_: Path, fmu_dir: Path | None) -> dict[str, str]:
    return {"fmus.observer-rms-1ms": _pair(_observer_rms(0.001, fmu_dir)),
            "fmus.observer-rms-10ms": _pair(_observer_rms(0.01, fmu_dir), 2)}


# --- reproduction ---------------------------------------------------------------------------------

def _armcosim(fmu_dir: Path | None, *arguments: str) -> None:
    """An armcosim command, its printed output left out."""
    subprocess.run([sys.executable, "-m", "armcosim.cli.main", *arguments, "--no-progress",
                    *(["--fmu-dir", str(fmu_dir)] if fmu_dir else [])], check=True, stdout=subprocess.DEVNULL)


def reproduction_numbers(work: Path, fmu_dir: Path | None, out: Path | None = None) -> dict[str, str]:
    """out: the folder of an `armcosim reproduce` already run (default: run it in work)."""
    import armcosim

    if out is None:
        out = work / "reproduction"
        _armcosim(fmu_dir, "reproduce", "--out", str(out))
    table = (out / "table1.md").read_text().strip()
    rows = {(int(r["controller"]), int(r["joint"])): r for r in csv.DictReader((out / "table1.csv").open())}
    after = "RMSE t>2s (rad)"
    factor = [float(rows[(4, j)][after]) / float(rows[(1, j)][after]) for j in (1, 2)]
    window = {variant: [m.rmse_after_transient for m in armcosim.run(
        "paper", set={"controller.variant": variant, "controller.fo_memory_length": 1000}, fmu_dir=fmu_dir).metrics()]
        for variant in (1, 4)}
    smaller = [float(rows[(1, j)][after]) / window[1][j - 1] for j in (1, 2)]
    return {
        "usage.four-controllers": _four_controllers(out),
        "paper.table1": "\n\n" + table + "\n\n",
        "paper.c1-c4-factor": f"{_factor(factor[0])} (joint 1) and {_factor(factor[1])} (joint 2)",
        "paper.window-smaller": f"{_factor(smaller[0])} and {_factor(smaller[1])} times smaller "
                                f"({_pair(window[1], 2)} rad)",
        "paper.window-factor": " / ".join(_factor(window[4][j] / window[1][j]) for j in (0, 1)),
    }


def _four_controllers(out: Path) -> str:
    """The table `armcosim run` prints for each controller of the reproduction (the same runs as
    `armcosim run --set controller.variant=N`), its header once."""
    import armcosim

    lines = []
    for controller in (1, 2, 3, 4):
        table = armcosim.load(out / f"controller{controller}_result.csv").metrics_table().splitlines()
        lines += [f"controller {controller}", *(table if controller == 1 else table[2:])]
    return "\n\n```\n" + "\n".join(lines) + "\n```\n\n"


# --- sweep ----------------------------------------------------------------------------------------

def sweep_numbers(work: Path, fmu_dir: Path | None, out: Path | None = None) -> dict[str, str]:
    """out: the folder of an `armcosim sweep robustness` already run (default: run it in work)."""
    if out is None:
        out = work / "robustness"
        _armcosim(fmu_dir, "sweep", "robustness", "--out", str(out))
    rows = [row for row in csv.DictReader((out / "runs.csv").open()) if row["outcome"] == "ok"]

    def median(joint: int, **where: str) -> float:
        chosen = [float(row[f"rmse_after_transient[{joint}]"]) for row in rows
                  if all(float(row[key]) == float(value) for key, value in where.items())]
        return statistics.median(chosen)

    def both(**where: str) -> str:
        return _pair([median(j, **where) for j in (1, 2)], 2)

    variant, error, amplitude = "controller.variant", "plant.model_error", "plant.disturbance_amplitude[1]"
    errors = sorted({float(row[error]) for row in rows})
    amplitudes = sorted({float(row[amplitude]) for row in rows})

    def ratio_span(worse: int, better: int) -> str:
        ratios = [median(j, **{variant: worse, error: e}) / median(j, **{variant: better, error: e})
                  for j in (1, 2) for e in errors]
        return f"{_factor(min(ratios))} to {_factor(max(ratios))}"

    numbers = {
        "sweeps.runs": f"{len(rows)} of {sum(1 for _ in csv.DictReader((out / 'runs.csv').open()))}",
        "sweeps.c1-no-error": both(**{variant: 1, error: errors[0]}),
        "sweeps.c1-most-error": both(**{variant: 1, error: errors[-1]}),
        "sweeps.c1-least-disturbance": both(**{variant: 1, amplitude: amplitudes[0]}),
        "sweeps.c1-most-disturbance": both(**{variant: 1, amplitude: amplitudes[-1]}),
        "sweeps.c2-over-c1": ratio_span(2, 1),
        "sweeps.c4-over-c1": ratio_span(4, 1),
        "sweeps.c4-no-error": both(**{variant: 4, error: errors[0]}),
        "sweeps.c4-most-error": both(**{variant: 4, error: errors[-1]}),
        "sweeps.c3": both(**{variant: 3}),
    }
    numbers["sweeps.summary"] = _sweep_summary(out)
    numbers["_figures"] = str(out)          # not a marker: where --write takes the figures from
    return numbers


def _sweep_summary(out: Path) -> str:
    """What `armcosim sweep robustness --out results/robustness` prints at its end: its line of counts
    and the summary table, both from the sweep's index.html (the table is the one the command printed)."""
    import html

    page = (out / "index.html").read_text()
    facts = dict((html.unescape(name), html.unescape(value)) for name, value in
                 re.findall(r"<dt>(.*?)</dt><dd>(.*?)</dd>", page))
    summary = html.unescape(re.search(r"<h2>Summary</h2>\n<pre>(.*?)</pre>", page, re.S).group(1))
    runs, counts = facts["runs"].split(": ")
    line = (f"{facts['sweep']}: {runs} runs of {facts['base scenario']} ({facts['each run'].rsplit(', ', 1)[0]}), "
            f"{counts}; results in results/robustness")
    return "\n\n```\n" + line + "\n" + summary.rstrip("\n") + "\n```\n\n"


@dataclass(frozen=True)
class Group:
    compute: Callable[..., dict[str, str]]     # (work folder, FMU folder or None[, the command's output folder])
    pages: tuple[str, ...]           # the doc pages holding its markers


GENERATORS = {"runs": Group(runs_numbers, ("fmus.md",)),
              "reproduction": Group(reproduction_numbers, ("paper.md", "usage.md")),
              "sweep": Group(sweep_numbers, ("sweeps.md",))}
FIGURES = ("rmse_distribution.png", "rmse_vs_model_error.png")     # sweep output -> docs/robustness/


def markers(page: Path) -> dict[str, str]:
    """KEY -> the value written between its markers on a page."""
    return {m.group("key"): m.group("value") for m in MARKER.finditer(page.read_text())}


def key_group(key: str) -> str:
    return {"fmus": "runs", "paper": "reproduction", "usage": "reproduction", "sweeps": "sweep"}[key.split(".")[0]]


def compute(groups: tuple[str, ...], fmu_dir: Path | None = None, outputs: dict[str, Path] | None = None
            ) -> dict[str, str]:
    """KEY -> measured text for every marker of the groups (fmu_dir: as --fmu-dir of armcosim; outputs:
    group -> the folder its command already wrote, instead of running it again)."""
    numbers = {}
    with tempfile.TemporaryDirectory() as work:
        for group in groups:
            given = (outputs or {}).get(group)
            numbers.update(GENERATORS[group].compute(Path(work), fmu_dir, *([given] if given else [])))
            if group == "sweep" and "_figures" in numbers:
                numbers["_figures"] = _keep_figures(Path(numbers["_figures"]), Path(tempfile.mkdtemp()))
    return numbers


def _keep_figures(out: Path, keep: Path) -> str:
    for name in FIGURES:
        shutil.copy(out / name, keep / name)
    return str(keep)


def stale(groups: tuple[str, ...], numbers: dict[str, str]) -> list[str]:
    """'page: KEY: written X, measured Y' for every marker of the groups whose value differs."""
    found = []
    for group in groups:
        for name in GENERATORS[group].pages:
            for key, value in markers(DOCS / name).items():
                if key_group(key) == group and numbers.get(key) != value:
                    found.append(f"docs/{name}: {key}: written {value.strip()!r}, measured "
                                 f"{(numbers.get(key) or 'nothing (no generator)').strip()!r}")
    return found


def write(groups: tuple[str, ...], numbers: dict[str, str]) -> None:
    for group in groups:
        for name in GENERATORS[group].pages:
            page = DOCS / name
            text = MARKER.sub(lambda m, group=group: m.group(0) if key_group(m.group("key")) != group else
                              f"<!-- numbers: {m.group('key')} -->{numbers[m.group('key')]}<!-- /numbers -->",
                              page.read_text())
            page.write_text(text)
    if "sweep" in groups:
        for name in FIGURES:
            shutil.copy(Path(numbers["_figures"]) / name, DOCS / "robustness" / name)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    action = parser.add_mutually_exclusive_group(required=True)
    action.add_argument("--check", action="store_true", help="measure and compare; exit 1 if any number differs")
    action.add_argument("--write", action="store_true", help="measure and rewrite the markers (and the figures)")
    parser.add_argument("--groups", default=",".join(GROUPS), help=f"comma-separated, of {', '.join(GROUPS)}")
    parser.add_argument("--fmu-dir", type=Path, default=None, help="as armcosim's --fmu-dir")
    parser.add_argument("--reproduction", type=Path, default=None, metavar="DIR",
                        help="the folder of a default `armcosim reproduce` already run, instead of running it")
    parser.add_argument("--sweep", type=Path, default=None, metavar="DIR",
                        help="the folder of `armcosim sweep robustness` already run, instead of running it")
    args = parser.parse_args(argv)
    groups = tuple(group.strip() for group in args.groups.split(","))
    if not set(groups) <= set(GROUPS):
        parser.error(f"--groups {args.groups!r}: give some of {', '.join(GROUPS)}")
    numbers = compute(groups, args.fmu_dir, {"reproduction": args.reproduction, "sweep": args.sweep})
    if args.write:
        write(groups, numbers)
        print(f"wrote the numbers of {', '.join(groups)}")
        return 0
    differences = stale(groups, numbers)
    print("\n".join(differences) or f"every number of {', '.join(groups)} is as measured")
    return 1 if differences else 0


if __name__ == "__main__":
    sys.exit(main())
