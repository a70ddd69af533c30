"""A long-range mission through real altimetry: days of flight, one new map a day (issue 27).

``scenario=med_eddies`` (``scenario.long_range.enabled``) flies this loop instead of the
1 s-tick :class:`auvsim.mission.loop.Mission`, whose MuJoCo hull and per-second sensing
would cost minutes per simulated day:

* **truth**: the geostrophic current of the daily ADT maps on the region's tangent plane,
  linear in time between maps (:func:`planner.currents.gridded.load_altimetry_maps`);
  t = 0 is the departure day's map time; the seed numbers the departures: seed s departs on
  the file's day ``history_days + latency_days - 1 + s`` (seed 0: the first day with enough
  past maps, 2005-04-07 for the shipped record);
* **the vehicle**: the steady-state crab model of the path follower
  (:mod:`auvsim.vehicle.long_range`), the energy from the full hull's cruise power;
* **what it knows** (one arm each, honest about it): at mission time t the newest map it
  holds is that of day ``d + floor(t / 1 day) - latency_days`` (NRT latency: on day d the
  map of day d-1). ``ocip`` plans on still water; ``scp`` on the newest map frozen
  (persistence); ``fcp`` on the eddy forecast (:mod:`planner.tracking.eddies`: eddies
  detected and fitted in every map it holds, tracked by the PMHT/Kalman vortex tracker,
  moved at their estimated drift); ``oracle`` on the true maps, future included. The H-ADCP
  measures the water velocity at the hull at each plan (``hadcp_std_mps`` noise); scp and
  fcp correct their field by the measured error near the vehicle
  (:class:`LocalCorrection`);
* **re-planning**: when a new map arrives (each day boundary) and when a path ends short of
  the goal; DE (the testbed optimiser) with the scenario's T_s, N and lattice spacing.

Metrics (``metrics.json``; same keys as the main loop, plus these): ``expected_time_s`` is
the departure plan's expected travel time (the prediction being judged),
``expected_time_last_s`` the last plan's start time plus its expected time, ``departure_day``
and ``departure_date``.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass, field, replace
from typing import ClassVar

import numpy as np

from auvsim.resources import data_file
from planner.currents.fields import CurrentField, GriddedCurrent, SumCurrent, ZeroCurrent
from planner.currents.gridded import AltimetryMaps, load_altimetry_maps

__all__ = [
    "ARMS",
    "DAY_S",
    "FCPKnowledge",
    "LocalCorrection",
    "MedWorld",
    "arm_knowledge",
    "build_med_world",
    "newest_known_day",
    "route_lonlat",
    "run_long_range",
]

DAY_S = 86400.0
ARMS = ("ocip", "scp", "fcp", "oracle")
#: H-ADCP water-velocity noise [m/s] and the reach of its correction [m] and [s].
HADCP_STD_MPS = 0.02
CORRECTION_LENGTH_M = 10_000.0
CORRECTION_TIME_S = 6 * 3600.0


@dataclass(frozen=True)
class LocalCorrection:
    """An H-ADCP correction: ``dv exp(-|p - c|²/L²) exp(-(t - t0)/τ)`` for t >= t0 [m/s]."""

    #: A time per point gives each point what its own time gives (elementwise arithmetic).
    TIME_ARRAYS_EXACT: ClassVar[bool] = True
    centre_xy: tuple[float, float]
    dv_mps: tuple[float, float]
    t0_s: float
    length_m: float = CORRECTION_LENGTH_M
    tau_s: float = CORRECTION_TIME_S

    def velocity(self, xy: np.ndarray, t_s: float | np.ndarray = 0.0) -> np.ndarray:
        xy = np.asarray(xy, float)
        d2 = ((xy - np.asarray(self.centre_xy)) ** 2).sum(-1) / self.length_m**2
        age = np.asarray(t_s, float) - self.t0_s
        w = np.exp(-d2) * np.where(age >= 0, np.exp(-np.maximum(age, 0.0) / self.tau_s), 0.0)
        return w[..., None] * np.asarray(self.dv_mps)


@dataclass
class MedWorld:
    """The data of one departure: maps (days ``first_day``..), truth, start and goal [m]."""

    maps: AltimetryMaps
    first_day: int
    departure_day: int
    start_xy: np.ndarray
    goal_xy: np.ndarray
    region: tuple[float, float]
    truth: CurrentField = field(init=False)

    def __post_init__(self) -> None:
        self.truth = self.maps.current()

    def local(self, day: int) -> int:
        """Index in ``maps`` of the file's day ``day``."""
        return day - self.first_day


