"""Text from input files inside generated C, XML, HTML and TOML: one escaping function per language.

Names and descriptions come from files a user may have downloaded (a URDF's robot and joint names,
an FMU's variable names, a scenario's file name). They reach generated text only through these
functions, which are tested against every character class (tests/test_safety_generated.py):

- C: `c_string_literal` writes every character outside plain printable ASCII (and `?`, `\\`, `"`,
  `*`, which start trigraphs, escapes, the literal's end and a comment's end) as octal escapes of its
  UTF-8 bytes; input text never goes into a C comment (a comment cannot escape `*/`).
- XML: `xml_text` refuses the characters XML 1.0 cannot hold (control characters, lone surrogates,
  U+FFFE, U+FFFF); ElementTree escapes the rest when it writes.
- HTML: `html_text` escapes `&`, `<`, `>`, `"` and `'` (and refuses what XML cannot hold).
- TOML: `toml_string` writes a basic string with `\\`, `"` and control characters escaped; `toml_value`
  writes any value a scenario holds (true/false, integers, floats by repr, which reads back bit for
  bit, strings through toml_string, lists of these): the one Python-to-TOML serialiser.

`check_name` is the refusal up front: a name a generated language cannot hold (a control character,
a lone surrogate, more than NAME_LIMIT characters) raises GeneratedTextError naming the element and
the value, before anything is built (CLI exit 2).
"""
from __future__ import annotations

import numbers
import unicodedata

from armcosim.master.scenario import ScenarioError

#: The longest name (robot, joint, link, FMU variable) that is built into FMUs and file names.
NAME_LIMIT = 200
#: Printable ASCII that a C string literal holds as itself (no `\\`, `"`, `?`, `*`: escape, end,
#: trigraph, and no `*/` even where the text is read as a comment).
_C_PLAIN = frozenset(chr(c) for c in range(0x20, 0x7F)) - {"\\", '"', "?", "*"}


class GeneratedTextError(ScenarioError):
    """Text from an input file that a generated language cannot hold (bad input: CLI exit 2)."""


def _unholdable(text: str) -> str | None:
    """A description of the first character XML 1.0 (and so FMI, HTML, the C names) cannot hold."""
    for index, char in enumerate(text):
        code = ord(char)
        if 0xD800 <= code <= 0xDFFF:
            return f"a lone surrogate U+{code:04X} at character {index + 1}"
        if code in (0xFFFE, 0xFFFF) or (unicodedata.category(char) == "Cc" and char not in "\t\n\r"):
            return f"the control character U+{code:04X} at character {index + 1}"
    return None


def check_name(text: str, what: str) -> str:
    """`text` when it can name `what` (e.g. "robot name", "joint 3 name") in generated C, XML, HTML,
    TOML and a file name, else GeneratedTextError naming what, the value and the rule."""
    if not isinstance(text, str):
        raise GeneratedTextError(f"{what} {text!r}: not text")
    found = _unholdable(text) or next((f"the control character U+{ord(c):04X} at character {i + 1}"
                                       for i, c in enumerate(text) if c in "\t\n\r"), None)
    if found:
        raise GeneratedTextError(f"{what} {text!r}: holds {found}; names may not hold control characters "
                                 "or lone surrogates (they cannot be written into the FMUs' XML and C)")
    if len(text) > NAME_LIMIT:
        raise GeneratedTextError(f"{what} {text[:40]!r}... has {len(text)} characters; at most {NAME_LIMIT} "
                                 "are allowed")
    return text


def c_string_literal(text: str) -> str:
    """A C99 string literal holding the UTF-8 bytes of text; anything but plain printable ASCII is an
    octal escape (three digits, so a following digit cannot extend it), `?` too (no trigraph)."""
    try:
        data = text.encode("utf-8")
    except UnicodeEncodeError:
        raise GeneratedTextError(f"{text!r}: a lone surrogate has no UTF-8 form for a C string") from None
    return '"' + "".join(chr(byte) if chr(byte) in _C_PLAIN else f"\\{byte:03o}" for byte in data) + '"'


def xml_text(text: str, what: str) -> str:
    """text for an XML attribute or element (ElementTree escapes `<`, `&`, `"` when it writes), or
    GeneratedTextError when XML 1.0 cannot hold one of its characters."""
    found = _unholdable(text)
    if found:
        raise GeneratedTextError(f"{what} {text!r}: holds {found}, which XML cannot hold")
    return text


def html_text(text: str) -> str:
    """text as HTML text or attribute value: &, <, >, " and ' escaped; the characters XML cannot hold
    (a page is read as XHTML too) are written as U+FFFD."""
    import html

    cleaned = "".join("\ufffd" if _unholdable(char) else char for char in text)
    return html.escape(cleaned, quote=True)


def toml_string(text: str) -> str:
    """A TOML basic string: `\\`, `"` and control characters escaped (\\uXXXX), the rest as itself;
    GeneratedTextError for a lone surrogate (TOML holds Unicode scalar values only)."""
    out = []
    for char in text:
        code = ord(char)
        if 0xD800 <= code <= 0xDFFF:
            raise GeneratedTextError(f"{text!r}: a lone surrogate U+{code:04X} cannot be written in TOML")
        if char in '\\"':
            out.append("\\" + char)
        elif code < 0x20 or code == 0x7F:
            out.append(f"\\u{code:04X}")
        else:
            out.append(char)
    return '"' + "".join(out) + '"'


def toml_value(value: object) -> str:
    """The TOML text of a value: true/false, an integer, a float by repr (bit for bit when read back;
    numpy's numbers as Python's), a string through toml_string, a list or tuple of these; TypeError for
    anything else."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        return repr(float(value))
    if isinstance(value, str):
        return toml_string(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(item) for item in value) + "]"
    raise TypeError(f"{value!r} has no TOML form")
