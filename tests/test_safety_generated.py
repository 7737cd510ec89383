"""No text from an input file reaches generated C, XML, HTML or TOML but through the one escaping
function of that language (armcosim.builder.generated_text), and names those languages cannot hold
are refused before anything is built."""
from __future__ import annotations

import subprocess
import tomllib
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path
from xml.sax.saxutils import escape

import pytest

from armcosim.builder.generated_text import (NAME_LIMIT, GeneratedTextError, c_string_literal, check_name, html_text,
                                             toml_string, xml_text)
from armcosim.builder.native import NATIVE, require_tools
from armcosim.builder.robot_fmus import MAX_BUILT_JOINTS, robot_recipes
from armcosim.builder.robot_native import description_header
from armcosim.cli.main import main
from armcosim.master.scenario import ScenarioError
from armcosim.robot_model.urdf_reader import load_urdf

#: The trial's robot name: closes the generated header's comment and compiles a constructor into the FMUs.
CONSTRUCTOR_ATTACK = 'x */ __attribute__((constructor)) static void p(void) { system("touch PWNED"); } /* y'
#: One text of each character class a name may hold and the languages must carry unchanged.
PRINTABLE = [CONSTRUCTOR_ATTACK, 'a"b', "back\\slash", "??/ trigraph ??= ??'", "*/ /* //", "<script>alert(1)</script>",
             "amp & quote ' \"", "ünïcødé 機械 🤖", "digits after escape é1", "\u00a0nbsp", "%s %n %d"]
#: Characters no generated language here holds: control characters, lone surrogates, XML's non-characters.
UNHOLDABLE = ["new\nline", "tab\t", "nul\x00", "bell\x07", "esc\x1b[31m", "del\x7f", "c1\x85", "lone \ud800",
              "lone \udfff", "fffe\ufffe"]


def _compile_and_print(tmp_path: Path, literals: list[str]) -> bytes:
    """Compile a C99 program that writes each literal's bytes (with -Werror -trigraphs) and run it."""
    compiler = require_tools()
    body = "\n".join(f"    fwrite({lit}, 1, sizeof {lit} - 1, stdout); putchar(0xFF);" for lit in literals)
    source = tmp_path / "print.c"
    source.write_text(f"#include <stdio.h>\nint main(void) {{\n{body}\n    return 0;\n}}\n")
    subprocess.run([compiler, "-std=c99", "-trigraphs", "-Wall", "-Wextra", "-Werror", str(source), "-o",
                    str(tmp_path / "print")], check=True, capture_output=True)
    return subprocess.run([str(tmp_path / "print")], check=True, capture_output=True, cwd=tmp_path).stdout


def test_a_c_string_literal_holds_every_printable_name_byte_for_byte(tmp_path):
    texts = PRINTABLE + ["new\nline", "nul\x00inside", "esc\x1b", "0\1\0012"]
    printed = _compile_and_print(tmp_path, [c_string_literal(text) for text in texts])
    assert printed.split(b"\xff")[:-1] == [text.encode() for text in texts]
    assert not (tmp_path / "PWNED").exists()
    for text in texts:         # only plain printable ASCII, never ?, \n, */ unescaped
        literal = c_string_literal(text)[1:-1]
        assert all(0x20 <= ord(c) < 0x7F for c in literal) and "?" not in literal and "*/" not in literal
    with pytest.raises(GeneratedTextError, match="lone surrogate"):
        c_string_literal("lone \ud800")


@pytest.mark.parametrize("text", UNHOLDABLE)
def test_a_name_no_generated_language_holds_is_refused_naming_it(text):
    with pytest.raises(GeneratedTextError, match="robot name"):
        check_name(text, "robot name")
    assert issubclass(GeneratedTextError, ScenarioError)       # the CLI's exit 2, the API's ScenarioError


