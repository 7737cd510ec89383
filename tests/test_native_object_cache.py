"""The native build's object cache (armcosim.builder.c_objects): objects reused by content, never a
damaged entry or a link, and the native FMUs built from it the same bytes as compiled afresh.

A small two-file C library is built with build_library into a temporary folder, the cache in a
temporary XDG_CACHE_HOME; every compiler command is recorded, so each test says which sources were
compiled and which came from the cache, and the library is loaded and called to show the objects work.
"""
from __future__ import annotations

import ctypes
import logging
import zipfile
from pathlib import Path

import pytest
from armcosim.builder import c_objects
from armcosim.builder.c_objects import LibraryBuild, build_library, cache_folder
from armcosim.builder.native import NativeBuildError, require_tools

SCALE_H = "#define SCALE {scale}\n"
SCALED_C = '#include "scale.h"\ndouble scaled(double x) { return SCALE * x; }\n'
SHIFTED_C = "double shifted(double x) { return x + 0.5; }\n"


@pytest.fixture()
def compiler(tmp_path, monkeypatch) -> str:
    try:
        found = require_tools()
    except NativeBuildError as missing:
        pytest.skip(str(missing))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    return found


@pytest.fixture()
def compiled(monkeypatch) -> list[str]:
    """The names of the sources compiled (not preprocessed, not linked) by the builds of the test."""
    names: list[str] = []
    real = c_objects._run

    def recording(command, folder, what):
        if "-c" in command:
            names.append(command[command.index("-c") + 1])
        return real(command, folder, what)

    monkeypatch.setattr(c_objects, "_run", recording)
    return names


def _library(tmp_path: Path, compiler: str, scale: str = "3.0", flags: tuple[str, ...] = ("-O2",), name: str = "a"):
    """Write the sources, build the library, return it loaded."""
    folder = tmp_path / f"src-{name}"
    folder.mkdir(exist_ok=True)
    (folder / "scale.h").write_text(SCALE_H.format(scale=scale))
    (folder / "scaled.c").write_text(SCALED_C)
    (folder / "shifted.c").write_text(SHIFTED_C)
    output = tmp_path / f"lib-{name}.so"
    build_library(compiler, LibraryBuild(folder, tmp_path / f"objects-{name}", ("scaled.c", "shifted.c"),
                                         ("-fPIC", "-std=c99", "-Wall", "-Werror", *flags), (), ("-lm",), output))
    library = ctypes.CDLL(str(output))
    for function in (library.scaled, library.shifted):
        function.restype, function.argtypes = ctypes.c_double, [ctypes.c_double]
    return library


def test_objects_come_from_the_cache_by_content(tmp_path, compiler, compiled):
    first = _library(tmp_path, compiler, name="a")
    assert sorted(compiled) == ["scaled.c", "shifted.c"] and first.scaled(2.0) == 6.0
    compiled.clear()
    again = _library(tmp_path, compiler, name="b")              # another folder, the same contents
    assert compiled == [] and again.scaled(2.0) == 6.0 and again.shifted(2.0) == 2.5
    changed = _library(tmp_path, compiler, scale="5.0", name="c")   # a header one source includes
    assert compiled == ["scaled.c"] and changed.scaled(2.0) == 10.0 and changed.shifted(1.0) == 1.5
    compiled.clear()
    _library(tmp_path, compiler, flags=("-O1",), name="d")      # other flags: other objects
    assert sorted(compiled) == ["scaled.c", "shifted.c"]
    entries = sorted(cache_folder().glob("*.o"))
    assert len(entries) == 5 and all(Path(f"{entry}.sha256").is_file() for entry in entries)


def test_a_damaged_entry_is_compiled_anew_with_a_warning(tmp_path, compiler, compiled, caplog):
    _library(tmp_path, compiler, name="a")
    for entry in cache_folder().glob("*.o"):
        entry.write_bytes(entry.read_bytes()[:100])             # truncated: its sha256 no longer matches
    compiled.clear()
    with caplog.at_level(logging.WARNING, logger="armcosim.build"):
        library = _library(tmp_path, compiler, name="b")
    assert sorted(compiled) == ["scaled.c", "shifted.c"]
    assert caplog.text.count("is damaged (its checksum differs): compiling it anew") == 2
    assert library.scaled(2.0) == 6.0
    compiled.clear()
    _library(tmp_path, compiler, name="c")                      # repaired: from the cache again
    assert compiled == []


def test_a_link_in_the_cache_is_neither_used_nor_written_through(tmp_path, compiler, compiled):
    _library(tmp_path, compiler, name="a")
    someone_else = tmp_path / "someone-else.txt"
    someone_else.write_text("not ours")
    own_bytes, other = sorted(cache_folder().glob("*.o"))
    copy = tmp_path / "copy.o"
    copy.write_bytes(own_bytes.read_bytes())          # a link to the very bytes recorded is refused too
    own_bytes.unlink()
    own_bytes.symlink_to(copy)
    other.unlink()
    other.symlink_to(someone_else)
    compiled.clear()
    library = _library(tmp_path, compiler, name="b")
    assert sorted(compiled) == ["scaled.c", "shifted.c"] and library.shifted(0.0) == 0.5
    assert someone_else.read_text() == "not ours"     # each link replaced by the object, not written through
    assert not own_bytes.is_symlink() and not other.is_symlink()


def test_a_native_fmu_from_the_cache_is_the_fmu_compiled_afresh(tmp_path, compiler, compiled, fmu_dir):
    from armcosim.builder.native import RECIPES, build_native_fmu

    recipe = RECIPES["SineTrajectory.fmu"]
    cold = build_native_fmu(recipe, fmu_dir / recipe.file_name, tmp_path / "cold")
    assert "glue_common.c" in compiled
    compiled.clear()
    warm = build_native_fmu(recipe, fmu_dir / recipe.file_name, tmp_path / "warm")
    assert compiled == []
    binary = f"binaries/linux64/{recipe.model_identifier}.so"
    with zipfile.ZipFile(cold) as first, zipfile.ZipFile(warm) as second:
        assert first.read(binary) == second.read(binary)         # the same objects, linked alike
        assert first.namelist() == second.namelist()


def test_a_source_that_does_not_compile_says_why_and_leaves_no_entry(tmp_path, compiler):
    folder = tmp_path / "broken"
    folder.mkdir()
    (folder / "broken.c").write_text("double broken(double x) { return x +; }\n")
    build = LibraryBuild(folder, tmp_path / "objects", ("broken.c",), ("-fPIC", "-std=c99"), (), ("-lm",),
                         tmp_path / "broken.so")
    with pytest.raises(c_objects.CompileError, match=r"compiling broken\.c failed:(.|\n)*broken\.c:1:"):
        build_library(compiler, build)
    assert not list(cache_folder().glob("*.o")) and not (tmp_path / "broken.so").exists()
