"""Tracking metrics of a manipulator run, computed from recorded FMU outputs.

joint_metrics() follows the signals a scenario's [tracking] section names (TrackedJoint); the
defaults are the paper scenario's: plant.q[i], trajectory.q_ref[i], controller.tau[i],
controller.d_hat[i], plant.d[i], controller.s[i] and controller.e[i]. The tracking error is taken
from the reference and measured columns, which belong to the same communication point.

A controller output belongs to the instant the controller sampled, not to the row that records it
(docs/master.md): in the paper scenario (Gauss-Seidel, controller first) row t_(k+1) holds the
outputs of the sample taken at t_k, and row t_0 the initial outputs. When a joint names the
controller's own sample of the error (`sampled_error`, the paper controller's e[i]), that lag is read
from the data (it equals reference - measured of the row it sampled, to the bit), and every estimate
is paired with the instant it estimates, whatever the master's algorithm and step order; without it
the outputs are taken as belonging to the row that records them.

Actuator limits (torque_limits): a joint whose torque drives a plant input tau[i] of a plant with an
effort[i] parameter (a robot's: the description's effort limit) is checked against it: its demand
exceeded the limit when its peak |tau| reached it, a controller that clips (clip_torque = 1) holding
a clipped joint at +-tau_max[i] exactly. The table gets an effort column and run.json a
torque_limits list, clipped or not.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from armcosim.master.result import Result

JOINTS = (1, 2)


@dataclass(frozen=True)
class TrackedJoint:
    """The recorded signals of one tracked joint; the optional ones may be None (reported as nan)."""

    reference: str
    measured: str
    torque: str | None = None
    estimate: str | None = None          # the observer's disturbance estimate
    disturbance: str | None = None       # the true disturbance it estimates
    surface: str | None = None           # the controller's sliding variable, for the reaching time
    sampled_error: str | None = None     # the controller's own sample of reference - measured: the instant
    #                                      its outputs belong to


#: The paper scenario's signals (scenarios/paper.toml names the same in its [tracking] section).
PAPER_JOINTS = tuple(TrackedJoint(f"trajectory.q_ref[{j}]", f"plant.q[{j}]", f"controller.tau[{j}]",
                                  f"controller.d_hat[{j}]", f"plant.d[{j}]", f"controller.s[{j}]",
                                  f"controller.e[{j}]") for j in JOINTS)
#: |s| below this (rad, the unit of e) counts as on the sliding surface: s hovers near 1e-6 once
#: there in controllers 1-3 at h = 1 ms, and is of order 1e-1 during the reaching phase.
REACHING_BAND = 1e-3
#: |d_hat - d| below this (rad/s2) counts as converged: about 2 % of the paper scenario's lumped
#: disturbance range (~5 rad/s2), a few times the observer's steady-state error (max ~0.07).
OBSERVER_BAND = 0.1
#: A series has settled into its band (|e|, |s| or |d_hat - d|) only if it stays inside from that time to
#: the end of the run and the run goes on for at least this long after it (s); otherwise it has not
#: settled. 1.1 s is longer than half the period of the paper's reference q_d = sin 3t, cos 3t
#: (pi/3 = 1.05 s), the interval at which a residual periodic |e| peaks (controller 4's joint 2 leaves
#: the 0.02 rad band once per such interval): inside for that long, the series has passed a peak inside
#: the band, and is not merely inside because the run ended between two peaks.
SETTLING_DWELL = 1.1


@dataclass(frozen=True)
class JointMetrics:
    joint: int
    rmse: float                  # position error RMSE over the whole run (rad)
    rmse_after_transient: float  # position error RMSE for t > transient (rad)
    settling_time: float         # first time after which |e| stays in the band to the end, at least
    #                              SETTLING_DWELL before the end (s); inf if not settled
    peak_torque: float           # max |tau| (N.m)
    observer_error_rms: float    # RMS of d_hat(t_k) - d(t_k) for t_k > observer_transient (rad/s2)
    reaching_time: float         # the same for |s| <= REACHING_BAND, over the controller's samples (s)
    observer_settling_time: float  # the same for |d_hat - d| <= OBSERVER_BAND (s)


def recorded(joints: tuple[TrackedJoint, ...], names: list[str]
             ) -> tuple[tuple[TrackedJoint, ...], list[tuple[str, str]]]:
    """(the joints with each optional signal that was not recorded left out, (field, name) of each left out).

    A run that records a subset (--record) still has the measures its signals allow: the RMSE and the
    settling time need only the reference and the measured position, which stay (MetricsAccumulator
    raises KeyError without them); the others read n/a. Without the sampled error, the controller's
    outputs are taken as belonging to the row that records them."""
    left_out: list[tuple[str, str]] = []
    kept = []
    for joint in joints:
        missing = {key: None for key in ("torque", "estimate", "disturbance", "surface", "sampled_error")
                   if getattr(joint, key) is not None and getattr(joint, key) not in names}
        left_out += [(key, getattr(joint, key)) for key in missing]
        kept.append(dataclasses.replace(joint, **missing))
    return tuple(kept), left_out


def unpaired_on_multirate(joints: tuple[TrackedJoint, ...], step_multiples: dict[str, int]
                          ) -> tuple[TrackedJoint, ...]:
    """The joints as a run's rows measure them: on a multi-rate plan (an instance stepping every m > 1
    base steps) a controller's sample is held over several rows, so no joint is paired by its
    sampled error."""
    if max(step_multiples.values()) > 1:
        return tuple(dataclasses.replace(joint, sampled_error=None) for joint in joints)
    return joints


def tracking_error(result: Result, joint: int) -> np.ndarray:
    """e = q_ref - q at every recorded communication point (eq. 8), for the paper scenario's names."""
    return _error(result, PAPER_JOINTS[joint - 1])


