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
from collections.abc import Callable

from armcosim.study.metrics import (
    OBSERVER_BAND,
    REACHING_BAND,
    SETTLING_DWELL,
    JointMetrics,
    format_settling,
    joint_metrics,
    significant,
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
class Column:
    """One column of Table 1: its name and unit, the value of a row, and how that value reads as text.

    The Markdown table, the printed table and table1.csv are all written from Table1.columns(): the CSV
    holds value() with every digit (csv_cell), the two others text(value())."""

    name: str
    unit: str
    value: Callable[[Table1Row], object]
    text: Callable[[object], str]

    @property
    def header(self) -> str:
        return f"{self.name} ({self.unit})" if self.unit else self.name


def csv_cell(value: object) -> str:
    """A table value for table1.csv: numbers with every digit (repr), inf for a time that did not settle
    (pandas and float() read it as infinity), empty for no number (not measured, not in the paper)."""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return "" if math.isnan(value) else "inf" if math.isinf(value) else repr(value)
    return str(value)


def paper_number(text: str) -> float:
    """A cell of Table 1 as printed as a number: ">10" (not settled in the paper's 10 s) is inf, "-" nan."""
    return math.nan if text == NOT_IN_PAPER else math.inf if text.startswith(">") else float(text)


@dataclass(frozen=True)
class Table1:
    rows: list[Table1Row]
    band: float                  # settling band on |e| (rad)
    stop_time: float             # end of the runs (s), for ">T" when a joint never settles
    transient: float             # RMSE-after-transient and chattering use t > transient (s)
    observer_transient: float    # the observer's error RMS uses t > observer_transient (s)

    def columns(self) -> list[Column]:
        """Every column, in order; the notes() say what each one is."""
        def time(value: float) -> str:
            return "n/a" if math.isnan(value) else format_settling(value, self.stop_time)

        return [Column("controller", "", lambda row: row.controller, str),
                Column("joint", "", lambda row: row.joint, str),
                Column(f"settling, band {self.band:g} rad", "s", lambda row: row.metrics.settling_time, time),
                Column("paper settling", "s", lambda row: paper_number(row.paper()[0]),
                       lambda value: _paper_text(value, "%.2f")),
                Column("RMSE", "rad", lambda row: row.metrics.rmse, significant),
                Column("paper RMSE", "rad", lambda row: paper_number(row.paper()[1]),
                       lambda value: _paper_text(value, "%.3f")),
                Column(f"RMSE t>{self.transient:g}s", "rad", lambda row: row.metrics.rmse_after_transient,
                       significant),
                Column(f"s reaches |s|<{REACHING_BAND:g}", "s", lambda row: row.metrics.reaching_time, time),
                Column(f"observer error RMS t>{self.observer_transient:g}s", "rad/s^2",
                       lambda row: row.metrics.observer_error_rms, significant),
                Column(f"observer within {OBSERVER_BAND:g}", "s", lambda row: row.metrics.observer_settling_time,
                       time),
                Column("peak |tau|", "N.m", lambda row: row.metrics.peak_torque, lambda value: significant(value, 5)),
                Column(f"chattering t>{self.transient:g}s", "N.m", lambda row: row.chattering, significant)]

    def headers(self) -> list[str]:
        return [column.header for column in self.columns()]

    def notes(self) -> list[str]:
        """One line per measure: what it is."""
        dwell = f"{SETTLING_DWELL:g} s"
        return [
            f"settling: first time after which |e| = |q_d - q| stays within {self.band:g} rad to the end of the "
            f"run, for at least {dwell} before the end; \">{self.stop_time:g}\" (inf in table1.csv): not settled, "
            "i.e. outside the band at the end or inside for less than that. The paper's \"angular displacement "
            "adjustment time\".",
            "RMSE: root mean square of e over the whole run; "
            f"RMSE t>{self.transient:g}s: the same after the transient.",
            f"s reaches: first sample time after which the sliding variable stays within |s| <= {REACHING_BAND:g} "
            f"to the end, for at least {dwell} (the reaching phase is over).",
            f"observer error RMS t>{self.observer_transient:g}s: RMS of d_hat - d, the AFSMDO's estimate of each "
            "sample t_k minus the true lumped disturbance at t_k (plant FMU output d); observer within: first "
            f"sample time after which |d_hat - d| <= {OBSERVER_BAND:g} rad/s^2 to the end, for at least {dwell}.",
            f"chattering t>{self.transient:g}s: RMS of the torque's change from one sample to the next, "
            "tau(t_k+1) - tau(t_k), after the transient.",
            "Measured values with 3 significant digits (peak torque 5), times to the sample; table1.csv holds "
            "every digit.",
            "paper: Table 1 as printed (controllers 1-3; \">10\" is inf in table1.csv); controller 4 is not in it "
            f"(\"{NOT_IN_PAPER}\", an empty cell in table1.csv). "
            + "; ".join(f"controller {c}: {text}" for c, text in CONTROLLERS.items()) + ".",
        ]

    def cells(self) -> list[list[str]]:
        """The text of every cell, row by row (the Markdown and the printed table)."""
        columns = self.columns()
        return [[column.text(column.value(row)) for column in columns] for row in self.rows]

    def write_csv(self, path: Path) -> Path:
        """The same columns as the Markdown table, as numbers for a spreadsheet or pandas (csv_cell)."""
        columns = self.columns()
        with Path(path).open("w", newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow([column.header for column in columns])
            for row in self.rows:
                writer.writerow([csv_cell(column.value(row)) for column in columns])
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
        columns = self.columns()
        rows = [[column.name for column in columns], [f"({column.unit})" if column.unit else "" for column in columns],
                *self.cells()]
        widths = [max(len(row[i]) for row in rows) for i in range(len(columns))]
        lines = ["  ".join(cell.rjust(width) for cell, width in zip(row, widths)) for row in rows]
        lines.insert(2, "-" * len(lines[0]))
        return "\n".join(lines + self.notes())


def _paper_text(value: float, spec: str) -> str:
    """A cell of Table 1 back as the paper prints it (settling times with 2 decimals, RMSEs with 3)."""
    return NOT_IN_PAPER if math.isnan(value) else ">10" if math.isinf(value) else spec % value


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
