"""D^a from t = 0 (controller_fmu/fractional.py): cost per update after 10 s, 100 s and 1000 s at h = 1 ms,
and the error against the direct full-history Grunwald-Letnikov sum over 100 s.

Plain script (`python benchmarks/bench_fractional.py`, about 3 minutes on the 2-core reference machine):
- cost: two channels (the controller's two joints), fed sin 2 pi t and a decaying tracking error; at
  n = 1e4, 1e5 and 1e6 samples the same 2000 updates are timed 15 times from one saved state and the
  fastest kept (other load on the machine only ever slows a repeat down); beside it the number of
  explicitly updated exponential modes, which grows like log n, and the truncated 1000-sample window
  (TruncatedGrunwaldLetnikov, fo_memory_length = 1000) for comparison;
- error: for every order and test signal, max |approx - exact| / max |exact| over every 997th sample
  of 100 s, and the same per sample relative to h^-a sum |w_j x_(k-j)|; exact is the direct sum
  (tests/fractional_reference.py, math.fsum of all k + 1 terms).
"""
from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from armcosim.controller_fmu.fractional import FullHistoryGrunwaldLetnikov, TruncatedGrunwaldLetnikov  # noqa: E402
from fractional_reference import SIGNALS, direct_gl  # noqa: E402

H = 1e-3
CHECKPOINTS = (10_000, 100_000, 1_000_000)      # 10 s, 100 s, 1000 s
WINDOW = 2_000
REPEATS = 15
ORDERS = (0.001, 0.3, 0.5, 0.7, 0.95)


def two_channel_inputs(n: int) -> list[list[float]]:
    t = np.arange(n) * H
    return np.column_stack([SIGNALS["sin"](t), SIGNALS["tracking_error"](t)]).tolist()


def fastest_update(derivative, samples: list[list[float]]) -> float:
    """Seconds per update: the fastest of REPEATS passes over `samples`, each from the same saved state."""
    saved, best = derivative.state(), math.inf
    for _ in range(REPEATS):
        derivative.restore(saved)
        start = time.perf_counter()
        for sample in samples:
            derivative.update(sample)
        best = min(best, (time.perf_counter() - start) / len(samples))
    derivative.restore(saved)
    return best


def costs(order: float, inputs: list[list[float]]) -> list[tuple[int, float, int]]:
    """(n, seconds per update after n samples, explicit modes then) at each checkpoint."""
    derivative, k, found = FullHistoryGrunwaldLetnikov(order, 2, H), 0, []
    for n in CHECKPOINTS:
        for sample in inputs[k:n]:
            derivative.update(sample)
        k = n
        found.append((n, fastest_update(derivative, inputs[n: n + WINDOW]), derivative.active_mode_count))
    return found


def truncated_cost(order: float, inputs: list[list[float]], memory: int = 1000) -> float:
    derivative = TruncatedGrunwaldLetnikov(order, 2, H, memory_length=memory)
    for sample in inputs[:memory]:
        derivative.update(sample)
    return fastest_update(derivative, inputs[memory: memory + WINDOW])


def errors_over(seconds: float) -> None:
    n = round(seconds / H)
    t = np.arange(n) * H
    ks = list(range(0, n, 997)) + [n - 1]
    print(f"\nerror against the direct full-history sum over {seconds:g} s (every 997th sample and the last)")
    print(f"{'a':>6} {'signal':>15} {'max|d|/max|exact|':>18} {'max |d|/(h^-a sum|w x|)':>24}")
    for order in ORDERS:
        signals = {name: SIGNALS[name](t) for name in SIGNALS}
        derivative = FullHistoryGrunwaldLetnikov(order, len(signals), H)
        out = np.array([derivative.update(sample) for sample in zip(*(x.tolist() for x in signals.values()))])
        for channel, (name, x) in enumerate(signals.items()):
            exact, magnitude = direct_gl(order, H, x, ks)
            error = np.abs(out[ks, channel] - exact)
            per_sample = np.where(error == 0, 0.0, error / np.maximum(magnitude, 1e-300))
            print(f"{order:6} {name:>15} {error.max() / np.abs(exact).max():18.2e} {per_sample.max():24.2e}")


def main() -> None:
    inputs = two_channel_inputs(CHECKPOINTS[-1] + WINDOW)
    print("cost per update of D^a from t = 0, 2 channels, h = 1 ms (us, fastest of 15 passes over 2000 "
          "updates) [explicit modes]")
    print(f"{'a':>6} " + " ".join(f"{f'after {n * H:g} s':>18}" for n in CHECKPOINTS)
          + f"  {'ratio 1000 s / 10 s':>20}  {'1000-sample window':>19}")
    for order in (0.001, 0.5, 0.95):
        measured = costs(order, inputs)
        window = truncated_cost(order, inputs)
        print(f"{order:6} " + " ".join(f"{cost * 1e6:10.2f} [{modes:3d}]  " for _, cost, modes in measured)
              + f"  {measured[-1][1] / measured[0][1]:20.2f}  {window * 1e6:16.1f} us")
    errors_over(100.0)


if __name__ == "__main__":
    main()
