"""A Python FMU's instance lives from fmi*Instantiate to fmi*FreeInstance, and no longer.

The slaves hold no reference cycle (their registered getters and setters reach the instance through
a weak proxy), so the wrapper's last reference frees an instance at fmi*FreeInstance, with Python's
cycle collector switched off as in a C host where it seldom runs; and the wrappers' insertion of
the resources folder into sys.path at every instantiation leaves no repeated entry behind. What
stays is pythonfmu 0.7.0's own: it executes the slave script afresh at every fmi2Instantiate, and
every class that made is kept (docs/fmi-notes.md); fmi2Reset reuses the class.
"""
from __future__ import annotations

import gc
import sys
from collections import Counter
from itertools import compress, repeat
from pathlib import Path

import pytest

from conformance_host import RawHost
from test_conformance import PAPER, ROBOT

CYCLES = 4
H = 1e-3
KINDS = [("fmu_dir", name) for name in PAPER] + [("python_fmi3_dir", name) for name in PAPER] + \
        [("robot_fmu_dir", name) for name in ROBOT]


def live(kind_matches) -> int:
    """How many objects the cycle collector tracks whose type kind_matches. Counted per type (map and
    Counter loop in C): late in a whole test run the heap holds millions of objects, and a Python
    loop calling a predicate on each took about a second per count."""
    kinds = Counter(map(type, gc.get_objects()))
    return sum(count for kind, count in kinds.items() if kind_matches(kind))


def live_classes(name: str) -> int:
    """How many classes named `name` the cycle collector tracks (isinstance mapped in C, as live)."""
    objects = gc.get_objects()
    return sum(1 for item in compress(objects, map(isinstance, objects, repeat(type))) if item.__name__ == name)


def is_slave(kind: type) -> bool:
    # the FMU's bundled pythonfmu is another module than the test's: compare by class name
    return any(base.__name__ in ("Fmi2Slave", "Fmi3Slave") for base in kind.__mro__[1:])


def cycle(host: RawHost) -> None:
    host.initialize()
    for k in range(3):
        assert host.step(k * H, H)[0] == 0, host.messages
    assert host.terminate() == 0
    host.free()


@pytest.mark.parametrize("folder, name", KINDS)
def test_an_instance_is_freed_at_free_instance_without_the_cycle_collector(request, folder, name):
    host = RawHost(Path(request.getfixturevalue(folder)) / f"{name}.fmu")
    path_length = len(sys.path)
    gc.collect()
    slaves_before = live(is_slave)
    gc.disable()
    try:
        for _ in range(CYCLES):
            cycle(host)
        slaves_after = live(is_slave)
    finally:
        gc.enable()
        host.close()
    assert slaves_after == slaves_before
    assert len(sys.path) <= path_length + 1        # the FMU's resources folder, once
    assert len(sys.path) == len(set(sys.path))


def test_pythonfmu_reruns_the_script_but_no_class_outlives_its_instantiation(fmu_dir):
    """pythonfmu 0.7.0 runs the slave script again at every fmi2Instantiate (a new class each time)
    and keeps the __mro__ list of every class it finds there; the script's last statement
    (fmu_support/script_reentry.py) hands it the module's own class instead, so no new class stays:
    before, one more per cycle (15 to 25 kB). fmi2Reset makes no class at all."""
    host = RawHost(Path(fmu_dir) / "SineTrajectory.fmu")
    try:
        def classes() -> int:
            gc.collect()
            return live_classes("SineTrajectory")

        cycle(host)
        before = classes()
        for _ in range(CYCLES):
            cycle(host)
        assert classes() == before
        host.initialize()
        for _ in range(CYCLES):
            assert host.raw["fmi2Reset"](host.fmu.component) == 0
            assert host.enter_initialization() == 0 and host.exit_initialization() == 0
        assert classes() == before
    finally:
        host.close()
