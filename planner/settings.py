"""The settings of the planning pipeline, in a module light enough for the configuration.

Four settings classes live here instead of beside the code they configure:

* :class:`EvaluatorSettings` - Algorithm 1, a path's travel time (:mod:`planner.path.evaluate`);
* :class:`ForecastSettings` - the forecast-map series (:mod:`planner.forecast`);
* :class:`TestbedSettings` - the testbed optimiser's stages (:mod:`planner.search.testbed`);
* :class:`PlannerSettings` - :func:`planner.planners.plan_path`, which holds the other three;

with the names they accept (:data:`PLANNER_NAMES`, :data:`PLANNER_ALIASES`,
:data:`OPTIMIZERS`, :data:`TIME_MODES`, :data:`CURRENT_SAMPLES`, :data:`RADIUS_METHODS`).

Why a module of their own: those four modules load scipy and numba, while the configuration
schema (``auvsim/config/schema.py``) takes its defaults from these classes and must answer a bad
command-line override before any of that loads (``tests/test_import_cost.py``). This module
imports only the standard library, numpy and the other light settings modules
(:mod:`planner.search.de`, :mod:`planner.search.jade`, :mod:`planner.search.polish`), so
every default is written once, here, and the schema reads it. Each class is re-exported
from the module it configures, so ``from planner.path.evaluate import EvaluatorSettings``
and the like keep working.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from planner.intervals import check_intervals
from planner.search.de import DESettings
from planner.search.jade import JADESettings
from planner.search.polish import PolishSettings

__all__ = [
    "CURRENT_SAMPLES",
    "OPTIMIZERS",
    "PAPER_INFEASIBLE",
    "PAPER_INITS",
    "PLANNER_ALIASES",
    "PLANNER_NAMES",
    "RADIUS_METHODS",
    "TIME_MODES",
    "EvaluatorSettings",
    "ForecastSettings",
    "PlannerSettings",
    "TestbedSettings",
]

#: The planner modes of the paper (:mod:`planner.planners`).
PLANNER_NAMES = ("ocip", "scp", "fcp")
#: The paper's names of scp/fcp when obstacles are present (Section 5.2).
PLANNER_ALIASES = {"sep": "scp", "fep": "fcp"}
#: Search strategies over the same chromosome, objective and constraints: ``testbed``
#: (lattice route -> JADE -> polish, :mod:`planner.search.testbed`) and ``paper`` (Table 1 DE,
#: Eq. 13-15 with random initialisation and J = inf for infeasible paths, Eq. 31; its
#: additions are named options, :class:`PlannerSettings`).
OPTIMIZERS = ("testbed", "paper")
#: The paper optimiser's first generation: ``random`` (Sec. 3.1.2, Eq. 34 on a re-plan) or
#: ``seeded`` (also the straight line, the chart routes, the rest of the path).
PAPER_INITS = ("random", "seeded")
#: The paper optimiser's cost of an infeasible path: ``inf`` (Eq. 31) or ``graded``.
PAPER_INFEASIBLE = ("inf", "graded")
#: How Algorithm 1 takes the maps in time: the map in force (Eq. 28) or the exact time.
TIME_MODES = ("piecewise", "continuous")
#: Where on a segment Algorithm 1 samples the current.
CURRENT_SAMPLES = ("midpoint", "start")
#: The no-fly radius of Eq. 8 (:func:`planner.forecast.no_fly_radius`).
RADIUS_METHODS = ("exact", "conservative")


@dataclass(frozen=True)
class EvaluatorSettings:
    """Settings of Algorithm 1.

    Attributes:
        speed_mps: V_a, water-referenced cruise speed [m/s] (paper: 1 m/s).
        time_mode: ``"piecewise"`` (the paper: map in force, Eq. 28) or ``"continuous"``.
        current_sample: where on a segment the current is taken: ``"midpoint"`` or ``"start"``.
        check_no_fly: test the moving no-fly disks (False: current and chart only).
    """

    speed_mps: float = 1.0
    time_mode: str = "piecewise"
    current_sample: str = "midpoint"
    check_no_fly: bool = True

    #: Accepted intervals (the one table; the scenario's ``speed_mps`` is further capped by
    #: the hull's top speed, ``auvsim.config.validation``).
    RULES: ClassVar[dict[str, str]] = {"speed_mps": "(0, inf)"}

    def __post_init__(self) -> None:
        check_intervals(self, self.RULES, "evaluator")
        if self.time_mode not in TIME_MODES:
            raise ValueError(f"time_mode must be one of {TIME_MODES}; got {self.time_mode!r}")
        if self.current_sample not in CURRENT_SAMPLES:
            raise ValueError(
                f"current_sample must be one of {CURRENT_SAMPLES}; got {self.current_sample!r}"
            )

    @classmethod
    def paper(cls) -> EvaluatorSettings:
        """The paper's evaluator: 1 m/s, piecewise-constant maps."""
        return cls()

    @property
    def piecewise(self) -> bool:
        return self.time_mode == "piecewise"