def _error(result: Result, tracked: TrackedJoint) -> np.ndarray:
    return result.column(tracked.reference) - result.column(tracked.measured)          # eq. 8


def controller_sample_lag(result: Result, tracked: TrackedJoint = PAPER_JOINTS[0]) -> int:
    """How many rows the controller's sample instant precedes the row that records its outputs: 1 or 0.

    1 when the controller samples before the plant steps (Gauss-Seidel with the controller first, or
    Jacobi): row t_(k+1) holds the sample of t_k. 0 when it samples after (Gauss-Seidel with the
    plant first): row t_(k+1) holds the sample of t_(k+1). Read from the data: the controller's
    tracked.sampled_error is reference - measured of the instant it sampled, the same double.
    """
    sampled = result.column(tracked.sampled_error)[1:]
    error = _error(result, tracked)
    if len(sampled) == 0 or np.array_equal(sampled, error[:-1]):
        return 1                                   # also when e is constant and both lags fit
    if np.array_equal(sampled, error[1:]):
        return 0
    raise ValueError(f"{tracked.sampled_error} matches {tracked.reference} - {tracked.measured} of no recorded "
                     "instant: it is not the controller's sample of that error, so its outputs cannot be paired "
                     "with time")


def sample_rows(result: Result, tracked: TrackedJoint) -> tuple[np.ndarray, np.ndarray]:
    """(rows that hold a controller sample's outputs, rows of the instants those samples were taken).

    Row t_0 (the initial outputs, before any sample) is left out when the lag is known; without a
    sampled_error every row is taken as its own instant."""
    rows = np.arange(result.rows)
    if tracked.sampled_error is None:
        return rows, rows
    return rows[1:], rows[1:] - controller_sample_lag(result, tracked)


def controller_samples(result: Result, name: str, tracked: TrackedJoint = PAPER_JOINTS[0]
                       ) -> tuple[np.ndarray, np.ndarray]:
    """(t_k, value) of a controller output (e.g. "controller.s[1]") at every sample it took."""
    outputs, instants = sample_rows(result, tracked)
    return result.times[instants], result.column(name)[outputs]


def estimate_error(result: Result, tracked: TrackedJoint) -> tuple[np.ndarray, np.ndarray]:
    """(t_k, estimate(t_k) - disturbance(t_k)): the estimate of sample t_k minus the disturbance at t_k.

    In the paper scenario d(t_k) is the plant's output at t_k: the lumped disturbance for the state at
    t_k and the torque held over the interval that ends there, the interval the observer's s_a averages
    over."""
    outputs, instants = sample_rows(result, tracked)
    return (result.times[instants],
            result.column(tracked.estimate)[outputs] - result.column(tracked.disturbance)[instants])


