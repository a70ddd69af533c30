"""The errors a user sees, and how an exception becomes the one line they read.

Every bad input is a :class:`ConfigError` whose message is one line naming the key, the value
and what is accepted (the CLI prints it and exits with status 2). Two ways to shorten any
exception for such a line, defined once here for the CLI, the configuration and the
experiments:

* :func:`first_line`: the first line of the message (the type's name when it has none);
* :func:`one_line`: ``"TypeName: message"`` with whitespace runs collapsed (for records that
  must say what kind of failure it was, e.g. a run's ``error`` in a sweep).
"""

from __future__ import annotations

import sys

__all__ = ["EXIT_BAD_INPUT", "ConfigError", "bad_input", "first_line", "one_line"]

#: The exit status of every command line refused for bad input.
EXIT_BAD_INPUT = 2


class ConfigError(ValueError):
    """A configuration the user must fix; its message is one line."""


def first_line(exc: BaseException) -> str:
    """The first line of ``exc``'s message, or its type's name when the message is empty."""
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


def one_line(exc: BaseException) -> str:
    """``"TypeName: message"`` on one line (whitespace runs collapsed)."""
    msg = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {msg}" if msg else type(exc).__name__


def bad_input(prog: str, message: str) -> int:
    """Print ``prog: message`` on stderr -> :data:`EXIT_BAD_INPUT` (for ``return`` in a CLI)."""
    print(f"{prog}: {message}", file=sys.stderr)
    return EXIT_BAD_INPUT
