"""Which function flies one run: a fixed registry, or a ``module:function`` named by the user.

A results directory is data and must never choose code: ``sweep.json`` records the run
function's name, but a resume only accepts a name from :data:`RUN_FUNCTIONS`; anything else has
to be given again on the command line (``run_fn=...``), where the user chooses it.
"""

from __future__ import annotations

import functools
import importlib
from collections.abc import Callable, Mapping
from typing import Any

RunFn = Callable[..., Mapping[str, Any]]

#: Run functions a resume may take from ``sweep.json``, by short name -> ``module:function``.
RUN_FUNCTIONS = {
    "mission": "auvsim.mission.runner:run_from_overrides",
    "long_range": "auvsim.mission.long_range_outputs:run_from_overrides",  # scenario=med_eddies
}
DEFAULT_RUN_FN = RUN_FUNCTIONS["mission"]
#: Where the mission's run function lived before the tree had rooms: a ``sweep.json`` written
#: then still resumes with the same function.
FORMER_NAMES = {
    "auvsim.mission:run_from_overrides": DEFAULT_RUN_FN,
    "auvsim.mission.loop:run_from_overrides": DEFAULT_RUN_FN,
}


def resolve_run_fn(spec: str | None) -> RunFn:
    """A registry name (``mission``) or ``"module:function"`` -> the function; None -> mission.

    Raises:
        ValueError: one line (bad form, module not importable, no such function).
    """
    name = spec or "mission"
    target = RUN_FUNCTIONS.get(name, name)
    mod, sep, fn = target.partition(":")
    if not sep or not mod or not fn:
        raise ValueError(
            f"run_fn must be one of {sorted(RUN_FUNCTIONS)} or 'package.module:function',"
            f" got {spec!r}"
        )
    try:
        module = importlib.import_module(mod)
    except ImportError as e:
        msg = " ".join(str(e).split())
        raise ValueError(f"cannot import {mod!r} for run_fn ({type(e).__name__}: {msg})") from None
    try:
        return getattr(module, fn)
    except AttributeError:
        raise ValueError(f"module {mod!r} has no function {fn!r} (run_fn={spec!r})") from None


def run_fn_for_resume(command_line: str | None, saved: str | None) -> RunFn:
    """The run function of a resumed sweep: the command line's if given, else ``sweep.json``'s
    only when it is a registry entry (by name or by its ``module:function``).

    Raises:
        ValueError: the stored name is not in the registry (one line saying what to pass).
    """
    if command_line:
        return resolve_run_fn(command_line)
    saved = saved or DEFAULT_RUN_FN
    allowed = {**RUN_FUNCTIONS, **{v: v for v in RUN_FUNCTIONS.values()}, **FORMER_NAMES}
    if saved not in allowed:
        raise ValueError(
            f"sweep.json names run_fn {saved!r}, which is not in the registry "
            f"({', '.join(sorted(RUN_FUNCTIONS.values()))}); a results directory cannot choose "
            "code: pass run_fn=<module:function> on the command line to resume it"
        )
    return resolve_run_fn(allowed[saved])


def run_fn_name(run_fn: RunFn) -> str:
    """``"module:qualname"`` of a run function (of the wrapped one for a ``partial``)."""
    f = run_fn.func if isinstance(run_fn, functools.partial) else run_fn
    return f"{getattr(f, '__module__', '?')}:{getattr(f, '__qualname__', repr(f))}"
