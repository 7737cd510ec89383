"""Mutation testing of the math modules with mutmut: how many wrong formulas the fast tests catch.

    pip install -e '.[test,mutation]'
    python tools/mutation_test.py                  # about 15-25 min on 2 busy cores
    python tools/mutation_test.py --work /tmp/mut  # keep the work directory (mutmut browse / show there)

mutmut names a mutant by its file's path and activates it by the function's __module__, so it
needs the files at the paths the package imports them from. The repository keeps one folder per
part (docs/architecture.md), so the script first assembles a copy with the installed layout:
armcosim/ (from orchestrator/) with robot_model/, plant_fmu/, controller_fmu/, trajectory_fmu/,
fmu_support/ inside it, the tests and scenarios beside. It builds the FMUs once from the clean
sources (the FMU-level tests in the selection use them through ARMCOSIM_TEST_FMU_DIR, so that no
test builds an FMU from mutated code), then runs `mutmut run` there and prints killed / survived per
module and every surviving mutant with its diff.

What is mutated: the math modules (robot_model's closed form of the paper's arm and its disturbance,
plant_fmu, controller_fmu, trajectory_fmu: every
function but the FMI adapters *_slave.py) and the master's stepping code (Master.run, the loop
Master._run, and the _get/_set/_do_step it calls; the rest of cosimulation.py checks scenarios and
is covered by test_scenario_errors.py, which needs FMU builds per test and is left out of the fast
command).
The test command is MUTATION_TESTS below. docs/testing.md lists the survivors and why each is
harmless or which test was added for it.
"""
from __future__ import annotations

import argparse
import ast
import difflib
import functools
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections import Counter, defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: folder in the repository -> its path under the assembled armcosim/ package
PACKAGE_FOLDERS = {"orchestrator": "armcosim", "plant_fmu": "armcosim/plant_fmu",
                   "controller_fmu": "armcosim/controller_fmu", "trajectory_fmu": "armcosim/trajectory_fmu",
                   "fmu_support": "armcosim/fmu_support", "parameter_table": "armcosim/parameter_table",
                   "robot_model": "armcosim/robot_model", "robots": "armcosim/robots",
                   "scenarios": "armcosim/scenarios"}
MUTATED = ["armcosim/robot_model/closed_form*.py", "armcosim/robot_model/disturbance.py", "armcosim/plant_fmu/*.py", "armcosim/controller_fmu/*.py",
           "armcosim/trajectory_fmu/*.py", "armcosim/master/cosimulation.py"]
NOT_MUTATED = ["*_slave.py", "*/__init__.py"]
#: The master's stepping code; every other function and class of cosimulation.py is not mutated.
STEPPING = {"run", "_run", "_get", "_set", "_do_step", "Master"}
#: The fast tests: math unit tests, and the FMU-level ones that run in a few seconds.
MUTATION_TESTS = ["tests/test_arm_dynamics.py", "tests/test_arm_lagrangian.py", "tests/test_control_law_math.py",
                  "tests/test_observer_convergence.py", "tests/test_declared_ranges.py", "tests/test_fractional.py",
                  "tests/test_fast_paths.py", "tests/test_integrator_trajectory_math.py",
                  "tests/test_master_stepping.py", "tests/test_fractional_state.py", "tests/test_foreign_fmus.py",
                  # not its 100 s comparisons (4 s each, per mutant of the D^a: 10 instead of ~100 a minute);
                  # test_fractional.py's impulse response checks the same kernel to 3e-12 in 0.5 s
                  "tests/test_fractional_accuracy.py::test_truncated_matches_direct_sum_while_within_memory"]
KILLED = {"killed", "timeout", "segfault", "caught by type check"}


def assemble(work: Path) -> None:
    """The repository's sources and tests in the installed layout, under work/."""
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    for folder, target in PACKAGE_FOLDERS.items():
        shutil.copytree(ROOT / folder, work / target, ignore=ignore, dirs_exist_ok=True)
    shutil.copytree(ROOT / "tests", work / "tests", ignore=ignore)
    shutil.copytree(ROOT / "scenarios", work / "scenarios", ignore=ignore)
    _only_stepping(work / "armcosim" / "master" / "cosimulation.py")
    config = (ROOT / "pyproject.toml").read_text() + "\n[tool.mutmut]\n" + "\n".join([
        'source_paths = ["armcosim"]',
        f"only_mutate = {json.dumps(MUTATED)}",
        f"do_not_mutate = {json.dumps(NOT_MUTATED)}",
        'also_copy = ["scenarios"]',
        f"pytest_add_cli_args_test_selection = {json.dumps(MUTATION_TESTS)}",
        'pytest_add_cli_args = ["-q", "-p", "no:cacheprovider", "-p", "no:randomly"]',
    ]) + "\n"
    (work / "pyproject.toml").write_text(config)


def _only_stepping(path: Path) -> None:
    """Mark every function and class of the master but its stepping code `# pragma: no mutate block`."""
    lines = path.read_text().splitlines()
    marked = []

    def header_line(node) -> int:
        index = node.body[0].lineno - 2            # the line before the first statement ends the header
        if not lines[index].rstrip().endswith(":"):
            raise SystemExit(f"{path}: cannot find the header of {node.name} (line {node.lineno})")
        return index

    def visit(nodes) -> None:
        for node in nodes:
            if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
                if node.name not in STEPPING:
                    marked.append(header_line(node))
                elif isinstance(node, ast.ClassDef):
                    visit(node.body)
    visit(ast.parse("\n".join(lines)).body)
    for index in marked:
        lines[index] += "  # pragma: no mutate block"
    path.write_text("\n".join(lines) + "\n")


