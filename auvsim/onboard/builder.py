"""The builder of the vehicle's onboard components from the config (paper Fig. 1).

One place turns ``cfg.scenario`` / ``cfg.planner`` into the parts the mission loop uses, and
the mission (:mod:`auvsim.mission.loop`), the optimality command
(:mod:`auvsim.experiment.optimality`) and the
experiments (through the mission) all build them here, so they cannot drift apart:

* the sensors: detecting sonar and H-ADCP (:mod:`auvsim.onboard.sensors`), each on its own stream;
* the trackers: PMHT obstacle and vortex trackers whose models match the truth's (Eq. 7) and
  the sensors' noise;
* the forecast provider (:class:`planner.interfaces.ForecastProvider`): Kalman forecast for
  FCP/FEP, static snapshot for SCP/SEP and OCIP (``planner.forecast=auto``), or the truth;
* the path planner (:class:`planner.interfaces.PathPlanner`): :class:`DEPlanner` (the paper's
  DE over B-splines), or a user's class named by ``planner._target_`` (``module.Class``,
  ``module:Class``, or the name of an ``auvsim.planners`` entry point), constructed as
  ``target(cfg, rng)`` with the composed config and the planner's random stream;
* the planning chart: land grown by ``planner.safety_margin_m``;
* the current sensing (:class:`auvsim.onboard.current_sensing.CurrentSensing`, issue 11): the
  H-ADCP's scan model (vortex parameters or along-beam bins), the onboard mean-flow filter
  and the sensed-water map; the Kalman and static forecasts add its background current.

The planner's settings are those of :func:`auvsim.config.planner_settings.planner_settings` (every
``planner`` key: ``optimizer``, the testbed budgets, the DE strategy), the one mapping the
mission, the optimality command and the benchmarks share.

A test or a user can hand :class:`~auvsim.mission.loop.Mission` an :class:`Onboard` of their own
(``Mission(cfg, world, onboard=...)``) with any part replaced.
"""

from __future__ import annotations

import importlib
import math
from dataclasses import dataclass, fields, replace
from importlib.metadata import entry_points
from typing import TypeVar

import numpy as np
from omegaconf import DictConfig, OmegaConf

from auvsim.config import planner_settings as planner_config
from auvsim.onboard.current_sensing import CurrentSensing
from auvsim.onboard.interfaces import CurrentSensor, ObstacleSensor, Tracker
from auvsim.onboard.sensors import HADCP, HADCPSettings, Sonar, SonarSettings
from auvsim.world.truth import RandomStreams, TruthWorld
from planner.chart.grid import Chart
from planner.forecast.maps import ForecastMaps
from planner.forecast.providers import (
    ForecastSettings,
    kalman_forecast,
    oracle_forecast,
    static_snapshot,
)
from planner.interfaces import ForecastProvider, PathPlanner, PlanRequest
from planner.path.evaluate import EvaluatorSettings
from planner.planners import PlannerSettings, PlanResult, canonical_planner, plan_path
from planner.tracking.tracks import ObstacleTracker, TrackerSettings, VortexTracker

__all__ = [
    "FORECAST_OF",
    "DEPlanner",
    "KalmanForecast",
    "Onboard",
    "OracleForecast",
    "StaticSnapshot",
    "build_onboard",
    "forecast_settings",
    "imm_settings",
    "inflate_chart",
    "make_planner",
    "planner_settings",
]

#: Which forecast each planner plans against by default (``planner.forecast=auto``).
FORECAST_OF = {"ocip": "static", "scp": "static", "fcp": "kalman"}
#: A clutter density or variance of exactly 0 would make the PMHT likelihoods singular.
_TINY = 1e-12
_S = TypeVar("_S")
#: The entry-point group a package can register its planners under.
PLANNER_ENTRY_POINTS = "auvsim.planners"


