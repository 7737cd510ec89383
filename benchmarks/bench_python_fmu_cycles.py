"""Memory per instantiate/free cycle of the Python FMI 2.0 FMUs in a plain C host.

Plain script (`python benchmarks/bench_python_fmu_cycles.py [--cycles 10000]`; about a minute per
1,000 cycles of the three FMUs on the 2-core reference machine). It builds the paper's three
pythonfmu FMUs into a temporary directory, compiles benchmarks/fmi2_cycle_host.c (dlopen,
fmi2Instantiate with the FMU's resources, setup, initialisation, 10 steps, terminate, free, N
times) and runs it on each FMU with libpython preloaded and PYTHONHOME / PYTHONPATH set as
docs/other-tools.md tells a native host to. Printed per FMU: the resident memory after 100 cycles
and at the end, and the growth per cycle. Target: under 3 KiB per cycle (pythonfmu 0.7.0 itself
keeps the __mro__ list of the slave class and a few strings per instantiation; before the FMI 2.0
scripts settled its re-execution, fmu_support/script_reentry.py, 14 to 26 KiB per cycle).
"""
from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import sysconfig
import tempfile
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from armcosim.builder.pythonfmu_build import ensure_built  # noqa: E402

FMUS = ("TwoLinkArm", "FoNftsmController", "SineTrajectory")
TARGET_KIB = 3.0


def host_environment() -> dict[str, str]:
    import numpy

    return {**os.environ,
            "LD_PRELOAD": f"{sysconfig.get_config_var('LIBDIR')}/{sysconfig.get_config_var('INSTSONAME')}",
            "PYTHONHOME": sys.base_prefix, "PYTHONPATH": str(Path(numpy.__file__).parents[1])}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cycles", type=int, default=2000, help="instantiate/free cycles per FMU (default 2000)")
    cycles = parser.parse_args().cycles
    import fmpy

    with tempfile.TemporaryDirectory(prefix="armcosim-cycles-") as work:
        work = Path(work)
        ensure_built(work / "fmus")
        host = work / "fmi2_cycle_host"
        subprocess.run(["cc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-O2", f"-I{Path(fmpy.__file__).parent / 'c-code'}",
                        str(ROOT / "benchmarks" / "fmi2_cycle_host.c"), "-o", str(host), "-ldl"], check=True)
        print(f"{'FMU':<20} {'cycles':>7} {'KiB after 100':>14} {'KiB at the end':>15} {'KiB per cycle':>14}")
        worst = 0.0
        for name in FMUS:
            unpacked = work / name
            with zipfile.ZipFile(work / "fmus" / f"{name}.fmu") as archive:
                archive.extractall(unpacked)
            guid = re.search(r'guid="([^"]+)"', (unpacked / "modelDescription.xml").read_text()).group(1)
            done = subprocess.run([str(host), str(unpacked / "binaries" / "linux64" / f"{name}.so"), guid,
                                   (unpacked / "resources").as_uri(), str(cycles)],
                                  env=host_environment(), capture_output=True, text=True, timeout=3600)
            found = re.search(r"(\d+) KiB after \d+, (\d+) KiB at the end: ([0-9.]+) KiB per cycle", done.stdout)
            if done.returncode or not found:
                print(f"{name}: the host failed ({done.returncode}): {done.stdout}{done.stderr}")
                return 1
            start, end, per_cycle = int(found[1]), int(found[2]), float(found[3])
            worst = max(worst, per_cycle)
            print(f"{name:<20} {cycles:>7} {start:>14} {end:>15} {per_cycle:>14.2f}")
        print(f"worst: {worst:.2f} KiB per cycle (target < {TARGET_KIB:g}): {'met' if worst < TARGET_KIB else 'NOT met'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
