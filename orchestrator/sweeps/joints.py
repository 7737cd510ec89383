"""The joints a sweep's metrics cover: every joint its base scenario tracks.

A scenario's [tracking] section names the signals of each tracked joint (docs/scenarios.md): the
paper's two joints, a robot's n. The sweep computes every metric of armcosim.study.metrics per
tracked joint, as `armcosim run` does, so runs.csv, the summaries and the figures have columns
metric[1] ... metric[n]. A base scenario without a [tracking] section is measured on the paper's
signals (the sweeps' behaviour before the section existed).
"""
from __future__ import annotations

import dataclasses

from armcosim.master.scenario import Scenario
from armcosim.study.metrics import PAPER_JOINTS, TrackedJoint, recorded, unpaired_on_multirate


def sweep_joints(base: Scenario) -> tuple[TrackedJoint, ...]:
    """The tracked joints of the base scenario (the paper's when it names none)."""
    from armcosim.study.metrics import tracked_joints

    return tracked_joints(base) if base.tracking else PAPER_JOINTS


def joint_numbers(base: Scenario) -> tuple[int, ...]:
    """1 ... n: the joint numbers of the metric columns (JointMetrics.joint)."""
    return tuple(range(1, len(sweep_joints(base)) + 1))


def measured_joints(scenario: Scenario, names: list[str]) -> tuple[TrackedJoint, ...]:
    """The tracked joints as a run recording `names` measures them: an optional signal it did not
    record is left out (n/a), and on a multi-rate scenario the controller's sample is not paired by
    its sampled error (a sample is held over several rows), as in `armcosim run`."""
    joints, _ = recorded(sweep_joints(scenario), names)
    return unpaired_on_multirate(joints, scenario.step_multiples())


def recording_metric_signals(base: Scenario, recorded: list[str]) -> Scenario:
    """A copy of the base scenario that records only the signals its metrics read, of the `recorded`
    ones (a sweep that keeps no results: its runs' other outputs are neither read from the FMUs nor
    copied row by row). The metrics are the same numbers: the same values of the same rows."""
    signals = [name for joint in measured_joints(base, recorded) for name in dataclasses.astuple(joint)
               if name is not None]
    # a checked base gives a checked copy (dataclasses.replace checks it, once: its record changed)
    return dataclasses.replace(base, record=list(dict.fromkeys(signals)))
