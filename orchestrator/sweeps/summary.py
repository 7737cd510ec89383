"""The table a sweep ends with: per controller, how many runs, how many failed, and the median and
worst RMSE after the transient of each joint (from the same metrics as runs.csv). The median is the
one of armcosim.sweeps.statistics (the value of a run, as the Monte Carlo summary's p50)."""
from __future__ import annotations

import math

from armcosim.sweeps.outcome import RunOutcome
from armcosim.sweeps.spec import SweepSpec
from armcosim.sweeps.statistics import median

GROUP_KEY = "controller.variant"
METRIC = "rmse_after_transient"          # armcosim.study.metrics.JointMetrics, t > 2 s
TRANSIENT = 2.0                          # s: joint_metrics' default transient, the one runs.csv holds


def summary_table(spec: SweepSpec, outcomes: list[RunOutcome], joints: tuple[int, ...] = (1, 2)) -> str:
    """One row per controller (per value of controller.variant, or one row when the sweep does not vary
    it): runs, failed, and per joint the median and the worst (largest) RMSE for t > 2 s of the runs
    that finished. n/a when no run finished or the runs end before 2 s (a note says which)."""
    varied = GROUP_KEY in spec.varied_keys
    groups: dict[object, list[RunOutcome]] = {}
    for outcome in outcomes:
        groups.setdefault(outcome.run.values[GROUP_KEY] if varied else "all", []).append(outcome)
    header = [("controller" if varied else "runs of"), "runs", "failed"]
    for joint in joints:
        header += [f"median e{joint}", f"worst e{joint}"]
    rows = [header]
    short = False
    for group, members in groups.items():
        done = [outcome for outcome in members if outcome.ok]
        row = [str(group), str(len(members)), str(len(members) - len(done))]
        for joint in joints:
            values = [outcome.metrics[f"{METRIC}[{joint}]"] for outcome in done]
            finite = [value for value in values if not math.isnan(value)]
            short |= len(finite) < len(values)
            row += [f"{median(finite):.3g}", f"{max(finite):.3g}"] if finite else ["n/a", "n/a"]
        rows.append(row)
    widths = [max(len(row[i]) for row in rows) for i in range(len(header))]
    lines = ["  ".join(cell.rjust(width) for cell, width in zip(row, widths)) for row in rows]
    lines.insert(1, "-" * len(lines[0]))
    lines.append(f"e1, e2: RMSE of the joint's tracking error for t > {TRANSIENT:g} s (rad) over the runs "
                 "that finished; worst = largest")
    if short:
        lines.append(f"n/a: runs that end by t = {TRANSIENT:g} s have no sample after the transient")
    return "\n".join(lines)
