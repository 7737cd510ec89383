"""armcosim's own FMI 2.0 wrapper for the Python FMUs, in place of pythonfmu's prebuilt binary.

pythonfmu builds the FMU (modelDescription.xml, resources/ with the slave script and the private
package); this module then puts the shared library compiled from native/python_wrapper (C99,
compiled here, objects cached by content as the native FMUs' are) at binaries/linux64/<model>.so
and writes resources/armcosim_wrapper.txt, what the library reads at fmi2Instantiate: the GUID it
checks, the slave module and class, and the libpython and site-packages folders of the Python that
built the FMU (used only in a host with no Python of its own). docs/fmi-notes.md says what the
wrapper checks that pythonfmu's does not.

Where no C compiler is found the FMU keeps pythonfmu's own binary, with its limits, and the build
says so once on stderr (`wrapper_kind` tells which an FMU gets, so a compiler that appears later
makes the FMUs stale and they are built again).
"""
from __future__ import annotations

import ctypes.util
import functools
import hashlib
import shutil
import site
import sys
import sysconfig
import tempfile
import zipfile
from pathlib import Path
from xml.etree.ElementTree import fromstring

from .c_objects import CompileError, LibraryBuild, build_library, compile_flags, find_compiler, fmi_headers, native_folder

SETTINGS_ENTRY = "resources/armcosim_wrapper.txt"
#: The wrapper's sources by FMI version, relative to the native package (pyformat.c: the native
#: glue's number texts; call_arguments.c: its checks of a call's arguments; fmi3_unsupported.c: the
#: FMI 3.0 functions a co-simulation FMU refuses).
COMMON_SOURCES = ("python_wrapper/slave_calls.c", "python_wrapper/python_host.c", "fmi/pyformat.c",
                  "fmi/call_arguments.c")
SOURCES = {False: ("python_wrapper/fmi2_python.c", *COMMON_SOURCES),
           True: ("python_wrapper/fmi3_python.c", *COMMON_SOURCES, "fmi/fmi3_unsupported.c")}
HEADERS = ("python_wrapper/python_host.h", "python_wrapper/slave_calls.h", "fmi/pyformat.h", "fmi/call_arguments.h", "fmi/armcosim_symbols.h",
           "fmi/libm_versions.h")
#: Where each FMI version's binary sits in the FMU (FMI 2.0's platform name, FMI 3.0's).
BINARY_FOLDER = {False: "binaries/linux64", True: "binaries/x86_64-linux"}
FLAGS = ("-std=c99", "-O2", "-fPIC", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-Ifmi")


def libraries() -> tuple[str, ...]:
    """The link's libraries: libdl by its run-time name (glibc 2.34 on ships only an empty libdl.a
    to link against), kept as a dependency, since before 2.34 the dl functions are its own."""
    dl = ctypes.util.find_library("dl")
    return ("-pthread", *((f"-l:{dl}",) if dl else ("-ldl",)), "-lm")
FALLBACK_NOTICE = ("armcosim: no C compiler found (cc, gcc or clang; or set CC): the Python FMUs keep pythonfmu's "
                   "and pythonfmu3's own binaries and their limits (docs/fmi-notes.md)")


NATIVE = native_folder()


def wrapper_kind(fmi3: bool = False) -> str:
    """What the Python FMUs (fmi3: the FMI 3.0 ones) carry now: 'armcosim <digest of the wrapper's
    sources>', or 'pythonfmu' when there is no C compiler."""
    if find_compiler() is None:
        return "pythonfmu"
    digest = hashlib.sha256()
    for name in SOURCES[fmi3] + HEADERS:
        digest.update(name.encode() + b"\0" + (NATIVE / name).read_bytes() + b"\0")
    return f"armcosim {digest.hexdigest()[:16]}"


@functools.cache
def _library(compiler: str, fmi3: bool) -> bytes:
    """The wrapper's shared library for one FMI version, compiled once per process (its objects from
    the object cache)."""
    with tempfile.TemporaryDirectory(prefix="armcosim-wrapper-") as work:
        output = Path(work) / "wrapper.so"
        try:
            build_library(compiler, LibraryBuild(NATIVE, Path(work) / "objects", SOURCES[fmi3],
                                                 compile_flags(FLAGS, (f"-I{fmi_headers()}",)), ("-Wl,--no-as-needed",),
                                                 libraries(),
                                                 output))
        except CompileError as error:
            raise CompileError(f"compiling armcosim's wrapper for the Python FMUs failed: {error}") from error
        return output.read_bytes()


@functools.cache
def _notice_fallback() -> None:
    print(FALLBACK_NOTICE, file=sys.stderr)


def settings_text(guid: str, module: str, class_name: str) -> str:
    """resources/armcosim_wrapper.txt: one `key value` a line (values are the builder's own: a GUID,
    Python identifiers and this Python's folders)."""
    library = Path(sysconfig.get_config_var("LIBDIR") or "") / (sysconfig.get_config_var("INSTSONAME") or "")
    lines = [f"guid {guid}", f"module {module}", f"class {class_name}"]
    if library.is_file():
        lines.append(f"libpython {library}")
    folders = [*site.getsitepackages(), site.getusersitepackages()]
    lines += [f"sitedir {folder}" for folder in dict.fromkeys(folders) if Path(folder).is_dir()][:8]
    if any("\n" in line for line in lines):
        raise ValueError(f"a folder of this Python has a line break in its name: {lines}")
    return "\n".join(lines) + "\n"


def install_wrapper(fmu_path: Path, model_identifier: str, fmi3: bool = False) -> bool:
    """Put armcosim's wrapper into a pythonfmu (fmi3: pythonfmu3) FMU, rewritten in place; False (and
    the stderr notice, once per process) when there is no C compiler and pythonfmu's binary stays."""
    compiler = find_compiler()
    if compiler is None:
        _notice_fallback()
        return False
    library = _library(compiler, fmi3)
    binary = f"{BINARY_FOLDER[fmi3]}/{model_identifier}.so"
    with zipfile.ZipFile(fmu_path) as archive:
        root = fromstring(archive.read("modelDescription.xml"))
        token = root.get("instantiationToken" if fmi3 else "guid")
        module = archive.read("resources/slavemodule.txt").decode().strip()
        entries = [(info, archive.read(info)) for info in archive.infolist()
                   if info.filename not in (binary, SETTINGS_ENTRY)]
    rewritten = fmu_path.with_name(fmu_path.name + ".wrapper")
    with zipfile.ZipFile(rewritten, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for info, data in entries:
            archive.writestr(info, data)
        archive.writestr(binary, library)
        archive.writestr(SETTINGS_ENTRY, settings_text(token, module, model_identifier))
    shutil.move(rewritten, fmu_path)
    return True