def newest_known_day(departure_day: int, t_s: float, latency_days: int) -> int:
    """The file day of the newest map the vehicle holds at mission time ``t_s`` [s]."""
    return departure_day + int(math.floor(t_s / DAY_S + 1e-9)) - latency_days


@functools.lru_cache(maxsize=2)
def _maps_cached(path: str, origin, lower, upper, spacing) -> AltimetryMaps:
    """Every map of the file on the plane (read once per process: about 7 s for 91 days)."""
    return load_altimetry_maps(path, origin, lower, upper, spacing)


def _maps_around(maps: AltimetryMaps, first: int, last: int, departure: int) -> AltimetryMaps:
    """Days ``first..last``, t = 0 at day ``departure``'s map."""
    k = slice(first, last + 1)
    return AltimetryMaps(
        maps.x_m, maps.y_m, maps.t_s[k] - maps.t_s[departure], maps.adt[k], maps.u[k],
        maps.v[k], maps.dates[k], maps.origin_lonlat,
    )  # fmt: skip


def departure_days(cfg_lr, n_days_in_file: int) -> tuple[int, int]:
    """First and last departure day a file of ``n_days_in_file`` maps supports."""
    first = int(cfg_lr.history_days) + int(cfg_lr.latency_days) - 1
    last = n_days_in_file - 1 - int(math.ceil(float(cfg_lr.max_days)))
    return first, last


def build_med_world(cfg) -> MedWorld:
    """The maps around the departure of ``cfg.seed``, start and goal on the tangent plane."""
    import xarray as xr

    from planner.currents.altimetry import lonlat_to_tangent_plane

    lr = cfg.scenario.long_range
    path = data_file(str(lr.file))
    with xr.open_dataset(path) as ds:
        dates = np.asarray(ds["time"].values)
    first_dep, last_dep = departure_days(lr, dates.size)
    day = first_dep + int(cfg.seed)
    if day > last_dep:
        raise ValueError(
            f"seed {int(cfg.seed)} is past the last departure of {path.name}: accepted "
            f"0..{last_dep - first_dep} (departure days {str(dates[first_dep])[:10]} .. "
            f"{str(dates[last_dep])[:10]}: history_days + latency before, max_days after)"
        )
    first = day - int(lr.history_days) - int(lr.latency_days) + 1
    last = min(dates.size - 1, day + int(math.ceil(float(lr.max_days))))
    w, h = float(cfg.scenario.region[0]), float(cfg.scenario.region[1])
    m = float(lr.margin_m)
    origin = (float(lr.origin_lonlat[0]), float(lr.origin_lonlat[1]))
    every = _maps_cached(str(path), origin, (-m, -m), (w + m, h + m), float(lr.grid_spacing_m))
    maps = _maps_around(every, first, last, day)
    ends = lonlat_to_tangent_plane(np.array(route_lonlat(lr), float), origin)
    for name, xy in zip(("start", "goal"), ends, strict=True):
        if not (0.0 <= xy[0] <= w and 0.0 <= xy[1] <= h):
            raise ValueError(
                f"the route's {name} is at ({xy[0] / 1e3:.1f}, {xy[1] / 1e3:.1f}) km on the "
                f"plane, outside the region [0, {w / 1e3:g}] x [0, {h / 1e3:g}] km"
            )
    return MedWorld(maps, first, day, ends[0], ends[1], (w, h))