@dataclass(frozen=True)
class ForecastSettings:
    """Forecast-map series.

    Attributes:
        interval_s: T_s, time between maps [s] (paper: the field is updated every 50 s).
        n_maps: N, number of maps (30 × 50 s = 1500 s of horizon).
        eta: tolerable collision probability η of Eq. 8.
        radius_method: ``"exact"`` or ``"conservative"`` (see
            :func:`planner.forecast.no_fly_radius`).
        obstacle_radius_m: radius of a tracked obstacle (the sonar gives points) [m]
            (5 m, as the truth world's default obstacles).
        safety_margin_m: AUV half-size + safety distance added to every disk [m]
            (the paper's Fig. 10 starts at a 2 m safety distance).
        max_uncertainty_radius_m: a track whose uncertainty radius R_η exceeds this in a map
            is left out of that map (its disk gets radius 0). A lost track (out of sonar reach,
            coasting) would otherwise grow a disk that covers the region and makes every path
            infeasible; beyond this size a prediction carries no usable position, and the
            online collision avoidance is what protects the vehicle. ``inf`` disables it.
    """

    interval_s: float = 50.0
    n_maps: int = 30
    eta: float = 0.01
    radius_method: str = "exact"
    obstacle_radius_m: float = 5.0
    safety_margin_m: float = 3.0
    max_uncertainty_radius_m: float = 150.0

    #: Accepted intervals (the one table: ``planner.interval_s`` etc. read it too).
    RULES: ClassVar[dict[str, str]] = {
        "interval_s": "(0, inf)",
        "n_maps": "int [1, 100000]",
        "eta": "(0, 1)",
        "obstacle_radius_m": "[0, inf)",
        "safety_margin_m": "[0, inf)",
        "max_uncertainty_radius_m": "(0, inf]",  # inf: never leave a track out
    }

    def __post_init__(self) -> None:
        check_intervals(self, self.RULES, "forecast")
        if self.radius_method not in RADIUS_METHODS:
            raise ValueError(
                f"radius_method must be 'exact' or 'conservative'; got {self.radius_method!r}"
            )

    @classmethod
    def paper(cls) -> ForecastSettings:
        return cls()

    def map_times(self, t0_s: float) -> np.ndarray:
        return float(t0_s) + self.interval_s * np.arange(self.n_maps)


@dataclass(frozen=True)
class TestbedSettings:
    """Settings of the testbed optimiser (:mod:`planner.search.testbed`).

    Attributes:
        lattice_spacing_m: node spacing h of the global stage's lattice [m].
        de: JADE's population and generations (the DE stage).
        polish: the local stage.
        n_polished: distinct best individuals of the final population that are polished.
        seed_spread_m: standard deviation of the Gaussian perturbations of the lattice seed
            in the first generation [m].
        perturbed_fraction: share of the first generation made of those perturbations (the
            rest, after the seeds and the warm start, is uniform in the region).
    """

    __test__ = False  # not a pytest test class despite its name

    lattice_spacing_m: float = 20.0
    de: JADESettings = field(default_factory=JADESettings)
    polish: PolishSettings = field(default_factory=PolishSettings)
    n_polished: int = 2
    seed_spread_m: float = 20.0
    perturbed_fraction: float = 0.4

    #: Accepted intervals (the one table: ``planner.lattice_spacing_m`` reads it too).
    RULES: ClassVar[dict[str, str]] = {
        "lattice_spacing_m": "(0, inf)",
        "n_polished": "int [0, 1000]",
        "seed_spread_m": "[0, inf)",
        "perturbed_fraction": "[0, 1]",
    }

    def __post_init__(self) -> None:
        check_intervals(self, self.RULES, "testbed")


