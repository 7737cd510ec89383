"""index.html of `armcosim run`: the run's facts from its run.json record, the tracking table, the
figures inline, every parameter value used and the command that makes the folder again."""
from __future__ import annotations

import shlex
from pathlib import Path

from armcosim import __version__
from armcosim.pages.render import figure_entries, write_page


def _shown(value: object) -> str:
    return "" if value is None else (f"{value!r}" if isinstance(value, float) else str(value))


def run_facts(record: dict) -> list[tuple[str, str]]:
    """(name, value) rows of a run.json record, in the order a reader asks for them."""
    outcome, scenario = record["outcome"], record["scenario"]
    facts = [("scenario", scenario["name"]), ("scenario file", scenario["source"] or "(built in)"),
             ("status", outcome["status"]), ("rows recorded", outcome["rows"]),
             ("last time (s)", outcome["last_time"]),
             ("start, stop, step (s)", f"{scenario['start_time']!r}, {scenario['stop_time']!r}, "
                                       f"{scenario['step_size']!r}"),
             ("master algorithm", f"{scenario['algorithm']}, order {', '.join(scenario['order'])}"),
             ("recorded", "every output" if scenario["record"] is None else ", ".join(scenario["record"])),
             ("output interval (s)", scenario["output_interval"] or "every step"),
             ("result file", outcome["result_file"] or "none")]
    if outcome.get("error"):
        facts.append(("error", outcome["error"]))
    return [(name, _shown(value)) for name, value in facts]


def write_run_page(folder, record: dict, command: list[str], table: str | None, no_table: str | None,
                   figures: list[Path]) -> Path:
    """index.html of a run folder (claimed in `folder`, an OutputFolder), from its run.json record."""
    instances = []
    for name, instance in record["scenario"]["instances"].items():
        used, given = instance["parameters_used"], instance["parameters_set"]
        instances.append({"name": name, "fmu": Path(instance["fmu"]).name,
                          "parameters": [(key, _shown(value), _shown(given.get(key))) for key, value in used.items()]})
    return write_page(
        folder, "run.html", title=f"armcosim run: {record['scenario']['name']}", facts=run_facts(record),
        table=table, no_table=no_table or "", error=record["outcome"].get("error"), instances=instances,
        versions=list(record["versions"].items()),
        figures=figure_entries((path, "") for path in figures if Path(path).suffix == ".png"),
        files=sorted(record.get("files", [])), commands=[shlex.join(command)], version=__version__)
