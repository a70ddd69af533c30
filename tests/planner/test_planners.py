"""Tests of planner.planners: modes, Zermelo closed forms, infeasibility handling."""

import numpy as np
import pytest

from planner.chart.grid import Chart
from planner.currents.fields import UniformCurrent, ZeroCurrent
from planner.forecast.maps import ForecastMaps
from planner.path.evaluate import path_travel_times
from planner.planners import (
    PLANNER_NAMES,
    PlannerSettings,
    canonical_planner,
    ignores_current,
    plan_path,
)
from planner.search.de import DESettings

A, B = (50.0, 50.0), (450.0, 400.0)
REGION = ((0.0, 0.0), (500.0, 500.0))


def zermelo_uniform(c, a, b, f=1.0):
    c, d = np.asarray(c), np.subtract(b, a)
    k = f * f - c @ c
    return (-(c @ d) + np.sqrt((c @ d) ** 2 + k * (d @ d))) / k


def test_names_and_aliases():
    assert PLANNER_NAMES == ("ocip", "scp", "fcp")
    assert [canonical_planner(n) for n in ("OCIP", "sep", "fep", "scp", "fcp")] == [
        "ocip", "scp", "fcp", "scp", "fcp",
    ]  # fmt: skip
    assert ignores_current("ocip") and not ignores_current("fep")
    with pytest.raises(ValueError, match="ocip, scp, fcp, sep, fep"):
        canonical_planner("astar")


def test_fcp_uniform_current_within_half_percent_of_zermelo():
    c = (0.5, -0.3)
    fm = ForecastMaps.without_obstacles(UniformCurrent(c))
    closed = zermelo_uniform(c, A, B)
    assert closed == pytest.approx(525.948, abs=1e-3)
    res = plan_path(A, B, 0.0, fm, None, REGION, PlannerSettings.paper(), np.random.default_rng(0))
    assert res.feasible and res.expected_time_s == pytest.approx(closed, rel=0.005)
    assert res.expected_time_s >= closed * (1 - 1e-9)  # nothing beats the optimum
    assert res.population.shape == (50, 10) and res.costs.shape == (50,)
    assert res.n_evaluations == 50 * 101 and res.cpu_s > 0
    np.testing.assert_array_equal(res.path[0], A)
    np.testing.assert_array_equal(res.path[-1], B)


def test_ocip_zero_current_within_half_percent_of_the_straight_line():
    # OCIP ignores the (here strong) current: its expected time is the still-water one.
    fm = ForecastMaps.without_obstacles(UniformCurrent((0.5, -0.3)))
    res = plan_path(
        A, B, 0.0, fm, None, REGION, PlannerSettings.paper(), np.random.default_rng(1),
        ignore_current=True,
    )  # fmt: skip
    ab = np.asarray(B, float) - np.asarray(A, float)
    length = float(np.hypot(*ab))
    assert res.feasible and res.expected_time_s == pytest.approx(length / 1.0, rel=0.005)
    # The current it ignored is really there: on the maps the same straight path takes the
    # closed-form time of a uniform current, L / (c.d + sqrt(V² - (c x d)²)).
    d, c = ab / length, np.array([0.5, -0.3])
    ground = c @ d + np.sqrt(1.0 - (c[0] * d[1] - c[1] * d[0]) ** 2)
    truth = path_travel_times(res.path[None], 0.0, fm, None, PlannerSettings.paper().evaluator)
    assert truth[0] == pytest.approx(length / ground, rel=0.005)


def test_without_the_straight_seed_de_still_finds_a_near_optimal_path():
    fm = ForecastMaps.without_obstacles(ZeroCurrent())
    s = PlannerSettings(optimizer="paper", seed_straight_line=False)
    times = [
        plan_path(A, B, 0.0, fm, None, REGION, s, np.random.default_rng(k)).expected_time_s
        for k in range(3)
    ]
    # The paper's operator with random initialisation: within 10 % of 531.5 s.
    assert np.all(np.array(times) < 531.507 * 1.10) and np.all(np.array(times) >= 531.5)


