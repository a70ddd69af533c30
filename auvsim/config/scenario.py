"""The scenario group's schema: the world, its current, obstacles, sensors and long-range mode.

Dataclasses that Hydra/OmegaConf check ``auvsim/conf/scenario/*.yaml`` against (unknown keys
and wrong types are rejected); :mod:`auvsim.config.schema` puts them under ``scenario`` of the
application's config and re-exports them. Defaults come from the settings dataclasses of the
components they configure (``tests/auvsim/config/test_defaults.py``). SI units throughout.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from omegaconf import MISSING

from auvsim.onboard.sensors import HADCPSettings, SonarSettings
from planner.settings import EvaluatorSettings

__all__ = [
    "BackgroundSpec",
    "CurrentConfig",
    "GriddedSpec",
    "HADCPConfig",
    "LongRangeSpec",
    "ObstacleGenerator",
    "ObstacleSpec",
    "ObstaclesConfig",
    "ScenarioConfig",
    "SensorsConfig",
    "SonarConfig",
    "StaticZone",
    "TidalConstituentSpec",
    "TideSpec",
    "VortexGenerator",
    "VortexSpec",
]


@dataclass
class VortexSpec:
    """One vortex of an explicit list: centre (m), drift (m/s), strength Γ (m²/s), radius δ (m)."""

    x: float = MISSING
    y: float = MISSING
    vx: float = 0.0
    vy: float = 0.0
    gamma: float = MISSING
    delta: float = MISSING


@dataclass
class VortexGenerator:
    """Random vortices (paper Sec. 5: four vortices, 0.1 m/s drift, current below 0.6 m/s)."""

    count: int = 4
    gamma_range: list[float] = field(default_factory=lambda: [150.0, 300.0])  # |Γ| m²/s
    delta_range: list[float] = field(default_factory=lambda: [40.0, 80.0])  # m
    drift_speed_mps: float = 0.1
    speed_cap_mps: float = 0.6
    # Centres are drawn in the region shrunk by this margin on every side (m).
    margin_m: float = 50.0
    # Eddies in a tidal stream are carried by it: add the tide's velocity at each centre at
    # departure to the drawn drift (issue 11; needs the `tide` part).
    drift_with_tide: bool = False
    # Vortices on the route (issue 23): the first len(route_fractions) of the `count` vortices
    # are centred on the straight start-goal line at these fractions of its length, shifted
    # sideways by a uniform draw in [-route_offset_m, route_offset_m] (m); [] = none.
    route_fractions: list[float] = field(default_factory=list)
    route_offset_m: float = 0.0


@dataclass
class BackgroundSpec:
    """Background flow linear in space: ``velocity + gradient (p - origin)`` (m/s, 1/s, m)."""

    velocity: list[float] = field(default_factory=lambda: [0.0, 0.0])
    gradient: list[list[float]] = field(default_factory=lambda: [[0.0, 0.0], [0.0, 0.0]])
    origin: list[float] = field(default_factory=lambda: [0.0, 0.0])


@dataclass
class TidalConstituentSpec:
    """One tidal harmonic ``A cos(ω t - φ)`` flowing toward ``direction_deg`` (ENU, from east)."""

    name: str = "M2"  # M2, S2, N2, K2, K1, O1 take their period from the name
    amplitude_mps: float = MISSING
    direction_deg: float = 0.0
    phase_deg: float = 0.0
    period_h: float | None = None  # overrides the named period


@dataclass
class TideSpec:
    constituents: list[TidalConstituentSpec] = field(default_factory=list)
    shape: str = "uniform"  # uniform | coast (s = min(1, distance to land / coast_width_m))
    coast_width_m: float = 200.0
    onboard: bool = False  # the vehicle carries this tide table (else it must estimate it)


@dataclass
class GriddedSpec:
    """An ocean-model forecast in a CF netCDF file (the rules: planner/currents/gridded.py)."""

    file: str = ""  # absolute, or relative to the working directory or the repository
    start_time: str | None = None  # ISO date-time of mission t = 0; None = the file's first
    onboard: bool = True  # the vehicle carries this forecast as its prior


@dataclass
class CurrentConfig:
    """The true current: a sum of parts (vortices, background, tide, gridded).

    ``parts`` lists them; unset, ``kind`` chooses the classic single part (vortices, a
    uniform ``velocity``, or none). See auvsim/world/current_parts.py.
    """

    kind: str | None = None  # vortices (default) | uniform | none; only when parts is unset
    parts: list[str] | None = None  # any of: vortices, background, tide, gridded
    velocity: list[float] = field(default_factory=lambda: [0.0, 0.0])  # kind=uniform, m/s
    background: BackgroundSpec = field(default_factory=BackgroundSpec)
    tide: TideSpec = field(default_factory=TideSpec)
    gridded: GriddedSpec = field(default_factory=GriddedSpec)
    vortices: list[VortexSpec] | None = None  # explicit list; None = draw `random`
    random: VortexGenerator = field(default_factory=VortexGenerator)
    # Process noise of the vortex states (Eq. 11 with Q of Eq. 7): q [m/s^1.5] on the centres,
    # random-walk intensities [unit/sqrt(s)] on strength and radius.
    q_centre: float = 5e-4
    q_gamma: float = 0.05
    q_delta: float = 0.01
    truth_dt_s: float = 1.0


@dataclass
class ObstacleSpec:
    """One moving obstacle: position (m), velocity (m/s), radius (m)."""

    x: float = MISSING
    y: float = MISSING
    vx: float = 0.0
    vy: float = 0.0
    radius: float = 5.0
    # motion=ct: this obstacle's turn rate [rad/s] (> 0 counter-clockwise); None = drawn.
    turn_rate_rad_s: float | None = None


@dataclass
class ObstacleGenerator:
    """Random CV obstacles: one per entry of `speeds_mps`, headings uniform."""

    speeds_mps: list[float] = field(default_factory=list)
    radius_m: float = 5.0
    # Box [xmin, ymin, xmax, ymax] the initial positions are drawn from (m); empty = region.
    spawn_box: list[float] = field(default_factory=list)
    min_distance_to_start_m: float = 80.0


@dataclass
class ObstaclesConfig:
    explicit: list[ObstacleSpec] | None = None
    random: ObstacleGenerator = field(default_factory=ObstacleGenerator)
    q: float = 3e-4  # Eq. 7 process-noise intensity q [m/s^1.5] (CV "in a period", Sec. 2.2)
    truth_dt_s: float = 1.0
    # Issue 24 (auvsim/world/obstacle_motion.py): cv (the paper's) | ct (a constant turn per
    # obstacle) | switching (a Markov chain of straight runs and turns).
    motion: str = "cv"
    turn_rate_range_rad_s: list[float] = field(default_factory=lambda: [0.005, 0.02])
    mean_straight_s: float = 150.0  # switching: mean sojourn of a straight run [s]
    mean_turn_s: float = 100.0  # switching: mean sojourn of a turn [s]


@dataclass
class StaticZone:
    """A static no-fly disk (marked on the chart like land)."""

    x: float = MISSING
    y: float = MISSING
    radius: float = MISSING


@dataclass
class SonarConfig:
    """The sonar's settings by name (auvsim.onboard.sensors.SonarSettings gives the defaults)."""

    range_m: float = SonarSettings.range_m
    fov_deg: float = SonarSettings.fov_deg
    p_detect: float = SonarSettings.p_detect
    clutter_rate: float = SonarSettings.clutter_rate  # mean false alarms per scan
    sigma_m: float = SonarSettings.sigma_m
    period_s: float = SonarSettings.period_s


