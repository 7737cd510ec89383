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
    JOINTS,
    OBSERVER_BAND,
    REACHING_BAND,
    format_settling,
    rms,
    torque_chattering,
    tracking_error,
)
from armcosim.study.paper_figures import PAPER_FIGURES
from armcosim.study.paper_studies import (
    GAIN_STARTS,
    OBSERVER_INITIAL_ESTIMATES,
    REFINEMENT,
    TABLE1_CONTROLLERS,
    Studies,
    compare,
    open_key,
    rmse_text,
)
from armcosim.study.paper_table import CONTROLLERS, PAPER_TABLE_1, Table1, Table1Row
from armcosim.master.result import Result
from armcosim.master.scenario import Scenario


def _by_key(table: Table1) -> dict[tuple[int, int], Table1Row]:
    return {(row.controller, row.joint): row for row in table.rows}


WHOLE_RUN = {"holds": "lower", "tie": "the same within the noise", "does not hold": "not lower"}


def _verdict(text: str) -> str:
    return text if text != "does not hold" else "**does not hold**"


def _claims(table: Table1, results: dict[int, Result], studies: Studies) -> list[str]:
    """The paper's qualitative claims of Section V, each measured on our runs, with "tie" inside the noise."""
    row = _by_key(table)
    noise = studies.noise(results)
    stop, after = table.stop_time, table.transient

    def settling(value: float) -> str:
        return format_settling(value, stop)

    def ordered(metric: str, controllers: tuple[int, ...], joint: int) -> tuple[str, float]:
        """Verdict on metric(c1) < metric(c2) < ..., and the noise that decides a tie (sum over each pair)."""
        values = [getattr(row[(c, joint)].metrics, metric) for c in controllers]
        pair_noise = [noise[(a, joint)][metric] + noise[(b, joint)][metric]
                      for a, b in zip(controllers, controllers[1:])]
        verdicts = [compare(x, y, n) for x, y, n in zip(values, values[1:], pair_noise)]
        worst = ("does not hold" if "does not hold" in verdicts else "tie" if "tie" in verdicts else "holds")
        return worst, max(pair_noise)

    lines = []
    for joint in JOINTS:
        r1, r2, r3 = (row[(c, joint)].metrics for c in (1, 2, 3))
        verdict, margin = ordered("rmse", (1, 2, 3), joint)
        lines.append(f"- Joint {joint}, RMSE controller 1 < controller 2 < controller 3 (Table 1): "
                     f"{_verdict(verdict)} ({r1.rmse:.4f} < {r2.rmse:.4f} < {r3.rmse:.4f} rad; noise "
                     f"{margin:.1e} rad).")
        verdict, margin = ordered("settling_time", (1, 2), joint)
        lines.append(f"- Joint {joint}, controller 1 settles before controller 2: {_verdict(verdict)} "
                     f"({settling(r1.settling_time)} s against {settling(r2.settling_time)} s, noise {margin:.3g} s"
                     f"; paper {row[(1, joint)].paper()[0]} s against {row[(2, joint)].paper()[0]} s).")
        lines.append(f"- Joint {joint}, controller 3 does not settle within the run (Table 1: >10 s): "
                     f"{_verdict('holds' if math.isinf(r3.settling_time) else 'does not hold')} "
                     f"({settling(r3.settling_time)} s).")
    for joint in JOINTS:
        c1, c4 = row[(1, joint)].metrics, row[(4, joint)].metrics
        e0 = float(tracking_error(results[1], joint)[0])
        verdict, margin = ordered("rmse_after_transient", (1, 4), joint)
        whole = compare(c1.rmse, c4.rmse, noise[(1, joint)]["rmse"] + noise[(4, joint)]["rmse"])
        line = (f"- Joint {joint}, controller 1 beats controller 4 (Fig. 5-6), judged by the RMSE for t > {after:g} s: "
                f"{_verdict(verdict)} ({c1.rmse_after_transient:.2e} against {c4.rmse_after_transient:.2e} rad, a "
                f"ratio of {c4.rmse_after_transient / c1.rmse_after_transient:.3g}; noise {margin:.1e} rad). Over "
                f"the whole run controller 1's RMSE is {WHOLE_RUN[whole]} ({c1.rmse:.4f} against {c4.rmse:.4f} rad)")
        if whole != "holds":
            line += (f": both controllers first remove the same initial error e(0) = {e0:.3g} rad, and that "
                     "transient dominates the whole-run figure; hence the judgement after it")
        lines.append(line + ".")
    lines += _reaching_claims(table, noise)
    lines += _observer_claims(table, results, studies)
    chatter = {c: [row[(c, j)].chattering for j in JOINTS] for c in CONTROLLERS}
    flips = [_sign_flips_per_second(results[1], joint, after) for joint in JOINTS]
    lower = [c for c in CONTROLLERS if c != 1 and all(
        compare(chatter[c][j - 1], chatter[1][j - 1], noise[(c, j)]["chattering"] + noise[(1, j)]["chattering"])
        == "holds" for j in JOINTS)]
    lines.append("- Fig. 4 is said to show \"almost no chattering\" in controller 1's torque. Our measure (RMS step "
                 "change of tau after the transient, joint 1 / joint 2, N.m): "
                 + ", ".join(f"controller {c} {a:.3f} / {b:.3f}" for c, (a, b) in chatter.items())
                 + f" (noise of controller 1's: {noise[(1, 1)]['chattering']:.1e} / {noise[(1, 2)]['chattering']:.1e})"
                 + f". Controller 1's sliding variable s changes sign {flips[0]:.0f} / {flips[1]:.0f} times per "
                   f"second for t > {after:g} s, and each flip moves the switching terms of the law, so its torque "
                   "is bounded and smooth at the scale of Fig. 4 but switches from sample to sample (Fig. 4's "
                   "after-transient panel)"
                 + (f"; by this measure it chatters more than controller{'s' * (len(lower) > 1)} "
                    f"{' and '.join(map(str, lower))}, beyond the noise." if lower else "."))
    return lines


