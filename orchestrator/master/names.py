"""Variable names: suggestions for a mistyped name, and record patterns with * and ? wildcards."""
from __future__ import annotations

import difflib
import re
from collections.abc import Iterable


def did_you_mean(word: str, candidates: Iterable[str]) -> str:
    """'; did you mean 'x'?' for the closest candidates (difflib), or '' when none is close."""
    close = difflib.get_close_matches(word, list(candidates), n=3, cutoff=0.6)
    if not close:
        return ""
    return "; did you mean " + " or ".join(repr(name) for name in close) + "?"


def is_pattern(text: str) -> bool:
    """True when `text` holds a * or ? wildcard (brackets are part of names such as q[1], not wildcards)."""
    return "*" in text or "?" in text


def pattern_matcher(pattern: str) -> re.Pattern:
    """A regular expression for `pattern`: * any run of characters, ? one character, all else literal."""
    return re.compile("".join(".*" if c == "*" else "." if c == "?" else re.escape(c) for c in pattern) + r"\Z")


def matching(pattern: str, names: Iterable[str]) -> list[str]:
    """The names that `pattern` matches, in their order; an exact name matches itself only."""
    if not is_pattern(pattern):
        return [name for name in names if name == pattern]
    regex = pattern_matcher(pattern)
    return [name for name in names if regex.match(name)]
