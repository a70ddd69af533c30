"""Re-planning rules (auvsim/mission/replanning.py), against hand values."""

from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from auvsim.mission.replanning import (
    LEAD_IN_M,
    PathRest,
    ReplanRule,
    keep_if_no_slower,
    replan_request,
)
from planner.chart.grid import Chart
from planner.currents.fields import UniformCurrent
from planner.forecast.providers import ForecastSettings, oracle_forecast
from planner.interfaces import PlanResult
from planner.path.evaluate import EvaluatorSettings


def test_the_rest_of_a_path_and_its_control_points():
    rest = PathRest(np.array([[0.0, 0.0], [100.0, 0.0], [100.0, 50.0]]))
    assert rest.length_m == 150.0
    ahead = rest.rest(40.0, np.array([40.0, 2.0]))
    np.testing.assert_allclose(ahead, [[40.0, 2.0], [100.0, 0.0], [100.0, 50.0]])
    assert rest.rest(149.5, np.zeros(2)) is None  # under a metre left: finished
    # Exactly at a vertex, the vertex is passed; before the start, every vertex is ahead.
    np.testing.assert_array_equal(rest.rest(100.0, np.ones(2)), [[1.0, 1.0], [100.0, 50.0]])
    np.testing.assert_array_equal(rest.rest(-3.0, np.ones(2))[1:], rest.path)
    pts = rest.control_points(30.0, 20.0, 3)  # evenly over arc 50..150: 75, 100, 125
    np.testing.assert_allclose(pts, [[[75.0, 0.0], [100.0, 0.0], [100.0, 25.0]]])


def _rule(mode: str, resense_due: bool = False, **over):
    rp = SimpleNamespace(max_replans=2, min_remaining_s=60.0, interval_s=100.0,
                         trigger_trace_m2=1e9)  # fmt: skip
    for k, v in over.items():
        setattr(rp, k, v)
    resense = SimpleNamespace(enabled=True, due=lambda *a: resense_due)
    return ReplanRule(mode, rp, resense, 100.0, 200.0)


def _due(rule, t_s, n_replans=0, arrival=1000.0):
    return rule.due(t_s, n_replans=n_replans, last_plan_t_s=0.0, expected_arrival_s=arrival,
                    rest=lambda: None, xy=np.zeros(2), obstacle_tracks=[], vortex_tracks=[],
                    coverage=None)  # fmt: skip


def test_the_rule_respects_its_mode_the_replan_cap_and_the_last_minute():
    assert not _due(_rule("none", resense_due=True), 500.0)
    assert _due(_rule("interval"), 100.0) and not _due(_rule("interval"), 99.0)
    assert not _due(_rule("interval"), 500.0, n_replans=2)  # max_replans reached
    assert not _due(_rule("interval"), 500.0, arrival=550.0)  # under 60 s to go
    assert _due(_rule("trigger", resense_due=True), 5.0)  # unexplored water ahead
    assert not _due(_rule("trigger"), 5.0)  # no track, nothing unexplored


@pytest.fixture
def request_in_a_current():
    """A request across open water in a uniform 0.5 m/s current along +x."""
    chart = Chart(np.ones((40, 40), bool), (0.0, 0.0), 5.0)
    forecast = oracle_forecast(UniformCurrent((0.5, 0.0)), lambda t: np.zeros((0, 4)),
                               np.zeros(0), 0.0, ForecastSettings(n_maps=4))  # fmt: skip
    return replan_request(xy=np.array([10.0, 100.0]), goal_xy=np.array([190.0, 100.0]), t_s=0.0,
                          forecast=forecast, planning_chart=chart, raw_chart=chart,
                          last_plan=None, heading_rad=0.0, seed_control_points=None)  # fmt: skip


def _result(expected_s: float) -> PlanResult:
    path = np.array([[10.0, 100.0], [100.0, 160.0], [190.0, 100.0]])
    return PlanResult(path=path, control_points=path[1:2], expected_time_s=expected_s,
                      feasible=True, population=None, costs=None, cpu_s=0.0, n_evaluations=0,
                      message="")  # fmt: skip


def test_the_rest_is_kept_exactly_when_it_is_no_slower(request_in_a_current):
    """Straight down-current the rest takes 180 m / 1.5 m/s = 120 s."""
    req = request_in_a_current
    ev = EvaluatorSettings(speed_mps=1.0)
    straight = np.array([[10.0, 100.0], [100.0, 100.0], [190.0, 100.0]])
    kept, trigger = keep_if_no_slower(_result(130.0), "trigger", straight, req, ev)
    assert trigger == "trigger:kept" and kept.expected_time_s == pytest.approx(120.0, rel=1e-3)
    np.testing.assert_array_equal(kept.path, straight)
    new, trigger = keep_if_no_slower(_result(110.0), "trigger", straight, req, ev)
    assert trigger == "trigger" and new.expected_time_s == 110.0
    evasive = straight[:2]  # does not end at the goal: never kept
    assert keep_if_no_slower(_result(500.0), "t", evasive, req, ev)[1] == "t"


def test_a_replan_request_warm_starts_and_leads_in(request_in_a_current):
    last = replace(_result(100.0), population=np.ones((4, 2)), costs=np.arange(4.0))
    req = replace(request_in_a_current)
    req2 = replan_request(xy=req.start_xy, goal_xy=req.goal_xy, t_s=5.0, forecast=req.forecast,
                          planning_chart=req.chart, raw_chart=req.chart, last_plan=last,
                          heading_rad=0.3, seed_control_points=None)  # fmt: skip
    assert req2.warm_start[0] is last.population and req2.warm_start[1] is last.costs  # Eq. 34
    assert req2.start_heading_rad == 0.3 and req2.lead_in_m == LEAD_IN_M