def build_fmus(directory: Path) -> None:
    from armcosim.builder.pythonfmu_build import ensure_built    # the clean sources, from the editable install

    ensure_built(directory, force=True)


def results(work: Path) -> dict[str, str]:
    """mutant name -> status, from `mutmut results --all true`."""
    out = subprocess.run([sys.executable, "-m", "mutmut", "results", "--all", "true"], cwd=work, check=True,
                         capture_output=True, text=True).stdout
    statuses = {}
    for line in out.splitlines():
        name, _, status = line.strip().partition(": ")
        if status:
            statuses[name] = status.strip()
    return statuses


def mutant_diff(work: Path, mutant: str) -> list[str]:
    """The lines a mutant changes, read from mutmut's mutants/ copy (`mutmut show` costs seconds each)."""
    module = module_of(mutant)
    function = mutant[len(module) + 1:]
    bodies = _mutant_bodies(work, module)
    original = bodies.get(function.rsplit("__mutmut_", 1)[0] + "__mutmut_orig", [])
    changed = bodies.get(function, [])
    return [("- " if line[0] == "-" else "+ ") + line[2:].strip()
            for line in difflib.ndiff(original, changed) if line[:1] in "-+"]


@functools.cache
def _mutant_bodies(work: Path, module: str) -> dict[str, list[str]]:
    """function name -> its body lines, for every original and mutant function of a mutated module."""
    lines = (work / "mutants" / Path(*module.split("."))).with_suffix(".py").read_text().splitlines()
    return {node.name: lines[node.lineno:node.end_lineno] for node in ast.walk(ast.parse("\n".join(lines)))
            if isinstance(node, ast.FunctionDef) and "__mutmut_" in node.name}


def module_of(mutant: str) -> str:
    """armcosim.plant_fmu.integrator.x_rk4_step__mutmut_3 -> armcosim.plant_fmu.integrator"""
    parts = mutant.split(".")
    for i in range(len(parts), 0, -1):
        if (Path(*parts[:i]).with_suffix(".py")).as_posix() in _FILES:
            return ".".join(parts[:i])
    return ".".join(parts[:3])


_FILES: set[str] = set()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--work", type=Path, help="work directory to use and keep (default: a temporary one)")
    parser.add_argument("--max-children", type=int, default=2, help="parallel mutant runs (default 2)")
    parser.add_argument("--report-only", action="store_true", help="only print the report of the run kept in --work")
    options = parser.parse_args()
    if options.report_only and not options.work:
        parser.error("--report-only needs --work")
    work = options.work or Path(tempfile.mkdtemp(prefix="armcosim_mutation_"))
    fmus = work / "fmus"
    if not options.report_only:
        if work.exists() and any(work.iterdir()):
            shutil.rmtree(work)
        work.mkdir(parents=True, exist_ok=True)
        assemble(work)
        build_fmus(fmus)
    _FILES.update(p.relative_to(work).as_posix() for p in (work / "armcosim").rglob("*.py"))
    environment = {**os.environ, "ARMCOSIM_TEST_FMU_DIR": str(fmus), "PYTHONDONTWRITEBYTECODE": "1"}
    started = time.perf_counter()
    if not options.report_only:
        run = subprocess.run([sys.executable, "-m", "mutmut", "run", "--max-children", str(options.max_children)],
                             cwd=work, env=environment, capture_output=True, text=True)
        (work / "mutmut-run.log").write_text(run.stdout + run.stderr)
        if run.returncode != 0:
            print((run.stdout + run.stderr)[-3000:])
            print(f"mutmut run failed (exit {run.returncode}); log in {work / 'mutmut-run.log'}")
            return 1
    elapsed = time.perf_counter() - started
    statuses = results(work)
    per_module: dict[str, Counter] = defaultdict(Counter)
    for name, status in statuses.items():
        per_module[module_of(name)]["killed" if status in KILLED else status] += 1
    timing = "the run kept in --work" if options.report_only else f"{elapsed / 60:.1f} min ({options.max_children} children)"
    print(f"mutmut over the math modules: {len(statuses)} mutants in {timing}; "
          f"tests: {' '.join(Path(t).name for t in MUTATION_TESTS)}\n")
    print(f"{'module':48s} {'mutants':>8s} {'killed':>7s} {'survived':>9s} {'no tests':>9s} {'killed %':>9s}")
    total = Counter()
    for module in sorted(per_module):
        c = per_module[module]
        count = sum(c.values())
        total.update(c)
        print(f"{module:48s} {count:8d} {c['killed']:7d} {c['survived']:9d} {c['no tests']:9d} "
              f"{100 * c['killed'] / count:8.1f}%")
    count = sum(total.values())
    print(f"{'all':48s} {count:8d} {total['killed']:7d} {total['survived']:9d} {total['no tests']:9d} "
          f"{100 * total['killed'] / count:8.1f}%")
    others = {s for c in per_module.values() for s in c} - {"killed", "survived", "no tests"}
    if others:
        print("other statuses: " + ", ".join(f"{s} {total[s]}" for s in sorted(others)))
    survivors = sorted(name for name, status in statuses.items() if status not in KILLED)
    if survivors:
        print(f"\n{len(survivors)} mutants not killed (the changed lines, original first):")
        for name in survivors:
            print(f"  {name} [{statuses[name]}]")
            for line in mutant_diff(work, name):
                print(f"      {line}")
    if not options.work:
        shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
