#!/usr/bin/env bash
# The memory check: 10,000 instantiate / initialise / step / save and restore state / free
# cycles of each native FMU under valgrind, in one process, with no leak and no memory error.
#
#   native/tests/memcheck.sh [FMU_DIR] [CYCLES]     (defaults: fmus/native and 10000)
#
# Needs valgrind, a C compiler and the native FMUs (`armcosim build --native`). The test suite runs
# the same check with 1,000 cycles (tests/test_native_state_and_hosts.py).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
fmu_dir="$(cd "${1:-fmus/native}" && pwd)"
cycles="${2:-10000}"
python="${PYTHON:-python3}"
headers="$("$python" -c 'import fmpy, pathlib; print(pathlib.Path(fmpy.__file__).parent / "c-code")')"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
"${CC:-cc}" -std=c99 -Wall -Wextra -Werror -O2 -I"$headers" "$here/c_host.c" -o "$work/c_host" -ldl
for fmu in TwoLinkArm FoNftsmController SineTrajectory; do
    mkdir -p "$work/$fmu"
    (cd "$work/$fmu" && unzip -q -o "$fmu_dir/$fmu.fmu" modelDescription.xml "binaries/linux64/$fmu.so")
    guid="$(sed -n 's/.* guid="\([^"]*\)".*/\1/p' "$work/$fmu/modelDescription.xml" | head -1)"
    echo "== $fmu: $cycles cycles under valgrind"
    valgrind --leak-check=full --show-leak-kinds=all --errors-for-leak-kinds=all --error-exitcode=9 \
        "$work/c_host" "$work/$fmu/binaries/linux64/$fmu.so" cycles "$cycles" "$guid" 2>&1 \
        | grep -E "cycles|in use at exit|total heap usage|All heap blocks|definitely|indirectly|ERROR SUMMARY"
done