def route_lonlat(lr) -> tuple[tuple[float, float], tuple[float, float]]:
    """The start and goal (lon, lat) [deg] the mission flies: ``routes[route]``."""
    r = [float(v) for v in lr.routes[int(lr.route)]]
    return (r[0], r[1]), (r[2], r[3])


#: Eddies fitted per map, by (file, day): a map's detection does not depend on the mission
#: (the tracker that links them does, and is run afresh in each one).
_DETECTIONS: dict[tuple[str, int], np.ndarray] = {}


class FCPKnowledge:
    """The FCP arm's eddy tracker, fed each map once, in time order, as it becomes known.

    The forecast field is tabulated at the forecast-map times on the maps' grid (the maps
    M_1..M_N of the paper): the planner then evaluates a grid, not 30 vortices per point.
    """

    def __init__(self, world: MedWorld, source: str, interval_s: float, n_maps: int) -> None:
        from planner.tracking.eddies import EddyTracker

        self.world, self.source = world, source
        self.interval_s, self.n_maps = float(interval_s), int(n_maps)
        self.tracker = EddyTracker()
        self.fed_through = world.first_day - 1
        #: The confirmed eddy states (k, 6) of the departure plan (for the drift measure).
        self.departure_states: np.ndarray | None = None

    def forecast(self, newest_day: int, t_s: float) -> CurrentField:
        from planner.tracking.eddies import eddy_forecast_current

        w, maps = self.world, self.world.maps
        from planner.tracking.eddies import detect_eddies

        for day in range(self.fed_through + 1, newest_day + 1):
            k = w.local(day)
            key = (self.source, day)
            if key not in _DETECTIONS:
                _DETECTIONS[key] = detect_eddies(maps.x_m, maps.y_m, maps.u[k], maps.v[k])
            self.tracker.add_detections(maps.t_s[k], _DETECTIONS[key])
        self.fed_through = max(self.fed_through, newest_day)
        k = w.local(newest_day)
        states = self.tracker.confirmed_states()
        if self.departure_states is None:
            self.departure_states = states
        field = eddy_forecast_current(maps.frozen(k), states, maps.t_s[k])
        times = t_s + self.interval_s * np.arange(self.n_maps)
        return GriddedCurrent.sample(field, maps.x_m, maps.y_m, times)


def arm_knowledge(arm: str, world: MedWorld, t_s: float, latency_days: int, fcp=None):
    """The current field arm ``arm`` plans on at ``t_s`` (before the H-ADCP correction)."""
    newest = newest_known_day(world.departure_day, t_s, latency_days)
    if newest < world.first_day:
        raise ValueError(f"no map known at t = {t_s:.0f} s (newest day {newest})")
    if arm == "ocip":
        return ZeroCurrent()
    if arm == "scp":
        return world.maps.frozen(world.local(newest))
    if arm == "fcp":
        return fcp.forecast(newest, t_s)
    if arm == "oracle":
        return world.truth
    raise ValueError(f"unknown arm {arm!r}; accepted: {', '.join(ARMS)}")


@dataclass
class _Flight:
    """What was flown so far: rows, plans, events."""

    t: list = field(default_factory=list)
    xy: list = field(default_factory=list)
    plans: list = field(default_factory=list)
    paths: list = field(default_factory=list)


