"""Memory per instantiate/free cycle of the Python FMI 2.0 FMUs in a plain C host.

Plain script (`python benchmarks/bench_python_fmu_cycles.py [--cycles 10000]`; about a minute per
1,000 cycles of the three FMUs on the 2-core reference machine). It builds the paper's three
pythonfmu FMUs into a temporary directory, compiles benchmarks/fmi2_cycle_host.c (dlopen,
fmi2Instantiate with the FMU's resources, setup, initialisation, 10 steps, terminate, free, N
times) and runs it on each FMU in an empty environment (armcosim's wrapper loads the libpython
recorded in the FMU and adds the site-packages folders of the Python that built it; with pythonfmu's
binary, kept where no C compiler is found, the host needs libpython preloaded and PYTHONHOME /
PYTHONPATH, docs/other-tools.md). Printed per FMU: the resident memory after 100 cycles and at the
end, and the growth per cycle. Target: under 1 KiB per cycle, the allocator's noise (pythonfmu
0.7.0's binary kept the __mro__ list of the slave class and a few strings per instantiation, 1.5 to
2 KiB per cycle, and 14 to 26 KiB before the FMI 2.0 scripts settled its re-execution,
fmu_support/script_reentry.py).
"""
from __future__ import annotations

import argparse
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
TARGET_KIB = 1.0


def host_environment(unpacked: Path) -> dict[str, str]:
    """Nothing for armcosim's wrapper; what docs/other-tools.md tells a native host for pythonfmu's binary."""
    if (unpacked / "resources" / "armcosim_wrapper.txt").is_file():
        return {}
    import numpy

    return {"LD_PRELOAD": f"{sysconfig.get_config_var('LIBDIR')}/{sysconfig.get_config_var('INSTSONAME')}",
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
                                  env=host_environment(unpacked), capture_output=True, text=True, timeout=3600)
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
