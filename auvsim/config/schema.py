"""Structured configuration: the schema of scenarios, planners and missions, and its validation.

The YAML files in ``auvsim/conf`` are checked against these dataclasses by Hydra/OmegaConf
(unknown keys and wrong types are rejected), and :func:`validate` adds the semantic checks
(speed > 0, start and goal inside the region and on water, known planner and current kinds).
Every rejection is a :class:`ConfigError` with one line that names the bad value and what is
accepted; the CLI turns it into exit status 2 before anything is written.

Units are SI throughout: metres, seconds, m/s, m²/s (vortex strength), radians only where the
name says ``_rad`` (angles in configs are degrees, ``_deg``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, DictConfig

# One source of defaults: every default below is read from the settings dataclass of the
# component it configures, never written here (tests/auvsim/config/test_defaults.py compares every
# pair, so a literal that creeps back in, or a key mapped onto the wrong field, is caught).
# All of those classes live in light modules (no scipy, no numba: a bad override is answered
# before any simulator code loads, tests/test_import_cost.py): the sensors' in
# auvsim.onboard.sensors, DE's, JADE's and the polish's in their own planner modules, and
# those of the modules that load scipy/numba (evaluate, forecast, planners, testbed) in
# planner.settings. The names the planner accepts (planner names and aliases, optimisers,
# time modes, radius methods) come from there too.
from auvsim.config.scenario import (  # the scenario group, also reachable from here
    BackgroundSpec,
    CurrentConfig,
    GriddedSpec,
    HADCPConfig,
    LongRangeSpec,
    ObstacleGenerator,
    ObstaclesConfig,
    ObstacleSpec,
    ScenarioConfig,
    SensorsConfig,
    SonarConfig,
    StaticZone,
    TidalConstituentSpec,
    TideSpec,
    VortexGenerator,
    VortexSpec,
)
from auvsim.errors import ConfigError, first_line
from planner.search.de import BOUNDS_RULES, STRATEGIES, DESettings
from planner.search.jade import JADESettings
from planner.search.polish import PolishSettings
from planner.settings import (
    OPTIMIZERS,
    PAPER_INFEASIBLE,
    PAPER_INITS,
    PLANNER_ALIASES,
    PLANNER_NAMES,
    RADIUS_METHODS,
    TIME_MODES,
    EvaluatorSettings,
    ForecastSettings,
    PlannerSettings,
    TestbedSettings,
)

__all__ = [
    "AppConfig",
    "BackgroundSpec",
    "ConfigError",
    "CurrentConfig",
    "GriddedSpec",
    "HADCPConfig",
    "LongRangeSpec",
    "MissionConfig",
    "ObstacleGenerator",
    "ObstacleSpec",
    "ObstaclesConfig",
    "PlannerConfig",
    "ScenarioConfig",
    "SensorsConfig",
    "SonarConfig",
    "StaticZone",
    "TidalConstituentSpec",
    "TideSpec",
    "VortexGenerator",
    "VortexSpec",
    "compose",
    "known_scenarios",
    "validate",
]

CONF_DIR = Path(__file__).resolve().parent.parent / "conf"
CURRENT_KINDS = ("vortices", "uniform", "none")
REPLAN_MODES = ("none", "interval", "trigger")


# --------------------------------------------------------------------------- planner schema
@dataclass
class PlannerConfig:
    """DE planner (Table 1 defaults) and the forecast it plans against."""

    name: str = "fcp"
    # A user's path planner (auvsim.onboard.builder.make_planner): "module.Class",
    # "module:Class" or an `auvsim.planners` entry point, built as target(cfg, rng); None = the
    # built-in planner (planner.optimizer picks its search).
    _target_: str | None = None
    # What the planner plans against: auto (fcp -> kalman forecast maps; scp and ocip -> the
    # static snapshot), or kalman | static | oracle (the truth: an ablation, not onboard).
    forecast: str = "auto"
    # The search: testbed (lattice route -> JADE -> polish, planner/search/testbed.py) | paper (the
    # Table 1 DE below, Eq. 13-15, for reproduction).
    optimizer: str = PlannerSettings.optimizer
    lattice_spacing_m: float = TestbedSettings.lattice_spacing_m  # testbed: global-stage lattice h
    testbed_population: int = JADESettings.population  # testbed: JADE population
    testbed_iterations: int = JADESettings.iterations  # testbed: JADE generations
    # testbed: BFGS iterations per polished candidate (0 = off)
    polish_iterations: int = PolishSettings.iterations
    # DE mutation: paper (Eq. 13, base c_i) | rand1 (base random)
    strategy: str = DESettings.strategy
    population: int = DESettings.population
    iterations: int = DESettings.iterations
    scale_f: float = DESettings.scale_f
    crossover: float = DESettings.crossover
    control_points: int = DESettings.control_points
    reuse_rate: float = DESettings.reuse_rate  # λ of Eq. 34
    # The paper optimiser's additions, each off by default (planner/search/de.py, planners.py):
    # first generation random (Sec. 3.1.2) | seeded (straight line, chart routes, rest of path)
    paper_init: str = PlannerSettings.paper_init
    # cost of an infeasible path: inf (Eq. 31) | graded (offset + violation in metres)
    paper_infeasible: str = PlannerSettings.paper_infeasible
    paper_donor_gene: bool = DESettings.donor_gene  # one gene always from the donor (Eq. 14 +)
    paper_bounds: str = DESettings.bounds  # a trial gene outside the region: clip | bounce
    paper_exclude_parent: bool = DESettings.exclude_parent  # Eq. 13's p, q also != i
    # Algorithm 1 maps ("piecewise") or "continuous"
    time_mode: str = EvaluatorSettings.time_mode
    # The forecast maps:
    interval_s: float = ForecastSettings.interval_s  # T_s
    n_maps: int = ForecastSettings.n_maps
    eta: float = ForecastSettings.eta  # tolerable collision probability (Eq. 8)
    radius_method: str = ForecastSettings.radius_method
    safety_margin_m: float = ForecastSettings.safety_margin_m
    # A track whose uncertainty radius exceeds this is left out of the map (lost track).
    max_uncertainty_radius_m: float = ForecastSettings.max_uncertainty_radius_m


# --------------------------------------------------------------------------- mission schema
@dataclass
class ReplanConfig:
    mode: str = "auto"  # auto (= scenario.replanning ? trigger : none) | none | interval | trigger
    interval_s: float = 200.0
    trigger_trace_m2: float = 100.0  # S of Eq. 35 [m²], position block of P(k+i|k)
    max_replans: int = 10
    sensing_s: float = 20.0  # sensing on for this long before each re-plan (duty cycle)
    min_remaining_s: float = 100.0  # no re-plan when the plan expects to arrive sooner
    # Re-sensing for the unknown (auvsim/onboard/resense.py): auto = scenario.resense_unexplored.
    unexplored: str = "auto"  # auto | on | off
    unexplored_share: float = 0.25  # of the path ahead (H-ADCP range) outside sensed water
    max_interval_s: float = 300.0  # with unexplored on: re-sense and re-plan at least this often
    coverage_cell_m: float = 20.0


@dataclass
class MissionConfig:
    presense_s: float = 200.0  # pre-departure sensing: "several intervals" of T_s (Sec. 5.1)
    goal_radius_m: float = 2.0
    max_time_s: float = 3000.0
    safety_distance_m: float = 2.0  # online collision avoidance threshold
    emergency_penalty_s: float = 30.0
    physics_dt_s: float = 0.01
    control_dt_s: float = 0.1
    replan: ReplanConfig = field(default_factory=ReplanConfig)
    record: bool = True


@dataclass
class TrackerConfig:
    """The onboard obstacle tracker (issue 24): cv (the paper's Eq. 6-7 Kalman filter per
    track) | imm (filterpy's IMM of a CV and a coordinated-turn model, planner/tracking/imm.py,
    its Markov chain and turn-rate prior taken from scenario.obstacles)."""

    obstacle_model: str = "cv"
    # imm: random-walk intensity of the coordinated-turn mode's turn rate [rad/s^1.5], the
    # IMM's model-mismatch noise (planner.tracking.imm.DEFAULT_TURN_RATE_Q, calibrated for
    # consistent 50-200 s predictions on manoeuvring_obstacles; README).
    imm_turn_rate_q: float = 2e-3
    # PMHT's EM as one compiled loop (planner/tracking/pmht_kernel.py; issue 26): the same
    # weights to 1e-9, and so the same tracks unless two sources' weights tie that closely,
    # 1.8x faster tracking; numba compiles it once per install (about 5 s, in the first
    # mission that uses it). Off for auvsim.run and the experiments (the committed results
    # were made with the numpy EM, and a first run stays short); on in the Gymnasium env and
    # the dm_control suite, where throughput is the point.
    compiled_em: bool = False


OBSTACLE_MODELS = ("cv", "imm")


@dataclass
class AppConfig:
    scenario: ScenarioConfig = MISSING
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    mission: MissionConfig = field(default_factory=MissionConfig)
    tracker: TrackerConfig = field(default_factory=TrackerConfig)
    seed: int = 0
    env_seed: int | None = (
        None  # None = seed; a different value varies only the truth world's noise
    )
    quiet: bool = False  # no progress bar or summary table (the run directory is still printed)
    overwrite: bool = False  # allow writing into a run directory that already holds files
    viewer: bool = False  # open the Rerun viewer on the recording (never in CI)
    figures: bool = False  # draw map.png and timeline.png into the run directory (auvsim.figures)


def _register() -> None:
    cs = ConfigStore.instance()
    cs.store(name="app_schema", node=AppConfig)
    cs.store(group="scenario", name="scenario_schema", node=ScenarioConfig)
    cs.store(group="planner", name="planner_schema", node=PlannerConfig)


_register()


def known_scenarios() -> list[str]:
    return sorted(p.stem for p in (CONF_DIR / "scenario").glob("*.yaml"))


def known_planners() -> list[str]:
    return sorted(p.stem for p in (CONF_DIR / "planner").glob("*.yaml"))


def _explain_compose_error(exc: BaseException, overrides: list[str]) -> str:
    """Turn a Hydra/OmegaConf error into one actionable line."""
    msg = str(exc)
    cause = str(exc.__cause__ or "")
    first = first_line(exc)
    if "Could not find 'hydra/launcher/" in msg:
        name = msg.split("'hydra/launcher/", 1)[1].split("'", 1)[0]
        return (
            f"Hydra launcher {name!r} is not installed (pip install hydra-{name}-launcher); "
            "the basic launcher needs nothing"
        )
    if "Could not find" in msg or "MissingConfigException" in type(exc).__name__:
        for group, known in (("scenario", known_scenarios()), ("planner", known_planners())):
            if f"'{group}/" in msg or f"{group}=" in msg.split("\n")[0]:
                bad = [o.split("=", 1)[1] for o in overrides if o.startswith(f"{group}=")]
                return f"unknown {group} {bad[0] if bad else '?'!r}; known: {', '.join(known)}"
        return first
    full_key = next(
        (ln.split(":", 1)[1].strip() for ln in cause.splitlines() if "full_key:" in ln), ""
    )
    if "not in" in cause and full_key:
        return f"unknown config key {full_key!r} (see auvsim/config/schema.py for the schema)"
    if cause and full_key:
        text = f"wrong type for {full_key}: {first_line(Exception(cause))}"
        if "(int) is incompatible with type hint 'float'" in text:
            # OmegaConf converts a whole number to float in a flat list, not in a nested one
            text += "; write it as a decimal number (30.0, not 30)"
        return text
    return first


def compose(overrides: list[str] | None = None, *, with_hydra: bool = False) -> DictConfig:
    """Compose and validate the application config from Hydra-style overrides.

    >>> cfg = compose(["scenario=open_water", "planner=scp", "seed=7"])

    Raises:
        ConfigError: one line naming the problem and the accepted values.
    """
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    overrides = list(overrides or [])
    if not any(o.startswith("scenario=") for o in overrides):
        pass  # the default list picks luxi
    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
            cfg = hydra_compose(
                config_name="config", overrides=overrides, return_hydra_config=with_hydra
            )
    except Exception as exc:  # Hydra raises many types; all become one line
        raise ConfigError(_explain_compose_error(exc, overrides)) from None
    finally:
        GlobalHydra.instance().clear()
    validate(cfg)
    return cfg


def _check(cond: bool, message: str) -> None:
    if not cond:
        raise ConfigError(message)


def _check_long_range_route(lr) -> None:
    """Issue 27: the start/goal pairs of a long-range mission and the one it flies."""
    routes = [list(r) for r in lr.routes]
    for i, r in enumerate(routes):
        _check(
            len(r) == 4 and -90 <= r[1] <= 90 and -90 <= r[3] <= 90,
            f"scenario.long_range.routes[{i}] must be [start lon, start lat, goal lon, goal lat] "
            f"(deg, latitudes in [-90, 90]); got {r}",
        )
    _check(bool(routes), "scenario.long_range.routes is empty; give at least one start/goal pair")
    accepted = f"0..{len(routes) - 1}"
    _check(
        int(lr.route) < len(routes),
        f"scenario.long_range.route {int(lr.route)} is not a route; accepted: {accepted}",
    )


def _check_obstacle_motion(obs) -> None:
    """Issue 24: the obstacles' motion model and its turn-rate range."""
    motions = ("cv", "ct", "switching")  # auvsim.world.obstacle_motion.MOTIONS
    _check(
        obs.motion in motions,
        f"scenario.obstacles.motion {obs.motion!r} unknown; accepted: {', '.join(motions)}",
    )
    rr = list(obs.turn_rate_range_rad_s)
    _check(
        len(rr) == 2 and rr[0] <= rr[1],
        f"scenario.obstacles.turn_rate_range_rad_s must be [low, high] with low <= high; got {rr}",
    )


