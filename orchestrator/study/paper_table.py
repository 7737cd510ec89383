"""Table 1 of the paper (Section V) beside the same measures taken from our FMU runs.

One row per controller and joint. The paper prints, for controllers 1 to 3, the "angular
displacement adjustment time" (read as the settling time into a band on |e|, paper note 11) and
the RMSE of the position error; we add the RMSE after the transient, the observer's error, the peak
torque and a chattering measure (armcosim.study.metrics.torque_chattering). The same rows render as
CSV, Markdown and plain text, so the terminal summary is the table of table1.md.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

from armcosim.study.metrics import (
    OBSERVER_BAND,
    REACHING_BAND,
    JointMetrics,
    format_settling,
    joint_metrics,
    torque_chattering,
)
from armcosim.master.result import Result

#: What each controller of Section V is (controller FMU parameter `variant`).
CONTROLLERS: dict[int, str] = {
    1: "adaptive FO-NFTSM + AFSMDO (eq. 29, the paper's controller)",
    2: "FO-NFTSM with fixed gains + AFSMDO (eq. 36)",
    3: "integer-order NTSM + AFSMDO (eq. 37)",
    4: "controller 1 without the observer's estimate in the law",
}

#: Table 1 as printed: (settling time, RMSE) per joint, as strings; controller 4 is not in Table 1.
PAPER_TABLE_1: dict[int, dict[int, tuple[str, str]]] = {
    1: {1: ("1.20", "0.026"), 2: ("1.35", "0.035")},
    2: {1: ("1.51", "0.034"), 2: ("1.52", "0.040")},
    3: {1: (">10", "0.106"), 2: (">10", "0.113")},
}
NOT_IN_PAPER = "-"


@dataclass(frozen=True)
class Table1Row:
    controller: int
    metrics: JointMetrics
    chattering: float            # RMS of the torque's step-to-step change after the transient (N.m)

    @property
    def joint(self) -> int:
        return self.metrics.joint

    def paper(self) -> tuple[str, str]:
        return PAPER_TABLE_1.get(self.controller, {}).get(self.joint, (NOT_IN_PAPER, NOT_IN_PAPER))


@dataclass(frozen=True)
class Table1:
    rows: list[Table1Row]
    band: float                  # settling band on |e| (rad)
    stop_time: float             # end of the runs (s), for ">T" when a joint never settles
    transient: float             # RMSE-after-transient and chattering use t > transient (s)
    observer_transient: float    # the observer's error RMS uses t > observer_transient (s)

    def columns(self) -> list[tuple[str, str]]:
        """(name, unit) of every column; the notes() say what each one is."""
        return [("controller", ""), ("joint", ""),
                (f"settling, band {self.band:g} rad", "s"), ("paper", "s"),
                ("RMSE", "rad"), ("paper", "rad"),
                (f"RMSE t>{self.transient:g}s", "rad"),
                (f"s reaches |s|<{REACHING_BAND:g}", "s"),
                (f"observer error RMS t>{self.observer_transient:g}s", "rad/s^2"),
                (f"observer within {OBSERVER_BAND:g}", "s"),
                ("peak |tau|", "N.m"),
                (f"chattering t>{self.transient:g}s", "N.m")]

    def headers(self) -> list[str]:
        return [f"{name} ({unit})" if unit else name for name, unit in self.columns()]

    def notes(self) -> list[str]:
        """One line per measure: what it is."""
        return [
            f"settling: first time after which |e| = |q_d - q| stays within {self.band:g} rad to the end "
            f"(\">{self.stop_time:g}\": never); the paper's \"angular displacement adjustment time\".",
            "RMSE: root mean square of e over the whole run; "
            f"RMSE t>{self.transient:g}s: the same after the transient.",
            f"s reaches: first sample time after which the sliding variable stays within |s| <= {REACHING_BAND:g} "
            "to the end (the reaching phase is over).",
            f"observer error RMS t>{self.observer_transient:g}s: RMS of d_hat - d, the AFSMDO's estimate of each "
            "sample t_k minus the true lumped disturbance at t_k (plant FMU output d); observer within: first "
            f"sample time after which |d_hat - d| <= {OBSERVER_BAND:g} rad/s^2 to the end.",
            f"chattering t>{self.transient:g}s: RMS of the torque's change from one sample to the next, "
            "tau(t_k+1) - tau(t_k), after the transient.",
            "paper: Table 1 as printed (controllers 1-3); controller 4 is not in it. "
            + "; ".join(f"controller {c}: {text}" for c, text in CONTROLLERS.items()) + ".",
        ]

    def cells(self) -> list[list[str]]:
        lines = []
        for row in self.rows:
            m = row.metrics
            paper_settling, paper_rmse = row.paper()
            lines.append([str(row.controller), str(row.joint),
                          format_settling(m.settling_time, self.stop_time), paper_settling,
                          f"{m.rmse:.4f}", paper_rmse,
                          f"{m.rmse_after_transient:.2e}",
                          format_settling(m.reaching_time, self.stop_time),
                          f"{m.observer_error_rms:.4f}",
                          format_settling(m.observer_settling_time, self.stop_time),
                          f"{m.peak_torque:.2f}",
                          f"{row.chattering:.3f}"])
        return lines

    def write_csv(self, path: Path) -> Path:
        """The Markdown table's measures as numbers for a spreadsheet or pandas, every digit: a cell with
        no number is empty, and the "settled" columns say whether the joint settled (true/false; the
        paper's empty for controller 4, which it does not show)."""
        def number(value: float | str) -> str:
            return "" if value in (NOT_IN_PAPER, "") or isinstance(value, str) and value.startswith(">") \
                or isinstance(value, float) and not math.isfinite(value) else repr(float(value))

        names = [name for name, _ in self.columns()]
        units = [unit for _, unit in self.columns()]
        headers = [f"{name} ({unit})" if unit else name for name, unit in zip(names, units)]
        headers[3], headers[5] = "paper settling (s)", "paper RMSE (rad)"     # unique names for pandas
        headers.insert(3, "settled")
        headers.insert(5, "paper settled")
        with Path(path).open("w", newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow(headers)
            for row in self.rows:
                m = row.metrics
                paper_settling, paper_rmse = row.paper()
                writer.writerow([row.controller, row.joint, number(m.settling_time),
                                 "true" if math.isfinite(m.settling_time) else "false",
                                 number(paper_settling),
                                 "" if paper_settling == NOT_IN_PAPER else
                                 "false" if paper_settling.startswith(">") else "true",
                                 number(m.rmse), number(paper_rmse), number(m.rmse_after_transient),
                                 number(m.observer_error_rms), number(m.peak_torque), number(row.chattering)])
        return Path(path)

    def to_markdown(self) -> str:
        """The table, then the notes as a list."""
        headers = [header.replace("|", "\\|") for header in self.headers()]
        lines = ["| " + " | ".join(headers) + " |",
                 "|" + "|".join(" --- " if i < 2 else " ---: " for i in range(len(headers))) + "|"]
        lines += ["| " + " | ".join(cells) + " |" for cells in self.cells()]
        lines += ["", *(f"- {note}" for note in self.notes())]
        return "\n".join(lines)

    def to_text(self) -> str:
        """The Markdown table for a terminal: aligned, names over units, the same notes below."""
        names, units = zip(*self.columns())
        units = tuple(f"({unit})" if unit else "" for unit in units)
        rows = [list(names), list(units), *self.cells()]
        widths = [max(len(row[i]) for row in rows) for i in range(len(names))]
        lines = ["  ".join(cell.rjust(width) for cell, width in zip(row, widths)) for row in rows]
        lines.insert(2, "-" * len(lines[0]))
        return "\n".join(lines + self.notes())


def build_table1(results: dict[int, Result], band: float, stop_time: float, transient: float = 2.0,
                 observer_transient: float = 1.0) -> Table1:
    """Measure every controller's run (results by variant) from its recorded FMU outputs."""
    rows = []
    for controller, result in results.items():
        for metrics in joint_metrics(result, band=band, transient=transient,
                                     observer_transient=observer_transient):
            torque = result.column(f"controller.tau[{metrics.joint}]")
            rows.append(Table1Row(controller, metrics, torque_chattering(result.times, torque, after=transient)))
    return Table1(rows, band, stop_time, transient, observer_transient)