# ---------------------------------------------------------------------- forecast providers
@dataclass(frozen=True)
class KalmanForecast:
    """FCP/FEP: the Kalman N-step prediction of every track (Eq. 20-24, no-fly disks Eq. 8).

    ``currents`` (optional) adds the non-vortex background the vehicle knows or has
    estimated (prior + mean flow with its trend); None: the vortices only.
    """

    settings: ForecastSettings
    currents: CurrentSensing | None = None

    def __call__(self, obstacle_tracks, vortex_tracks, t_s: float) -> ForecastMaps:
        bg = None if self.currents is None else self.currents.forecast_background(t_s)
        return kalman_forecast(obstacle_tracks, vortex_tracks, t_s, self.settings, background=bg)


@dataclass(frozen=True)
class StaticSnapshot:
    """SCP/SEP: the environment frozen as sensed at ``t_s`` (the background frozen too)."""

    settings: ForecastSettings
    currents: CurrentSensing | None = None

    def __call__(self, obstacle_tracks, vortex_tracks, t_s: float) -> ForecastMaps:
        bg = None if self.currents is None else self.currents.forecast_background(t_s, frozen=True)
        return static_snapshot(obstacle_tracks, vortex_tracks, t_s, self.settings, background=bg)


@dataclass(frozen=True)
class OracleForecast:
    """The truth (an ablation: what a perfect forecast gives); ignores the tracks."""

    world: TruthWorld
    settings: ForecastSettings

    def __call__(self, obstacle_tracks, vortex_tracks, t_s: float) -> ForecastMaps:
        w = self.world
        return oracle_forecast(w.current, w.obstacle_states, w.obstacle_radii, t_s, self.settings)


# ---------------------------------------------------------------------- the DE planner
@dataclass
class DEPlanner:
    """The paper's planner (Fig. 4): DE over B-splines on the forecast maps.

    The one place the mission calls :func:`planner.planners.plan_path`. ``ignore_current``
    makes it OCIP (the current taken as zero in the evaluation).
    """

    settings: PlannerSettings
    rng: np.random.Generator
    ignore_current: bool = False

    def plan(self, request: PlanRequest) -> PlanResult:
        return plan_path(
            request.start_xy,
            request.goal_xy,
            request.t_start_s,
            request.forecast,
            request.chart,
            request.bounds,
            self.settings,
            self.rng,
            warm_start=request.warm_start,
            ignore_current=self.ignore_current,
            seed_control_points=request.seed_control_points,
            start_heading_rad=request.start_heading_rad,
            lead_in_m=request.lead_in_m,
        )


# ---------------------------------------------------------------------- settings from cfg
def settings_from(cls: type[_S], section, **extra) -> _S:
    """The settings dataclass ``cls`` from the config keys of the same names, plus ``extra``.

    The config schema takes its keys and defaults from these dataclasses
    (``tests/auvsim/config/test_defaults.py``), so a key means the same thing in both.
    """
    names = {f.name for f in fields(cls)}  # type: ignore[arg-type]  # cls is a dataclass
    return cls(**{k: section[k] for k in section if k in names}, **extra)


def planner_settings(cfg: DictConfig, time_mode: str | None = None) -> PlannerSettings:
    """The planner's settings of the composed config:
    :func:`auvsim.config.planner_settings.planner_settings`
    on ``cfg.planner`` at the scenario's speed (optimizer, testbed budgets, DE, evaluator).

    ``time_mode`` overrides ``planner.time_mode`` (the optimality command's continuous mode).
    """
    return planner_config.planner_settings(
        cfg.planner, float(cfg.scenario.speed_mps), time_mode=time_mode
    )


def forecast_settings(cfg: DictConfig) -> ForecastSettings:
    """Forecast-map settings (T_s, N, η of Eq. 8, margins) from ``cfg.planner``."""
    return settings_from(
        ForecastSettings, cfg.planner, obstacle_radius_m=typical_obstacle_radius(cfg.scenario)
    )


def typical_obstacle_radius(sc) -> float:
    """The obstacle radius [m] the planner assumes (the sonar measures positions, not sizes)."""
    if sc.obstacles.explicit:
        return float(max(o.radius for o in sc.obstacles.explicit))
    return float(sc.obstacles.random.radius_m)


