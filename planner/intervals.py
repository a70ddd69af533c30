"""Accepted intervals, written once: the rule table every settings class and the config share.

A settings dataclass declares ``RULES: ClassVar[dict[str, str]]``, field name -> interval as
written in mathematics (``"(0, 1]"``, ``"[0, inf)"``, ``"int [1, 100]"`` for whole numbers),
and calls :func:`check_intervals` in ``__post_init__``. The command line's validation
(``auvsim.config.validation``) reads the same table for every config key that configures a
settings field, so an interval can only be changed in one place. Relations between fields
(e.g. DE/rand/1 needs a population of at least 4) stay in the class's ``__post_init__``.

Every value must also be finite unless its interval is closed at infinity (``"(0, inf]"``).
Standard library only, so importing a settings module stays light.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping
from typing import Any

__all__ = ["check_intervals", "in_interval", "parse_interval"]

_INTERVAL = re.compile(r"^(int )?([\[(])\s*(\S+),\s*(\S+)\s*([\])])$")


def parse_interval(spec: str) -> tuple[bool, float, float, bool, bool]:
    """``"int (0, 1]"`` -> (whole, lo, hi, lo_closed, hi_closed); ValueError if malformed."""
    m = _INTERVAL.match(spec)
    if m is None:
        raise ValueError(f"bad interval {spec!r}")
    whole, left, lo, hi, right = m.groups()
    return bool(whole), float(lo), float(hi), left == "[", right == "]"


def in_interval(value: float, spec: str) -> bool:
    """Whether ``value`` lies in the interval ``spec`` ("(0, 1]", "int [0, inf)", ...)."""
    whole, lo, hi, lo_closed, hi_closed = parse_interval(spec)
    v = float(value)
    if math.isnan(v):
        return False
    if whole and not (math.isfinite(v) and v.is_integer()):
        return False
    above = v >= lo if lo_closed else v > lo
    below = v <= hi if hi_closed else v < hi
    return above and below


def _items(value: Any) -> Iterable[Any]:
    return value if isinstance(value, tuple | list) else (value,)


def check_intervals(obj: Any, rules: Mapping[str, str], owner: str) -> None:
    """Raise ``ValueError("<owner> <field> must be in <interval>; got <value>")`` for the first
    field of ``obj`` outside its interval in ``rules`` (each item of a tuple or list field)."""
    for name, spec in rules.items():
        value = getattr(obj, name)
        for item in _items(value):
            if isinstance(item, bool) or not isinstance(item, int | float):
                raise ValueError(f"{owner} {name} must be a number in {spec}; got {value!r}")
            if not in_interval(item, spec):
                raise ValueError(f"{owner} {name} must be in {spec}; got {value}")