def validate(cfg: DictConfig) -> None:
    """Semantic checks beyond the schema's types. Raises :class:`ConfigError` (one line).

    Every number is checked first (finite, its interval: ``auvsim.config.validation``), then the
    names and kinds below, then the relations between keys and the memory estimate.
    """
    from auvsim.config import validation as validation

    validation.check_numbers(cfg)
    sc = cfg.scenario
    _check(len(sc.region) == 2, f"scenario.region must be [width, height]; got {list(sc.region)}")
    # Intervals (positive sizes, finite coordinates, ...) were checked by check_numbers
    # above, from the one rule table; here only what an interval cannot say.
    w, h = float(sc.region[0]), float(sc.region[1])
    for name in ("start", "goal"):
        p = list(sc[name])
        _check(len(p) == 2, f"scenario.{name} must be [x, y]; got {p}")
        _check(
            0 <= p[0] <= w and 0 <= p[1] <= h,
            f"scenario.{name} {p} is outside the region [0, {w:g}] x [0, {h:g}]",
        )
    cur = sc.current
    _check(
        cur.kind in CURRENT_KINDS + (None,),
        f"scenario.current.kind {cur.kind!r} unknown; accepted: {', '.join(CURRENT_KINDS)}",
    )
    from auvsim.world.current_parts import validate_current_parts

    validate_current_parts(cfg, ConfigError)
    if cur.kind == "uniform":
        _check(len(cur.velocity) == 2, "scenario.current.velocity must be [u, v] (m/s)")
        _check(
            math.hypot(*cur.velocity) < sc.speed_mps,
            f"uniform current {list(cur.velocity)} is not slower than the vehicle "
            f"({sc.speed_mps} m/s): no path can make progress against it",
        )
    if cur.kind in ("vortices", None) and not cur.vortices:
        g = cur.random
        for name in ("gamma_range", "delta_range"):
            r = list(g[name])
            _check(
                len(r) == 2 and r[0] <= r[1],
                f"scenario.current.random.{name} must be [lo, hi] with lo <= hi; got {r}",
            )
    _check_obstacle_motion(sc.obstacles)
    _check_long_range_route(sc.long_range)
    _check(
        cfg.tracker.obstacle_model in OBSTACLE_MODELS,
        f"tracker.obstacle_model {cfg.tracker.obstacle_model!r} unknown; accepted: "
        f"{', '.join(OBSTACLE_MODELS)}",
    )

    pl = cfg.planner
    names = PLANNER_NAMES + tuple(PLANNER_ALIASES)
    _check(pl.name in names, f"planner.name {pl.name!r} unknown; accepted: {', '.join(names)}")
    _check(
        pl.forecast in ("auto", "kalman", "static", "oracle"),
        f"planner.forecast {pl.forecast!r} unknown; accepted: auto, kalman, static, oracle",
    )
    _check(
        pl.strategy in STRATEGIES,
        f"planner.strategy {pl.strategy!r} unknown; accepted: {', '.join(STRATEGIES)}",
    )
    _check(
        pl.optimizer in OPTIMIZERS,
        f"planner.optimizer {pl.optimizer!r} unknown; accepted: {', '.join(OPTIMIZERS)}",
    )
    for key, accepted in (
        ("paper_init", PAPER_INITS),
        ("paper_infeasible", PAPER_INFEASIBLE),
        ("paper_bounds", BOUNDS_RULES),
    ):
        _check(
            pl[key] in accepted,
            f"planner.{key} {pl[key]!r} unknown; accepted: {', '.join(accepted)}",
        )
    _check(
        pl.strategy != "rand1" or pl.population >= 4,
        f"planner.population must be >= 4 with planner.strategy=rand1; got {pl.population}",
    )
    _check(
        pl.time_mode in TIME_MODES,
        f"planner.time_mode {pl.time_mode!r} unknown; accepted: {', '.join(TIME_MODES)}",
    )
    _check(
        pl.radius_method in RADIUS_METHODS,
        f"planner.radius_method {pl.radius_method!r} unknown; "
        f"accepted: {', '.join(RADIUS_METHODS)}",
    )
    ms = cfg.mission
    _check(
        ms.replan.mode in REPLAN_MODES + ("auto",),
        f"mission.replan.mode {ms.replan.mode!r} unknown; "
        f"accepted: auto, {', '.join(REPLAN_MODES)}",
    )
    validation.check_relations(cfg)
    validation.check_memory(cfg)


def numeric_keys() -> list[str]:
    """Dotted patterns of every numeric key of the schema (``[*]`` for list items): the keys
    that :data:`auvsim.config.validation.NUMERIC_RULES` must give an interval."""
    from auvsim.config import validation

    keys = validation.numeric_schema_keys(AppConfig)
    return keys + validation.numeric_schema_keys(ScenarioConfig, "scenario")
