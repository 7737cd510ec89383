"""String values in a numeric exchange: each distinct string gets a code, held as a float.

The master moves every exchanged value through one float vector (master.cosimulation); a String
output is read as C strings, interned here, and its code goes into the vector and the result rows.
Codes are given in order of first appearance, so the same run gives the same codes. Integers up to
2^53 are exact as doubles, far beyond any number of distinct strings a run can hold.
"""
from __future__ import annotations


class StringTable:
    """Distinct strings of a run, in order of first appearance; code = position."""

    def __init__(self) -> None:
        self.texts: list[str] = []
        self.raw: list[bytes] = []          # the same strings as the FMU's UTF-8 bytes, for fmi2SetString
        self._codes: dict[bytes, int] = {}

    def code(self, value: bytes | None) -> int:
        """The code of a C string read from an FMU (NULL reads as the empty string)."""
        value = value or b""
        found = self._codes.get(value)
        if found is None:
            found = self._codes[value] = len(self.raw)
            self.raw.append(value)
            self.texts.append(value.decode("utf-8", "replace"))
        return found

    def encode(self, text: str) -> int:
        """The code of a Python string (a start value, say)."""
        return self.code(text.encode("utf-8"))
