"""`armcosim sweep SWEEP --robot FILE [--plant mujoco]`: the sweep's base scenario is the robot's (as
`armcosim run --robot` builds it), its draws the sweep file's [robot] tables resolved per joint
(NAME[*]) and relative to the robot's own values ({ scaled = ... }, { shifted = ... }); on the
MuJoCo plant the shipped montecarlo draws the dynamics the controller does not model, draw for draw
the shipped Panda sweep file's. Bad combinations are refused with exit 2 naming the option."""
from __future__ import annotations

import csv

import numpy as np
import pytest

from armcosim.cli.main import main
from armcosim.master.scenario import ScenarioError
from armcosim.sweeps.base_keys import resolved
from armcosim.sweeps.spec import SweepError, load_sweep

from helpers import ROOT
from robot_urdfs import MIXED_ARM


def _rows(folder) -> list[dict[str, str]]:
    with (folder / "runs.csv").open(newline="") as handle:
        return list(csv.DictReader(handle))


def _values(table: dict[str, float]):
    """value() of base_keys over a table of a 3-joint base: KEY -> its value (ScenarioError if absent)."""
    def value(instance: str, name: str, where: str) -> float:
        key = f"{instance}.{name}"
        if key not in table:
            raise ScenarioError(f"{where}: no parameter {key}")
        return table[key]
    return value


THREE_JOINTS = {**{f"plant.q0[{i}]": start for i, start in ((1, 0.25), (2, -1.5), (3, 2.0))},
                **{f"plant.offset[{i}]": 4.0 * i for i in (1, 2, 3)},
                **{f"plant.amplitude[{i}]": 0.0 for i in (1, 2, 3)},
                **{f"plant.friction[{i}]": 0.0 for i in (1, 2, 3)}, "plant.model_error": 0.1}


def test_every_joint_keys_expand_in_place_and_relative_draws_use_the_base_values(tmp_path):
    # q0[*] shifted, offset[*] scaled, friction[*] set, amplitude[*] linked to amplitude[1] of the grid;
    # q0[2] given by itself wins over q0[*]. Each value must be the base's value plus / times the raw
    # draw of numpy's default_rng([seed, sample]) in the expanded file order.
    (tmp_path / "s.toml").write_text(
        '[sweep]\nscenario = "x.toml"\nseed = 7\nsamples = 3\n'
        '[set]\n"plant.friction[*]" = 0.5\n'
        '[grid]\n"plant.amplitude[1]" = [1.0, 2.0]\n'
        '[random]\n"plant.model_error" = "uniform(0.0, 0.3)"\n'
        '"plant.q0[*]" = { shifted = "uniform(-0.1, 0.1)" }\n"plant.q0[2]" = "normal(-1.5, 0.01)"\n'
        '"plant.offset[*]" = { scaled = "uniform(0.0, 2.0)" }\n'
        '[linked]\n"plant.amplitude[*]" = "plant.amplitude[1]"\n')
    spec = resolved(load_sweep(tmp_path / "s.toml"), _values(THREE_JOINTS))
    assert list(spec.random) == ["plant.model_error", "plant.q0[1]", "plant.q0[3]", "plant.q0[2]",
                                 "plant.offset[1]", "plant.offset[2]", "plant.offset[3]"]
    assert spec.fixed == {f"plant.friction[{i}]": 0.5 for i in (1, 2, 3)}
    assert spec.linked == {"plant.amplitude[2]": "plant.amplitude[1]", "plant.amplitude[3]": "plant.amplitude[1]"}
    runs = spec.runs()
    assert len(runs) == 2 * 3
    for run in runs:
        rng = np.random.default_rng([7, run.sample])
        raw = [rng.uniform(0.0, 0.3), rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), rng.normal(-1.5, 0.01),
               rng.uniform(0.0, 2.0), rng.uniform(0.0, 2.0), rng.uniform(0.0, 2.0)]
        assert run.values["plant.model_error"] == raw[0]
        assert run.values["plant.q0[1]"] == 0.25 + raw[1] and run.values["plant.q0[3]"] == 2.0 + raw[2]
        assert run.values["plant.q0[2]"] == raw[3]
        assert [run.values[f"plant.offset[{i}]"] for i in (1, 2, 3)] == [4.0 * raw[4], 8.0 * raw[5], 12.0 * raw[6]]
        assert run.values["plant.amplitude[3]"] == run.values["plant.amplitude[1]"] in (1.0, 2.0)