def _noise_note(studies: Studies, reported: dict) -> str:
    substeps = int(reported[1]["plant"]["substeps"])
    return (f"Each claim is computed from the runs. A difference counts as a **tie** when it is within the numerical "
            f"noise of the two numbers: the sum of how much each changes when the plant integrates with "
            f"{REFINEMENT * substeps} RK4 substeps per step instead of {substeps} (one extra run per controller), "
            f"plus, for times, one sample h = {studies.step_size:g} s each, the resolution they are measured at. "
            f"`studies.csv` holds the metrics of every extra run.")


def _reaching_claims(table: Table1, noise: dict) -> list[str]:
    """Finite-time reaching of the sliding surface (Theorem 1), measured as |s| <= REACHING_BAND for good."""
    row = _by_key(table)
    stop = table.stop_time
    times = "; ".join(
        f"controller {c}: " + " / ".join(format_settling(row[(c, j)].metrics.reaching_time, stop) for j in JOINTS) + " s"
        for c in CONTROLLERS)
    never = [c for c in CONTROLLERS if any(math.isinf(row[(c, j)].metrics.reaching_time) for j in JOINTS)]
    reached = [c for c in CONTROLLERS if c not in never]
    verdict = "holds" if 1 in reached else "does not hold"
    return [f"- The sliding variable reaches the surface in finite time (Theorem 1), measured as the first sample "
            f"time after which |s| <= {REACHING_BAND:g} to the end of the run (joint 1 / joint 2): {times}. For "
            f"controller 1: {_verdict(verdict)}"
            + (f"; controller{'s' * (len(never) > 1)} {' and '.join(map(str, never))} never stay{'s' * (len(never) == 1)} "
               "there" if never else "")
            + f" (noise of controller 1's times: {noise[(1, 1)]['reaching_time']:.3g} / "
              f"{noise[(1, 2)]['reaching_time']:.3g} s)."]


