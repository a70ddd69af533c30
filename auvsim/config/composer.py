"""Composing many configs that differ only in their seeds, once.

An experiment composes one config per run: the same scenario, planner and arm overrides, each
run with its own ``seed`` and ``env_seed``. Hydra's compose costs about 0.17 s of CPU (it loads
and merges the YAML groups every time), a sixth of a replanning mission's 1.1 s.
:func:`compose_seeded` composes the other overrides once per process and sets the two seeds on
a copy. The copy is the config Hydra composes, its ``hydra`` section included (the task
overrides and ``override_dirname``); ``tests/auvsim/config/test_composer.py`` holds the two
equal. Anything it does not recognise as a plain seed (a sweep ``seed=0,1``, a string, a key
given twice, a syntax error) goes to :func:`auvsim.config.schema.compose` as it is, so bad
input gets the same one-line error.
"""

from __future__ import annotations

import copy
import re
from collections import OrderedDict
from typing import cast

from omegaconf import DictConfig, open_dict, read_write

from auvsim.config.schema import compose, validate

__all__ = ["SEED_KEYS", "compose_seeded"]

#: The keys set on the cached copy; every other override selects the composed base.
SEED_KEYS = ("seed", "env_seed")
#: Bases kept per process (one per arm and grid cell of a sweep: a handful).
_MAX_BASES = 32
_BASES: OrderedDict[tuple, DictConfig] = OrderedDict()


def _plain_seeds(overrides: list[str]):
    """``(seeds, rest, parsed)``: ``{key: value}`` of the plain seed overrides and the other
    override texts in order, or None when the cache must not be used."""
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.core.override_parser.types import OverrideType

    try:
        parsed = OverridesParser.create().parse_overrides(overrides)
    except Exception:  # noqa: BLE001 - compose() gives the one-line error
        return None
    seeds: dict[str, int | None] = {}
    rest = []
    for text, o in zip(overrides, parsed, strict=True):
        if o.key_or_group not in SEED_KEYS:
            rest.append(text)
            continue
        if o.key_or_group in seeds or o.package is not None or o.type != OverrideType.CHANGE:
            return None
        if o.is_sweep_override():
            return None
        v = o.value()
        plain_int = isinstance(v, int) and not isinstance(v, bool)
        if not (plain_int or (v is None and o.key_or_group == "env_seed")):
            return None
        seeds[o.key_or_group] = cast(int | None, v)  # checked just above: an int or None
    return (seeds, rest, parsed) if seeds else None


def _override_dirname(parsed, job_config) -> str:
    """Hydra's ``hydra.job.override_dirname``: the sorted override lines not excluded, joined
    by ``item_sep``, with ``=`` written as ``kv_sep``."""
    od = job_config.override_dirname
    lines = sorted(o.input_line for o in parsed if o.key_or_group not in od.exclude_keys)
    return re.sub("[=]", od.kv_sep, od.item_sep.join(lines))


def compose_seeded(overrides: list[str] | None = None, *, with_hydra: bool = False) -> DictConfig:
    """:func:`auvsim.config.schema.compose` of ``overrides``, composing once per process
    everything but ``seed=`` and ``env_seed=`` (module docstring).

    Raises:
        ConfigError: as ``compose`` (one line naming the problem and the accepted values).
    """
    overrides = list(overrides or [])
    plain = _plain_seeds(overrides)
    if plain is None:
        return compose(overrides, with_hydra=with_hydra)
    seeds, rest, parsed = plain
    key = (tuple(rest), with_hydra)
    base = _BASES.get(key)
    if base is None:
        base = compose(rest, with_hydra=with_hydra)
        _BASES[key] = base
        while len(_BASES) > _MAX_BASES:
            _BASES.popitem(last=False)
    else:
        _BASES.move_to_end(key)
    cfg = copy.deepcopy(base)
    with read_write(cfg), open_dict(cfg):
        for k, v in seeds.items():
            cfg[k] = v
        if with_hydra:
            cfg.hydra.overrides.task = list(overrides)
            cfg.hydra.job.override_dirname = _override_dirname(parsed, cfg.hydra.job.config)
    validate(cfg)
    return cfg