def observer_error(result: Result, joint: int) -> tuple[np.ndarray, np.ndarray]:
    """estimate_error() of the paper scenario's joint: d_hat of sample t_k minus the plant's d at t_k."""
    return estimate_error(result, PAPER_JOINTS[joint - 1])


def rms(values: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(values)))) if len(values) else math.nan


def settled(since: float, end: float, dwell: float = SETTLING_DWELL) -> float:
    """since, if a series inside its band from `since` to `end` stays there at least `dwell`; else inf."""
    return since if end - since >= dwell * (1.0 - 1e-12) else math.inf     # 1e-12: n steps of h exactly


def settling_time(time: np.ndarray, error: np.ndarray, band: float, dwell: float = SETTLING_DWELL) -> float:
    """First time after which |error| stays within band until the end, if that leaves at least `dwell`
    before the end (SETTLING_DWELL); inf if it is not settled."""
    if len(time) == 0:
        return math.inf
    outside = np.flatnonzero(np.abs(error) > band)
    if len(outside) == 0:
        return settled(float(time[0]), float(time[-1]), dwell)
    last = outside[-1]
    return math.inf if last == len(time) - 1 else settled(float(time[last + 1]), float(time[-1]), dwell)


def joint_metrics(result: Result, band: float = 0.02, transient: float = 2.0,
                  observer_transient: float = 1.0, joints: tuple[TrackedJoint, ...] = PAPER_JOINTS) -> list[JointMetrics]:
    """One row per tracked joint, from the signals `joints` names (KeyError if one was not recorded).

    The reaching time (|s| <= REACHING_BAND for good) and the observer's convergence time
    (|estimate - disturbance| <= OBSERVER_BAND for good) are nan when the joint names no such signal.
    MetricsAccumulator fed the whole run as one block: the numbers of a streamed run, bit for bit."""
    accumulator = MetricsAccumulator(result.names, band, transient, observer_transient, joints)
    accumulator.write(result.times, result.values[: result.rows], last=True)
    return accumulator.metrics()


def reaching_time(result: Result, joint: int, band: float = REACHING_BAND) -> float:
    """First sample time after which the paper controller's |s| stays within band to the end (settling_time())."""
    return settling_time(*controller_samples(result, f"controller.s[{joint}]"), band)


def observer_settling_time(result: Result, joint: int, band: float = OBSERVER_BAND) -> float:
    """First sample time after which |d_hat - d| stays within band to the end (settling_time()); inf if not."""
    return settling_time(*observer_error(result, joint), band)


class _Settling:
    """settling_time() of a series fed block by block: the first time after which |value| <= band to the end."""

    def __init__(self, band: float, empty: float, dwell: float) -> None:
        self.band, self.empty, self.dwell = band, empty, dwell
        self.first: float | None = None
        self.since: float | None = None      # None: nothing outside yet (then the first time); inf: last one outside
        self.last = math.nan                 # the last time seen

    def write(self, times: np.ndarray, values: np.ndarray) -> None:
        if not len(times):
            return
        self.last = float(times[-1])
        if self.first is None:
            self.first = self.since = float(times[0])
        outside = np.flatnonzero(np.abs(values) > self.band)
        if len(outside):
            last = outside[-1]
            self.since = float(times[last + 1]) if last + 1 < len(times) else math.inf
        elif math.isinf(self.since):
            self.since = float(times[0])

    def value(self) -> float:
        return self.empty if self.first is None else settled(self.since, self.last, self.dwell)


class _MeanSquare:
    """rms() of a series fed block by block (the sum of squares added per block)."""

    def __init__(self) -> None:
        self.total, self.count = 0.0, 0

    def write(self, values: np.ndarray) -> None:
        self.total += float(np.sum(np.square(values)))
        self.count += len(values)

    def value(self) -> float:
        return math.sqrt(self.total / self.count) if self.count else math.nan


class _Samples:
    """The controller-sample series of one joint for one sample lag (estimate error, surface)."""

    def __init__(self, observer_transient: float, dwell: float) -> None:
        self.observer_transient = observer_transient
        self.observer_rms = _MeanSquare()
        self.observer_settling = _Settling(OBSERVER_BAND, math.inf, dwell)
        self.reaching = _Settling(REACHING_BAND, math.inf, dwell)
        self.consistent = True               # the sampled error matched reference - measured so far

    def write(self, times, estimate_error, surface) -> None:
        if estimate_error is not None:
            self.observer_rms.write(estimate_error[times > self.observer_transient])
            self.observer_settling.write(times, estimate_error)
        if surface is not None:
            self.reaching.write(times, surface)