@pytest.mark.parametrize("text", PRINTABLE)
def test_every_printable_name_passes_every_language_and_reads_back(text):
    assert check_name(text, "robot name") == text
    root = ET.Element("r", name=xml_text(text, "name"))
    root.text = xml_text(text, "text")
    back = ET.fromstring(ET.tostring(root, encoding="unicode"))
    assert back.get("name") == text and back.text == text
    assert tomllib.loads(f"k = {toml_string(text)}")["k"] == text
    page = html_text(text)
    assert "<" not in page and ">" not in page and '"' not in page and "'" not in page
    assert ET.fromstring(f"<p>{page}</p>").text == text                # an XML parser reads the text back


def test_the_other_character_classes_in_xml_html_toml():
    for text in UNHOLDABLE:
        if text in ("new\nline", "tab\t"):       # XML holds these (a name does not: check_name)
            assert ET.fromstring(ET.tostring(ET.Element("r", v=xml_text(text, "v")))).get("v") == text
            continue
        with pytest.raises(GeneratedTextError):
            xml_text(text, "name")
        assert "\x00" not in html_text(text) and "\ud800" not in html_text(text)
    for text in ("new\nline", "nul\x00", "esc\x1b", "del\x7f", 'q"', "b\\"):
        assert tomllib.loads(f"k = {toml_string(text)}")["k"] == text
    with pytest.raises(GeneratedTextError, match="lone surrogate"):
        toml_string("\udc80")
    with pytest.raises(GeneratedTextError, match=f"at most {NAME_LIMIT}"):
        check_name("r" * (NAME_LIMIT + 1), "robot name")


def _hostile_robot(tmp_path: Path, name: str, joint: str = "j1", raw: bool = False) -> Path:
    """A one-joint URDF of that robot and joint name (raw: already written as XML, e.g. &#10;)."""
    def quoted(text: str) -> str:
        return text if raw else escape(text, {'"': '&quot;'})

    urdf = tmp_path / "evil.urdf"
    urdf.write_text(f"""<?xml version="1.0"?>
<robot name="{quoted(name)}">
  <link name="base"/>
  <link name="a"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <joint name="{quoted(joint)}" type="revolute"><parent link="base"/><child link="a"/>
    <axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="50" velocity="2"/></joint>
</robot>
""")
    return urdf


def test_the_constructor_attack_never_reaches_the_compiler_as_code(tmp_path):
    # The trial: the robot's name went into a C comment of robot_description.h through repr(); its
    # `*/` ended the comment and a constructor ran `touch PWNED` whenever an FMU was loaded.
    robot = load_urdf(_hostile_robot(tmp_path, CONSTRUCTOR_ATTACK, joint='j1 */ int evil; /* ??/'))
    header = description_header(robot)
    assert CONSTRUCTOR_ATTACK not in header and "system(" not in header and "*/ int evil" not in header
    (tmp_path / "robot_description.h").write_text(header)
    compiler = require_tools()
    program = tmp_path / "names.c"
    program.write_text('#include <stdio.h>\n#include "robot_description.h"\n'
                       "static const char *names[] = ROBOT_JOINT_NAMES;\n"
                       "static const RobotDynamics robot = ROBOT_DESCRIPTION;\n"
                       'int main(void) { puts(names[0]); return robot.n == 1 ? 0 : 1; }\n')
    subprocess.run([compiler, "-std=c99", "-trigraphs", "-Wall", "-Wextra", "-Werror", f"-I{tmp_path}",
                    f"-I{NATIVE / 'models' / 'robot'}", f"-I{NATIVE / 'fmi'}", str(program), "-o",
                    str(tmp_path / "names")], check=True, capture_output=True, text=True)
    done = subprocess.run([str(tmp_path / "names")], capture_output=True, cwd=tmp_path)
    assert done.returncode == 0 and done.stdout.decode().strip() == "j1 */ int evil; /* ??/"
    assert not (tmp_path / "PWNED").exists()


