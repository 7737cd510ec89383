"""TOML from a user, read in bounded time and memory: scenario files, sweep files, --set values.

tomllib's work grows with the square of a dotted key's parts (`a.a.a...` of 16,000 parts takes
gigabytes) and it recurses once per nested array (RecursionError at about 1,000). So before tomllib
sees a text, one linear pass over it (`measure`) counts its keys, the parts of its longest dotted key
and its deepest nesting, skipping strings and comments, and a text over any limit is refused, as is
a file over MAX_BYTES or one that is not UTF-8 (UTF-16, Latin-1, binary: named as such).

files_read() tells a caller which files read_file was asked for inside a block (a scenario and its
bases: application.kept_checks keeps what was made of them while they stay unchanged).
"""
from __future__ import annotations

import contextlib
import contextvars
import tomllib
from dataclasses import dataclass
from pathlib import Path
from collections.abc import Iterator

MAX_BYTES = 256 * 1024        # the shipped scenario and sweep files are under 8 KiB
MAX_KEYS = 10_000
MAX_KEY_PARTS = 32
MAX_DEPTH = 32
_FILES_READ: contextvars.ContextVar[list[Path] | None] = contextvars.ContextVar("files_read", default=None)


@dataclass
class Shape:
    keys: int = 0
    key_parts: int = 1        # of the longest dotted key or table header
    depth: int = 0            # of the deepest nesting of arrays and inline tables


def measure(text: str) -> Shape:
    """The shape of a TOML text in one pass (a text that is not valid TOML is measured as far as it goes)."""
    shape, stack, in_key, parts, i, n = Shape(), [], True, 1, 0, len(text)
    while i < n:
        c = text[i]
        if c in "\"'":
            i = _string_end(text, i)
            continue
        if c == "#":
            i = n if text.find("\n", i) < 0 else text.find("\n", i)
            continue
        if c == "\n" and not stack:
            in_key, parts = True, 1
        elif in_key:
            if c == ".":
                parts += 1
                shape.key_parts = max(shape.key_parts, parts)
            elif c == "=" or (c == "]" and not stack):
                shape.keys += 1
                in_key, parts = c == "]", 1
            elif c == "}" and stack:
                stack.pop()
                in_key = False
        elif c in "[{":
            stack.append(c)
            shape.depth = max(shape.depth, len(stack))
            if c == "{":
                in_key, parts = True, 1
        elif c in "]}" and stack:
            stack.pop()
        elif c == "," and stack and stack[-1] == "{":
            in_key, parts = True, 1
        i += 1
    return shape


def _string_end(text: str, i: int) -> int:
    """The index after the string that starts at text[i] (the end of the text if it is not closed)."""
    quote = text[i]
    delimiter = quote * 3 if text.startswith(quote * 3, i) else quote
    j = i + len(delimiter)
    while True:
        end = text.find(delimiter, j)
        if end < 0:
            return len(text)
        if quote == "'" or _unescaped(text, end):
            end += len(delimiter)
            while end < len(text) and text[end] == quote and len(delimiter) == 3:   # """a"""" ends later
                end += 1
            return end
        j = end + 1


def _unescaped(text: str, index: int) -> bool:
    backslashes = 0
    while index - backslashes - 1 >= 0 and text[index - backslashes - 1] == "\\":
        backslashes += 1
    return backslashes % 2 == 0


def check_shape(text: str, where: str, error: type[ValueError]) -> None:
    """`error` (naming `where`) when the text has more keys, key parts or nesting than armcosim reads."""
    shape = measure(text)
    for count, limit, what in ((shape.keys, MAX_KEYS, "keys"),
                               (shape.key_parts, MAX_KEY_PARTS, "parts in one dotted key"),
                               (shape.depth, MAX_DEPTH, "levels of nested arrays or tables")):
        if count > limit:
            raise error(f"{where}: {count} {what}, more than the {limit} armcosim reads; refused")


def loads(text: str, where: str, error: type[ValueError]) -> dict:
    """tomllib.loads for a text within the limits; `error` (naming `where`) for anything else."""
    check_shape(text, where, error)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as problem:
        raise error(f"{where}: not valid TOML: {problem}") from None
    except (RecursionError, MemoryError):
        raise error(f"{where}: too deeply nested to read; refused") from None
    except ValueError as problem:        # an integer of more than sys.get_int_max_str_digits() digits
        raise error(f"{where}: {problem.args[0].split(':')[0].lower()}; refused") from None


def read_file(path: Path, what: str, error: type[ValueError]) -> dict:
    """The parsed TOML file, or `error` saying it is missing, too big, not UTF-8 text or not valid TOML."""
    if (reads := _FILES_READ.get()) is not None:
        reads.append(path)
    try:
        if not path.is_file():
            raise error(f"{what} {str(path)!r} not found")
        size = path.stat().st_size
        if size > MAX_BYTES:
            raise error(f"{path}: {size} bytes, more than the {MAX_BYTES} bytes a {what} may have; refused")
        data = path.read_bytes()[:MAX_BYTES + 1]
    except OSError as problem:
        raise error(f"{what} {str(path)!r} cannot be read: {problem.strerror or problem}") from None
    if len(data) > MAX_BYTES:
        raise error(f"{path}: more than the {MAX_BYTES} bytes a {what} may have; refused")
    return loads(_text(data, path, what, error), str(path), error)


def _text(data: bytes, path: Path, what: str, error: type[ValueError]) -> str:
    if data.startswith((b"\xff\xfe", b"\xfe\xff")):
        raise error(f"{path}: the {what} is UTF-16 text; TOML is UTF-8: save it as UTF-8")
    if b"\x00" in data:
        raise error(f"{path}: the {what} is a binary file, not TOML text")
    try:
        return data.decode("utf-8").removeprefix("\ufeff")
    except UnicodeDecodeError as problem:
        line = data[:problem.start].count(b"\n") + 1
        raise error(f"{path}: line {line}: byte 0x{data[problem.start]:02x} is not UTF-8 (a Latin-1 or "
                    "Windows file?); TOML is UTF-8: save it as UTF-8") from None


@contextlib.contextmanager
def files_read() -> Iterator[list[Path]]:
    """The list of every path read_file is asked for (read or not) while the block runs, in this thread."""
    reads: list[Path] = []
    token = _FILES_READ.set(reads)
    try:
        yield reads
    finally:
        _FILES_READ.reset(token)
