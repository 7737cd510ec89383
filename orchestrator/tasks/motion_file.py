"""Read a motion file: `# key = value` option lines (TOML values), then a CSV header and a row per point.

    # motion = "waypoints"          # waypoints | recorded | poses (default: poses when the header has
    #                               #   x, y, z, roll, pitch, yaw, else waypoints)
    # acceleration = 4.0            # rad/s2, one number or a list per joint (waypoints, poses)
    # jerk = [40, 40, 40, 40, 40, 40, 40]
    # pass_through = false          # waypoints: pass through them (true) or stop at each (default)
    time,panda_joint1,...           # `time` optional for waypoints and poses, required for recorded
    0.0,0.0,...

A comment line of the form `# key = value` is an option (an unknown key is refused), any other is
free text. Every refusal is a MotionError naming the file, the row (its line number) or the key.
"""
from __future__ import annotations

import csv
import io
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

#: The largest motion file read (bytes): a recorded motion at 1 kHz for ten minutes of seven joints
#: is about 60 MB of text; beyond this the file is refused before it is read.
MAX_MOTION_BYTES = 64 * 1024 * 1024
KINDS = ("waypoints", "recorded", "poses")
OPTION_KEYS = ("motion", "acceleration", "jerk", "velocity", "pass_through", "tool")
POSE_COLUMNS = ("x", "y", "z", "roll", "pitch", "yaw")
#: `# key = value`: an option line (any other comment line is free text).
OPTION_LINE = re.compile(r"#\s*([A-Za-z_]+)\s*=(.*)")


class MotionError(ValueError):
    """A motion file or option refused, with the file and the row or key at fault."""


@dataclass(frozen=True)
class MotionFile:
    path: Path
    kind: str
    columns: tuple[str, ...]                 # the header, without `time`
    times: tuple[float, ...] | None          # the time column, if any
    rows: tuple[tuple[float, ...], ...]      # the other columns, a tuple per data row
    lines: tuple[int, ...]                   # the file's line number of each row (messages name it)
    options: dict = field(default_factory=dict)

    def where(self, row: int) -> str:
        """'FILE, line L' of data row `row`."""
        return f"{self.path}, line {self.lines[row]}"


def read_motion_file(path: Path) -> MotionFile:
    """The motion file's options and rows; refused (MotionError) when unreadable, a value is not a finite
    number, a row has the wrong number of fields, or the time column does not increase."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_MOTION_BYTES:
            raise MotionError(f"{path}: {size} bytes, over the {MAX_MOTION_BYTES} bytes a motion file may have")
        text = path.read_text(encoding="utf-8-sig")
    except OSError as error:
        raise MotionError(f"{path}: cannot read the motion file ({error.strerror or error})") from None
    except UnicodeDecodeError:
        raise MotionError(f"{path}: not UTF-8 text") from None
    options, data_lines = {}, []
    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped:
            continue
        if stripped.startswith("#"):
            option = OPTION_LINE.fullmatch(stripped)
            if option:
                key, value = option.group(1), option.group(2)
                if key not in OPTION_KEYS:
                    raise MotionError(f"{path}, line {number}: unknown option {key!r} (known: {', '.join(OPTION_KEYS)})")
                try:
                    options[key] = tomllib.loads(f"v = {value.strip()}")["v"]
                except tomllib.TOMLDecodeError:
                    raise MotionError(f"{path}, line {number}: {key} = {value.strip()!r} is no TOML value") from None
            continue
        data_lines.append((number, line))
    if not data_lines:
        raise MotionError(f"{path}: no header line (the column names) and no rows")
    header_number, header_line = data_lines[0]
    header = tuple(name.strip() for name in next(csv.reader(io.StringIO(header_line))))
    if len(set(header)) != len(header) or not all(header):
        raise MotionError(f"{path}, line {header_number}: the header {', '.join(header)} has an empty or repeated "
                          "column name")
    values: list[tuple[float, ...]] = []
    lines = []
    for number, line in data_lines[1:]:
        fields = next(csv.reader(io.StringIO(line)))
        if len(fields) != len(header):
            raise MotionError(f"{path}, line {number}: {len(fields)} fields, the header has {len(header)}")
        row = []
        for name, text_value in zip(header, fields):
            try:
                value = float(text_value)
            except ValueError:
                value = math.nan
            if not math.isfinite(value):
                raise MotionError(f"{path}, line {number}: {name} = {text_value.strip()!r} is not a finite number")
            row.append(value)
        values.append(tuple(row))
        lines.append(number)
    if not values:
        raise MotionError(f"{path}: a header and no rows")
    times = None
    if "time" in header:
        index = header.index("time")
        times = tuple(row[index] for row in values)
        for k in range(1, len(times)):
            if not times[k] > times[k - 1]:
                raise MotionError(f"{path}, line {lines[k]}: time = {times[k]!r} does not increase (the row before "
                                  f"has {times[k - 1]!r})")
        values = [row[:index] + row[index + 1:] for row in values]
        header = header[:index] + header[index + 1:]
    kind = options.get("motion", "poses" if set(POSE_COLUMNS) <= set(header) else "waypoints")
    if kind not in KINDS:
        raise MotionError(f"{path}: motion = {kind!r}; give one of {', '.join(KINDS)}")
    return MotionFile(path, kind, header, times, tuple(values), tuple(lines), options)
