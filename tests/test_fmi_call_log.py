"""The FMI call log (`armcosim run --log-fmi FILE`, armcosim.master.fmi_call_log): every FMI call of a
run, with its arguments and status, for pythonfmu and native FMUs of both FMI versions; a logged run
gives the rows of an unlogged one bit for bit; the file goes only where the output folder allows."""
from __future__ import annotations

import json
import os
import re
import subprocess
from pathlib import Path

import pytest

from armcosim.master.cosimulation import Master
from armcosim.master.fmi_call_log import FmiCallLog
from armcosim.application.scenario_files import load_scenario

from helpers import CLI, ROOT

STEPS = 10
H = 0.001                         # the paper's step size (scenarios/paper.toml)
#: scenario -> (the session fixture of its FMUs' folder, how deep that folder lies below the FMU directory)
LOGGED = {"paper": ("fmu_dir", 0), "paper-native": ("native_fmu_dir", 1), "paper-fmi3-native": ("native_fmi3_dir", 2)}


def _scenario(name: str, request):
    fixture, depth = LOGGED[name]
    folder = Path(request.getfixturevalue(fixture))
    for _ in range(depth):
        folder = folder.parent
    return load_scenario(ROOT / "scenarios" / f"{name}.toml", fmu_dir=folder).with_overrides(
        [f"simulation.stop_time={STEPS * H}"])


def _calls(log: Path) -> dict[str, list[str]]:
    """instance -> its logged calls, in order."""
    found: dict[str, list[str]] = {}
    for line in log.read_text(encoding="utf-8").splitlines():
        instance, call = re.fullmatch(r"\[(\w+)\] (.*)", line).groups()
        found.setdefault(instance, []).append(call)
    return found


@pytest.mark.parametrize("name", sorted(LOGGED))
def test_a_logged_run_lists_every_call_and_gives_the_same_rows(name, request, tmp_path):
    scenario = _scenario(name, request)
    plain = Master(scenario).run()
    master = Master(scenario)
    with FmiCallLog(tmp_path / "calls.log") as log:
        master.call_log = log
        logged = master.run()
    assert logged.step_loop == "Python (FMI call log)"
    assert plain.step_loop == "C"              # the C loop steps FMI 2.0 and FMI 3.0 FMUs alike
    assert (logged.values.tobytes(), logged.times.tobytes()) == (plain.values.tobytes(), plain.times.tobytes())

    calls = _calls(tmp_path / "calls.log")
    assert sorted(calls) == sorted(scenario.instances)
    fmi = "fmi3" if "fmi3" in name else "fmi2"
    set_up = ([f"{fmi}InstantiateCoSimulation"] if fmi == "fmi3" else [f"{fmi}Instantiate"])
    initialisation = ([] if fmi == "fmi3" else ["fmi2SetupExperiment"]) + [
        f"{fmi}EnterInitializationMode", f"{fmi}ExitInitializationMode"]
    get, put = ("fmi3GetFloat64", "fmi3SetFloat64") if fmi == "fmi3" else ("fmi2GetReal", "fmi2SetReal")
    time_argument = "currentCommunicationPoint"
    for made in calls.values():
        functions = [call.split("(", 1)[0] for call in made]
        assert functions[0] == set_up[0]
        assert [f for f in functions if f in initialisation] == initialisation
        assert functions.index(initialisation[-1]) < functions.index(f"{fmi}DoStep")
        assert functions[-2:] == [f"{fmi}Terminate", f"{fmi}FreeInstance"]
        steps = [call for call in made if call.startswith(f"{fmi}DoStep(")]
        # t_k = k h, printed as repr prints the double the master passed
        assert [re.search(time_argument + r"=([^,]+),", call).group(1) for call in steps] == \
            [repr(k * H) for k in range(STEPS)]
        # every status is OK (fmpy writes "-> OK" after each call returning a status); instantiate returns
        # the instance's address, which every later call takes; free instance returns nothing
        component = re.search(r"-> (0x[0-9a-f]+)$", made[0]).group(1)
        assert all(call.endswith("-> OK") for call in made[1:-1]) and made[-1].endswith(")")
        assert {re.match(r"\w+\((?:c|instance)=(0x[0-9a-f]+)[,)]", call).group(1) for call in made[1:]} == {component}
        assert any(call.startswith(get + "(") for call in made) and any(call.startswith(put + "(") for call in made)
    # The plant's last read of its outputs holds the last row's joint angle, as the log prints it.
    last_read = [call for call in calls["plant"] if call.startswith(get + "(")][-1]
    assert repr(float(logged.column("plant.q[1]")[-1])) in last_read


def _cli(*words: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([*CLI, *words], cwd=cwd, capture_output=True,
                          text=True, env={**os.environ, "MPLBACKEND": "Agg"}, timeout=300)


def test_the_run_command_writes_the_log_into_its_folder_and_says_the_loop(fmu_dir, tmp_path):
    common = ("run", "paper", "--stop", str(STEPS * H), "--figures", "none", "--fmu-dir", str(fmu_dir), "--no-build")
    plain = _cli(*common, "--out", "plain", cwd=tmp_path)
    logged = _cli(*common, "--out", "logged", "--log-fmi", "calls.log", cwd=tmp_path)
    assert plain.returncode == 0 and logged.returncode == 0, plain.stderr + logged.stderr
    assert (tmp_path / "logged" / "result.csv").read_bytes() == (tmp_path / "plain" / "result.csv").read_bytes()
    assert json.loads((tmp_path / "logged" / "run.json").read_text())["outcome"]["step_loop"] == "Python (FMI call log)"
    calls = _calls(tmp_path / "logged" / "calls.log")
    assert sum(call.startswith("fmi2DoStep(") for call in calls["controller"]) == STEPS
    # The log is one of the run's files: the next run into the folder replaces it.
    again = _cli(*common, "--out", "logged", "--log-fmi", "calls.log", cwd=tmp_path)
    assert again.returncode == 0, again.stderr


@pytest.mark.parametrize("name, says", [
    ("../calls.log", "give a file name for the output folder"),
    ("/tmp/calls.log", "give a file name for the output folder"),
    ("logs/calls.log", "give a file name for the output folder"),
    ("run.json", "the run writes run.json itself"),
])
def test_a_log_name_outside_the_folder_or_of_another_file_is_refused_before_the_run(fmu_dir, tmp_path, name, says):
    refused = _cli("run", "paper", "--stop", "0.01", "--figures", "none", "--fmu-dir", str(fmu_dir), "--no-build",
                   "--out", "out", "--log-fmi", name, cwd=tmp_path)
    assert refused.returncode == 2 and f"--log-fmi {name!r}: {says}" in refused.stderr, refused.stderr
    assert not (tmp_path / "out").exists()


def test_the_log_is_never_written_through_a_link(fmu_dir, tmp_path):
    (tmp_path / "out").mkdir()
    target = tmp_path / "elsewhere.txt"
    target.write_text("a user's file\n")
    (tmp_path / "out" / "calls.log").symlink_to(target)
    refused = _cli("run", "paper", "--stop", "0.01", "--figures", "none", "--fmu-dir", str(fmu_dir), "--no-build",
                   "--out", "out", "--log-fmi", "calls.log", cwd=tmp_path)
    assert refused.returncode == 2 and "calls.log is not a file of an earlier armcosim run" in refused.stderr, \
        refused.stderr
    assert target.read_text() == "a user's file\n"