def inflate_chart(chart: Chart, margin_m: float) -> Chart:
    """The chart with land grown so that its water is at least ``margin_m`` [m] from land.

    :meth:`planner.chart.grid.Chart.with_margin` measures the gap between cells. (The earlier test
    ``clearance(centre) > margin`` on centre distances removed no cell at all for a margin
    below the cell size: with 5 m cells the 3 m margin did nothing, and paths near the
    optimum grazed cages.)
    """
    return chart.with_margin(margin_m)


# ---------------------------------------------------------------------- the builder
@dataclass
class Onboard:
    """The onboard components of one mission (any can be a stub with the same methods).

    Attributes:
        sonar, hadcp: the sensors (:mod:`auvsim.onboard.interfaces`).
        obstacle_tracker, vortex_tracker: their trackers.
        forecast: tracks -> forecast maps (:class:`planner.interfaces.ForecastProvider`).
        planner: plan requests -> plans (:class:`planner.interfaces.PathPlanner`).
        planning_chart: the chart the planner must keep clear of (land + margin).
        evaluator: Algorithm 1 settings the mission re-times the rest of its path with.
        currents: the H-ADCP's scan model, mean flow and sensed-water map (issue 11); None
            lets the mission build the default one around ``hadcp``.
    """

    sonar: ObstacleSensor
    hadcp: CurrentSensor
    obstacle_tracker: Tracker
    vortex_tracker: Tracker
    forecast: ForecastProvider
    planner: PathPlanner
    planning_chart: Chart
    evaluator: EvaluatorSettings
    currents: CurrentSensing | None = None


def forecast_kind(cfg: DictConfig) -> str:
    """``kalman | static | oracle``: ``planner.forecast``, or the mode's own when ``auto``."""
    kind = str(cfg.planner.forecast)
    return FORECAST_OF[canonical_planner(cfg.planner.name)] if kind == "auto" else kind


def make_forecast(
    cfg, world: TruthWorld, currents: CurrentSensing | None = None
) -> ForecastProvider:
    """The forecast provider of ``cfg.planner`` (see :func:`forecast_kind`); ``currents``
    supplies the background current of the Kalman and static forecasts."""
    settings = forecast_settings(cfg)
    kind = forecast_kind(cfg)
    if kind == "kalman":
        return KalmanForecast(settings, currents)
    if kind == "static":
        return StaticSnapshot(settings, currents)
    return OracleForecast(world, settings)


def load_planner_target(target: str):
    """``module.Name`` / ``module:Name`` / an ``auvsim.planners`` entry point -> the object.

    Raises:
        ValueError: one line naming the target, why it failed and the accepted forms.
    """
    accepted = "give module.Class, module:Class or an auvsim.planners entry point name"
    if ":" not in target and "." not in target:
        found = entry_points(group=PLANNER_ENTRY_POINTS, name=target)
        if not found:
            raise ValueError(f"planner._target_ {target!r}: no such entry point; {accepted}")
        return next(iter(found)).load()
    module, _, name = target.rpartition(":") if ":" in target else target.rpartition(".")
    try:
        obj = importlib.import_module(module)
        for part in name.split("."):
            obj = getattr(obj, part)
    except (ImportError, AttributeError, ValueError) as exc:
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ValueError(f"planner._target_ {target!r}: {reason}; {accepted}") from None
    if not callable(obj):
        raise ValueError(f"planner._target_ {target!r} is not callable; {accepted}")
    return obj


def make_planner(
    cfg: DictConfig, rng: np.random.Generator, time_mode: str | None = None
) -> PathPlanner:
    """The path planner of ``cfg.planner``: a user's ``_target_`` or :class:`DEPlanner`."""
    target = OmegaConf.select(cfg, "planner._target_", default=None)
    if target:
        planner = load_planner_target(str(target))(cfg, rng)
        if not isinstance(planner, PathPlanner):
            raise TypeError(f"planner._target_ {target!r} built {planner!r}, which has no plan()")
        return planner
    return DEPlanner(
        planner_settings(cfg, time_mode),
        rng,
        ignore_current=canonical_planner(cfg.planner.name) == "ocip",
    )


