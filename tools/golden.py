"""Golden outputs: the first second of every shipped scenario's result, committed in tests/golden/.

As the FMI Reference FMUs keep a reference result beside each model, tests/golden/<scenario>.csv
holds the result.csv of `<scenario>` run to 1 s (rows every OUTPUT_INTERVAL seconds, so that the
folder stays small). tests/test_golden.py runs each scenario again and compares the text, every
digit printed: a change of any FMU's numbers, carried into both twins (Python and C) alike so that
the twin tests still pass, shows up in review as a changed golden file.

Regenerate after a change that is meant to move the numbers, and commit the files with it:

    python tools/golden.py                  # every scenario of GOLDEN
    python tools/golden.py paper ur5e       # only these

The FMUs are built (or taken up to date) in the default FMU folder, as `armcosim run` does;
--fmu-dir DIR takes another.
"""
from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FOLDER = ROOT / "tests" / "golden"
STOP = 1.0                # s of each scenario kept
#: shipped scenario -> the output interval of its golden file (s): a row every 10 ms for the paper's
#: 2-joint scenarios, every 20 ms for the robots (more columns), so the folder stays under about 2 MB.
GOLDEN = {
    "paper": 0.01, "paper-native": 0.01, "paper-mixed": 0.01, "paper-urdf": 0.01,
    "paper-fmi3": 0.01, "paper-fmi3-native": 0.01, "paper-fmi3-mixed": 0.01,
    "ur5e": 0.02, "panda": 0.02, "panda-native": 0.02, "panda-mujoco": 0.02, "ur5e-mujoco": 0.02,
    "panda-mujoco-mixed": 0.02, "panda-pick-and-place": 0.02, "ur5e-tool-circle": 0.02,
}


def result_text(scenario: str, fmu_dir: Path | None = None) -> str:
    """The result.csv text of `scenario` run to STOP with its golden output interval, through the API."""
    import armcosim

    result = armcosim.run(scenario, stop=STOP, output_interval=GOLDEN[scenario], fmu_dir=fmu_dir)
    with tempfile.TemporaryDirectory() as folder:
        return result.write(Path(folder) / "run").read_text(encoding="utf-8")


def golden_path(scenario: str) -> Path:
    return FOLDER / f"{scenario}.csv"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenarios", nargs="*", metavar="SCENARIO", help=f"default: all of {', '.join(GOLDEN)}")
    parser.add_argument("--fmu-dir", type=Path, default=None, help="where the FMUs live and are built")
    args = parser.parse_args(argv)
    unknown = [name for name in args.scenarios if name not in GOLDEN]
    if unknown:
        parser.error(f"no golden output for {', '.join(unknown)}; known: {', '.join(GOLDEN)}")
    FOLDER.mkdir(parents=True, exist_ok=True)
    for scenario in args.scenarios or GOLDEN:
        text = result_text(scenario, args.fmu_dir)
        path = golden_path(scenario)
        changed = not path.is_file() or path.read_text(encoding="utf-8") != text
        path.write_text(text, encoding="utf-8")
        print(f"{path.relative_to(ROOT)}: {len(text)} bytes{' (changed)' if changed else ''}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