def _disturbance_rate(result: Result, joint: int, after: float, window: int = 51) -> float:
    """max |dd/dt| of the plant's d for t > after, from d averaged over `window` samples (the motion, not the
    sample-to-sample switching of d that the torque's flips cause)."""
    d = result.column(f"plant.d[{joint}]")
    smooth = np.convolve(d, np.ones(window) / window, mode="valid")
    times = result.times[window // 2: window // 2 + len(smooth)]
    rate = np.gradient(smooth, times)
    return float(np.max(np.abs(rate[times > after])))


def _observer_claims(table: Table1, results: dict[int, Result], studies: Studies) -> list[str]:
    """The AFSMDO: its error after the transient, when it converges for a range of initial errors, b3_hat."""
    row = _by_key(table)
    result = results[1]
    late = result.times > table.observer_transient
    lines = []
    for joint in JOINTS:
        d = result.column(f"plant.d[{joint}]")[late]
        spread = rms(d - np.mean(d))
        error = row[(1, joint)].metrics.observer_error_rms
        lines.append(f"- Joint {joint}, the AFSMDO estimates the lumped disturbance (Fig. 7): for "
                     f"t > {table.observer_transient:g} s the RMS of d_hat - d is {error:.4f} rad/s^2, "
                     f"{100 * error / spread:.1f} % of the RMS variation of d itself ({spread:.3f} rad/s^2).")
    rows = studies.observer_rows()
    settled = [r[4] for r in rows]
    finals = [r[3] for r in rows]
    converged = all(map(math.isfinite, settled))
    lines.append(
        "- The observer converges in a fixed time, whatever its initial error (Theorem 2): "
        + _verdict("holds" if converged else "does not hold")
        + (f" in that every run stays within the band from {max(settled):.3g} s at the latest" if converged else "")
        + f". Measured on controller 1 "
        f"with the initial estimate d_hat0 = {', '.join(f'{e:g}' for e in OBSERVER_INITIAL_ESTIMATES)} rad/s^2 "
        f"(initial errors d_hat0 - d(0) from {min(r[2] for r in rows):.3g} to {max(r[2] for r in rows):.3g} rad/s^2), "
        f"as the first sample time after which |d_hat - d| <= {OBSERVER_BAND:g} rad/s^2 to the end: "
        + "; ".join(f"d_hat0 = {r[0]:g}, joint {r[1]}: {format_settling(r[4], table.stop_time)} s" for r in rows)
        + f". The spread of these times over the initial errors is "
          f"{(max(settled) - min(settled)) if converged else math.inf:.3g} s. The error "
          f"then stays bounded rather than going to zero: its RMS for t > {table.observer_transient:g} s is "
          f"{min(finals):.3g} to {max(finals):.3g} rad/s^2 over these runs (Fig. 8).")
    b3 = [float(result.column(f"controller.b3_hat[{joint}]")[-1]) for joint in JOINTS]
    rate = [_disturbance_rate(result, joint, table.observer_transient) for joint in JOINTS]
    lines.append(
        f"- The fixed-time proof needs the observer's switching gain b3 above |d'| (eq. 18-19). The adaptive "
        f"b3_hat (controller FMU output) ends at {b3[0]:.3g} / {b3[1]:.3g} (joint 1 / joint 2), while |d'| of the "
        f"recorded d (averaged over 51 samples) reaches {rate[0]:.3g} / {rate[1]:.3g} rad/s^3 for "
        f"t > {table.observer_transient:g} s: the condition "
        + _verdict("holds" if all(b >= r for b, r in zip(b3, rate)) else "does not hold")
        + ", which is why the error stays bounded instead of vanishing.")
    return lines


def _sign_flips_per_second(result: Result, joint: int, after: float) -> float:
    """How often the controller's sliding variable s[joint] changes sign, per second, for t > after."""
    late = result.times > after
    sliding = np.sign(result.column(f"controller.s[{joint}]")[late])
    duration = result.times[late][-1] - result.times[late][0]
    return float(np.count_nonzero(sliding[1:] != sliding[:-1]) / duration)


def _error_after_transient_share(result: Result, joint: int, transient: float) -> tuple[float, float]:
    """(e(0), fraction of the whole run's sum of e^2 accumulated for t > transient)."""
    error = tracking_error(result, joint)
    late = result.times > transient
    return float(error[0]), float(np.sum(error[late] ** 2) / np.sum(error ** 2))


def _step_of(result: Result) -> float:
    """The communication step of a run, from its recorded times."""
    return float(result.times[1] - result.times[0])


def _differences(table: Table1, results: dict[int, Result], controller: dict, plant: dict,
                 studies: Studies) -> list[str]:
    row = _by_key(table)
    on_reference = [studies.metrics(run)[2].rmse for run in studies.runs("open")
                    if run.controller == 1 and run.label == open_key(float(controller["k1_hat0"]), "reference")]
    on_reference = on_reference[0] if on_reference else math.nan
    e0, late_share = _error_after_transient_share(results[1], 2, table.transient)
    e0_joint1 = float(tracking_error(results[1], 1)[0])
    c1 = [row[(1, j)] for j in JOINTS]
    arm = ", ".join(f"{name} = {controller[name]}" for name in ("p1", "p2", "p3", "p4", "p5", "g"))
    return [
        f"**Joint 2 starts {e0:.3g} rad away from its reference.** The paper gives no initial state; we start "
        f"at rest at q(0) = [{plant['q0[1]']}, {plant['q0[2]']}] rad (paper note 10) while q_d2(0) = cos 0 = 1. "
        f"For controller 1, all but a fraction {late_share:.1e} of joint 2's sum of squared errors over the run "
        f"accumulates before t = {table.transient:g} s, so its whole-run RMSE ({c1[1].metrics.rmse:.4f} rad) "
        f"measures how fast that initial error is removed, not the tracking precision, and cannot approach the paper's "
        f"{c1[1].paper()[1]} rad; started on the reference it is {on_reference:.2g} rad (see what the paper leaves "
        f"open, below). After the transient the error is {c1[1].metrics.rmse_after_transient:.2e} rad RMS. Joint 1 "
        f"starts with e(0) = {e0_joint1:.3g} rad and lands near Table 1 ({c1[0].metrics.rmse:.4f} against "
        f"{c1[0].paper()[1]} rad).",
        f"**The arm of reference [33] is not given.** Plant and controller use the two-link model of Liu Jinkun's "
        f"sliding-mode textbook ({arm}; paper note 9), with the plant's true model the nominal one divided by "
        f"1 - model_error = {1 - plant['model_error']:g}. These runs do not measure how much another arm moves the "
        "numbers; `--set plant.p1=... --set controller.p1=...` try one.",
        f"**The initial adaptive gains are not given.** We use k1_hat(0) = {controller['k1_hat0']} and "
        f"k3_hat(0) = {controller['k3_hat0']}, also controller 2's fixed gains (paper note 8). They set how "
        "fast the error falls in the first instants, hence the settling times and the whole-run RMSEs: the table "
        "of what the paper leaves open, below, shows Table 1's cells for other values.",
        f"**\"Angular displacement adjustment time\" is not defined.** We report the settling time: the first time "
        f"after which |e| stays within {table.band:g} rad to the end of the run (paper note 11; `--band` changes "
        f"it). Our controller 1 settles at {format_settling(c1[0].metrics.settling_time, table.stop_time)} / "
        f"{format_settling(c1[1].metrics.settling_time, table.stop_time)} s against the paper's "
        f"{c1[0].paper()[0]} / {c1[1].paper()[0]} s; a wider band gives earlier times.",
        "**Sampled-data details the paper leaves open** (paper notes 1-7): the corrected surface, the observer's "
        "s_a taken as the backward difference of z over the step, and controller 4 read as controller 1 without "
        "d_hat in the law. Each is listed under the resolutions below.",
    ] + ([] if int(controller["fo_memory_length"]) == 0 else [
        "**D^a is truncated in these runs.** " + _fractional_text(int(controller["fo_memory_length"]),
                                                                  _step_of(results[1]))
        + " The window changes the after-transient error: compare with the default `fo_memory_length = 0`."])


def _open_section(table: Table1, studies: Studies) -> list[str]:
    """Table 1's cells for the values the paper does not give, and how far they move the comparison."""
    runs = studies.runs("open")
    by = {(run.controller, run.label): studies.metrics(run) for run in runs}
    labels = list(dict.fromkeys(run.label for run in runs))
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
    for joint in JOINTS:
        spans = []
        for controller in TABLE1_CONTROLLERS:
            values = [by[(controller, label)][joint].rmse for label in labels]
            spans.append(f"controller {controller} {rmse_text(min(values))} to {rmse_text(max(values))}")
        ordered = [label for label in labels
                   if by[(1, label)][joint].rmse < by[(2, label)][joint].rmse < by[(3, label)][joint].rmse]
        lines.append(f"- Joint {joint}: the RMSE spans {', '.join(spans)} rad over these cells (paper "
                     f"{', '.join(PAPER_TABLE_1[c][joint][1] for c in TABLE1_CONTROLLERS)}); the order controller 1 "
                     f"< 2 < 3 holds in {len(ordered)} of {len(labels)} columns"
                     + (f" (not with {', '.join(label for label in labels if label not in ordered)})"
                        if len(ordered) < len(labels) else "") + ".")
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
    initialised FMUs reported back through FMI. The values shown are those of controller 1's run;
    the controller's `variant` lists every run's value."""
    used = {}
    for name, spec in scenario.instances.items():
        used[name] = {}
        for variable in read_model_description(str(spec.fmu)).modelVariables:
            if variable.causality != "parameter":
                continue
            value = reported[1][name][variable.name]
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


def _chattering_note(table: Table1, result: Result, step_size: float) -> str:
    smooth = [_smooth_step_change(result, joint, table.transient) for joint in JOINTS]
    return (f"How to read the chattering column: a torque that only followed the motion would change little per "
            f"sample; controller 1's torque averaged over 51 samples changes by {smooth[0]:.3f} / {smooth[1]:.3f} N.m "
            f"RMS per sample (joint 1 / joint 2, t > {table.transient:g} s, h = {step_size:g} s). Each sign flip of "
            "the switching terms k4 sign(s) and |s|^(1/2) sign(s) adds a jump, so values well above that are "
            f"chattering. Taken for t > {table.transient:g} s so that the peak at t = 0 does not mask the steady "
            "state; it depends on h, so compare runs of the same step only.")


def write_report(path: Path, scenario: Scenario, table: Table1, results: dict[int, Result],
                 reported: dict[int, dict[str, dict[str, object]]], figures: list[Path], command: str,
                 result_files: dict[int, Path], studies: Studies) -> Path:
    """Write report.md beside the table and the figures (figure links are relative).

    reported: per controller variant, the parameter values its FMUs reported (Master.parameters_used())."""
    simulation = (f"start {scenario.start_time:g} s, stop {scenario.stop_time:g} s, step h = {scenario.step_size:g} s "
                  f"({scenario.step_count} steps), master algorithm {scenario.algorithm}, step order "
                  f"{', '.join(scenario.order)}")
    used = parameters_used(scenario, reported)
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
        _chattering_note(table, results[1], scenario.step_size),
        "",
        "## The paper's claims, checked",
        "",
        _noise_note(studies, reported),
        "",
        *_claims(table, results, studies),
        "",
        "## Figures",
        "",
        *[f"**{PAPER_FIGURES[figure.name]}**\n\n![{PAPER_FIGURES[figure.name]}]({figure.name})\n"
          for figure in figures],
        "## Where and why our numbers differ from the paper",
        "",
        *[f"- {text}" for text in _differences(table, results, controller, plant, studies)],
        "",
        "## What the paper leaves open",
        "",
        *_open_section(table, studies),
        "",
        "## Configuration used",
        "",
        f"Scenario `{scenario.source or scenario.name}`: {simulation}. FMUs: {fmus}. Settling band "
        f"{table.band:g} rad; transient for the RMSE after it and for the chattering {table.transient:g} s; "
        f"observer transient {table.observer_transient:g} s.",
        "",
        "Resolutions of the paper's gaps (numbered as in docs/paper-notes.md) that these runs use:",
        "",
        *_resolutions(scenario, table, controller, plant),
        "",
        "Every parameter, as the initialised FMUs reported it back through FMI (controller 1's run; the runs "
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
