"""Checks of every number in the configuration, before anything is written (issue 14).

:func:`auvsim.config.schema.validate` calls :func:`check_numbers` first, then its own semantic
checks,
then :func:`check_relations` and :func:`check_memory`. Every rejection is one
:class:`auvsim.config.schema.ConfigError` line naming the key, the value and what is accepted.

* :data:`NUMERIC_RULES` gives each numeric key of the schema (``auvsim.config.schema.AppConfig``)
its
  accepted interval, written as in mathematics: ``"(0, 1]"``, ``"[0, inf)"``; ``[*]`` stands for
  every item of a list. Every number must also be finite (NaN and ±inf are refused anywhere in
  the tree, including keys a newer schema adds before they get a rule here).
  ``tests/auvsim/config/test_validation.py`` walks the schema and fails when a numeric key has no
  rule.
* Relations between keys: the clocks nest (physics step <= control step < the mission's 1 s
  loop tick, each a whole multiple of the one inside it; a control step of 2.5 s used to make
  ``advance(1 s)`` round to zero steps, so simulated time never moved), start and goal more
  than the goal radius apart, ordered ranges and boxes.
* Memory: the arrays a run allocates up front or accumulates (chart raster and its distance
  transform, truth tracks over the horizon, the flown trajectory) are estimated from the config
  and a run whose estimate exceeds half of this machine's RAM is refused with the figure.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import typing
from collections.abc import Iterator
from typing import Any

from omegaconf import DictConfig, ListConfig, OmegaConf

from auvsim.errors import ConfigError
from auvsim.onboard.sensors import HADCPSettings, SonarSettings
from planner.intervals import in_interval
from planner.search.de import DESettings
from planner.search.jade import JADESettings
from planner.search.polish import PolishSettings
from planner.settings import ForecastSettings, TestbedSettings

__all__ = [
    "NUMERIC_RULES",
    "SETTINGS_RULE_SOURCES",
    "check_memory",
    "check_numbers",
    "check_relations",
    "in_interval",
    "numeric_schema_keys",
]

#: The mission's loop tick [s] (``auvsim.mission.loop.TICK_S``): sensing, threat checks, triggers.
LOOP_TICK_S = 1.0
#: Smallest physics step [s] accepted: 0.1 ms is 10x finer than the hull needs (its fastest
#: time constant is the 0.1 s rudder servo); finer steps only multiply the run time (1e-300
#: used to be accepted and never finished).
MIN_PHYSICS_DT_S = 1e-4
#: Top water speed of the hull [m/s]: the shaft-speed limit 1525 rpm at 600 rpm per m/s of
#: the speed feed-forward (``auvsim.vehicle.guidance.GuidanceSettings``), rounded down.
MAX_SPEED_MPS = 2.5
#: Fraction of the physical RAM one run may be estimated to need.
MEMORY_FRACTION = 0.5

#: Accepted interval of every numeric key of the schema. "int" marks whole numbers.
_OWN_RULES: dict[str, str] = {
    "seed": "int [0, inf)",
    "env_seed": "int [0, inf)",
    # scenario
    "scenario.region[*]": "(0, inf)",
    "scenario.chart_resolution_m": "(0, inf)",
    "scenario.chart_origin_lonlat[*]": "[-180, 180]",
    "scenario.start[*]": "(-inf, inf)",
    "scenario.goal[*]": "(-inf, inf)",
    "scenario.speed_mps": f"(0, {MAX_SPEED_MPS}]",
    # issue 27: the long-range mission through altimetry
    "scenario.long_range.origin_lonlat[*]": "[-180, 180]",
    "scenario.long_range.routes[*][*]": "[-180, 180]",
    "scenario.long_range.route": "int [0, 100]",
    "scenario.long_range.grid_spacing_m": "[500, 50000]",
    "scenario.long_range.margin_m": "[0, 500000]",
    "scenario.long_range.latency_days": "int [0, 30]",
    "scenario.long_range.history_days": "int [1, 60]",
    "scenario.long_range.max_days": "(0, 60]",
    "scenario.long_range.step_s": "[1, 600]",
    "scenario.long_range.lookahead_m": "[10, 20000]",
    "scenario.long_range.goal_radius_m": "(0, 20000]",
    "scenario.long_range.interval_s": "[60, 86400]",
    "scenario.long_range.n_maps": "int [1, 2000]",
    "scenario.long_range.lattice_spacing_m": "[100, 50000]",
    "scenario.current.velocity[*]": "(-inf, inf)",
    "scenario.current.vortices[*].x": "(-inf, inf)",
    "scenario.current.vortices[*].y": "(-inf, inf)",
    "scenario.current.vortices[*].vx": "(-inf, inf)",
    "scenario.current.vortices[*].vy": "(-inf, inf)",
    "scenario.current.vortices[*].gamma": "(-inf, inf)",
    "scenario.current.vortices[*].delta": "(0, inf)",
    "scenario.current.random.count": "int [0, inf)",
    "scenario.current.random.gamma_range[*]": "(0, inf)",
    "scenario.current.random.delta_range[*]": "(0, inf)",
    "scenario.current.random.drift_speed_mps": "[0, inf)",
    "scenario.current.random.speed_cap_mps": "(0, inf)",
    "scenario.current.random.margin_m": "[0, inf)",
    "scenario.current.random.route_fractions[*]": "(0, 1)",
    "scenario.current.random.route_offset_m": "[0, inf)",
    "scenario.current.q_centre": "[0, inf)",
    "scenario.current.q_gamma": "[0, inf)",
    "scenario.current.q_delta": "[0, inf)",
    "scenario.current.truth_dt_s": "(0, inf)",
    # composable parts (auvsim/world/current_parts.py checks their relations)
    "scenario.current.background.velocity[*]": "(-inf, inf)",
    "scenario.current.background.gradient[*][*]": "(-inf, inf)",
    "scenario.current.background.origin[*]": "(-inf, inf)",
    "scenario.current.tide.constituents[*].amplitude_mps": "[0, inf)",
    "scenario.current.tide.constituents[*].direction_deg": "[-360, 360]",
    "scenario.current.tide.constituents[*].phase_deg": "[-360, 360]",
    "scenario.current.tide.constituents[*].period_h": "(0, inf)",
    "scenario.current.tide.coast_width_m": "(0, inf)",
    "scenario.obstacles.explicit[*].x": "(-inf, inf)",
    "scenario.obstacles.explicit[*].y": "(-inf, inf)",
    "scenario.obstacles.explicit[*].vx": "(-inf, inf)",
    "scenario.obstacles.explicit[*].vy": "(-inf, inf)",
    "scenario.obstacles.explicit[*].radius": "(0, inf)",
    "scenario.obstacles.random.speeds_mps[*]": "[0, inf)",
    "scenario.obstacles.random.radius_m": "(0, inf)",
    "scenario.obstacles.random.spawn_box[*]": "(-inf, inf)",
    "scenario.obstacles.random.min_distance_to_start_m": "[0, inf)",
    "scenario.obstacles.q": "[0, inf)",
    "scenario.obstacles.explicit[*].turn_rate_rad_s": "[-1, 1]",
    "scenario.obstacles.turn_rate_range_rad_s[*]": "[0, 1]",
    "scenario.obstacles.mean_straight_s": "(0, inf)",
    "scenario.obstacles.mean_turn_s": "(0, inf)",
    "scenario.obstacles.truth_dt_s": "(0, inf)",
    "tracker.imm_turn_rate_q": "[0, inf)",
    "scenario.static_zones[*].x": "(-inf, inf)",
    "scenario.static_zones[*].y": "(-inf, inf)",
    "scenario.static_zones[*].radius": "(0, inf)",
    "scenario.sensors.hadcp.presense_bearings": "int [1, 3600]",
    # mission
    "mission.presense_s": "[0, inf)",
    "mission.goal_radius_m": "(0, inf)",
    "mission.max_time_s": "(0, inf)",
    "mission.safety_distance_m": "[0, inf)",
    "mission.emergency_penalty_s": "[0, inf)",
    "mission.physics_dt_s": f"[{MIN_PHYSICS_DT_S:g}, inf)",
    "mission.control_dt_s": f"(0, {LOOP_TICK_S:g})",
    "mission.replan.interval_s": "(0, inf)",
    "mission.replan.trigger_trace_m2": "(0, inf)",
    "mission.replan.max_replans": "int [0, inf)",
    "mission.replan.sensing_s": "[0, inf)",
    "mission.replan.min_remaining_s": "[0, inf)",
    "mission.replan.unexplored_share": "[0, 1]",
    "mission.replan.max_interval_s": "(0, inf)",
    "mission.replan.coverage_cell_m": "(0, inf)",
}

#: Config keys that configure a field of a settings class take that class's interval
#: (``RULES``, the one table of :mod:`planner.intervals`): config key -> (class, field).
SETTINGS_RULE_SOURCES: dict[str, tuple[Any, str]] = {
    **{f"scenario.sensors.sonar.{f}": (SonarSettings, f) for f in SonarSettings.RULES},
    **{
        f"scenario.sensors.hadcp.{f}{'[*]' if f == 'beam_angles_deg' else ''}": (HADCPSettings, f)
        for f in HADCPSettings.RULES
    },
    **{f"planner.{f}": (DESettings, f) for f in DESettings.RULES},
    **{
        f"planner.{f}": (ForecastSettings, f)
        for f in ("interval_s", "n_maps", "eta", "safety_margin_m", "max_uncertainty_radius_m")
    },
    "planner.testbed_population": (JADESettings, "population"),
    "planner.testbed_iterations": (JADESettings, "iterations"),
    "planner.polish_iterations": (PolishSettings, "iterations"),
    "planner.lattice_spacing_m": (TestbedSettings, "lattice_spacing_m"),
}

#: Accepted interval of every numeric key of the schema. "int" marks whole numbers.
NUMERIC_RULES: dict[str, str] = {
    **_OWN_RULES,
    **{key: cls.RULES[name] for key, (cls, name) in SETTINGS_RULE_SOURCES.items()},
}

#: Why an interval is what it is, appended to the rejection of the keys that need it.
RULE_REASONS: dict[str, str] = {
    "mission.control_dt_s": f"shorter than the mission's {LOOP_TICK_S:g} s loop tick",
    "mission.physics_dt_s": "finer steps only multiply the run time",
    "scenario.speed_mps": "the hull's top speed",
    "seed": "a NumPy seed",
    "env_seed": "a NumPy seed",
}


def _error(message: str) -> Exception:
    return ConfigError(message)


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _leaves(node: Any, prefix: str = "") -> Iterator[tuple[str, Any]]:
    """(dotted key, value) of every leaf of a config tree; list items as ``key[i]``."""
    if isinstance(node, DictConfig):
        for raw_key in node:
            key = str(raw_key)
            if prefix == "" and key == "hydra":
                continue  # Hydra's own section is Hydra's to check
            if OmegaConf.is_missing(node, key):
                name = f"{prefix}.{key}" if prefix else str(key)
                raise _error(f"{name} is required but missing")
            value = node[key]
            yield from _leaves(value, f"{prefix}.{key}" if prefix else str(key))
    elif isinstance(node, ListConfig):
        for i, value in enumerate(node):
            yield from _leaves(value, f"{prefix}[{i}]")
    else:
        yield prefix, node


def _pattern_of(key: str) -> str:
    return re.sub(r"\[\d+\]", "[*]", key)


def check_numbers(cfg: DictConfig) -> None:
    """Every number finite; every numeric key inside its :data:`NUMERIC_RULES` interval."""
    for key, value in _leaves(cfg):
        if not _is_number(value):
            continue
        if not math.isfinite(value):
            raise _error(f"{key} must be a finite number; got {value}")
        spec = NUMERIC_RULES.get(_pattern_of(key))
        if spec is not None and not in_interval(value, spec):
            why = RULE_REASONS.get(_pattern_of(key))
            raise _error(f"{key} must be in {spec}{f' ({why})' if why else ''}; got {value}")


def _whole_multiple(big: float, small: float) -> bool:
    n = round(big / small)
    return n >= 1 and abs(n * small - big) <= 1e-9 * big


def check_relations(cfg: DictConfig) -> None:
    """Rules that tie keys together (clocks, ranges, boxes, start vs goal)."""
    sc, ms = cfg.scenario, cfg.mission
    dt_p, dt_c = float(ms.physics_dt_s), float(ms.control_dt_s)
    if dt_p > dt_c:
        raise _error(f"mission.physics_dt_s ({dt_p:g}) must be <= mission.control_dt_s ({dt_c:g})")
    if not _whole_multiple(dt_c, dt_p):
        raise _error(
            f"mission.control_dt_s ({dt_c:g}) must be a whole multiple of "
            f"mission.physics_dt_s ({dt_p:g})"
        )
    if not _whole_multiple(LOOP_TICK_S, dt_c):
        raise _error(
            f"mission.control_dt_s ({dt_c:g}) must divide the {LOOP_TICK_S:g} s loop tick "
            "(e.g. 0.05, 0.1, 0.2, 0.5)"
        )
    w, h = float(sc.region[0]), float(sc.region[1])
    origin = sc.get("chart_origin_lonlat")
    if origin is not None:
        if len(origin) != 2 or not -90.0 <= float(origin[1]) <= 90.0:
            raise _error(
                f"scenario.chart_origin_lonlat must be [lon, lat] with lat in [-90, 90]; "
                f"got {list(origin)}"
            )
    start_goal = math.dist(sc.start, sc.goal)
    if start_goal <= float(ms.goal_radius_m):
        raise _error(
            f"scenario.start {list(sc.start)} and scenario.goal {list(sc.goal)} are "
            f"{start_goal:g} m apart: they must be more than mission.goal_radius_m "
            f"({ms.goal_radius_m:g} m) apart"
        )
    cur = sc.current
    if cur.kind == "vortices" and not cur.vortices:
        margin = float(cur.random.margin_m)
        if 2.0 * margin >= min(w, h):
            raise _error(
                f"scenario.current.random.margin_m ({margin:g}) leaves no room in the "
                f"{w:g} m x {h:g} m region: it must be < {min(w, h) / 2:g}"
            )
        n_route = len(cur.random.route_fractions)
        if n_route > int(cur.random.count):
            raise _error(
                f"scenario.current.random.route_fractions has {n_route} entries but "
                f"scenario.current.random.count is {cur.random.count}: at most count vortices "
                "can be placed on the route"
            )
    box = list(sc.obstacles.random.spawn_box)
    if box:
        if len(box) != 4 or not (box[0] < box[2] and box[1] < box[3]):
            raise _error(
                "scenario.obstacles.random.spawn_box must be [] or [xmin, ymin, xmax, ymax] "
                f"with xmin < xmax and ymin < ymax; got {box}"
            )
        if box[2] <= 0 or box[3] <= 0 or box[0] >= w or box[1] >= h:
            raise _error(
                f"scenario.obstacles.random.spawn_box {box} does not overlap the region "
                f"[0, {w:g}] x [0, {h:g}]"
            )


# --------------------------------------------------------------------------- memory
def estimate_memory_bytes(cfg: DictConfig) -> dict[str, float]:
    """Bytes a run allocates for its largest arrays, by part (upper-bound estimates).

    * chart: the water raster (1 B/cell), its Euclidean distance transform (8 B/cell) and the
      planner's inflated copy (cell centres 16 B + clearance 8 B + masks); scipy's EDT needs
      about 3 int64 per cell while it works: 64 B/cell in all.
    * truth: vortex (6 floats) and obstacle (4 floats) states every ``truth_dt_s`` over the
      horizon ``max_time_s + 100 s``, with the random-walk and noise arrays drawn alongside
      (x3).
    * trajectory: 18 float64 per control step over ``max_time_s``, kept until the end and
      concatenated once (x2).
    """
    sc, ms = cfg.scenario, cfg.mission
    w, h = float(sc.region[0]), float(sc.region[1])
    res = float(sc.chart_resolution_m)
    cells = math.ceil(w / res) * math.ceil(h / res)
    horizon = float(ms.max_time_s) + 100.0
    cur = sc.current
    n_vort = 0
    if cur.kind == "vortices":
        n_vort = len(cur.vortices) if cur.vortices else int(cur.random.count)
    obs = sc.obstacles
    n_obs = len(obs.explicit) if obs.explicit else len(obs.random.speeds_mps)
    steps_v = horizon / float(cur.truth_dt_s) + 1
    steps_o = horizon / float(obs.truth_dt_s) + 1
    truth = 3 * 8 * (steps_v * 6 * n_vort + (steps_o + steps_v) * 4 * n_obs + steps_v)
    trajectory = 2 * 8 * 18 * (float(ms.max_time_s) / float(ms.control_dt_s))
    return {"chart": 64.0 * cells, "truth": float(truth), "trajectory": trajectory}


def memory_limit_bytes() -> float:
    """:data:`MEMORY_FRACTION` of the physical RAM of this machine."""
    try:
        ram = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, ValueError, OSError):  # not a POSIX system: assume 8 GB
        ram = 8 * 2**30
    return MEMORY_FRACTION * float(ram)


def _gb(n: float) -> str:
    return f"{n / 2**30:.3g} GB"


def check_memory(cfg: DictConfig) -> None:
    """Refuse a run whose estimated memory exceeds :func:`memory_limit_bytes`."""
    parts = estimate_memory_bytes(cfg)
    total, limit = sum(parts.values()), memory_limit_bytes()
    if total > limit:
        worst = max(parts, key=lambda k: parts[k])
        hint = {
            "chart": "a smaller scenario.region or a coarser scenario.chart_resolution_m",
            "truth": "a shorter mission.max_time_s, fewer vortices/obstacles or a longer "
            "truth_dt_s",
            "trajectory": "a shorter mission.max_time_s or a longer mission.control_dt_s",
        }[worst]
        raise _error(
            f"this run would need about {_gb(total)} of memory ({worst} {_gb(parts[worst])}), "
            f"more than the limit {_gb(limit)} (half of this machine's RAM); try {hint}"
        )


# --------------------------------------------------------------------------- schema walk
def numeric_schema_keys(schema: type, prefix: str = "") -> list[str]:
    """Dotted patterns of every numeric field of a schema dataclass (``[*]`` for lists), e.g.
    ``numeric_schema_keys(AppConfig)`` (the scenario group's keys under ``scenario``)."""
    out: list[str] = []
    hints = typing.get_type_hints(schema)
    for f in dataclasses.fields(schema):
        key = f"{prefix}.{f.name}" if prefix else f.name
        out += _numeric_keys_of_type(hints[f.name], key)
    return out


def _numeric_keys_of_type(tp: Any, key: str) -> list[str]:
    origin = typing.get_origin(tp)
    args = [a for a in typing.get_args(tp) if a is not type(None)]
    if origin in (list, typing.List):  # noqa: UP006 - both spellings can occur
        return _numeric_keys_of_type(args[0], f"{key}[*]")
    if args and origin is not None:  # Optional[...] / X | None
        return [k for a in args for k in _numeric_keys_of_type(a, key)]
    if dataclasses.is_dataclass(tp):
        return numeric_schema_keys(tp if isinstance(tp, type) else type(tp), key)
    if tp in (int, float):
        return [key]
    return []
