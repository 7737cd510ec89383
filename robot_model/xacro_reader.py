"""A robot description written in xacro (ROS's XML macro language), expanded to URDF by the `xacro`
package in a child process (docs/robot-model.md).

A xacro file is a program: it evaluates Python expressions, includes other files and reads YAML. So
it runs in its own Python process with a CPU-time and an address-space limit (resource.setrlimit)
and a wall-clock time-out, and only its standard output (the URDF text, at most
MAX_DESCRIPTION_BYTES) comes back. `$(find NAME)` and `package://NAME/` (in <xacro:include>) resolve
to the folders given as packages (NAME -> DIR), as ROS resolves them to a package's share folder;
any other package is refused by name. The expanded URDF is then read by load_urdf like any other.
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from collections.abc import Mapping

from .description import RobotDescriptionError
from .description_file import MAX_DESCRIPTION_BYTES

#: The limits of the expanding process: CPU seconds, wall-clock seconds, address space (bytes).
CPU_SECONDS = 30
WALL_SECONDS = 60
ADDRESS_SPACE = 2 * 1024 ** 3

#: The child process's program: reads {file, args, packages} as JSON on stdin, writes the URDF.
_CHILD = r'''
import json, os, re, resource, sys
limits = json.loads(sys.argv[1])
resource.setrlimit(resource.RLIMIT_CPU, (limits["cpu"], limits["cpu"]))
resource.setrlimit(resource.RLIMIT_AS, (limits["memory"], limits["memory"]))
request = json.load(sys.stdin)
packages = request["packages"]
try:
    import xacro
    import xacro.substitution_args as substitution
except ImportError:
    sys.exit("the xacro package is not installed: pip install 'armcosim[xacro]' (or pip install xacro)")

def find(name):
    if name not in packages:
        raise RuntimeError(f"package {name!r} is not known: give --package {name}=DIR")
    return packages[name]

absolute = xacro.abs_filename_spec
def filename(spec):
    match = re.match(r"package://([^/]+)/(.*)", spec)
    return os.path.join(find(match.group(1)), match.group(2)) if match else absolute(spec)

substitution._eval_find = find
xacro.abs_filename_spec = filename
try:
    document = xacro.process_file(request["file"], mappings=request["args"])
    sys.stdout.write(document.toprettyxml(indent="  "))
except BaseException as error:
    inner = error
    while (getattr(inner, "exc", None) or inner.__cause__ or inner.__context__) is not None:
        inner = getattr(inner, "exc", None) or inner.__cause__ or inner.__context__
    where = " ".join(str(error).split())
    cause = f"{type(inner).__name__}: {inner}" if str(inner) else type(inner).__name__
    if isinstance(inner, MemoryError):
        cause = f"MemoryError: over the {limits['memory'] // 1024 ** 2} MiB a xacro expansion may take"
    sys.exit(cause if inner is error else f"{cause} ({where})")
'''


def is_xacro(path: Path) -> bool:
    """A .xacro file (robot.xacro, robot.urdf.xacro)."""
    return Path(path).suffix == ".xacro"


def expand_xacro(path: Path, args: Mapping[str, str] | None = None, packages: Mapping[str, Path] | None = None) -> str:
    """The URDF text a xacro file expands to, with its arguments (NAME -> VALUE, as NAME:=VALUE on
    xacro's command line) and the packages it may find (NAME -> DIR); RobotDescriptionError naming
    the file when it does not expand."""
    where = str(path)
    request = {"file": str(Path(path).resolve()), "args": {str(k): str(v) for k, v in (args or {}).items()},
               "packages": {str(k): str(Path(v).resolve()) for k, v in (packages or {}).items()}}
    limits = json.dumps({"cpu": CPU_SECONDS, "memory": ADDRESS_SPACE})
    try:
        done = subprocess.run([sys.executable, "-I", "-c", _CHILD, limits], input=json.dumps(request),
                              capture_output=True, text=True, timeout=WALL_SECONDS)
    except subprocess.TimeoutExpired:
        raise RobotDescriptionError(f"{where}: xacro did not finish within {WALL_SECONDS} s (a xacro file is a "
                                    "program: this one may loop)") from None
    if done.returncode != 0:
        lines = [line for line in done.stderr.strip().splitlines() if line.strip()]
        cause = " ".join(lines[-3:]) if lines else f"ended with code {done.returncode} (over {CPU_SECONDS} s of CPU or " \
                                        f"{ADDRESS_SPACE // 1024 ** 2} MiB of memory?)"
        raise RobotDescriptionError(f"{where}: xacro could not expand it: {cause}")
    if len(done.stdout) > MAX_DESCRIPTION_BYTES:
        raise RobotDescriptionError(f"{where}: expands to {len(done.stdout)} characters, over the "
                                    f"{MAX_DESCRIPTION_BYTES} a robot description may have")
    return done.stdout
