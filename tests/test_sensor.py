"""Joint sensors (sensor_fmu, docs/tasks.md): the encoder math, its Python and C FMUs bit for bit, and
the sensor wired between plant and controller by --sensor."""
from __future__ import annotations

import math
import random

import numpy as np
import pytest

from helpers import ROOT, SingleFmu
from test_native_state_and_hosts import c_host  # noqa: F401 - the fixture compiling native/tests/c_host.c
from armcosim.cli.main import main
from armcosim.master.cosimulation import Master
from armcosim.robot_model.urdf_reader import load_urdf
from armcosim.robots import shipped_robot
from armcosim.application.run_options import RunOptions
from armcosim.sensor_fmu.encoder import EncoderBank, SensorSettings, quantised, splitmix64, standard_normal


def test_splitmix64_gives_the_published_sequence():
    # The reference values of splitmix64 (Vigna's splitmix64.c) from seed 1234567, and from seed 0.
    state, outputs = 1234567, []
    for _ in range(3):
        state, value = splitmix64(state)
        outputs.append(value)
    assert outputs == [6457827717110365317, 3203168211198807973, 9817491932198370423]
    assert splitmix64(0)[1] == 0xE220A8397B1DCDAF


def test_the_noise_is_standard_normal():
    state, values = 3, []
    for _ in range(20000):
        state, z = standard_normal(state)
        values.append(z)
    # 20,000 samples: the mean's standard error is 0.007, the standard deviation's 0.005.
    assert abs(np.mean(values)) < 0.03 and abs(np.std(values) - 1.0) < 0.02
    assert abs(np.mean(np.abs(values)) - math.sqrt(2 / math.pi)) < 0.02     # E|z| of a normal, not of a uniform


def test_quantisation_velocity_and_delay():
    counts, h = 4096, 0.001
    resolution = 2 * math.pi / counts
    bank = EncoderBank(2, SensorSettings(counts=counts, delay=2))
    angles = [(0.3 * math.sin(k * h * 5), -1.0 + 0.2 * k * h) for k in range(50)]
    measured = []
    for angle in angles:
        bank.sample(list(angle), h)
        measured.append(bank.outputs())
    direct = [[quantised(a, counts) for a in angle] for angle in angles]
    for k, row in enumerate(direct):
        # A whole number of counts, within half a count of the angle (no noise).
        assert all(abs(q / resolution - round(q / resolution)) < 1e-9 and abs(q - a) <= resolution / 2 + 1e-15
                   for q, a in zip(row, angles[k]))
    for k in range(50):
        old = max(k - 2, 0)                     # the output of sample k is sample k - delay's
        assert measured[k][:2] == direct[old]
        velocity = [(direct[old][i] - direct[old - 1][i]) / h if old > 0 else 0.0 for i in range(2)]
        assert measured[k][2:] == velocity


def test_the_velocity_filter_is_a_first_order_low_pass():
    h, constant = 0.001, 0.01
    bank = EncoderBank(1, SensorSettings(velocity_filter=constant))
    for k in range(200):                        # a ramp of 2 rad/s from t = 0, no quantisation
        bank.sample([2.0 * k * h], h)
    # The filtered difference of a ramp tends to the slope as 1 - (T / (T + h))^(k - 1).
    expected = 2.0 * (1 - (constant / (constant + h)) ** 199)
    assert bank.outputs()[1] == pytest.approx(expected, rel=1e-9)


@pytest.fixture(scope="module")
def sensor_fmus(tmp_path_factory):
    from armcosim.builder.native import NativeBuildError, require_tools
    from armcosim.builder.robot_fmus import ensure_sensor_built
    from armcosim.builder.robot_native import sensor_native_built

    try:
        require_tools()
    except NativeBuildError as missing:
        pytest.skip(str(missing))
    robot = load_urdf(shipped_robot("ur5e"))
    directory = tmp_path_factory.mktemp("sensor")
    python, _ = ensure_sensor_built(directory, robot, "Ur5e")
    native, _ = sensor_native_built(robot, python, directory / "native")
    return robot, python, native


def test_the_python_and_native_sensor_fmus_measure_bit_for_bit(sensor_fmus):
    robot, python, native = sensor_fmus
    settings = {"counts": 4096, "noise": 1e-4, "delay": 3, "seed": -5, "velocity_filter": 0.01}
    names = [f"{kind}[{i}]" for kind in ("q", "dq") for i in range(1, robot.n + 1)]
    bank = EncoderBank(robot.n, SensorSettings(**settings))
    rng = random.Random(11)
    h = 0.001
    with SingleFmu(python, settings) as py, SingleFmu(native, settings) as c:
        assert py.get(*names) == c.get(*names) == [0.0] * len(names)      # before the first sample
        for k in range(1500):
            angles = {f"angle[{i}]": rng.uniform(-3, 3) * 0.01 + 0.001 * k for i in range(1, robot.n + 1)}
            py.set_values(angles)
            c.set_values(angles)
            py.step(k * h, h)
            c.step(k * h, h)
            bank.sample(list(angles.values()), h)
            expected = py.get(*names)
            assert c.get(*names) == expected == bank.outputs(), k