def test_mostly_infeasible_start_converges_through_a_gap():
    # A wall across the region at y in [240, 260] with one 40 m gap at x in [400, 440]:
    # nearly all random initial paths cross it, yet DE must find a feasible path.
    water = np.ones((100, 100), bool)
    water[48:52, :] = False
    water[48:52, 80:88] = True
    chart = Chart(water, (0.0, 0.0), 5.0)
    fm = ForecastMaps.without_obstacles(ZeroCurrent())
    s = PlannerSettings(optimizer="paper", seed_straight_line=False)
    res = plan_path(A, B, 0.0, fm, chart, REGION, s, np.random.default_rng(2))
    assert res.history[0] > s.infeasible_offset_s  # the first generation had no feasible path
    assert res.feasible and np.isfinite(res.expected_time_s)
    assert bool(chart.path_free(res.path))
    assert res.min_radius_m >= 15.0  # the kinematic constraint is enforced
    # Through the gap it is longer than the straight line: at least A-gap-B.
    assert res.expected_time_s > np.hypot(370, 200) + np.hypot(30, 150)


def test_no_feasible_path_is_reported_not_raised():
    water = np.ones((100, 100), bool)
    water[70:90, 80:100] = False  # the goal (450, 400) is on land
    chart = Chart(water, (0.0, 0.0), 5.0)
    fm = ForecastMaps.without_obstacles(ZeroCurrent())
    s = PlannerSettings(de=DESettings(iterations=10))
    res = plan_path(A, B, 0.0, fm, chart, REGION, s, np.random.default_rng(3))
    assert not res.feasible and np.isinf(res.expected_time_s)
    assert "no feasible path" in res.message and res.violation_m > 0


def test_same_seed_same_plan_and_warm_start():
    fm = ForecastMaps.without_obstacles(UniformCurrent((0.2, 0.1)))
    s = PlannerSettings.paper()
    a = plan_path(A, B, 0.0, fm, None, REGION, s, np.random.default_rng(9))
    b = plan_path(A, B, 0.0, fm, None, REGION, s, np.random.default_rng(9))
    np.testing.assert_array_equal(a.path, b.path)
    assert a.expected_time_s == b.expected_time_s
    # Re-plan from a point on the way with the previous population (Eq. 34).
    mid = tuple(a.path[30])
    w = plan_path(mid, B, 200.0, fm, None, REGION, s, np.random.default_rng(10),
                  warm_start=(a.population, a.costs))  # fmt: skip
    closed = zermelo_uniform((0.2, 0.1), mid, B)
    assert w.feasible and w.expected_time_s == pytest.approx(closed, rel=0.005)


def test_moving_disk_on_the_straight_line_is_avoided():
    # A disk sitting on the straight line at the time the vehicle would pass it.
    n = 30
    t = np.arange(n) * 50.0
    centre = np.array([250.0, 225.0])  # on the line A-B, reached at ~ 265 s
    fm = ForecastMaps(
        ZeroCurrent(), 0.0, 50.0, np.broadcast_to(centre, (n, 1, 2)).copy(),
        np.zeros((n, 1, 2)), np.where((t >= 150) & (t <= 400), 30.0, 0.0)[:, None],
    )  # fmt: skip
    res = plan_path(A, B, 0.0, fm, None, REGION, PlannerSettings(), np.random.default_rng(4))
    assert res.feasible and res.expected_time_s > 531.6
    assert res.expected_time_s < 531.507 * 1.05


def test_bad_inputs():
    fm = ForecastMaps.without_obstacles(ZeroCurrent())
    with pytest.raises(ValueError, match="bounds"):
        plan_path(A, B, 0.0, fm, None, ((0, 0), (0, 1)), PlannerSettings(), np.random.default_rng())
    with pytest.raises(ValueError, match="start_xy"):
        plan_path((np.nan, 0), B, 0.0, fm, None, REGION, PlannerSettings(), np.random.default_rng())
    with pytest.raises(ValueError, match="n_path_samples"):
        PlannerSettings(n_path_samples=1)
