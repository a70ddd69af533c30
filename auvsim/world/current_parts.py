"""The truth current as a sum of optional parts, from ``scenario.current`` (issue 11).

``scenario.current.parts`` lists the parts, each configured in its own section:

* ``vortices`` - the paper's moving Lamb-Oseen vortices (``vortices`` / ``random``; drawn
  and simulated in :mod:`auvsim.world.truth`);
* ``background`` - a flow linear in space, ``velocity + gradient (p - origin)``
  (:class:`planner.currents.fields.LinearCurrent`);
* ``tide`` - harmonic constituents (M2, S2, ...; amplitude, direction, phase), spatially
  uniform or weakened toward the coast (:class:`planner.currents.fields.TidalCurrent`);
* ``gridded`` - an ocean-model forecast from a CF netCDF file (:mod:`planner.currents.gridded`).

When ``parts`` is unset the classic ``kind`` applies: ``vortices`` (the default),
``uniform`` (= a background of ``velocity``) or ``none``; so the existing scenarios and the
``scenario.current.kind=uniform scenario.current.velocity=[u,v]`` override keep their meaning.

``onboard: true`` on ``tide`` or ``gridded`` says the vehicle carries that part as prior
knowledge (a tide table, an ocean-model forecast): the forecast then contains it, and the
H-ADCP estimates only what is left (:mod:`auvsim.onboard.current_sensing`).
"""

from __future__ import annotations

import functools
import math
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from auvsim.resources import data_file
from planner.chart.grid import Chart
from planner.currents.fields import (
    CurrentField,
    GriddedCurrent,
    LinearCurrent,
    ScalarGrid,
    SumCurrent,
    TidalConstituent,
    TidalCurrent,
    ZeroCurrent,
)
from planner.currents.gridded import GriddedDataError, check_coverage, load_netcdf_current

if TYPE_CHECKING:  # omegaconf: for the annotations only
    from omegaconf import DictConfig

__all__ = [
    "CURRENT_PARTS",
    "background_field",
    "build_parts",
    "gridded_field",
    "onboard_prior",
    "resolve_parts",
    "scenario_origin_lonlat",
    "tide_field",
    "validate_current_parts",
]

CURRENT_PARTS = ("vortices", "background", "tide", "gridded")
TIDE_SHAPES = ("uniform", "coast")


#: An (x, y) or (u, v) pair, as planner.currents.fields takes them.
Pair = tuple[float, float]


def resolve_parts(cur) -> list[str]:
    """The list of parts of ``scenario.current`` (``parts``, else from ``kind``)."""
    if cur.get("parts", None) is not None:
        return [str(p) for p in cur.parts]
    kind = cur.kind or "vortices"
    return {"vortices": ["vortices"], "uniform": ["background"], "none": []}.get(kind, [kind])


def _background_velocity(cur) -> list[float]:
    """kind=uniform keeps its ``velocity`` key; a listed background uses its own section."""
    if cur.get("parts", None) is None and (cur.kind or "vortices") == "uniform":
        return [float(v) for v in cur.velocity]
    return [float(v) for v in cur.background.velocity]


def scenario_origin_lonlat(sc) -> tuple[float, float] | None:
    """(lon, lat) of the chart's local origin: the scenario's, or the named chart's."""
    origin = sc.get("chart_origin_lonlat", None)
    if origin:
        return float(origin[0]), float(origin[1])
    if sc.get("chart", None) == "luxi":
        from auvsim.world.charts import LUXI_ORIGIN_LONLAT

        return LUXI_ORIGIN_LONLAT
    return None


@functools.lru_cache(maxsize=8)
def _load_cached(path: str, mtime: float, origin, start_time) -> GriddedCurrent:
    return load_netcdf_current(path, origin, start_time)


def gridded_field(sc) -> GriddedCurrent:
    """The scenario's gridded part (read once per file version)."""
    g = sc.current.gridded
    path = data_file(str(g.file))
    if not path.is_file():
        raise GriddedDataError(f"scenario.current.gridded.file {str(g.file)!r} does not exist")
    return _load_cached(
        str(path), path.stat().st_mtime, scenario_origin_lonlat(sc), g.get("start_time", None)
    )


