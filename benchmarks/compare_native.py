"""Native against pythonfmu FMUs, bit for bit, over the whole paper scenario for controllers 1 to 4.

    python benchmarks/compare_native.py [--fmu-dir DIR]

Builds both sets of FMUs (into a temporary directory unless --fmu-dir is given), runs
scenarios/paper.toml and scenarios/paper-native.toml through armcosim's master with
controller.variant = 1..4, and prints per controller: rows, signals, how many of the
rows x signals values differ (==), and the largest absolute difference.
"""
from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from armcosim.builder.native import ensure_native_built  # noqa: E402
from armcosim.master.cosimulation import Master  # noqa: E402
from armcosim.application.scenario_files import load_scenario  # noqa: E402


def compare(fmu_dir: Path) -> None:
    ensure_native_built(fmu_dir)
    print(f"{'controller':>10s} {'rows':>6s} {'signals':>7s} {'values':>8s} {'differ':>6s} {'max |diff|':>10s}"
          f"  {'max |tau1| (N.m)':>16s}")
    for variant in (1, 2, 3, 4):
        override = [f"controller.variant={variant}"]
        python = Master(load_scenario(ROOT / "scenarios" / "paper.toml", fmu_dir=fmu_dir).with_overrides(override)).run()
        native = Master(load_scenario(ROOT / "scenarios" / "paper-native.toml",
                                      fmu_dir=fmu_dir).with_overrides(override)).run()
        assert python.names == native.names and python.rows == native.rows
        a, b = python.values[:python.rows], native.values[:native.rows]
        differ = int(np.count_nonzero(a != b))
        print(f"{variant:>10d} {python.rows:>6d} {len(python.names):>7d} {a.size:>8d} {differ:>6d} "
              f"{float(np.max(np.abs(a - b))):>10.3g}  {float(np.max(np.abs(b[:, python.names.index('controller.tau[1]')]))):>16.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu-dir", type=Path)
    args = parser.parse_args()
    if args.fmu_dir:
        compare(args.fmu_dir)
    else:
        with tempfile.TemporaryDirectory(prefix="armcosim-compare-") as work:
            compare(Path(work))


if __name__ == "__main__":
    main()
