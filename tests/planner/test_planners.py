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


#: The paper optimiser with the testbed's seeds (straight line, chart routes): the tests of
#: closed-form optima below are tests of the evaluator and the spline, not of random search.
SEEDED_PAPER = PlannerSettings(optimizer="paper", paper_init="seeded")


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
    res = plan_path(A, B, 0.0, fm, None, REGION, SEEDED_PAPER, np.random.default_rng(0))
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
        A, B, 0.0, fm, None, REGION, SEEDED_PAPER, np.random.default_rng(1),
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
    s = PlannerSettings.paper()  # random initialisation (Sec. 3.1.2): no straight line
    assert s.paper_init == "random" and s.paper_infeasible == "inf"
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
    s = PlannerSettings(optimizer="paper", paper_infeasible="graded")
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
    s = SEEDED_PAPER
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


def test_paper_optimiser_initialises_at_random_unless_seeded():
    # Generation 0 only (iterations=0): seeded, the best individual is the straight line
    # (531.507 s in still water); at random (Sec. 3.1.2) no individual is that good.
    fm = ForecastMaps.without_obstacles(ZeroCurrent())
    de0 = DESettings(iterations=0)
    straight = float(np.hypot(400.0, 350.0))
    seeded = PlannerSettings(optimizer="paper", de=de0, paper_init="seeded")
    res = plan_path(A, B, 0.0, fm, None, REGION, seeded, np.random.default_rng(5))
    assert res.expected_time_s == pytest.approx(straight, rel=1e-6)
    for k in range(3):
        random = PlannerSettings(optimizer="paper", de=de0)
        res = plan_path(A, B, 0.0, fm, None, REGION, random, np.random.default_rng(k))
        assert res.expected_time_s > straight * 1.01


def test_infeasible_cost_is_inf_for_the_paper_and_graded_otherwise():
    # A path straight through a land wall: Eq. 31 gives J = inf; the graded cost gives
    # 1e9 s + its violation in metres (the wall is 20 m thick on the path's line).
    from planner.path.spline import control_points_to_chromosome, straight_line_control_points
    from planner.planners import make_objective

    water = np.ones((100, 100), bool)
    water[48:52, :] = False  # y in [240, 260]
    chart = Chart(water, (0.0, 0.0), 5.0)
    fm = ForecastMaps.without_obstacles(ZeroCurrent())
    x = control_points_to_chromosome(straight_line_control_points(np.array(A), np.array(B), 5))
    s = PlannerSettings(optimizer="paper")
    inf_cost, _ = make_objective(A, B, 0.0, fm, chart, s, infeasible="inf")
    graded, _ = make_objective(A, B, 0.0, fm, chart, s, infeasible="graded")
    assert np.isinf(inf_cost(x[None])[0])
    g = graded(x[None])[0]
    assert 1e9 + 15.0 < g < 1e9 + 40.0  # about 20 m / sin(41.2°) = 30 m of the line on land
    # The exact paper optimiser's first generation on this chart had no feasible path: inf.
    res = plan_path(A, B, 0.0, fm, chart, REGION, PlannerSettings.paper(), np.random.default_rng(2))
    assert np.isinf(res.history[0])