def background_field(sc) -> LinearCurrent:
    b = sc.current.background
    # velocity and origin are (2,), the gradient (2, 2) in the scenario schema
    # (auvsim/config/scenario.py); tuple() of a sequence cannot tell mypy its length.
    return LinearCurrent(
        cast(Pair, tuple(_background_velocity(sc.current))),
        cast(tuple[Pair, Pair], tuple(tuple(float(v) for v in row) for row in b.gradient)),
        cast(Pair, tuple(float(v) for v in b.origin)),
    )


def _coast_shape(chart: Chart, width_m: float) -> ScalarGrid:
    """``s = min(1, distance to land / width)`` on the chart's cell centres (1 in open water)."""
    ny, nx = chart.water.shape
    centres = chart.cell_centres().reshape(ny, nx, 2)
    clear = np.asarray(chart.clearance(centres.reshape(-1, 2)), float).reshape(ny, nx)
    values = np.clip(np.where(np.isfinite(clear), clear, width_m) / width_m, 0.0, 1.0)
    return ScalarGrid(centres[0, :, 0], centres[:, 0, 1], values)


def tide_field(sc, chart: Chart | None = None) -> TidalCurrent:
    t = sc.current.tide
    cons = []
    for c in t.constituents:
        if c.get("period_h", None) is not None:
            cons.append(
                TidalConstituent(
                    str(c.name),
                    float(c.period_h) * 3600.0,
                    float(c.amplitude_mps),
                    float(c.direction_deg),
                    float(c.phase_deg),
                )
            )
        else:
            cons.append(
                TidalConstituent.named(
                    str(c.name), float(c.amplitude_mps), float(c.direction_deg), float(c.phase_deg)
                )
            )
    shape = None
    if str(t.shape) == "coast" and chart is not None:
        shape = _coast_shape(chart, float(t.coast_width_m))
    return TidalCurrent(tuple(cons), shape)


def build_parts(sc, chart: Chart) -> dict[str, CurrentField]:
    """The non-vortex truth parts by name (the vortices are simulated in auvsim.world.truth)."""
    out: dict[str, CurrentField] = {}
    for name in resolve_parts(sc.current):
        if name == "background":
            out[name] = background_field(sc)
        elif name == "tide":
            out[name] = tide_field(sc, chart)
        elif name == "gridded":
            out[name] = gridded_field(sc)
    return out


def onboard_prior(sc, parts: dict[str, CurrentField]) -> CurrentField:
    """What the vehicle knows before sensing: the parts marked ``onboard`` (else still water)."""
    known = [
        parts[name]
        for name in ("tide", "gridded")
        if name in parts and bool(sc.current[name].get("onboard", False))
    ]
    if not known:
        return ZeroCurrent()
    return known[0] if len(known) == 1 else SumCurrent(tuple(known))


def _validate_sensing(cfg: DictConfig, check, error) -> None:
    """The H-ADCP model keys and the re-sensing keys (issue 11) as one-line errors."""
    from omegaconf import OmegaConf

    from auvsim.onboard.sensors import HADCPSettings

    had = cfg.scenario.get("sensors", {}).get("hadcp", None)
    if had is not None:
        kw = cast(
            dict[str, Any], OmegaConf.to_container(had) if OmegaConf.is_config(had) else dict(had)
        )  # scenario.sensors.hadcp: a mapping of HADCPSettings' fields
        kw.pop("presense_bearings", None)
        try:
            HADCPSettings(**kw)
        except (TypeError, ValueError) as exc:
            raise error(f"scenario.sensors.hadcp: {str(exc).splitlines()[0]}") from None
    rp = cfg.get("mission", {}).get("replan", None)
    if rp is not None:
        mode = str(rp.get("unexplored", "auto"))
        check(
            mode in ("auto", "on", "off"),
            f"mission.replan.unexplored {mode!r} unknown; accepted: auto, on, off",
        )
        share = float(rp.get("unexplored_share", 0.25))
        check(
            0.0 <= share <= 1.0, f"mission.replan.unexplored_share must be in [0, 1]; got {share}"
        )
        check(
            float(rp.get("max_interval_s", 300.0)) > 0, "mission.replan.max_interval_s must be > 0"
        )
        check(
            float(rp.get("coverage_cell_m", 20.0)) > 0, "mission.replan.coverage_cell_m must be > 0"
        )