def _plan(arm, world, xy, t_s, cfg, fcp, rng_planner, rng_hadcp, warm):
    """One plan of ``arm`` from ``xy`` at ``t_s`` -> PlanResult (with .cpu_s)."""
    from auvsim.config.planner_settings import planner_settings
    from planner.forecast.maps import ForecastMaps
    from planner.planners import plan_path

    lr = cfg.scenario.long_range
    known = arm_knowledge(arm, world, t_s, int(lr.latency_days), fcp)
    if arm in ("scp", "fcp"):  # the H-ADCP's water velocity at the hull corrects the field
        measured = world.truth.velocity(xy, t_s) + rng_hadcp.normal(0.0, HADCP_STD_MPS, 2)
        dv = measured - known.velocity(xy, t_s)
        known = SumCurrent((known, LocalCorrection(tuple(xy), tuple(dv), t_s)))
    settings = planner_settings(cfg.planner, float(cfg.scenario.speed_mps))
    settings = replace(
        settings, testbed=replace(settings.testbed, lattice_spacing_m=float(lr.lattice_spacing_m))
    )
    maps = ForecastMaps.without_obstacles(
        known, start_time_s=t_s, interval_s=float(lr.interval_s), n_maps=int(lr.n_maps),
        kind=arm,
    )  # fmt: skip
    w, h = world.region
    return plan_path(
        xy, world.goal_xy, t_s, maps, None, ((0.0, 0.0), (w, h)), settings, rng_planner,
        warm_start=warm, ignore_current=(arm == "ocip"),
    )  # fmt: skip


def run_long_range(cfg, world: MedWorld | None = None) -> dict:
    """Fly one long-range mission of ``cfg.planner.name`` -> metrics (and ``_flight``)."""
    from auvsim.mission.safeguards import first_outside, left_region
    from auvsim.vehicle.long_range import fly_path_long_range, steady_shaft_power_w
    from auvsim.world.truth import RandomStreams

    wall0 = time.perf_counter()
    world = world or build_med_world(cfg)
    lr = cfg.scenario.long_range
    arm = {"sep": "scp", "fep": "fcp"}.get(str(cfg.planner.name), str(cfg.planner.name))
    if str(cfg.planner.forecast) == "oracle":
        arm = "oracle"
    streams = RandomStreams(int(cfg.seed), cfg.get("env_seed", None))
    rng_planner, rng_hadcp = streams.generator("planner"), streams.generator("hadcp")
    fcp = None
    if arm == "fcp":
        fcp = FCPKnowledge(world, str(lr.file), float(lr.interval_s), int(lr.n_maps))
    speed, t_max = float(cfg.scenario.speed_mps), float(lr.max_days) * DAY_S
    xy, t, flight = world.start_xy.copy(), 0.0, _Flight()
    flight.t.append(0.0)
    flight.xy.append(xy.copy())
    failure, arrival, trigger, warm = None, math.nan, "departure", None
    while True:
        result = _plan(arm, world, xy, t, cfg, fcp, rng_planner, rng_hadcp, warm)
        expected = float(result.expected_time_s) if result.feasible else None
        flight.plans.append(
            {"t_s": t, "cpu_s": result.cpu_s, "trigger": trigger,
             "feasible": bool(result.feasible), "expected_time_s": expected}
        )  # fmt: skip
        if result.feasible:
            path = result.path
            flight.paths.append(path)
            warm = (result.population, result.costs)
        elif flight.paths and trigger != "path_end":
            # As the short-range mission does: a re-plan that finds nothing feasible (a
            # current stronger than the vehicle across every candidate) keeps the path
            # already flown, which stays valid until its end.
            path = flight.paths[-1]
            flight.plans[-1]["trigger"] = f"{trigger}:kept"
        else:
            failure = f"no feasible path from ({xy[0]:.0f}, {xy[1]:.0f}) at t = {t:.0f} s"
            break
        until = min((math.floor(t / DAY_S + 1e-9) + 1) * DAY_S, t_max)
        track = fly_path_long_range(
            path, world.truth, speed_mps=speed, t0_s=t, until_s=until, start_xy=xy,
            step_s=float(lr.step_s), lookahead_m=float(lr.lookahead_m),
            goal_xy=world.goal_xy, goal_radius_m=float(lr.goal_radius_m),
        )  # fmt: skip
        leg_t, leg_xy = np.asarray(track.t_s), np.asarray(track.xy).reshape(-1, 2)
        # A current stronger than the vehicle can push it off the planner's chart (a path
        # along the region's edge): the run ends there, as the short-range mission's does.
        bounds = ((0.0, 0.0), world.region)
        i, outside = first_outside(leg_xy[:, 0], leg_xy[:, 1], bounds), None
        if i is not None:
            outside = left_region(leg_xy[i:, 0], leg_xy[i:, 1], leg_t[i:], bounds)
            leg_t, leg_xy = leg_t[: i + 1], leg_xy[: i + 1]
        if len(leg_t):
            flight.t.extend(leg_t.tolist())
            flight.xy.extend(leg_xy)
            xy, t = leg_xy[-1].copy(), float(leg_t[-1])
        if outside is not None:
            failure = outside
            break
        if math.isfinite(track.arrival_t_s):
            arrival = track.arrival_t_s
            break
        if t >= t_max - 1e-6:
            failure = f"timeout after {float(lr.max_days):g} days"
            break
        trigger = "path_end" if track.reached_end else "new_map"
    end_t = arrival if math.isfinite(arrival) else t
    metrics = _metrics(cfg, world, arm, flight, arrival, end_t, failure, wall0)
    metrics["energy_j"] = steady_shaft_power_w(speed) * end_t
    metrics.update(_eddy_scales(fcp, world, speed))
    metrics["_flight"] = flight
    return metrics


