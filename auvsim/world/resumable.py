"""Resumable work: long computations as generators that pause between short pieces.

A vector env's worker builds its next episode while it waits for a command, and a command
that arrives during a piece of that work waits for the piece to end, so the long steps of an
episode's construction (the truth world's trajectories, an H-ADCP sweep) are generators that
yield None after each piece of about a millisecond and return their result
(``TruthWorld.generate_steps``, ``simulate_cv_steps``, ``simulate_turning_steps``,
``CurrentSensing.vortex_scan_steps``). :func:`drain` runs one through in one go, which is what
the plain functions do: a pause changes no draw and no number.
"""

from __future__ import annotations

from collections.abc import Generator
from typing import Any, TypeVar

__all__ = ["drain"]

T = TypeVar("T")


def drain(steps: Generator[Any, Any, T]) -> T:
    """Run a resumable computation (a ``*_steps`` generator) to its end -> its return value."""
    while True:
        try:
            next(steps)
        except StopIteration as done:
            return done.value