def test_the_paper_sweeps_keep_their_draws_and_their_robot_tables_resolve():
    # The paper's files have no [*] and no relative draw: resolving them calls no value() and changes
    # no run (their draws, runs.csv and the docs' numbers stay as they were).
    def no_value(instance, name, where):
        raise AssertionError(f"value() asked for {instance}.{name}")
    for name in ("montecarlo", "robustness"):
        spec = load_sweep(ROOT / "scenarios" / f"{name}.toml").with_samples(3)
        assert resolved(spec, no_value).runs() == spec.runs()
    robot = resolved(load_sweep(ROOT / "scenarios" / "robustness.toml", robot=True), _values(
        {**THREE_JOINTS, **{f"plant.disturbance_amplitude[{i}]": 0.0 for i in (1, 2, 3)}}))
    assert robot.linked == {f"plant.disturbance_amplitude[{i}]": "plant.disturbance_amplitude[1]" for i in (2, 3)}
    assert list(robot.random) == ["plant.q0[1]", "plant.q0[2]", "plant.q0[3]"]
    mujoco = load_sweep(ROOT / "scenarios" / "montecarlo.toml", robot=True, plant="mujoco")
    assert (mujoco.samples, mujoco.seed, mujoco.error_bound) == (50, 2032, 0.01)
    assert set(mujoco.random) == {"plant.model_error", "plant.payload_mass", "plant.payload_time",
                                  "plant.armature[*]", "plant.frictionloss[*]"}


@pytest.mark.parametrize("text, message", [
    ('[robot]\nruns = 3\n', "[robot]: unknown key(s) runs"),
    ('[robot.bullet]\nsamples = 3\n', "[robot]: unknown key(s) bullet"),
    ('[robot.mujoco.random]\n"plant.x" = "gauss(1, 2)"\n', "on a robot's mujoco plant ([robot.mujoco] random)"),
    ('[robot.grid]\n"plant.x[*]" = [1.0]\n', "[*] (every joint) is for [set], [random] and [linked]"),
    ('[robot.random]\n"plant.x" = { halved = "uniform(0, 1)" }\n', "give a distribution, { scaled"),
    ('[robot.linked]\n"plant.x[1]" = "plant.model_error[*]"\n', "must name a key of [grid] or [random]"),
])
def test_bad_robot_tables_are_refused_naming_the_table(tmp_path, text, message):
    (tmp_path / "s.toml").write_text('[sweep]\nscenario = "x.toml"\nseed = 1\n[grid]\n"plant.g" = [9.8]\n' + text)
    with pytest.raises(SweepError) as error:
        load_sweep(tmp_path / "s.toml")               # every variant is checked, whichever is asked for
    assert message in str(error.value)


@pytest.mark.parametrize("words, message", [
    (["--plant", "mujoco"], "--plant goes with --robot"),
    (["--joints", "a,b"], "--joints goes with --robot"),
    (["--robot", "no-such-arm"], "--robot = 'no-such-arm': no such file"),
    (["--robot", "panda", "--set", "plant.model_error=0.1"], "--set plant.model_error: montecarlo varies these"),
    (["--robot", "panda", "--native", "--python-fmus"], "--native and --python-fmus: give one"),
])
def test_bad_combinations_exit_2_naming_the_option(capsys, words, message):
    assert main(["sweep", "montecarlo", *words]) == 2
    assert message in capsys.readouterr().err