def _eddy_scales(fcp: FCPKnowledge | None, world: MedWorld, speed_mps: float) -> dict:
    """FCP's tracked eddies at departure: median drift [m/s], median δ [m] and the drift per
    crossing in radii (drift x straight-line crossing time / δ), the sensitivity sweep's axis."""
    if fcp is None or fcp.departure_states is None or fcp.departure_states.shape[0] == 0:
        return {"eddy_drift_mps": None, "eddy_delta_m": None, "displacement_delta": None}
    st = fcp.departure_states
    drift = float(np.median(np.hypot(st[:, 2], st[:, 3])))
    delta = float(np.median(st[:, 5]))
    crossing_s = float(np.hypot(*(world.goal_xy - world.start_xy))) / speed_mps
    return {
        "eddy_drift_mps": drift,
        "eddy_delta_m": delta,
        "displacement_delta": drift * crossing_s / delta,
    }


def _metrics(cfg, world, arm, flight, arrival, end_t, failure, wall0) -> dict:
    xy = np.asarray(flight.xy)
    length = float(np.hypot(*np.diff(xy, axis=0).T).sum()) if len(xy) > 1 else 0.0
    last = [p for p in flight.plans if p["feasible"]][-1] if flight.plans[0]["feasible"] else None
    reached = math.isfinite(arrival)
    date = str(world.maps.dates[world.local(world.departure_day)])[:10]
    return {
        "scenario": str(cfg.scenario.name),
        "planner": arm,
        "seed": int(cfg.seed),
        "reached_goal": reached,
        "failure": failure,
        "expected_time_s": float(flight.plans[0]["expected_time_s"] or math.nan),
        "execution_time_s": float(end_t),
        "sim_time_s": float(end_t),
        "penalty_time_s": 0.0,
        "energy_j": math.nan,
        "path_length_m": length,
        "min_obstacle_clearance_m": None,
        "min_land_clearance_m": None,
        "collisions": 0,
        "emergency_maneuvers": 0,
        "replans": len(flight.plans) - 1,
        "planning_cpu_s": float(sum(p["cpu_s"] for p in flight.plans)),
        "plans": flight.plans,
        "wall_s": time.perf_counter() - wall0,
        "sim_steps": len(flight.t),
        "compile_s": None,
        "expected_time_last_s": (
            float(last["t_s"] + last["expected_time_s"]) if last is not None else math.nan
        ),
        "route": int(cfg.scenario.long_range.route),
        "departure_day": int(world.departure_day),
        "departure_date": date,
        "speed_mps": float(cfg.scenario.speed_mps),
    }
