"""Tests that tell the paper's method from its baselines, with stub onboard components.

Each test replaces one part of the onboard stack (:class:`auvsim.onboard.builder.Onboard`) with a
stub that records what the mission hands it, so a test fails if

* FCP plans on anything but the Kalman forecast (SCP on anything but the static snapshot);
* a re-plan drops the warm start of Eq. 34 (the previous plan's population and costs);
* the trace trigger of Eq. 35 is ignored, or the sensors are not duty-cycled around it;
* the 30 s penalty of an emergency manoeuvre is not counted in the execution time.

The stub planner flies a straight line (no DE), so each mission costs about a second.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvsim.config.prepare import prepare
from auvsim.mission.loop import Mission
from auvsim.onboard.builder import build_onboard
from planner.interfaces import PathPlanner, PlanRequest, PlanResult

N_PATH = 101


class StraightPlanner:
    """A PathPlanner stub: the straight line to the goal; records every request.

    Each result carries a population of its own (its plan number in every gene), so a test can
    tell which plan a warm start came from.
    """

    def __init__(self, speed_mps: float = 1.0, control_points: int = 5) -> None:
        self.speed_mps = speed_mps
        self.genes = 2 * control_points
        self.requests: list[PlanRequest] = []
        self.results: list[PlanResult] = []

    def plan(self, request: PlanRequest) -> PlanResult:
        self.requests.append(request)
        a = np.asarray(request.start_xy, float)
        b = np.asarray(request.goal_xy, float)
        path = a + np.linspace(0.0, 1.0, N_PATH)[:, None] * (b - a)
        k = float(len(self.results))
        result = PlanResult(
            path=path,
            control_points=path[1:-1:20],
            expected_time_s=float(np.hypot(*(b - a))) / self.speed_mps,
            feasible=True,
            population=np.full((4, self.genes), k),
            costs=np.arange(4.0) + k,
            cpu_s=0.0,
            n_evaluations=0,
            message="straight line",
        )
        self.results.append(result)
        return result


class SpyTracker:
    """Wraps a tracker and records the time of every scan it is given."""

    def __init__(self, inner) -> None:
        self.inner = inner
        self.scan_times: list[float] = []

    @property
    def tracks(self):
        return self.inner.tracks

    def step(self, t_s, measurements, in_view=None, measurement_covs=None):
        self.scan_times.append(float(t_s))
        self.inner.step(t_s, measurements, in_view, measurement_covs=measurement_covs)


def _mission(overrides: list[str], planner: StraightPlanner | None = None):
    """A mission of ``overrides`` whose planner is the straight-line stub -> (mission, stub)."""
    cfg, world, _ = prepare(["mission.record=false", *overrides])
    onboard = build_onboard(cfg, world)
    onboard.planner = planner or StraightPlanner(float(cfg.scenario.speed_mps))
    return Mission(cfg, world, onboard=onboard), onboard.planner


def test_the_stub_planner_fits_the_protocol():
    assert isinstance(StraightPlanner(), PathPlanner)


# One obstacle drifting north at 0.5 m/s in sight of the sonar from the start, no current:
# the Kalman forecast moves its no-fly disk 0.5 m/s x 50 s per map; the snapshot holds it.
MOVING_OBSTACLE = [
    "scenario=open_water",
    "seed=0",
    "scenario.current.kind=none",
    "scenario.obstacles.explicit=[{x:300,y:60,vx:0,vy:0.5,radius:3}]",
    "mission.replan.mode=none",
]


@pytest.mark.parametrize(("planner", "expected_shift_m"), [("fcp", 250.0), ("scp", 0.0)])
def test_fcp_plans_on_the_kalman_forecast_and_scp_on_the_snapshot(planner, expected_shift_m):
    mission, stub = _mission([*MOVING_OBSTACLE, f"planner={planner}"])
    mission.run()
    forecast = stub.requests[0].forecast
    assert forecast.start_time_s == 0.0 and forecast.interval_s == 50.0
    assert forecast.n_obstacles == 1
    # Map 10 against map 0: Eq. 20-24 predict 10 x 50 s x (0, 0.5) m/s = (0, 250) m.
    shift = forecast.obstacle_xy[10, 0] - forecast.obstacle_xy[0, 0]
    np.testing.assert_allclose(shift, [0.0, expected_shift_m], atol=5.0)
    # Map 0 is the tracker's estimate of the truth at departure, (300, 60) m.
    np.testing.assert_allclose(forecast.obstacle_xy[0, 0], [300.0, 60.0], atol=3.0)


def test_every_replan_is_warm_started_from_the_previous_plan():
    mission, stub = _mission(
        [
            "scenario=open_water",
            "planner=fcp",
            "seed=0",
            "mission.replan.mode=interval",
            "mission.replan.interval_s=100",
            "mission.replan.sensing_s=10",
        ]
    )
    m = mission.run()
    assert m["reached_goal"] and m["replans"] >= 3
    assert stub.requests[0].warm_start is None  # departure: nothing to reuse
    for prev, req in zip(stub.results, stub.requests[1:], strict=False):
        population, costs = req.warm_start
        assert population is prev.population and costs is prev.costs  # Eq. 34
        # A re-plan leaves along the current heading and is seeded with the rest of the path.
        assert req.start_heading_rad is not None and req.seed_control_points.shape == (1, 5, 2)
    # The re-plans are due every 100 s after the previous one, after 10 s of re-sensing.
    np.testing.assert_allclose(np.diff([p["t_s"] for p in m["plans"]]), 110.0, atol=1.0)


def _trigger_mission(threshold_m2: float):
    mission, stub = _mission(
        [
            "scenario=open_water",
            "planner=fcp",
            "seed=0",
            "mission.replan.mode=trigger",
            f"mission.replan.trigger_trace_m2={threshold_m2}",
            "mission.replan.sensing_s=20",
        ]
    )
    spy = SpyTracker(mission.onboard.vortex_tracker)
    mission.onboard.vortex_tracker = spy
    return mission, stub, spy


def test_the_trace_trigger_replans_after_resensing_and_a_huge_threshold_never():
    mission, _, spy = _trigger_mission(30.0)
    m = mission.run()
    triggered = [p for p in m["plans"] if p["trigger"].startswith("trigger")]
    assert triggered, m["plans"]
    first = triggered[0]["t_s"]
    # Duty cycle: in flight the H-ADCP (period 10 s) is off until the trigger fires, then
    # scans for the 20 s of re-sensing before the re-plan.
    flight = np.array([t for t in spy.scan_times if 0.0 < t <= first])
    assert flight.size >= 2
    assert flight.min() >= first - 20.0 - 1e-9
    # With S beyond any covariance the trigger never fires: one plan, no scan in flight.
    quiet, _, quiet_spy = _trigger_mission(1e12)
    mq = quiet.run()
    assert mq["replans"] == 0 and [p["trigger"] for p in mq["plans"]] == ["departure"]
    assert max(quiet_spy.scan_times) < 0.0


@pytest.mark.parametrize("penalty_s", [30.0, 45.0])
def test_an_emergency_manoeuvre_costs_its_penalty(penalty_s):
    # The straight-line stub ignores the obstacle; it crosses the path as the vehicle gets
    # there, so only the online avoidance (Sec. 5.2) reacts: one manoeuvre, one penalty.
    mission, stub = _mission(
        [
            "scenario=open_water",
            "planner=fcp",
            "seed=0",
            "scenario.current.kind=none",
            "scenario.obstacles.explicit=[{x:275.6,y:97.4,vx:0,vy:0.5,radius:3}]",
            "scenario.obstacles.q=0",
            "mission.replan.mode=none",
            f"mission.emergency_penalty_s={penalty_s}",
        ]
    )
    m = mission.run()
    assert m["reached_goal"]
    assert m["emergency_maneuvers"] == 1
    assert m["penalty_time_s"] == penalty_s
    assert m["execution_time_s"] == pytest.approx(m["sim_time_s"] + penalty_s)
    assert [p["trigger"] for p in m["plans"]] == ["departure", "after_emergency"]
    # The obstacle came within the 2 m safety distance (that is what triggered it).
    assert m["min_obstacle_clearance_m"] <= 2.0
    # The re-plan after the manoeuvre starts where the vehicle is, not at the start.
    assert math.hypot(*(stub.requests[1].start_xy - np.array([50.0, 50.0]))) > 100.0