def validate_current_parts(cfg: DictConfig, error=ValueError) -> None:
    """Semantic checks of ``scenario.current``'s parts; raises ``error`` with one line."""

    def check(cond: bool, message: str) -> None:
        if not cond:
            raise error(message)

    sc = cfg.scenario
    cur = sc.current
    _validate_sensing(cfg, check, error)
    if cur.get("parts", None) is not None:
        check(
            cur.kind is None,
            "scenario.current.kind and scenario.current.parts are exclusive; "
            "use parts (any of: " + ", ".join(CURRENT_PARTS) + ")",
        )
    parts = resolve_parts(cur)
    for p in parts:
        check(
            p in CURRENT_PARTS,
            f"scenario.current.parts: unknown part {p!r}; accepted: {', '.join(CURRENT_PARTS)}",
        )
    check(len(set(parts)) == len(parts), f"scenario.current.parts lists a part twice: {parts}")
    speed = float(sc.speed_mps)
    if "background" in parts:
        b = cur.background
        vel = _background_velocity(cur)
        check(len(vel) == 2, "scenario.current.background.velocity must be [u, v] (m/s)")
        check(
            len(b.gradient) == 2 and all(len(r) == 2 for r in b.gradient),
            "scenario.current.background.gradient must be [[du/dx, du/dy], [dv/dx, dv/dy]] (1/s)",
        )
        check(len(b.origin) == 2, "scenario.current.background.origin must be [x, y] (m)")
        for v in vel + [float(x) for r in b.gradient for x in r]:
            check(math.isfinite(v), f"scenario.current.background has a non-finite value {v}")
        w, h = float(sc.region[0]), float(sc.region[1])
        corners = np.array([[0.0, 0.0], [w, 0.0], [0.0, h], [w, h]])
        peak = float(np.hypot(*background_field(sc).velocity(corners).T).max())
        check(
            peak < speed,
            f"background current reaches {peak:.2f} m/s in the region, not slower than the "
            f"vehicle ({speed} m/s): no path can make progress against it",
        )
    if "tide" in parts:
        t = cur.tide
        check(
            str(t.shape) in TIDE_SHAPES,
            f"scenario.current.tide.shape {t.shape!r} unknown; accepted: {', '.join(TIDE_SHAPES)}",
        )
        check(t.coast_width_m > 0, "scenario.current.tide.coast_width_m must be > 0")
        check(len(t.constituents) > 0, "scenario.current.tide needs at least one constituent")
        total = 0.0
        for i, c in enumerate(t.constituents):
            where = f"scenario.current.tide.constituents[{i}]"
            check(
                math.isfinite(c.amplitude_mps) and c.amplitude_mps >= 0,
                f"{where}.amplitude_mps must be >= 0 m/s; got {c.amplitude_mps}",
            )
            if c.get("period_h", None) is None:
                from planner.currents.fields import TIDAL_PERIODS_H

                check(
                    str(c.name) in TIDAL_PERIODS_H,
                    f"{where}.name {c.name!r} unknown; accepted: "
                    f"{', '.join(TIDAL_PERIODS_H)} (or set period_h)",
                )
            else:
                check(c.period_h > 0, f"{where}.period_h must be > 0; got {c.period_h}")
            total += float(c.amplitude_mps)
        check(
            total < speed,
            f"tidal stream can reach {total:.2f} m/s (sum of amplitudes), not slower than the "
            f"vehicle ({speed} m/s)",
        )
    if "gridded" in parts:
        g = cur.gridded
        check(bool(str(g.file)), "scenario.current.gridded.file must name a netCDF file")
        try:
            grid = gridded_field(sc)
            w, h = float(sc.region[0]), float(sc.region[1])
            t0 = -float(cfg.mission.presense_s) if "mission" in cfg else 0.0
            t1 = float(cfg.mission.max_time_s) if "mission" in cfg else 0.0
            check_coverage(grid, (0.0, 0.0), (w, h), t0, t1, what=f"gridded current {g.file!r}")
        except GriddedDataError as exc:
            raise error(str(exc)) from None
        except ValueError as exc:  # e.g. a bad start_time string
            raise error(f"scenario.current.gridded: {str(exc).splitlines()[0]}") from None
        peak = float(np.hypot(grid.u, grid.v).max())
        check(
            peak < speed,
            f"gridded current {g.file!r} reaches {peak:.2f} m/s, not slower than the vehicle "
            f"({speed} m/s)",
        )