def _sensors(cfg: DictConfig, streams: RandomStreams) -> tuple[Sonar, HADCP]:
    """The sensors from their config sections (the keys are the settings' own names)."""
    sensors = cfg.scenario.sensors  # hadcp.presense_bearings is the mission's, not the sensor's
    sonar = Sonar(settings_from(SonarSettings, sensors.sonar), streams.generator("sonar"))
    hadcp = HADCP(settings_from(HADCPSettings, sensors.hadcp), streams.generator("hadcp"))
    return sonar, hadcp


def imm_settings(cfg: DictConfig):
    """The IMM's settings (issue 24) for a composed config: its Markov chain and turn-rate
    prior match the truth's obstacles (``scenario.obstacles``), its CT mode's turn-rate noise
    is ``tracker.imm_turn_rate_q``. Imports filterpy's side of the tracker."""
    from planner.tracking.imm import IMMSettings

    obs = cfg.scenario.obstacles
    low, high = (float(v) for v in obs.turn_rate_range_rad_s)
    return IMMSettings.for_turn_rates(
        low,
        high,
        float(obs.mean_straight_s),
        float(obs.mean_turn_s),
        float(cfg.tracker.imm_turn_rate_q),
    )


def _trackers(cfg: DictConfig, sonar: Sonar) -> tuple[Tracker, VortexTracker]:
    """PMHT trackers whose models match the truth (Eq. 7 intensities) and the sensors."""
    sc = cfg.scenario
    son, had = sc.sensors.sonar, sc.sensors.hadcp
    compiled_em = bool(cfg.tracker.get("compiled_em", False))  # the EM compiled (issue 26)
    obstacle_settings = TrackerSettings(
        q=float(sc.obstacles.q),
        measurement_std=(float(son.sigma_m), float(son.sigma_m)),
        p_detect=float(son.p_detect),
        clutter_density=max(sonar.settings.clutter_density, _TINY),
    )
    obstacle_tracker: Tracker
    if cfg.tracker.obstacle_model == "imm":  # issue 24; filterpy is imported only here
        from planner.tracking.imm import IMMObstacleTracker

        obstacle_tracker = IMMObstacleTracker(obstacle_settings, imm_settings(cfg))
    else:
        obstacle_tracker = ObstacleTracker(obstacle_settings, compiled=compiled_em)
    vortex_tracker = VortexTracker(
        replace(
            TrackerSettings.vortices(),
            q=float(sc.current.q_centre),
            random_walk_q=(float(sc.current.q_gamma), float(sc.current.q_delta)),
            measurement_std=tuple(
                math.sqrt(max(v, _TINY))
                for v in (had.centre_var_m2, had.centre_var_m2, had.gamma_var, had.delta_var)
            ),
        ),
        compiled=compiled_em,
    )
    return obstacle_tracker, vortex_tracker


def build_onboard(cfg: DictConfig, world: TruthWorld) -> Onboard:
    """All onboard components of a mission from the composed config and its truth world."""
    streams = RandomStreams(int(cfg.seed), cfg.env_seed)
    sonar, hadcp = _sensors(cfg, streams)
    # Issue 11: mean flow, beam model and sensed-water map (auvsim/onboard/current_sensing.py).
    currents = CurrentSensing(cfg, world, hadcp, streams)
    obstacle_tracker, vortex_tracker = _trackers(cfg, sonar)
    settings = planner_settings(cfg)
    return Onboard(
        sonar=sonar,
        hadcp=hadcp,
        obstacle_tracker=obstacle_tracker,
        vortex_tracker=vortex_tracker,
        forecast=make_forecast(cfg, world, currents),
        planner=make_planner(cfg, streams.generator("planner")),
        planning_chart=inflate_chart(world.chart, float(cfg.planner.safety_margin_m)),
        evaluator=settings.evaluator,
        currents=currents,
    )
