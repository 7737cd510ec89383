"""Golden outputs (tests/golden/, written by tools/golden.py): the first second of every shipped
scenario, run again through the API and compared with the committed result.csv as text, every digit
printed. The FMUs' numbers are deterministic (same scenario, same bits), so any difference is a change
of the numbers: intended ones regenerate the files (`python tools/golden.py SCENARIO`) and show in
review; the Python-against-C twin tests cannot see a change made to both twins, this test does."""
from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

from helpers import ROOT

_spec = importlib.util.spec_from_file_location("golden_tool", ROOT / "tools" / "golden.py")
golden = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(golden)

#: scenario -> the session fixtures whose builds it runs on (built once for the whole test session)
PAPER = {
    "paper": (), "paper-urdf": (), "paper-native": ("native_fmu_dir",), "paper-mixed": ("native_fmu_dir",),
    "paper-fmi3": ("python_fmi3_dir",), "paper-fmi3-native": ("native_fmi3_dir",),
    "paper-fmi3-mixed": ("python_fmi3_dir", "native_fmi3_dir"),
}
#: the robots' FMUs are built for the run (pythonfmu, C, MuJoCo plant): tens of seconds each
ROBOTS = [name for name in golden.GOLDEN if name not in PAPER]


def _first_difference(expected: str, found: str) -> str:
    for number, (want, got) in enumerate(zip(expected.splitlines(), found.splitlines()), start=1):
        if want != got:
            columns = expected.splitlines()[0].split(",")
            changed = [f"{name}: {a} -> {b}" for name, a, b in zip(columns, want.split(","), got.split(","))
                       if a != b]
            return f"line {number}: " + "; ".join(changed[:5])
    return f"{len(expected.splitlines())} lines expected, {len(found.splitlines())} found"


def _check(scenario: str, fmu_dir: Path) -> None:
    expected = golden.golden_path(scenario).read_text(encoding="utf-8")
    found = golden.result_text(scenario, fmu_dir)
    assert found == expected, (f"{scenario}'s first second differs from tests/golden/{scenario}.csv "
                               f"({_first_difference(expected, found)}); if the change is meant, regenerate it "
                               f"with `python tools/golden.py {scenario}` and commit the file")


def test_every_shipped_scenario_has_its_golden_file_and_no_file_is_left_over():
    from armcosim.locations import scenario_summary, shipped_scenarios

    runs = [name for name, path in shipped_scenarios().items() if scenario_summary(path)[0] == "scenario"]
    assert sorted(golden.GOLDEN) == sorted(runs)          # a new scenario gets its golden first second
    assert sorted(path.stem for path in golden.FOLDER.glob("*.csv")) == sorted(golden.GOLDEN)
    assert set(PAPER) | set(ROBOTS) == set(golden.GOLDEN)
    # the folder stays small (the output intervals of tools/golden.py are chosen for it)
    assert sum(path.stat().st_size for path in golden.FOLDER.glob("*.csv")) < 2 * 1024 * 1024


@pytest.mark.parametrize("scenario", sorted(PAPER))
def test_the_paper_scenarios_give_their_golden_first_second(scenario, fmu_dir, request):
    for fixture in PAPER[scenario]:
        request.getfixturevalue(fixture)
    _check(scenario, fmu_dir)


@pytest.mark.slow
@pytest.mark.parametrize("scenario", sorted(ROBOTS))
def test_the_robot_scenarios_give_their_golden_first_second(scenario, fmu_dir):
    _check(scenario, fmu_dir)
