"""Command-line plumbing shared by the study, leaderboard and training CLIs.

* :class:`OneLineArgumentParser` -- bad input is one line on stderr (``prog: error: ...``)
  and exit status 2, never a usage dump or a traceback;
* :func:`arg_type` -- an argparse ``type=`` that parses the text and applies one of the
  package's validators (:mod:`halfcar_env.util.validate`), so a CLI accepts exactly what
  the Python API accepts, with the same message;
* :func:`one_line` -- an exception's message as one line (a YAML parser's error spans three).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from typing import Any, NoReturn

__all__ = ["OneLineArgumentParser", "arg_type", "int_option", "one_line"]


class OneLineArgumentParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are a single line (and exit status 2)."""

    def error(self, message: str) -> NoReturn:
        print(f"{self.prog}: error: {message} (see --help)", file=sys.stderr)
        raise SystemExit(2)


def arg_type(check: Callable[[Any], Any], kind: type = float) -> Callable[[str], Any]:
    """Parse the text as ``kind``, then apply ``check`` (a validator raising ValueError)."""

    def parse(text: str) -> Any:
        try:
            value = kind(text)
        except ValueError:
            what = "an integer" if kind is int else "a number"
            raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}") from None
        try:
            return check(value)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    return parse


def int_option(flag: str, low: int, high: int | None = None) -> Callable[[str], int]:
    """An int option ``flag`` in [low, high]; messages start with the flag's name."""
    from .validate import integer

    parse = arg_type(lambda v: integer(flag, v, low=low, high=high), int)

    def named(text: str) -> int:
        try:
            return int(parse(text))
        except argparse.ArgumentTypeError as exc:
            msg = str(exc)
            raise argparse.ArgumentTypeError(msg if msg.startswith(flag) else f"{flag} {msg}") from None

    return named


def one_line(exc: BaseException) -> str:
    """``exc``'s message on one line; a YAML error (PyYAML's MarkedYAMLError) as ``line L, column C: problem``."""
    mark, problem = getattr(exc, "problem_mark", None), getattr(exc, "problem", None)
    if mark is not None and problem:
        context = getattr(exc, "context", None)
        return f"line {mark.line + 1}, column {mark.column + 1}: {context + ', ' if context else ''}{problem}"
    return " ".join(str(exc).split())