def test_a_draw_the_robots_plant_cannot_take_names_the_parameter_and_the_fmu(tmp_path, capsys):
    # armature[*] is a MuJoCo plant's parameter: on the Newton-Euler plant the sweep is refused
    # before any run, naming the key and the FMU.
    (tmp_path / "arm.urdf").write_text(MIXED_ARM)
    (tmp_path / "s.toml").write_text('[sweep]\nscenario = "x.toml"\nseed = 1\n[random]\n"plant.model_error" = '
                                     '"uniform(0, 0.1)"\n[robot.random]\n"plant.armature[*]" = "uniform(0, 0.2)"\n')
    assert main(["sweep", str(tmp_path / "s.toml"), "--robot", str(tmp_path / "arm.urdf"), "--python-fmus",
                 "--fmu-dir", str(tmp_path / "fmus"), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert ("random.'plant.armature[*]': FMU MixedArm.fmu of instance 'plant' has no variable 'armature[1]' "
            "([*] stands for armature[1] ... armature[n])") in err
    assert not (tmp_path / "out").exists()


def test_montecarlo_on_a_robot_draws_around_its_own_values_and_measures_its_joints(tmp_path, capsys):
    # The Newton-Euler robot of three joints (one prismatic): every run's q0 within 0.1 of the FMU's
    # start pose, the disturbance offsets between 0 and twice the robot's default, and runs.csv with
    # the metrics of joint 3; the page's command runs the same sweep again.
    (tmp_path / "arm.urdf").write_text(MIXED_ARM)
    out, fmus = tmp_path / "out", tmp_path / "fmus"
    assert main(["sweep", "montecarlo", "--robot", str(tmp_path / "arm.urdf"), "--python-fmus", "--samples", "2",
                 "--stop", "0.2", "--workers", "1", "--fmu-dir", str(fmus), "--out", str(out),
                 "--no-progress"]) == 0
    printed = capsys.readouterr()
    assert "the base scenario is --robot" in printed.err and "[robot] random" in printed.err
    rows = _rows(out)
    assert len(rows) == 4 * 2 and {row["outcome"] for row in rows} == {"ok"}
    assert "rmse[3]" in rows[0] and "rmse[4]" not in rows[0]
    from armcosim.master.descriptions import model_description
    plant = next(fmus.rglob("MixedArm.fmu"))
    start = {v.name: float(v.start) for v in model_description(plant).modelVariables if v.start is not None
             and v.causality == "parameter"}
    for row in rows:
        for i in (1, 2, 3):
            assert abs(float(row[f"plant.q0[{i}]"]) - start[f"q0[{i}]"]) <= 0.1
            assert 0.0 <= float(row[f"plant.disturbance_offset[{i}]"]) <= 2.0 * start[f"disturbance_offset[{i}]"]
    # common random numbers: every controller sees the same draws
    assert len({row["plant.q0[2]"] for row in rows}) == 2
    assert "P(e > 0.01)" in printed.out and "any of e1 ... e3" in printed.out
    page = (out / "index.html").read_text()           # its command runs the same sweep again
    assert f"--robot {tmp_path / 'arm.urdf'}" in page and "--python-fmus" in page


@pytest.mark.slow
def test_montecarlo_on_the_mujoco_panda_is_the_shipped_panda_sweep_draw_for_draw(tmp_path, capsys):
    # `sweep montecarlo --robot panda --plant mujoco` takes the file's [robot.mujoco] tables: the
    # model error, payload, armature[1..7] and frictionloss[1..7] drawn with the Panda file's seed,
    # on the scenario `run --robot panda --plant mujoco` builds, which is panda-mujoco.toml. So its
    # runs.csv is the shipped montecarlo-panda-mujoco sweep's, value for value and metric for metric,
    # with the Monte Carlo files (percentiles, sensitivity, figures) beside it.
    fmus = tmp_path / "fmus"
    common = ["--python-fmus", "--samples", "1", "--stop", "0.3", "--workers", "1", "--fmu-dir", str(fmus),
              "--no-progress"]
    assert main(["sweep", "montecarlo", "--robot", "panda", "--plant", "mujoco", *common,
                 "--out", str(tmp_path / "robot")]) == 0
    assert main(["sweep", "montecarlo-panda-mujoco", *common[1:], "--out", str(tmp_path / "file")]) == 0
    robot, shipped = _rows(tmp_path / "robot"), _rows(tmp_path / "file")
    assert len(robot) == 4 and robot == shipped
    assert "plant.frictionloss[7]" in robot[0] and "plant.disturbance_offset[1]" not in robot[0]
    for name in ("percentiles.csv", "sensitivity.csv", "montecarlo_distributions.png", "rmse_distribution.png"):
        assert (tmp_path / "robot" / name).is_file()
    assert "P(e > 0.01)" in capsys.readouterr().out