@pytest.fixture(scope="module")
def ur5e_run_fmus(tmp_path_factory):
    """One FMU folder for the runs of the UR5e with a sensor below (and the refusals that read the built
    sensor FMU's declared ranges): the first builds the FMUs, the others reuse them."""
    return tmp_path_factory.mktemp("ur5e_with_sensor")


def test_sensor_runs_between_plant_and_controller(ur5e_run_fmus):
    options = RunOptions(robot="ur5e", sensor=(("counts", 4096), ("delay", 2), ("seed", 3)), stop=0.05,
                         fmu_dir=ur5e_run_fmus)
    scenario = options.check().scenario
    assert scenario.order[0] == "sensor"
    assert scenario.connections["controller.q[1]"] == "sensor.q[1]"
    assert scenario.connections["sensor.angle[1]"] == "plant.q[1]"
    result = Master(scenario).run()
    resolution = 2 * math.pi / 4096
    plant_q, sensor_q = result.column("plant.q[2]"), result.column("sensor.q[2]")
    # Row k + 1 holds the sensor's output after its step at t_k: the plant's q at t_(k - 2), quantised.
    for k in range(2, len(plant_q) - 1):
        assert sensor_q[k + 1] == quantised(plant_q[k - 2], 4096)
    assert np.max(np.abs(sensor_q[3:] - plant_q[:-3])) <= resolution / 2 + 1e-15


@pytest.mark.parametrize("given, expected", [
    ("counts=-1", "parameter 'counts'"),
    ("noise=x", "--sensor noise='x' is not a number"),
    ("gain=2", "--sensor 'gain=2': give KEY=VALUE pairs"),
    ("delay=1001", "parameter 'delay'"),
])
def test_bad_sensor_settings_exit_2_before_anything_runs(ur5e_run_fmus, tmp_path, capsys, given, expected):
    out = tmp_path / "out"
    assert main(["run", "--robot", "ur5e", "--sensor", given, "--fmu-dir", str(ur5e_run_fmus), "--out", str(out),
                 "--figures", "none"]) == 2
    assert expected in capsys.readouterr().err
    assert not out.exists()


# Slow, as the other memory checks under valgrind: the same native FMUs are instantiated, stepped and
# freed in the default set by test_the_python_and_native_sensor_fmus_measure_bit_for_bit (the sensor)
# and test_tasks.py's test_the_python_and_native_trajectory_fmus_give_the_table_bit_for_bit (the table).
@pytest.mark.slow
def test_the_native_sensor_and_table_fmus_leak_nothing_under_valgrind(sensor_fmus, c_host, tmp_path):
    """200 instantiate / initialise / step / save and restore state / free cycles of each new native
    FMU under valgrind (native/tests/c_host.c, as the paper FMUs' memory check)."""
    import shutil
    import subprocess

    from test_native_state_and_hosts import _library
    from armcosim.builder.robot_fmus import ensure_motion_built
    from armcosim.builder.robot_native import motion_native_built
    from armcosim.tasks.motion import load_motion

    valgrind = shutil.which("valgrind")
    assert valgrind is not None, "valgrind is needed for the memory check (apt-get install valgrind)"
    robot, _, native = sensor_fmus
    motion = load_motion(ROOT / "scenarios" / "tasks" / "ur5e-tool-circle.csv", robot, shipped_robot("ur5e"))
    python_table, _ = ensure_motion_built(tmp_path, robot, "Ur5e", motion)
    native_table, _ = motion_native_built(motion, python_table, tmp_path / "native")
    for fmu in (native, native_table):
        library, guid = _library(fmu.parent, fmu.name, tmp_path / fmu.stem)
        completed = subprocess.run([valgrind, "--leak-check=full", "--show-leak-kinds=all",
                                    "--errors-for-leak-kinds=all", "--error-exitcode=9", str(c_host), str(library),
                                    "cycles", "200", guid], capture_output=True, text=True, timeout=600)
        assert completed.returncode == 0, completed.stderr[-3000:]
        assert "All heap blocks were freed -- no leaks are possible" in completed.stderr
        assert "ERROR SUMMARY: 0 errors" in completed.stderr


def test_a_scenario_sensor_section_is_checked_before_anything_runs(tmp_path, capsys):
    file = tmp_path / "s.toml"
    file.write_text('base = "robot"\n[robot]\ndescription = "ur5e"\nsensor = { counts = 4096, filter = 0.01 }\n')
    assert main(["run", str(file), "--fmu-dir", str(tmp_path / "fmus"), "--figures", "none",
                 "--out", str(tmp_path / "out")]) == 2
    assert "robot.sensor.filter: unknown key (known: counts, noise, delay, seed, velocity_filter)" in \
        capsys.readouterr().err
    assert not (tmp_path / "fmus").exists() and not (tmp_path / "out").exists()
