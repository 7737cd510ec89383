"""Compile a native FMU's C sources into its shared library: in parallel, objects cached by content.

A native FMU's build was fmpy's CMake build of the source FMU: a configure (CMake probing the
compiler) and a build per FMU, one FMU after the other, every object compiled anew each time. Here
the compiler is asked who it is once per process, every `.c` is compiled on its own (as many at once
as there are CPUs, the FMUs of one robot at the same time) and the objects are linked, with the
flags that build used (`-O3 -DNDEBUG -fPIC -Wall -Wextra -Wpedantic` over the native build's own), so
the binaries compute the same doubles.

Objects are cached in the per-user cache ($XDG_CACHE_HOME/armcosim/objects, ~/.cache/...), keyed by
the sha256 of the preprocessed source (every header it includes, the generated ones too, so a robot
description of another robot is another key), the compile flags, the file's name and the compiler's
identity (its path, `--version` and target). Each entry is written under a temporary name and
moved over its name (a link there is replaced, never written through), its sha256 in a file
beside it, both under the entry's lock; an entry whose bytes do not have that sha256 (truncated,
replaced, a link) is never used: it is compiled anew with a warning. Compiling runs in the FMU's
sources/ folder with relative names, so no temporary path reaches the preprocessed text or the key.
"""
from __future__ import annotations

import contextlib
import functools
import hashlib
import importlib.util
import logging
import os
import shutil
import subprocess
import threading
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import TypeVar

from ..master.checked_cache import entry_lock, intact_bytes, store, usable_folder, was_there

T = TypeVar("T")

LOG = logging.getLogger("armcosim.build")
#: What CMake's Release build of a source FMU added to the native build's flags (fmpy's CMakeLists:
#: CMAKE_BUILD_TYPE Release, FMI_ALL_WARNINGS, a shared library); the FMI 3.0 FMUs keep their -O2.
RELEASE_FLAGS = ("-O3", "-DNDEBUG", "-fPIC", "-Wall", "-Wextra", "-Wpedantic")