@dataclass
class HADCPConfig:
    """H-ADCP as a vortex-parameter sensor; noise as variances (paper 5.1: N(0,1), (0,0.5))."""

    range_m: float = HADCPSettings.range_m  # look-ahead beam length
    # a vortex is sensed when its centre is within this x δ of the beam
    influence_factor: float = HADCPSettings.influence_factor
    p_detect: float = HADCPSettings.p_detect
    centre_var_m2: float = HADCPSettings.centre_var_m2
    gamma_var: float = HADCPSettings.gamma_var
    delta_var: float = HADCPSettings.delta_var
    period_s: float = HADCPSettings.period_s
    # Pre-departure sensing sweeps the beam over this many bearings (the vehicle turns on the spot).
    presense_bearings: int = 36
    # parameters: the paper's vortex-parameter sensor; beams: along-beam velocity bins fitted
    # by planner/tracking/beam_estimator.py (see auvsim/onboard/sensors.py).
    model: str = HADCPSettings.model
    # Noise of the mean water velocity the parameter sensor reports besides the vortices (m/s).
    background_std_mps: float = HADCPSettings.background_std_mps
    beam_angles_deg: list[float] = field(
        default_factory=lambda: list(HADCPSettings.beam_angles_deg)
    )
    cell_size_m: float = HADCPSettings.cell_size_m
    n_cells: int = HADCPSettings.n_cells
    blanking_m: float = HADCPSettings.blanking_m
    cell_noise_mps: float = HADCPSettings.cell_noise_mps  # per-cell Doppler noise (1 sigma)
    # error of the own velocity removed from the bins
    nav_velocity_sigma_mps: float = HADCPSettings.nav_velocity_sigma_mps
    # estimate the background onboard: auto (= non-vortex parts) | on | off
    mean_flow: str = HADCPSettings.mean_flow