def test_a_robot_named_script_is_text_in_the_fmus_documentation(tmp_path):
    robot = load_urdf(_hostile_robot(tmp_path, "<script>alert(1)</script>", joint="<b>j1</b>"))
    text = "".join(recipe.model for recipe in robot_recipes(robot, "Evil"))
    assert "<script>" not in text and "&lt;script&gt;" in text and "<b>" not in text
    from armcosim.builder.robot_fmus import ensure_robot_built

    [(arm, _), *_] = ensure_robot_built(tmp_path / "fmus", robot, "Evil")
    with zipfile.ZipFile(arm) as archive:
        page = archive.read("documentation/index.html").decode()
    assert "<script>" not in page and "<b>" not in page and "&lt;script&gt;alert(1)&lt;/script&gt;" in page


@pytest.mark.parametrize(("name", "joint", "said"), [
    ("new&#10;line", "j1", "robot name"), ("ok", "j&#9;1", "joint 1 name"), ("r" * 300, "j1", "robot name")])
def test_the_cli_refuses_an_unholdable_robot_before_building(tmp_path, monkeypatch, capsys, name, joint, said):
    # XML 1.0 carries a newline and a tab in an attribute (as &#10;, &#9;), not other control characters.
    monkeypatch.chdir(tmp_path)
    urdf = _hostile_robot(tmp_path, name, joint, raw=True)
    assert main(["build", "--robot", str(urdf), "--fmu-dir", str(tmp_path / "fmus")]) == 2
    assert said in capsys.readouterr().err
    assert not (tmp_path / "fmus").exists() or not any((tmp_path / "fmus").iterdir())


def test_a_robot_with_more_joints_than_armcosim_builds_is_refused_with_the_limit(tmp_path, monkeypatch, capsys):
    import numpy as np

    from robot_urdfs import random_chain_urdf

    urdf = tmp_path / "long.urdf"
    urdf.write_text(random_chain_urdf(np.random.default_rng(3), MAX_BUILT_JOINTS + 1))
    assert main(["build", "--robot", str(urdf), "--fmu-dir", str(tmp_path / "fmus")]) == 2
    assert f"at most {MAX_BUILT_JOINTS}" in capsys.readouterr().err


#: Loads an FMU's library and instantiates it (a constructor would run at the load).
_LOAD = """import sys, fmpy, fmpy.fmi2
path = sys.argv[1]
description = fmpy.read_model_description(path)
slave = fmpy.fmi2.FMU2Slave(guid=description.guid, unzipDirectory=fmpy.extract(path),
                            modelIdentifier=description.coSimulation.modelIdentifier, instanceName="x")
slave.instantiate()
slave.freeInstance()
print("loaded")
"""


@pytest.mark.slow
def test_the_native_fmus_of_the_attack_robot_run_no_code(tmp_path, monkeypatch):
    # The whole trial: build the native FMUs of the robot and load them; no PWNED appears anywhere.
    import sys

    monkeypatch.chdir(tmp_path)
    urdf = _hostile_robot(tmp_path, CONSTRUCTOR_ATTACK)
    assert main(["build", "--robot", str(urdf), "--native", "--fmu-dir", str(tmp_path / "fmus"), "--name", "Evil"]) == 0
    natives = sorted((tmp_path / "fmus" / "robots").glob("Evil-*/native/Evil*.fmu"))   # the description's folder
    assert len(natives) == 3
    for fmu in natives:
        done = subprocess.run([sys.executable, "-c", _LOAD, str(fmu)], capture_output=True, text=True, cwd=tmp_path)
        assert done.stdout.strip() == "loaded", done.stderr
        with zipfile.ZipFile(fmu) as archive:
            assert b"system(" not in archive.read("sources/robot_description.h")
    assert not list(tmp_path.rglob("PWNED"))


def test_an_ssp_export_refuses_a_name_xml_cannot_hold(tmp_path, fmu_dir, capsys):
    # The scenario's name (its file's) goes into SystemStructure.ssd: a control character is refused.
    from helpers import PAPER

    scenario = tmp_path / "pa\x01per.toml"
    scenario.write_text(PAPER.read_text())
    assert main(["export-ssp", str(scenario), "--fmu-dir", str(fmu_dir), "-o", str(tmp_path / "x.ssp")]) == 2
    assert "holds the control character U+0001 at character 3, which XML cannot hold" in capsys.readouterr().err
    assert not (tmp_path / "x.ssp").exists()
