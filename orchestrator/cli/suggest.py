"""Suggestions for mistyped commands, options and choices (difflib), on argparse's error messages."""
from __future__ import annotations

import argparse
import re

from armcosim.master.names import did_you_mean

_INVALID_CHOICE = re.compile(r"argument (?P<argument>[^:]+): invalid choice: '(?P<value>[^']*)' \(choose from (?P<choices>.*)\)")


class SuggestingParser(argparse.ArgumentParser):
    """An ArgumentParser whose 'invalid choice' errors add the closest choices."""

    def error(self, message: str):
        match = _INVALID_CHOICE.search(message)
        if match:
            choices = re.findall(r"'([^']*)'", match.group("choices"))
            message += did_you_mean(match.group("value"), choices)
        super().error(message)


def _subparser(parser: argparse.ArgumentParser, command: str | None) -> argparse.ArgumentParser:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction) and command in action.choices:
            return action.choices[command]
    return parser


def unrecognized_message(parser: argparse.ArgumentParser, command: str | None, extras: list[str]) -> str:
    """'unrecognized arguments: --stpo 1; did you mean '--stop'?' for the command's own options."""
    options = [option for action in _subparser(parser, command)._actions for option in action.option_strings]
    hints = [did_you_mean(word.partition("=")[0], options) for word in extras if word.startswith("-")]
    return f"unrecognized arguments: {' '.join(extras)}" + "".join(hint for hint in hints if hint)
