"""report.md of a reproduction: the table, the figures, the configuration as used, and the differences.

Every number in the report is read from the runs' recorded FMU outputs, from the Table1 built from
them, or from the scenario and the FMUs' model descriptions; the paper's printed values come from
armcosim.study.paper_table.PAPER_TABLE_1.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from fmpy import read_model_description

from armcosim.study.metrics import (
    OBSERVER_BAND,
    REACHING_BAND,
    SETTLING_DWELL,
    format_settling,
    rms,
    significant,
    torque_chattering,
    tracking_error,
)
from armcosim.study.paper_studies import (
    GAIN_STARTS,
    OBSERVER_INITIAL_ESTIMATES,
    REFINEMENT,
    Studies,
    TieRule,
    main_controller,
    open_key,
)
from armcosim.study.paper_table import CONTROLLERS, NOT_IN_PAPER, PAPER_TABLE_1, Table1, Table1Row
from armcosim.locations import without_shipped_paths
from armcosim.master.result import Result
from armcosim.master.scenario import Scenario


def _by_key(table: Table1) -> dict[tuple[int, int], Table1Row]:
    return {(row.controller, row.joint): row for row in table.rows}


def _joints(table: Table1) -> list[int]:
    """The joints the table measures (from its rows, not a fixed count)."""
    return sorted({row.joint for row in table.rows})


PAPER_STOP_TIME = 10.0       # s: Section V's runs (Figs. 2-7 span 0..10 s)
WHOLE_RUN = {"holds": "lower", "tie": "the same within the noise", "does not hold": "not lower"}


def _verdict(text: str) -> str:
    return text if text != "does not hold" else "**does not hold**"


def _n(value: float) -> str:
    return significant(value)


def _distinct(values: list[float]) -> list[str]:
    """The values with 3 significant digits, or as many more as it takes for different values to read
    differently (a verdict between two numbers must not rest on digits the report hides)."""
    digits = 3
    while digits < 17 and len({significant(v, digits) for v in values}) < len(set(values)):
        digits += 1
    return [significant(v, digits) for v in values]


def _ratio(value: float, paper: str) -> str:
    """value against a Table 1 cell, as a factor (no judgement of "near" or "far")."""
    return f"{value / float(paper):.3g} times the paper's {paper}"


def _initial_errors(result: Result, joint: int) -> tuple[float, float]:
    """(e(0), de(0)) of a joint: reference minus measured position and velocity at t_0."""
    e0 = float(tracking_error(result, joint)[0])
    de0 = float(result.column(f"trajectory.dq_ref[{joint}]")[0] - result.column(f"plant.dq[{joint}]")[0])
    return e0, de0


def _claims(table: Table1, results: dict[int, Result], studies: Studies, ties: TieRule) -> list[str]:
    """The paper's qualitative claims of Section V that the controllers run can test, each measured, with
    every comparison judged by the one TieRule."""
    row = _by_key(table)
    stop, after = table.stop_time, table.transient
    ran = set(results)

    def settling(value: float) -> str:
        return format_settling(value, stop)

    lines = []
    for joint in _joints(table):
        if {1, 2, 3} <= ran:
            r = {c: row[(c, joint)].metrics.rmse for c in (1, 2, 3)}
            lines.append(f"- Joint {joint}, RMSE controller 1 < controller 2 < controller 3 (Table 1): "
                         f"{_verdict(ties.ordered('rmse', joint, r))} ({' < '.join(_distinct(list(r.values())))} rad; "
                         f"noise of each step {ties.margins('rmse', joint, (1, 2, 3))} rad).")
        if {1, 2} <= ran:
            t = {c: row[(c, joint)].metrics.settling_time for c in (1, 2)}
            lines.append(f"- Joint {joint}, controller 1 settles before controller 2: "
                         f"{_verdict(ties.ordered('settling_time', joint, t))} ({settling(t[1])} s against "
                         f"{settling(t[2])} s, noise {ties.margins('settling_time', joint, (1, 2))} s; paper "
                         f"{row[(1, joint)].paper()[0]} s against {row[(2, joint)].paper()[0]} s)"
                         + _settling_over_unknowns(studies, ties, joint, stop) + ".")
        if 3 in ran:
            r3 = row[(3, joint)].metrics
            lines.append(f"- Joint {joint}, controller 3 does not settle within the run (Table 1: >10 s): "
                         f"{_verdict('holds' if math.isinf(r3.settling_time) else 'does not hold')} "
                         f"({settling(r3.settling_time)} s).")
    if {1, 4} <= ran:
        for joint in _joints(table):
            c1, c4 = row[(1, joint)].metrics, row[(4, joint)].metrics
            verdict = ties.ordered("rmse_after_transient", joint,
                                   {1: c1.rmse_after_transient, 4: c4.rmse_after_transient})
            whole = ties.ordered("rmse", joint, {1: c1.rmse, 4: c4.rmse})
            after_text = _distinct([c1.rmse_after_transient, c4.rmse_after_transient])
            whole_text = _distinct([c1.rmse, c4.rmse])
            line = (f"- Joint {joint}, controller 1 beats controller 4 (Fig. 5-6), judged by the RMSE for "
                    f"t > {after:g} s: {_verdict(verdict)} ({after_text[0]} against {after_text[1]} rad, a ratio of "
                    f"{c4.rmse_after_transient / c1.rmse_after_transient:.3g}; noise "
                    f"{ties.margins('rmse_after_transient', joint, (1, 4))} rad). Over the whole run controller "
                    f"1's RMSE is {WHOLE_RUN[whole]} ({whole_text[0]} against {whole_text[1]} rad)")
            if whole != "holds":
                e0 = _initial_errors(results[1], joint)[0]
                shares = [1.0 - _error_after_transient_share(results[c], joint, after) for c in (1, 4)]
                line += (f": e(0) = {e0:.3g} rad for both, and {100 * shares[0]:.3g} % / {100 * shares[1]:.3g} % "
                         f"of their sums of e^2 accumulate before t = {after:g} s")
            lines.append(line + ".")
    lines += _reaching_claims(table, ties)
    if 1 in ran:
        lines += _observer_claims(table, results, studies)
        lines.append(_chattering_claim(table, results, ties))
    return lines


def _settling_over_unknowns(studies: Studies, ties: TieRule, joint: int, stop: float) -> str:
    """How controller 1 against 2's settling order fares in each run of the paper's unknowns (the open
    study: the initial adaptive gains and state the paper does not give), judged by the same rule."""
    by = {(run.controller, run.label): studies.metrics(run) for run in studies.runs("open")}
    labels = [label for label in dict.fromkeys(label for _, label in by) if (1, label) in by and (2, label) in by]
    if not labels:
        return ""
    cells = {label: {c: by[(c, label)][joint].settling_time for c in (1, 2)} for label in labels}
    verdicts = {label: ties.ordered("settling_time", joint, cells[label]) for label in labels}
    if len(set(verdicts.values())) == 1:
        return (f"; the same ({verdicts[labels[0]]}) in every run of the paper's unknowns below "
                f"({', '.join(labels)})")
    worded = {"holds": "holds", "tie": "is a tie", "does not hold": "**reverses**"}
    return ("; it depends on what the paper does not give (the runs below): it "
            + "; ".join(f"{worded[verdicts[label]]} with {label} ({format_settling(cells[label][1], stop)} s against "
                        f"{format_settling(cells[label][2], stop)} s)" for label in labels))


def _chattering_claim(table: Table1, results: dict[int, Result], ties: TieRule) -> str:
    row = _by_key(table)
    joints, after = _joints(table), table.transient
    chatter = {c: {j: row[(c, j)].chattering for j in joints} for c in sorted(results)}
    flips = [_sign_flips_per_second(results[1], joint, after) for joint in joints]
    lower = [c for c in chatter if c != 1 and all(
        ties.ordered("chattering", j, {c: chatter[c][j], 1: chatter[1][j]}) == "holds" for j in joints)]
    higher = [c for c in chatter if c != 1 and all(
        ties.ordered("chattering", j, {1: chatter[1][j], c: chatter[c][j]}) == "holds" for j in joints)]
    slash = " / ".join
    noise = slash(f"{ties.noise[(1, j)]['chattering']:.1e}" for j in joints)
    text = ("- Fig. 4 is said to show \"almost no chattering\" in controller 1's torque. Our measure (RMS step "
            f"change of tau after the transient, {slash(f'joint {j}' for j in joints)}, N.m): "
            + ", ".join(f"controller {c} {slash(_n(v) for v in values.values())}" for c, values in chatter.items())
            + f" (noise of controller 1's: {noise})"
            + f". Controller 1's sliding variable s changes sign {slash(f'{f:.0f}' for f in flips)} times per "
              f"second for t > {after:g} s")
    if any(f > 0 for f in flips):
        text += ", and each flip moves the switching terms of the law, so its torque switches from sample to sample"
    if lower:
        text += (f"; by this measure it chatters more than controller{'s' * (len(lower) > 1)} "
                 f"{' and '.join(map(str, lower))}, beyond the noise")
    if higher:
        text += (f"; less than controller{'s' * (len(higher) > 1)} {' and '.join(map(str, higher))}, "
                 "beyond the noise")
    return text + "."


def _noise_note(studies: Studies, reported: dict) -> str:
    substeps = int(next(iter(reported.values()))["plant"]["substeps"])
    return (f"Each claim is computed from the runs. Every comparison below follows one rule: a difference counts "
            f"as a **tie** when it is within the numerical noise of the two numbers, the sum of how much each "
            f"changes when the plant integrates with {REFINEMENT * substeps} RK4 substeps per step instead of "
            f"{substeps} (one extra run per controller), plus, for times, one sample h = {studies.step_size:g} s "
            f"each, the resolution they are measured at. A number of a study run is judged with the noise of its "
            f"controller's main run. A time that did not settle (inside its band from then to the end, for at "
            f"least {SETTLING_DWELL:g} s before the end) reads \">{studies.stop_time:g}\". `studies.csv` holds the "
            "metrics of every extra run. The rule measures numerical reproducibility (how far a number moves "
            "with the integration's resolution), not statistical significance and not the distance to the "
            "paper's numbers: a difference beyond it is one the co-simulation resolves, not one a different "
            "scenario would keep.")


def _reaching_claims(table: Table1, ties: TieRule) -> list[str]:
    """Finite-time reaching of the sliding surface (Theorem 1), measured as |s| <= REACHING_BAND for good."""
    row = _by_key(table)
    stop, joints = table.stop_time, _joints(table)
    controllers = sorted({r.controller for r in table.rows})
    times = "; ".join(
        f"controller {c}: " + " / ".join(format_settling(row[(c, j)].metrics.reaching_time, stop) for j in joints) + " s"
        for c in controllers)
    never = [c for c in controllers if any(math.isinf(row[(c, j)].metrics.reaching_time) for j in joints)]
    line = (f"- The sliding variable reaches the surface in finite time (Theorem 1), measured as the first sample "
            f"time after which |s| <= {REACHING_BAND:g} to the end of the run, for at least {SETTLING_DWELL:g} s "
            f"({' / '.join(f'joint {j}' for j in joints)}): {times}.")
    if 1 in controllers:
        line += (f" For controller 1: {_verdict('does not hold' if 1 in never else 'holds')} (noise of its times: "
                 + " / ".join(f"{ties.noise[(1, j)]['reaching_time']:.3g}" for j in joints) + " s).")
    for c in (c for c in never if c != 1):
        off = [j for j in joints if math.isinf(row[(c, j)].metrics.reaching_time)]
        where = ("on any joint" if len(off) == len(joints) else
                 f"on joint{'s' * (len(off) > 1)} {' and '.join(map(str, off))}")
        line += f" Controller {c} does not stay there {where}."
    return [line]


def _disturbance_rate(result: Result, joint: int, after: float, window: int = 51) -> float:
    """max |dd/dt| of the plant's d for t > after, from d averaged over `window` samples (the motion, not the
    sample-to-sample switching of d that the torque's flips cause)."""
    d = result.column(f"plant.d[{joint}]")
    smooth = np.convolve(d, np.ones(window) / window, mode="valid")
    times = result.times[window // 2: window // 2 + len(smooth)]
    rate = np.gradient(smooth, times)
    return float(np.max(np.abs(rate[times > after])))


def _spread(rows: list, joint: int) -> float:
    """max - min of one joint's observer settling times over the initial estimates (rows of observer_rows())."""
    times = [r[4] for r in rows if r[1] == joint]
    return max(times) - min(times)


def _observer_claims(table: Table1, results: dict[int, Result], studies: Studies) -> list[str]:
    """The AFSMDO: its error after the transient, when it converges for a range of initial errors, b3_hat."""
    row = _by_key(table)
    result = results[1]
    joints = _joints(table)
    late = result.times > table.observer_transient
    lines = []
    for joint in joints:
        d = result.column(f"plant.d[{joint}]")[late]
        spread = rms(d - np.mean(d))
        error = row[(1, joint)].metrics.observer_error_rms
        lines.append(f"- Joint {joint}, the AFSMDO estimates the lumped disturbance (Fig. 7): for "
                     f"t > {table.observer_transient:g} s the RMS of d_hat - d is {_n(error)} rad/s^2, "
                     f"{100 * error / spread:.3g} % of the RMS variation of d itself ({_n(spread)} rad/s^2).")
    rows = studies.observer_rows()
    settled = [r[4] for r in rows]
    finals = [r[3] for r in rows]
    converged = all(map(math.isfinite, settled))
    lines.append(
        "- The observer converges in a fixed time, whatever its initial error (Theorem 2): "
        + _verdict("holds" if converged else "does not hold")
        + (f" in that every run stays within the band from {max(settled):.3g} s at the latest" if converged else
           f" in that {sum(not math.isfinite(t) for t in settled)} of {len(settled)} runs and joints do not settle")
        + f". Measured on controller 1 "
        f"with the initial estimate d_hat0 = {', '.join(f'{e:g}' for e in OBSERVER_INITIAL_ESTIMATES)} rad/s^2 "
        f"(initial errors d_hat0 - d(0) from {min(r[2] for r in rows):.3g} to {max(r[2] for r in rows):.3g} rad/s^2), "
        f"as the first sample time after which |d_hat - d| <= {OBSERVER_BAND:g} rad/s^2 to the end, for at least "
        f"{SETTLING_DWELL:g} s: "
        + "; ".join(f"d_hat0 = {r[0]:g}, joint {r[1]}: {format_settling(r[4], table.stop_time)} s" for r in rows)
        + (". The spread of these times over the initial errors, per joint (the theorem's claim: one joint's "
           "time does not grow with its initial error), is "
           + "; ".join(f"joint {joint}: {_spread(rows, joint):.3g} s" for joint in joints)
           + f" (both joints' times together span {max(settled) - min(settled):.3g} s, which mixes the two "
             "joints' different disturbances into the spread)"
           if converged else "")
        + f". Its error RMS for t > {table.observer_transient:g} s is "
          f"{_n(min(finals))} to {_n(max(finals))} rad/s^2 over these runs (Fig. 8).")
    b3 = [float(result.column(f"controller.b3_hat[{joint}]")[-1]) for joint in joints]
    rate = [_disturbance_rate(result, joint, table.observer_transient) for joint in joints]
    holds = all(b >= r for b, r in zip(b3, rate))
    lines.append(
        f"- The fixed-time proof needs the observer's switching gain b3 above |d'| (eq. 18-19). The adaptive "
        f"b3_hat (controller FMU output) ends at {' / '.join(_n(b) for b in b3)} "
        f"({' / '.join(f'joint {j}' for j in joints)}), while |d'| of the recorded d (averaged over 51 samples) "
        f"reaches {' / '.join(_n(r) for r in rate)} rad/s^3 for t > {table.observer_transient:g} s: the condition "
        + _verdict("holds" if holds else "does not hold")
        + ("." if holds else ", so the proof's premise is not met in these runs."))
    return lines


def _sign_flips_per_second(result: Result, joint: int, after: float) -> float:
    """How often the controller's sliding variable s[joint] changes sign, per second, for t > after."""
    late = result.times > after
    sliding = np.sign(result.column(f"controller.s[{joint}]")[late])
    duration = result.times[late][-1] - result.times[late][0]
    return float(np.count_nonzero(sliding[1:] != sliding[:-1]) / duration)


def _error_after_transient_share(result: Result, joint: int, transient: float) -> float:
    """The fraction of the whole run's sum of e^2 accumulated for t > transient (0 when e is 0 throughout)."""
    error = tracking_error(result, joint)
    total = float(np.sum(error ** 2))
    return float(np.sum(error[result.times > transient] ** 2) / total) if total > 0 else 0.0


def _step_of(result: Result) -> float:
    """The communication step of a run, from its recorded times."""
    return float(result.times[1] - result.times[0])


def _initial_state_text(table: Table1, results: dict[int, Result], controller: dict, plant: dict,
                        studies: Studies) -> str:
    """What the initial state does to the whole-run RMSE, from the main run's recorded errors."""
    main = main_controller(results)
    result, row, joints = results[main], _by_key(table), _joints(table)
    errors = {j: _initial_errors(result, j) for j in joints}
    q0 = ", ".join(str(plant[f"q0[{j}]"]) for j in joints)
    dq0 = ", ".join(str(plant[f"dq0[{j}]"]) for j in joints)
    away = [j for j in joints if abs(errors[j][0]) > table.band]
    head = (f"**The arm starts {max(abs(errors[j][0]) for j in away):.3g} rad from its reference "
            f"(joint {', '.join(map(str, away))} outside the {table.band:g} rad band).**" if away else
            f"**The arm starts within the {table.band:g} rad band of its reference.**")
    text = [head, f"The paper gives no initial state (paper note 10); these runs start at q(0) = [{q0}] rad, "
            f"dq(0) = [{dq0}] rad/s, so e(0) = [{', '.join(f'{errors[j][0]:.3g}' for j in joints)}] rad and "
            f"de(0) = [{', '.join(f'{errors[j][1]:.3g}' for j in joints)}] rad/s. For controller {main}:"]
    for joint in joints:
        metrics = row[(main, joint)].metrics
        before = 1.0 - _error_after_transient_share(result, joint, table.transient)
        paper = row[(main, joint)].paper()[1]
        sentence = (f"joint {joint}'s whole-run RMSE is {_n(metrics.rmse)} rad"
                    + (f" ({_ratio(metrics.rmse, paper)} rad)" if paper != NOT_IN_PAPER else "")
                    + f"; {100 * before:.3g} % of its sum of e^2 accumulates before t = {table.transient:g} s")
        if before > 0.5:
            sentence += (", so that RMSE measures mostly how fast the initial error is removed"
                         if joint in away else f", so that RMSE is mostly that of the first {table.transient:g} s")
        text.append(sentence + f"; after the transient the error is {_n(metrics.rmse_after_transient)} rad RMS.")
    on_reference = [studies.metrics(run) for run in studies.runs("open")
                    if run.controller == main and run.label == open_key(float(controller["k1_hat0"]), "reference")]
    if on_reference:
        text.append("Started on the reference (q(0) = q_d(0), dq(0) = dq_d(0); see what the paper leaves open, "
                    "below) its whole-run RMSE is "
                    + " / ".join(_n(on_reference[0][j].rmse) for j in joints) + " rad.")
    return " ".join(text)


def _differences(table: Table1, results: dict[int, Result], controller: dict, plant: dict,
                 studies: Studies) -> list[str]:
    row = _by_key(table)
    main = main_controller(results)
    joints = _joints(table)
    arm = ", ".join(f"{name} = {controller[name]}" for name in ("p1", "p2", "p3", "p4", "p5", "g"))
    settling = " / ".join(format_settling(row[(main, j)].metrics.settling_time, table.stop_time) for j in joints)
    paper_settling = " / ".join(row[(main, j)].paper()[0] for j in joints)
    return [
        _initial_state_text(table, results, controller, plant, studies),
        f"**The arm of reference [33] is not given.** Plant and controller use the two-link model of Liu Jinkun's "
        f"sliding-mode textbook ({arm}; paper note 9), with the plant's true model the nominal one divided by "
        f"1 - model_error = {1 - plant['model_error']:g}. These runs do not measure how much another arm moves the "
        "numbers; `--set plant.p1=... --set controller.p1=...` try one.",
        f"**The initial adaptive gains are not given.** We use k1_hat(0) = {controller['k1_hat0']} and "
        f"k3_hat(0) = {controller['k3_hat0']}, also controller 2's fixed gains (paper note 8). They set how "
        "fast the error falls in the first instants, hence the settling times and the whole-run RMSEs"
        + (": the table of what the paper leaves open, below, shows Table 1's cells for other values."
           if studies.runs("open") else "."),
        f"**\"Angular displacement adjustment time\" is not defined.** We report the settling time: the first time "
        f"after which |e| stays within {table.band:g} rad to the end of the run, for at least {SETTLING_DWELL:g} s "
        f"before the end (paper note 11; `--band` changes the band). Controller {main} settles at {settling} s"
        + (f" against the paper's {paper_settling} s" if main in PAPER_TABLE_1 else "")
        + "; a wider band gives the same or earlier times.",
        "**Sampled-data details the paper leaves open** (paper notes 1-7): the corrected surface, the observer's "
        "s_a taken as the backward difference of z over the step, and controller 4 read as controller 1 without "
        "d_hat in the law. Each is listed under the resolutions below.",
    ] + ([] if int(controller["fo_memory_length"]) == 0 else [
        "**D^a is truncated in these runs.** " + _fractional_text(int(controller["fo_memory_length"]),
                                                                  _step_of(results[main]))
        + " The window changes the after-transient error: compare with the default `fo_memory_length = 0`."])


def _open_section(table: Table1, studies: Studies, ties: TieRule) -> list[str]:
    """Table 1's cells for the values the paper does not give, and how far they move the comparison."""
    runs = studies.runs("open")
    if not runs:
        return ["No study run of the paper's unknowns: they are run for controllers 1-3 only."]
    by = {(run.controller, run.label): studies.metrics(run) for run in runs}
    labels = list(dict.fromkeys(run.label for run in runs))
    controllers = sorted({run.controller for run in runs})
    lines = [
        f"Section V gives neither the initial adaptive gains k1_hat(0), k3_hat(0) (paper note 8) nor the initial "
        f"state (paper note 10). Each cell below is one run of {table.stop_time:g} s: settling time (band "
        f"{table.band:g} rad) / RMSE (rad) over the whole run, with k1_hat(0) = k3_hat(0) = "
        f"{' or '.join(f'{g:g}' for g in GAIN_STARTS)} and the arm at rest at q = 0 or started on the reference "
        "(q(0) = q_d(0), dq(0) = dq_d(0), read from the trajectory FMU at t_0).",
        "",
        *studies.open_table(PAPER_TABLE_1),
        "",
    ]
    for joint in _joints(table):
        spans = []
        for controller in controllers:
            values = [by[(controller, label)][joint].rmse for label in labels]
            spans.append(f"controller {controller} {_n(min(values))} to {_n(max(values))}")
        line = (f"- Joint {joint}: the RMSE spans {', '.join(spans)} rad over these cells (paper "
                f"{', '.join(PAPER_TABLE_1[c].get(joint, (NOT_IN_PAPER, NOT_IN_PAPER))[1] for c in controllers)})")
        if len(controllers) > 1:
            verdicts = {label: ties.ordered("rmse", joint, {c: by[(c, label)][joint].rmse for c in controllers})
                        for label in labels}
            counts = {v: [label for label in labels if verdicts[label] == v] for v in ("holds", "tie", "does not hold")}
            line += (f"; the order controller {' < '.join(map(str, controllers))} holds in {len(counts['holds'])} "
                     f"of {len(labels)} columns"
                     + "".join(f", is a tie in {len(counts[v])} ({', '.join(counts[v])})" if v == "tie" else
                               f", does not hold in {len(counts[v])} ({', '.join(counts[v])})"
                               for v in ("tie", "does not hold") if counts[v]))
        lines.append(line + ".")
    return lines


def _fractional_text(memory: int, step_size: float) -> str:
    """How D^a e was computed in these runs (controller parameter fo_memory_length)."""
    if memory == 0:
        return ("D^a is the Grunwald-Letnikov sum over the whole history from the start of the run, as the paper's "
                "D^a (Riemann-Liouville, not Caputo): the last 8 lags directly, the older ones through a "
                "sum-of-exponentials form of the weights (`fo_memory_length = 0`; controller_fmu/fractional.py).")
    return (f"D^a is the Grunwald-Letnikov sum over the last {memory} samples only ({memory * step_size:g} s, "
            "`fo_memory_length`): the short-memory approximation, not the paper's D^a from t = 0.")


def _resolutions(scenario: Scenario, table: Table1, controller: dict, plant: dict) -> list[str]:
    form = controller["equivalent_form"]
    memory = int(controller["fo_memory_length"])
    return [
        "1. Surface, eq. 10 corrected: s = D^a e + m1 sig^l1(e) + m2 sig^l2(de), sig^p(x) = |x|^p sign(x).",
        "2. Error sign e = q_d - q.",
        f"3. Equivalent term of eq. 29/36: equivalent_form = {form} "
        + ("(the bracket as printed, D^a e + m1 l1 |e|^(l1-1))." if form == 1 else
           f"(derived from eq. 11, D^(a+1) e / de, |de| floored at de_floor = {controller['de_floor']} rad/s)."),
        "4. Controller 3 (eq. 37): s = de + m1 sig^l1(e), equivalent term m1 l1 |e|^(l1-1) de, adaptive laws "
        "13-14 as printed.",
        "5. Controller 4: controller 1 with d_hat left out of the law; the observer still runs.",
        f"6. Model error: true M, C, G = nominal / (1 - {plant['model_error']}); tau_d = "
        f"{plant['disturbance_offset[1]']} + {plant['disturbance_amplitude[1]']} sin(2 pi "
        f"{plant['disturbance_frequency[1]']} t) N.m (joint 1; joint 2: {plant['disturbance_offset[2]']} + "
        f"{plant['disturbance_amplitude[2]']} sin(2 pi {plant['disturbance_frequency[2]']} t)); lumped "
        "disturbance d = M0^-1 F_d, output by the plant FMU as d[i].",
        f"7. Observer: s_a = dz/dt as the backward difference of z over the step h = {scenario.step_size:g} s; "
        "m_hat, d_hat, b3_hat, the integral of eq. 12 and the adaptive gains advance by explicit Euler.",
        f"8. r_2 = 0.1, r_2 = 0.1 read as k2 = {controller['k2']}, k4 = {controller['k4']}; "
        f"k1_hat(0) = {controller['k1_hat0']}, k3_hat(0) = {controller['k3_hat0']}.",
        "9. The arm is the textbook two-link model (parameters p1..p5, g in the table below).",
        f"10. Initial state q(0) = [{plant['q0[1]']}, {plant['q0[2]']}] rad, "
        f"dq(0) = [{plant['dq0[1]']}, {plant['dq0[2]']}] rad/s.",
        f"11. Settling time into the band |e| <= {table.band:g} rad.",
        "Also: " + _fractional_text(memory, scenario.step_size),
    ]


def parameters_used(scenario: Scenario, reported: dict[int, dict[str, dict[str, object]]]
                    ) -> dict[str, dict[str, tuple[object, str, object]]]:
    """instance -> parameter -> (value, where it came from, model variable), every parameter of every FMU.

    reported: per controller variant, Master.parameters_used() of its run, i.e. the values the
    initialised FMUs reported back through FMI. The values shown are those of the main run
    (main_controller: controller 1 when it ran); the controller's `variant` lists every run's value."""
    main = main_controller(reported)
    used = {}
    for name, spec in scenario.instances.items():
        used[name] = {}
        for variable in read_model_description(str(spec.fmu)).modelVariables:
            if variable.causality != "parameter":
                continue
            value = reported[main][name][variable.name]
            if name == "controller" and variable.name == "variant":
                value = ", ".join(str(reported[v][name][variable.name]) for v in sorted(reported))
            source = "scenario" if variable.name in spec.parameters else "FMU default"
            used[name][variable.name] = (value, source, variable)
    return used


def _parameter_rows(used: dict[str, dict[str, tuple[object, str, object]]]) -> list[str]:
    lines = ["| instance | parameter | value used | unit | from | meaning |", "| --- | --- | ---: | --- | --- | --- |"]
    for name, parameters in used.items():
        for parameter, (value, source, variable) in parameters.items():
            if name == "controller" and parameter == "variant":
                source = "one run each"
            meaning = (variable.description or "").replace("|", "\\|")
            lines.append(f"| {name} | `{parameter}` | {value} | {variable.unit or ''} | {source} | {meaning} |")
    return lines


def _smooth_step_change(result: Result, joint: int, after: float, window: int = 51) -> float:
    """The chattering measure of the torque averaged over `window` samples: the part that follows the motion."""
    torque = result.column(f"controller.tau[{joint}]")
    smooth = np.convolve(torque, np.ones(window) / window, mode="valid")
    times = result.times[window // 2: window // 2 + len(smooth)]
    return torque_chattering(times, smooth, after=after)


def _chattering_note(table: Table1, results: dict[int, Result], step_size: float) -> str:
    main = main_controller(results)
    joints = _joints(table)
    smooth = [_smooth_step_change(results[main], joint, table.transient) for joint in joints]
    return (f"How to read the chattering column: a torque that only followed the motion would change little per "
            f"sample; controller {main}'s torque averaged over 51 samples changes by "
            f"{' / '.join(_n(v) for v in smooth)} N.m RMS per sample ({' / '.join(f'joint {j}' for j in joints)}, "
            f"t > {table.transient:g} s, h = {step_size:g} s). Each sign flip of "
            "the switching terms k4 sign(s) and |s|^(1/2) sign(s) adds a jump, so values well above that are "
            f"chattering. Taken for t > {table.transient:g} s so that the peak at t = 0 does not mask the steady "
            "state; it depends on h, so compare runs of the same step only.")


def write_report(path: Path, scenario: Scenario, table: Table1, results: dict[int, Result],
                 reported: dict[int, dict[str, dict[str, object]]], figures: list[tuple[Path, str]], command: str,
                 result_files: dict[int, Path], studies: Studies) -> Path:
    """Write report.md beside the table and the figures (figure links are relative).

    reported: per controller variant, the parameter values its FMUs reported (Master.parameters_used())."""
    simulation = (f"start {scenario.start_time:g} s, stop {scenario.stop_time:g} s, step h = {scenario.step_size:g} s "
                  f"({scenario.step_count} steps), master algorithm {scenario.algorithm}, step order "
                  f"{', '.join(scenario.order)}")
    used = parameters_used(scenario, reported)
    ties = TieRule(studies.noise(results))
    controller, plant = ({k: v[0] for k, v in used[name].items()} for name in ("controller", "plant"))
    fmus = ", ".join(f"`{name}`: {spec.fmu.name}" for name, spec in scenario.instances.items())
    sections = [
        "# Reproduction of Section V of the paper through FMI co-simulation",
        "",
        "The paper *Adaptive Fractional-Order Non-Singular Fast Terminal Sliding Mode Control Based on Fixed "
        "Time Disturbance Observer for Manipulators* proposes a controller for a two-link robot arm whose model "
        "is known only approximately and which is pushed by an external disturbance. Its Section V makes the "
        "arm follow q_d1 = sin(3t), q_d2 = cos(3t) rad with four controllers and compares them in Table 1 and "
        "Figures 2 to 7. Here the arm, the controller and the reference are separate FMI 2.0 co-simulation FMUs "
        "stepped by a fixed-step master; every number and curve below comes from the FMUs' outputs recorded "
        "at each communication point.",
        "",
        *([f"**This reproduction stops at t = {scenario.stop_time:g} s, before the paper's {PAPER_STOP_TIME:g} s: "
           f"its numbers (RMSE, settling, chattering, observer error) are those of 0..{scenario.stop_time:g} s, "
           "not of the paper's window, and Table 1's paper columns are for the whole 10 s.**", ""]
          if scenario.stop_time < PAPER_STOP_TIME else []),
        "Regenerate everything in this folder with:",
        "",
        f"```\n{command}\n```",
        "",
        "## The controllers",
        "",
        *[f"- **controller {c}**: {text} (`controller.variant = {c}`); recorded outputs in "
          f"`{result_files[c].name}`, run record `{result_files[c].stem.replace('_result', '_run')}.json`"
          for c, text in CONTROLLERS.items() if c in result_files],
        "",
        "## Table 1, ours beside the paper's",
        "",
        table.to_markdown(),
        "",
        _chattering_note(table, results, scenario.step_size),
        "",
        "## The paper's claims, checked",
        "",
        _noise_note(studies, reported),
        "",
        *_claims(table, results, studies, ties),
        "",
        "## Figures",
        "",
        *[f"**{caption}**\n\n![{caption}]({figure.name})\n" for figure, caption in figures],
        "## Where and why our numbers differ from the paper",
        "",
        *[f"- {text}" for text in _differences(table, results, controller, plant, studies)],
        "",
        "## What the paper leaves open",
        "",
        *_open_section(table, studies, ties),
        "",
        "## Configuration used",
        "",
        f"Scenario `{without_shipped_paths(str(scenario.source or scenario.name))}`: {simulation}. FMUs: {fmus}. "
        f"Settling band "
        f"{table.band:g} rad; transient for the RMSE after it and for the chattering {table.transient:g} s; "
        f"observer transient {table.observer_transient:g} s.",
        "",
        "Resolutions of the paper's gaps (numbered as in docs/paper-notes.md) that these runs use:",
        "",
        *_resolutions(scenario, table, controller, plant),
        "",
        f"Every parameter, as the initialised FMUs reported it back through FMI (controller "
        f"{main_controller(results)}'s run; the runs "
        "differ only in `variant`). \"scenario\" marks values the scenario file or a `--set` override gave; "
        "`controllerN_run.json` holds the same for each run, with the software versions:",
        "",
        *_parameter_rows(used),
        "",
        "Connections (input = output): "
        + "; ".join(f"`{target}` = `{source}`" for target, source in scenario.connections.items()) + ".",
        "",
    ]
    path = Path(path)
    path.write_text("\n".join(sections))
    return path