class MetricsAccumulator:
    """The tracking metrics of a run fed block by block (a sink of the master): memory does not grow
    with the run. joint_metrics() is one block holding every row; over several blocks the sums of
    squares are added per block, which changes only their rounding. The sample lag of controller
    outputs (controller_sample_lag) is followed for both candidates, 1 and 0, and the one the data
    bears out is taken at the end."""

    def __init__(self, names: list[str], band: float = 0.02, transient: float = 2.0,
                 observer_transient: float = 1.0, joints: tuple[TrackedJoint, ...] = PAPER_JOINTS,
                 dwell: float = SETTLING_DWELL) -> None:
        def position(name: str | None) -> int | None:
            if name is None:
                return None
            try:
                return names.index(name)
            except ValueError:
                raise KeyError(f"{name!r} was not recorded (recorded: {', '.join(names)})") from None

        self.band, self.transient, self.observer_transient = band, transient, observer_transient
        self.joints = joints
        self._columns = [{key: position(getattr(j, key)) for key in (
            "reference", "measured", "torque", "estimate", "disturbance", "surface", "sampled_error")} for j in joints]
        self._observed = [j.estimate is not None and j.disturbance is not None for j in joints]
        self._rmse = [_MeanSquare() for _ in joints]
        self._rmse_after = [_MeanSquare() for _ in joints]
        self._settling = [_Settling(band, math.nan, dwell) for _ in joints]
        self._peak = [0.0] * len(joints)
        # per joint: lag -> samples (lags 1 and 0 with a sampled_error; None: every row its own instant)
        self._samples = [{1: _Samples(observer_transient, dwell), 0: _Samples(observer_transient, dwell)}
                         if j.sampled_error is not None else {None: _Samples(observer_transient, dwell)} for j in joints]
        self._previous: tuple[np.ndarray, np.ndarray] | None = None     # the last row seen: (time, values)

    def write(self, time: np.ndarray, values: np.ndarray, last: bool = False) -> None:
        """A block of rows; last: no block follows (then lag 0 is not followed where lag 1, which
        metrics() takes first, is borne out: a sweep's run measured in one block does half the work)."""
        if not len(time):
            return
        if self._previous is None:                     # row t_0 holds no controller sample's outputs
            outputs, ext_time, ext_values = values[1:], time, values
        else:
            outputs = values
            ext_time = np.concatenate([self._previous[0], time])
            ext_values = np.concatenate([self._previous[1], values])
        after = time > self.transient
        for i, c in enumerate(self._columns):
            error = values[:, c["reference"]] - values[:, c["measured"]]                # eq. 8
            self._rmse[i].write(error)
            self._rmse_after[i].write(error[after])
            self._settling[i].write(time, error)
            if c["torque"] is not None:            # np.max keeps a NaN, as joint_metrics' max over the column
                self._peak[i] = float(np.max([self._peak[i], np.max(np.abs(values[:, c["torque"]]))]))
            for lag, samples in self._samples[i].items():
                if last and lag == 0 and self._samples[i][1].consistent:
                    continue
                if lag is None:
                    out, inst, times = values, values, time
                else:
                    inst = ext_values[:-1] if lag == 1 else ext_values[1:]
                    times = ext_time[:-1] if lag == 1 else ext_time[1:]
                    out = outputs
                    if samples.consistent and len(out):
                        samples.consistent = np.array_equal(out[:, c["sampled_error"]],
                                                            inst[:, c["reference"]] - inst[:, c["measured"]])
                estimate_error = (out[:, c["estimate"]] - inst[:, c["disturbance"]]) if self._observed[i] else None
                surface = out[:, c["surface"]] if c["surface"] is not None else None
                samples.write(times, estimate_error, surface)
        self._previous = (time[-1:].copy(), values[-1:].copy())

    def metrics(self) -> list[JointMetrics]:
        found = []
        for i, tracked in enumerate(self.joints):
            candidates = self._samples[i]
            if None in candidates:
                samples = candidates[None]
            elif candidates[1].consistent:         # also when e is constant and both lags fit
                samples = candidates[1]
            elif candidates[0].consistent:
                samples = candidates[0]
            else:
                raise ValueError(f"{tracked.sampled_error} matches {tracked.reference} - {tracked.measured} of no "
                                 "recorded instant: it is not the controller's sample of that error, so its outputs "
                                 "cannot be paired with time")
            found.append(JointMetrics(
                joint=i + 1,
                rmse=self._rmse[i].value(),
                rmse_after_transient=self._rmse_after[i].value(),
                settling_time=self._settling[i].value(),
                peak_torque=self._peak[i] if tracked.torque else math.nan,
                observer_error_rms=samples.observer_rms.value() if self._observed[i] else math.nan,
                reaching_time=samples.reaching.value() if tracked.surface else math.nan,
                observer_settling_time=samples.observer_settling.value() if self._observed[i] else math.nan,
            ))
        return found