@dataclass(frozen=True)
class PlannerSettings:
    """Settings of :func:`planner.planners.plan_path`.

    Attributes:
        optimizer: ``"testbed"`` (default: :mod:`planner.search.testbed`) or ``"paper"`` (the
            Table 1 DE of :mod:`planner.search.de`, for reproduction).
        de: DE parameters (Table 1) including r = ``de.control_points`` and λ =
            ``de.reuse_rate`` (both optimisers); population, iterations, F, K and the
            strategy are the paper optimiser's.
        testbed: the testbed optimiser's stages (lattice, JADE, polish).
        evaluator: Algorithm 1 settings (speed V_a, piecewise/continuous maps).
        n_path_samples: points per sampled path (n - 1 segments evaluated by Algorithm 1).
        spline_degree: B-spline degree (3 = cubic).
        oversampling: dense spline samples per path segment (arc-length table, curvature).
        r_min_m: minimum turning radius [m] (paper: 15 m).
        enforce_turn_radius: treat a tighter turn as infeasible (see :mod:`planner.planners`).
        paper_init: the paper optimiser's first generation, ``"random"`` (the paper) or
            ``"seeded"`` (with the seeds below and the rest of the path on a re-plan, as the
            testbed optimiser always does).
        paper_infeasible: the paper optimiser's cost of an infeasible path, ``"inf"`` (Eq. 31)
            or ``"graded"`` (``infeasible_offset_s`` + violation, as the testbed always does).
        seed_straight_line: put the straight start-goal path into the first generation.
        seed_chart_route: also seed control points along the shortest route through the
            chart's water cells (``planner.chart.geodesic``), when the chart has cells.
        infeasible_offset_s: cost offset of infeasible paths [s]; must exceed any feasible
            travel time (1e9 s is 30 years).
    """

    optimizer: str = "testbed"
    de: DESettings = field(default_factory=DESettings)
    testbed: TestbedSettings = field(default_factory=TestbedSettings)
    evaluator: EvaluatorSettings = field(default_factory=EvaluatorSettings)
    n_path_samples: int = 101
    spline_degree: int = 3
    oversampling: int = 4
    r_min_m: float = 15.0
    enforce_turn_radius: bool = True
    paper_init: str = "random"
    paper_infeasible: str = "inf"
    seed_straight_line: bool = True
    seed_chart_route: bool = True
    infeasible_offset_s: float = 1e9

    def __post_init__(self) -> None:
        if self.optimizer not in OPTIMIZERS:
            raise ValueError(f"optimizer must be one of {OPTIMIZERS}; got {self.optimizer!r}")
        if self.paper_init not in PAPER_INITS:
            raise ValueError(f"paper_init must be one of {PAPER_INITS}; got {self.paper_init!r}")
        if self.paper_infeasible not in PAPER_INFEASIBLE:
            raise ValueError(
                f"paper_infeasible must be one of {PAPER_INFEASIBLE}; got {self.paper_infeasible!r}"
            )
        if int(self.n_path_samples) != self.n_path_samples or self.n_path_samples < 2:
            raise ValueError(f"n_path_samples must be an integer >= 2; got {self.n_path_samples}")
        if self.spline_degree < 1:
            raise ValueError(f"spline_degree must be >= 1; got {self.spline_degree}")
        if self.oversampling < 1:
            raise ValueError(f"oversampling must be >= 1; got {self.oversampling}")
        if not self.r_min_m > 0:
            raise ValueError(f"r_min_m must be > 0; got {self.r_min_m}")
        if not self.infeasible_offset_s > 0:
            raise ValueError(f"infeasible_offset_s must be > 0; got {self.infeasible_offset_s}")

    @classmethod
    def paper(cls) -> PlannerSettings:
        """The paper's planner: Table 1 DE, 1 m/s, piecewise maps, R_min = 15 m."""
        return cls(optimizer="paper", de=DESettings.paper(), evaluator=EvaluatorSettings.paper())
