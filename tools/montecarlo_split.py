"""Which drawn mismatch a robot's Monte Carlo sweep fails on: its runs.csv split by each [random] group.

    python tools/montecarlo_split.py SWEEP.toml RUNS.csv

For each controller: the largest joint's RMSE after the transient (the one the error bound is checked
on) at its 50th / 95th percentile, the probability of exceeding the sweep's error_bound with its
Wilson and Clopper-Pearson 95 % intervals, and the same probability in the lower and the upper half
of each mismatch's draws (the armature and the frictionloss summed over the joints, the payload mass,
the model error), with Spearman's rank correlation of that mismatch with the largest RMSE, and the
correlation of the most often largest joint's RMSE with that joint's own friction and armature draws. A mismatch
the controller survives leaves P(exceed) equal in both halves; one it does not survive puts the
exceedances into the upper half. Used for docs/robots.md.
"""
from __future__ import annotations

import csv
import math
import sys
from pathlib import Path

import numpy as np
from scipy import stats

from armcosim.sweeps.statistics import spearman_rho, wilson_interval
from armcosim.sweeps.spec import load_sweep

METRIC = "rmse_after_transient"
MISMATCHES = {"armature (sum, kg.m2)": "plant.armature[", "frictionloss (sum, N.m)": "plant.frictionloss[",
              "payload_mass (kg)": "plant.payload_mass", "model_error": "plant.model_error"}


def _load(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as handle:
        return list(csv.DictReader(handle))


def _largest(row: dict[str, str]) -> float:
    """The largest joint's RMSE after the transient (inf for a failed run: it exceeds any bound)."""
    if row["outcome"] != "ok":
        return math.inf
    return max(float(value) for key, value in row.items() if key.startswith(f"{METRIC}["))


def _worst_joint(row: dict[str, str]) -> str:
    """The joint whose RMSE after the transient is the largest (the run's name for it: "[7]")."""
    errors = {key[len(METRIC):]: float(value) for key, value in row.items() if key.startswith(f"{METRIC}[")}
    return max(errors, key=errors.get)


def _mismatch(row: dict[str, str], prefix: str) -> float:
    return sum(float(value) for key, value in row.items() if key.startswith(prefix))


def _interval_text(exceeding: int, runs: int) -> str:
    wilson = wilson_interval(exceeding, runs)
    exact = stats.binomtest(exceeding, runs).proportion_ci(0.95, method="exact")
    return (f"{exceeding}/{runs} = {exceeding / runs:.3f}, Wilson [{wilson[0]:.3f}, {wilson[1]:.3f}], "
            f"Clopper-Pearson [{exact.low:.3f}, {exact.high:.3f}]")


def main(sweep_file: str, runs_file: str) -> None:
    bound = load_sweep(Path(sweep_file)).error_bound
    rows = _load(Path(runs_file))
    for variant in sorted({row["controller.variant"] for row in rows}):
        members = [row for row in rows if row["controller.variant"] == variant]
        largest = np.array([_largest(row) for row in members])
        finite = largest[np.isfinite(largest)]
        p50, p95 = (np.percentile(finite, (50, 95), method="inverted_cdf") if len(finite) else (math.nan,) * 2)
        exceeding = int(np.sum(~(largest <= bound)))
        print(f"controller {variant}: {len(members)} runs, {len(members) - len(finite)} failed; largest joint "
              f"RMSE t>2s p50 {p50:.3g}, p95 {p95:.3g} rad; P(> {bound:g}) {_interval_text(exceeding, len(members))}")
        worst = [_worst_joint(row) for row in members if row["outcome"] == "ok"]
        print("    largest on joint " + ", ".join(f"{joint}: {worst.count(joint)} runs" for joint in sorted(set(worst))))
        joint = max(set(worst), key=worst.count)          # the joint that is the largest most often
        done = [row for row in members if row["outcome"] == "ok"]
        error = np.array([float(row[f"{METRIC}{joint}"]) for row in done])
        own = {key: spearman_rho(np.array([float(row[f"plant.{key}{joint}"]) for row in done]), error)
               for key in ("frictionloss", "armature")}
        print(f"    joint {joint}'s RMSE against its own draws: Spearman rho with frictionloss{joint} "
              f"{own['frictionloss']:+.2f}, armature{joint} {own['armature']:+.2f}; smallest {error.min():.3g} rad at "
              f"frictionloss {float(done[error.argmin()][f'plant.frictionloss{joint}']):.2f} N.m")
        for name, prefix in MISMATCHES.items():
            drawn = np.array([_mismatch(row, prefix) for row in members])
            upper = drawn > np.median(drawn)
            halves = []
            for half in (~upper, upper):
                runs, over = int(half.sum()), int(np.sum(~(largest[half] <= bound)))
                halves.append(f"{over}/{runs}")
            rho = spearman_rho(drawn, np.where(np.isfinite(largest), largest, np.finfo(float).max))
            print(f"    {name:24s} exceed in lower half {halves[0]:>6s}, upper half {halves[1]:>6s}; "
                  f"Spearman rho with the largest RMSE {rho:+.2f}")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(*sys.argv[1:])