@dataclass(frozen=True)
class TorqueLimit:
    """A tracked joint's torque against the effort limit of the plant input it drives."""

    joint: int                   # the tracked joint's number (table row)
    plant_joint: str             # the plant input it drives, e.g. "plant.tau[2]"
    effort: float                # the plant's effort[i] (N.m or N)
    clip_limit: float | None     # the controller's tau_max[i] when it clips (clip_torque = 1), else None


def torque_limits(joints: tuple[TrackedJoint, ...], connections: dict[str, str],
                  parameters_used: dict[str, dict[str, object]]) -> list[TorqueLimit]:
    """The effort limit of each tracked joint whose torque signal is connected to a plant input
    INSTANCE.tau[i] whose FMU has an effort[i] parameter (a robot plant); empty for the paper's."""
    found = []
    for number, joint in enumerate(joints, start=1):
        if joint.torque is None:
            continue
        for target, source in connections.items():
            instance, _, variable = target.partition(".")
            if source != joint.torque or not variable.startswith("tau["):
                continue
            index = variable[len("tau"):]                         # "[i]"
            effort = parameters_used.get(instance, {}).get(f"effort{index}")
            if effort is None:
                continue
            controller, _, _ = joint.torque.partition(".")
            used = parameters_used.get(controller, {})
            clip = used.get(f"tau_max{index}") if used.get("clip_torque") == 1 else None
            found.append(TorqueLimit(number, target, float(effort), None if clip is None else float(clip)))
            break
    return found


def torque_limit_report(metrics: list[JointMetrics], limits: list[TorqueLimit]) -> list[dict]:
    """run.json's torque_limits: per limited joint its peak |tau|, the effort limit, whether the demand
    exceeded it (peak |tau| >= effort: a clipped torque sits at the limit) and whether it was clipped."""
    peaks = {m.joint: m.peak_torque for m in metrics}
    report = []
    for limit in limits:
        peak = peaks[limit.joint]
        report.append({"joint": limit.joint, "plant_input": limit.plant_joint, "peak_torque": peak,
                       "effort": limit.effort, "exceeded": bool(peak >= limit.effort),
                       "clipped": bool(limit.clip_limit is not None and peak >= limit.clip_limit)})
    return report


def significant(value: float, digits: int = 3) -> str:
    """A measured number with `digits` significant digits, trailing zeros kept (5.50e-06, not 0.0000; 0.640);
    nan: n/a."""
    if math.isnan(value):
        return "n/a"
    text = f"{value:#.{digits}g}"
    return text[:-1] if text.endswith(".") else text


def format_settling(value: float, stop_time: float) -> str:
    return f">{stop_time:g}" if math.isinf(value) else f"{value:.3f}"


def _time_cell(value: float, stop_time: float) -> str:
    return "n/a" if math.isnan(value) else format_settling(value, stop_time) + " s"