def _cpus() -> int:
    """The CPUs this process may run on (its affinity, which a container or taskset narrows)."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


#: At most one compiler process per CPU, however many libraries are built at once (a robot's three FMUs).
_COMPILERS = threading.BoundedSemaphore(_cpus())


class CompileError(RuntimeError):
    """A source did not compile or the library did not link (the message carries the compiler's output)."""


@dataclass(frozen=True)
class LibraryBuild:
    """One shared library: the .c files of `folder` (names relative to it), the compile flags (paths
    in them relative to folder or absolute), the link inputs beyond the objects; the objects are
    written to `objects` (a folder of the build's own, outside what the FMU packs)."""

    folder: Path
    objects: Path
    c_files: tuple[str, ...]
    compile_flags: tuple[str, ...]
    link_flags: tuple[str, ...]
    libraries: tuple[str, ...]
    output: Path


def find_compiler() -> str | None:
    """The C compiler the builds use: $CC (default cc), else gcc or clang on PATH; None if there is none."""
    return shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc") or shutil.which("clang")


def fmi_headers() -> Path:
    """fmpy's copy of the FMI 2.0 and 3.0 headers (fmpy/c-code), which the glues include."""
    import fmpy

    return Path(fmpy.__file__).parent / "c-code"


def native_folder() -> Path:
    """The C sources: the armcosim.native package data (found by path, not imported)."""
    spec = importlib.util.find_spec("armcosim.native")
    if spec is None or not spec.submodule_search_locations:
        raise RuntimeError("armcosim.native (the native FMUs' C sources) is not installed")
    return Path(list(spec.submodule_search_locations)[0]).resolve()


@functools.cache
def compiler_identity(compiler: str) -> str:
    """The sha256 of what decides the compiler's code: its resolved path, `--version` and target."""
    resolved = shutil.which(compiler) or compiler
    try:
        version = subprocess.run([resolved, "--version"], capture_output=True, text=True, check=True).stdout
        target = subprocess.run([resolved, "-dumpmachine"], capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError) as error:
        raise CompileError(f"the C compiler {compiler!r} does not run: {error}") from None
    return hashlib.sha256("\0".join((os.path.realpath(resolved), version, target)).encode()).hexdigest()


def cache_folder() -> Path:
    """The per-user object cache (kept across runs; never the temp folder a build is done in)."""
    cache = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(cache) / "armcosim" / "objects"


def build_library(compiler: str, build: LibraryBuild, jobs: int | None = None) -> None:
    """Compile build's .c files (cached by content, jobs at a time: default the CPU count) and link
    them into build.output."""
    identity = compiler_identity(compiler)
    objects = build.objects
    objects.mkdir(parents=True, exist_ok=True)
    with ThreadPoolExecutor(max_workers=jobs or _cpus()) as pool:
        compiled = list(pool.map(lambda name: _object(compiler, identity, build, name, objects), build.c_files))
    command = [compiler, *build.compile_flags, *build.link_flags, "-shared", "-Wl,--no-undefined",
               f"-Wl,-soname,{build.output.name}", "-o", str(build.output), *map(str, compiled), *build.libraries]
    _run(command, build.folder, f"linking {build.output.name}")


def _run(command: list[str], folder: Path, what: str) -> bytes:
    with _COMPILERS:
        done = subprocess.run(command, cwd=folder, capture_output=True, check=False)
    if done.returncode != 0:
        raise CompileError(f"{what} failed:\n$ {' '.join(command)}\n"
                           + (done.stdout + done.stderr).decode(errors="replace")[-6000:])
    return done.stdout


def _object(compiler: str, identity: str, build: LibraryBuild, name: str, objects: Path) -> Path:
    """The object of one .c file, from the cache when an intact entry of its key is there."""
    preprocessed = _run([compiler, *build.compile_flags, "-E", "-P", name], build.folder, f"preprocessing {name}")
    key = hashlib.sha256(b"\0".join((identity.encode(), " ".join(build.compile_flags).encode(), name.encode(),
                                     preprocessed))).hexdigest()
    out = objects / f"{Path(name).stem}.o"
    compile_command = [compiler, *build.compile_flags, "-c", name, "-o", str(out)]
    entry = cache_folder() / f"{key}.o"
    with contextlib.ExitStack() as held:  # two builds of one object wait for each other, of two objects not
        try:
            held.enter_context(entry_lock(usable_folder(entry.parent) / entry.name))
        except OSError as problem:
            LOG.warning("no object cache (%s): compiling %s without it", problem, name)
            _run(compile_command, build.folder, f"compiling {name}")
            return out
        cached = intact_bytes(entry)
        if cached is not None:
            out.write_bytes(cached)       # the bytes checked, not the file, which could change after the check
            return out
        if was_there(entry):
            LOG.warning("the cached object %s (of %s) is damaged (its checksum differs): compiling it anew",
                        entry, name)
        _run(compile_command, build.folder, f"compiling {name}")
        try:                              # a cache that cannot be written only costs the next build a compile
            store(entry, out.read_bytes())
        except OSError as problem:
            LOG.warning("cannot write the object cache entry %s: %s", entry, problem)
    return out


def in_parallel(calls: Sequence[Callable[[], T]]) -> list[T]:
    """Each call's result, in order, the calls made in threads of their own (each builds one library,
    its compiler processes bounded with the others'); the first call's exception, in order, is raised."""
    if len(calls) < 2:
        return [call() for call in calls]
    with ThreadPoolExecutor(max_workers=len(calls)) as pool:
        futures = [pool.submit(call) for call in calls]
        return [future.result() for future in futures]


def compile_flags(*groups: Sequence[str]) -> tuple[str, ...]:
    """The flags of several groups in order, split where a group is one string of flags."""
    return tuple(flag for group in groups for flag in (group.split() if isinstance(group, str) else group))