@dataclass
class SensorsConfig:
    sonar: SonarConfig = field(default_factory=SonarConfig)
    hadcp: HADCPConfig = field(default_factory=HADCPConfig)


@dataclass
class LongRangeSpec:
    """A long-range mission through daily altimetry maps (issue 27, auvsim/mission/long_range.py).

    The seed is the departure day (index into the file's maps); t = 0 is that day's map time.
    """

    enabled: bool = False
    file: str = ""  # L4 altimetry netCDF with adt; absolute, or relative to the repository
    origin_lonlat: list[float] = field(default_factory=lambda: [4.0, 37.3])  # region's SW corner
    # Start/goal pairs [start lon, start lat, goal lon, goal lat] (deg); the mission flies
    # routes[route] (``route``: an experiment's grid axis over the pairs).
    routes: list[list[float]] = field(default_factory=lambda: [[4.25, 37.5, 6.0, 38.5]])
    route: int = 0
    grid_spacing_m: float = 5000.0  # tangent-plane grid of the maps
    margin_m: float = 40000.0  # maps beyond the region (eddies near its edge are fitted whole)
    latency_days: int = 1  # NRT: the map of day d is known on day d + latency
    history_days: int = 6  # maps the FCP tracker has seen before departure
    max_days: float = 8.0  # give up after this long
    step_s: float = 30.0  # crab model step (auvsim/vehicle/long_range.py)
    lookahead_m: float = 500.0  # its LOS lookahead
    goal_radius_m: float = 1000.0
    interval_s: float = 3600.0  # T_s of the forecast maps
    n_maps: int = 192  # N (N T_s = the planning horizon)
    lattice_spacing_m: float = 2000.0  # the testbed optimiser's lattice h


@dataclass
class ScenarioConfig:
    """A world: region, chart, start/goal, vehicle speed, current, obstacles, sensors."""

    name: str = MISSING
    description: str = ""
    region: list[float] = field(default_factory=lambda: [500.0, 500.0])  # width, height (m)
    chart: str | None = None  # None, "luxi", or a path to .geojson/.png/.npy
    chart_resolution_m: float = 5.0
    chart_origin_lonlat: list[float] | None = None  # (lon, lat) of the SW corner, GeoJSON charts
    start: list[float] = field(default_factory=lambda: [50.0, 50.0])
    goal: list[float] = field(default_factory=lambda: [450.0, 400.0])
    speed_mps: float = EvaluatorSettings.speed_mps  # water-referenced cruise speed V_a
    current: CurrentConfig = field(default_factory=CurrentConfig)
    obstacles: ObstaclesConfig = field(default_factory=ObstaclesConfig)
    static_zones: list[StaticZone] = field(default_factory=list)
    sensors: SensorsConfig = field(default_factory=SensorsConfig)
    replanning: bool = False  # the paper's scenario uses re-planning by default
    resense_unexplored: bool = False  # re-sense when the path ahead leaves the sensed water
    long_range: LongRangeSpec = field(default_factory=LongRangeSpec)  # issue 27