def metrics_table(metrics: list[JointMetrics], stop_time: float, band: float, transient: float = 2.0,
                  observer_transient: float = 1.0, limits: list[TorqueLimit] = (),
                  labels: list[str] | None = None) -> str:
    """A plain-text table, one row per joint; a measure that cannot be taken reads n/a, and a note
    below says why (a run that ends before the transient is over has no sample after it). With
    limits (torque_limits), an effort column and a line per joint whose demand exceeded its limit.
    labels: what the joint column says per row (a robot's: number and URDF name); default the number."""
    cells = labels if labels is not None else [str(m.joint) for m in metrics]
    width = max([5, *map(len, cells)])
    align = ">" if labels is None else "<"          # numbers to the right, names to the left
    header = (f"{'joint':{align}{width}}  {'RMSE (rad)':>10}  {f'RMSE t>{transient:g}s':>12}  "
              f"{f'settling ({band:g} rad)':>19}  {'peak |tau| (N.m)':>16}  {f'd_hat-d RMS t>{observer_transient:g}s':>18}"
              f"  {f'|s|<{REACHING_BAND:g} from':>15}  {f'|d_hat-d|<{OBSERVER_BAND:g} from':>19}")
    by_joint = {limit.joint: limit for limit in limits}
    if by_joint:
        header += f"  {'effort (N.m)':>14}"
    lines = [header, "-" * len(header)]
    for m, cell in zip(metrics, cells):
        lines.append(f"{cell:{align}{width}}  {significant(m.rmse):>10}  {significant(m.rmse_after_transient):>12}  "
                     f"{_time_cell(m.settling_time, stop_time):>19}  {significant(m.peak_torque, 5):>16}  "
                     f"{significant(m.observer_error_rms):>18}  {_time_cell(m.reaching_time, stop_time):>15}  "
                     f"{_time_cell(m.observer_settling_time, stop_time):>19}")
        if by_joint:
            limit = by_joint.get(m.joint)
            cell = "n/a" if limit is None else significant(limit.effort, 5) + (" !" if m.peak_torque >= limit.effort else "")
            lines[-1] += f"  {cell:>14}"
    for name, after, values, signals in (
            (f"RMSE t>{transient:g}s", transient, [m.rmse_after_transient for m in metrics], ""),
            ("peak |tau|", None, [m.peak_torque for m in metrics], "torque signal"),
            (f"d_hat-d RMS t>{observer_transient:g}s", observer_transient, [m.observer_error_rms for m in metrics],
             "estimate and disturbance signals"),
            (f"|s|<{REACHING_BAND:g} from", None, [m.reaching_time for m in metrics], "surface signal"),
            (f"|d_hat-d|<{OBSERVER_BAND:g} from", None, [m.observer_settling_time for m in metrics],
             "estimate and disturbance signals")):
        if any(math.isnan(value) for value in values):
            why = (f"needs samples after t = {after:g} s; the run ends at t = {stop_time:g} s"
                   if after is not None and stop_time <= after else
                   f"no {signals}: the scenario's [tracking] names none, or the run did not record it")
            lines.append(f"n/a: {name}: {why}")
    for entry in torque_limit_report(metrics, list(limits)):
        if entry["exceeded"]:
            how = "clipped to it" if entry["clipped"] else "not clipped: the plant got more than its actuator gives"
            lines.append(f"! joint {cells[entry['joint'] - 1]} ({entry['plant_input']}): the torque demand reached the effort "
                         f"limit {significant(entry['effort'], 5)} N.m (peak |tau| {significant(entry['peak_torque'], 5)}); {how}")
    if any(cell.endswith(PRISMATIC_MARK) for cell in cells):
        lines.append(f"{PRISMATIC_MARK.strip()}: a prismatic joint: its errors and RMSE in m (m/s2 for d_hat-d), its "
                     "force in N")
    return "\n".join(lines)


#: What a prismatic joint's row of metrics_table carries after its label.
PRISMATIC_MARK = " [m, N]"


def torque_chattering(time: np.ndarray, torque: np.ndarray, after: float = 2.0) -> float:
    """RMS of the torque's step-to-step change tau_(k+1) - tau_k over the steps that end after `after` (N.m).

    A sampled torque that follows the motion smoothly changes by about |dtau/dt| h per step; switching
    on sign(s) adds jumps of the switching gain's size at every flip, so the measure grows with the
    amplitude and the frequency of chattering. It is taken after the transient so that the large
    torques of the first instants (the peak at t = 0) do not mask the steady-state behaviour. It
    depends on the step h: compare runs of the same step only.
    """
    changes = np.diff(torque)[time[1:] > after]
    return rms(changes)


def tracked_joints(scenario) -> tuple:
    """The scenario's [tracking] joints as study.metrics.TrackedJoint, connected inputs named by their source."""
    return tuple(TrackedJoint(**{key: scenario.signal(ref) for key, ref in joint.items()})
                 for joint in scenario.tracking)
