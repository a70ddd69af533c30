"""Tests of the testbed optimiser (planner.search.testbed and its stages: lattice, JADE, polish).

Closed forms (shared reference sheet, section 1): uniform current c = (0.5, -0.3), F = 1,
(50, 50) -> (450, 400): T = 525.948 s; linear shear u = 0.0015 y: T = 431.739 s. The vortex
world has two homotopy classes whose best times differ by 22 % (measured with a wall that
closes one side): the optimiser must take the better side with every planner seed.
"""

from dataclasses import replace

import numpy as np
import pytest

from planner.chart.grid import Chart
from planner.currents.fields import MovingVortexField, UniformCurrent, ZeroCurrent
from planner.forecast.maps import ForecastMaps
from planner.optimal import tangent_arc_tangent_length, zermelo_linear_shear
from planner.path.spline import (
    control_points_to_chromosome,
    fit_control_points,
    sample_paths,
    straight_line_control_points,
)
from planner.planners import PlannerSettings, plan_path
from planner.search.de import DESettings
from planner.search.jade import JADESettings, jade
from planner.search.lattice import fastest_lattice_route
from planner.search.polish import PolishSettings, polish
from planner.search.testbed import TestbedSettings

A, B = np.array((50.0, 50.0)), np.array((450.0, 400.0))
REGION = ((0.0, 0.0), (500.0, 500.0))
UNIFORM_T = 525.948  # Zermelo, c = (0.5, -0.3)
SHEAR = 0.0015
MID = (A + B) / 2
D = (B - A) / np.linalg.norm(B - A)
LEFT = np.array((-D[1], D[0]))


class ShearCurrent:
    """u = s y, v = 0 (a steady linear shear; any CurrentField works with the planner)."""

    def __init__(self, s: float) -> None:
        self.s = s

    def velocity(self, xy, t_s):
        xy = np.asarray(xy, float)
        out = np.zeros(xy.shape)
        out[..., 0] = self.s * xy[..., 1]
        return out


def vortex_maps(gamma=300.0, delta=60.0) -> ForecastMaps:
    state = np.array([[MID[0], MID[1], 0.0, 0.0, gamma, delta]])
    return ForecastMaps.without_obstacles(MovingVortexField.constant_velocity(state))


def side_of_line(p) -> int:
    """+1 left of the line A -> B (looking along it), -1 right."""
    r = np.asarray(p) - MID
    return int(np.sign(D[0] * r[1] - D[1] * r[0]))


def wall_chart(side: int) -> Chart:
    """Open water with a 12 m wall from the line's midpoint to the border on one side."""
    xs = (np.arange(100) + 0.5) * 5.0
    x, y = np.meshgrid(xs, xs)
    rel = np.stack((x - MID[0], y - MID[1]), -1)
    land = (rel @ (side * LEFT) > -5.0) & (np.abs(rel @ D) < 6.0)
    return Chart(~land, (0.0, 0.0), 5.0)


def test_default_is_testbed_and_paper_is_table_1():
    assert PlannerSettings().optimizer == "testbed"
    paper = PlannerSettings.paper()
    assert paper.optimizer == "paper" and paper.de == DESettings()
    with pytest.raises(ValueError, match="testbed"):
        PlannerSettings(optimizer="cmaes")


def test_uniform_current_closed_form_to_a_tenth_of_a_percent():
    fm = ForecastMaps.without_obstacles(UniformCurrent((0.5, -0.3)))
    for k in range(3):
        res = plan_path(A, B, 0.0, fm, None, REGION, PlannerSettings(), np.random.default_rng(k))
        assert res.feasible
        assert res.expected_time_s == pytest.approx(UNIFORM_T, rel=1e-3)
        assert res.expected_time_s >= UNIFORM_T - 1e-3  # nothing beats the optimum


def test_linear_shear_closed_form_to_a_tenth_of_a_percent():
    closed = zermelo_linear_shear(A, B, SHEAR, 1.0).time_s
    assert closed == pytest.approx(431.739, abs=1e-3)
    fm = ForecastMaps.without_obstacles(ShearCurrent(SHEAR))
    res = plan_path(A, B, 0.0, fm, None, REGION, PlannerSettings(), np.random.default_rng(0))
    assert res.feasible
    # The evaluator's 100 straight segments cut the curved optimum by a hair (< 0.05 %).
    assert res.expected_time_s == pytest.approx(closed, rel=1e-3)


def test_two_homotopy_classes_the_better_side_with_every_seed():
    fm = vortex_maps()
    s = PlannerSettings()
    # Best of each class, with a wall closing the other side.
    t_left = min(
        plan_path(
            A, B, 0.0, fm, wall_chart(-1), REGION, s, np.random.default_rng(k)
        ).expected_time_s
        for k in range(2)
    )
    t_right = min(
        plan_path(
            A, B, 0.0, fm, wall_chart(+1), REGION, s, np.random.default_rng(k)
        ).expected_time_s
        for k in range(2)
    )
    assert t_left > 1.05 * t_right  # the classes differ by more than 5 % (here 22 %)
    for k in range(10):
        res = plan_path(A, B, 0.0, fm, None, REGION, s, np.random.default_rng(100 + k))
        assert side_of_line(res.path[50]) == -1  # with the vortex's flow (it turns CCW)
        assert res.expected_time_s == pytest.approx(t_right, rel=1e-3)
        assert res.expected_time_s <= t_right * (1 + 1e-3)


def test_planner_seed_spread_is_tiny_in_a_vortex_world():
    fm = vortex_maps(400.0, 60.0)
    times = [
        plan_path(
            A, B, 0.0, fm, None, REGION, PlannerSettings(), np.random.default_rng(k)
        ).expected_time_s
        for k in range(5)
    ]
    assert np.std(times) / np.mean(times) < 1e-3


def test_lattice_route_picks_the_side_with_the_flow_and_is_close_to_the_optimum():
    fm = vortex_maps()
    route = fastest_lattice_route(A, B, 0.0, fm, None, REGION, 1.0, 20.0)
    assert route.found
    np.testing.assert_array_equal(route.points[0], A)
    np.testing.assert_array_equal(route.points[-1], B)
    middle = route.points[len(route.points) // 2]
    assert side_of_line(middle) == -1
    # The lattice model is coarse (16 headings, node-mean current) but within a few percent.
    assert route.time_s == pytest.approx(461.2, rel=0.03)


def test_lattice_route_around_a_disk_in_still_water():
    # Still water, a 60 m disk of land on the straight line: tangent-arc-tangent is optimal.
    chart = Chart.empty(500, 500, 5.0).with_disks(MID, 60.0)
    fm = ForecastMaps.without_obstacles(ZeroCurrent())
    route = fastest_lattice_route(A, B, 0.0, fm, chart, REGION, 1.0, 10.0)
    best = tangent_arc_tangent_length(A, B, MID, 60.0)
    assert bool(chart.path_free(route.points))
    assert best <= route.time_s <= 1.03 * best  # the 16-connected lattice's length error


def test_lattice_route_respects_moving_no_fly_disks():
    # A disk parked on the straight line for the whole horizon closes it.
    n = 30
    xy = np.broadcast_to(MID, (n, 1, 2)).copy()
    fm = ForecastMaps(ZeroCurrent(), 0.0, 50.0, xy, np.zeros((n, 1, 2)), np.full((n, 1), 40.0))
    route = fastest_lattice_route(A, B, 0.0, fm, None, REGION, 1.0, 10.0)
    dist = np.min(np.hypot(*(route.points - MID).T))
    assert dist >= 40.0 - 1e-9
    free = fastest_lattice_route(A, B, 0.0, fm, None, REGION, 1.0, 10.0, check_no_fly=False)
    assert free.time_s < route.time_s


def test_lattice_no_route_when_the_goal_is_walled_in():
    water = np.ones((100, 100), bool)
    water[70:90, 80:100] = False
    water[75:85, 85:95] = True  # a pond around the goal with no way in
    chart = Chart(water, (0.0, 0.0), 5.0)
    fm = ForecastMaps.without_obstacles(ZeroCurrent())
    route = fastest_lattice_route(A, (450.0, 400.0), 0.0, fm, chart, REGION, 1.0, 10.0)
    assert not route.found and np.isinf(route.time_s)


class _NotAChart:
    """A chart the lattice does not recognise: it takes the numpy path (Chart.segment_free)."""

    def __init__(self, chart):
        self.chart, self.water, self.resolution_m = chart, chart.water, chart.resolution_m

    def clearance(self, xy):
        return self.chart.clearance(xy)

    def segment_free(self, a, b):
        return self.chart.segment_free(a, b)


def test_compiled_lattice_land_mask_equals_chart_segment_free():
    """The compiled edge mask is Chart.segment_free's verdict edge by edge, including
    lattices whose nodes sit on grid corners (diagonals through corners: closed cells)."""
    import planner.search.lattice as lat

    rng = np.random.default_rng(7)
    edges = 0
    for trial in range(12):
        ny, nx = rng.integers(20, 60, 2)
        res = float(rng.choice([1.0, 2.5, 5.0]))
        chart = Chart(rng.random((ny, nx)) > rng.uniform(0.05, 0.4), (0.0, -2.0), res)
        h = float(rng.choice([res, 2 * res, 3.3]))
        start = np.array([0.0, -2.0]) + res * rng.integers(0, 10, 2) * (1.0 if trial % 2 else 1.37)
        x0, y0, nxl, nyl, _, _ = lat._lattice(start, chart.bounds, h)
        lat._EDGE_CACHE.clear()
        compiled = lat._open_edges(chart, x0, y0, h, nxl, nyl).copy()
        lat._EDGE_CACHE.clear()
        reference = lat._open_edges(_NotAChart(chart), x0, y0, h, nxl, nyl)
        lat._EDGE_CACHE.clear()
        np.testing.assert_array_equal(compiled, reference)
        edges += compiled.size
        assert 0 < compiled.sum() < compiled.size  # both verdicts occur
    assert edges > 100_000


def test_fit_control_points_straight_line_exactly_and_curves_closely():
    # A straight route: the fitted control points lie on the line, in order (the spline is
    # the line itself; their spacing follows the chord-length parametrisation).
    line = np.linspace(A, B, 37)
    fitted = fit_control_points(line, A, B, 5)
    rel = fitted - A
    np.testing.assert_allclose(rel @ LEFT, 0.0, atol=1e-9)
    assert np.all(np.diff(rel @ D) > 0)
    # A smooth curved spline sampled by arc length: chord-length parameters differ from the
    # spline's own, so the fit is close, not exact (a few metres on a 500 m path).
    rng = np.random.default_rng(1)
    cps = straight_line_control_points(A, B, 5) + rng.normal(0, 20, (5, 2))
    dense = sample_paths(A, B, cps, n_samples=401).points[0]
    again = sample_paths(A, B, fit_control_points(dense, A, B, 5), n_samples=401).points[0]
    assert np.max(np.hypot(*(again - dense).T)) < 4.0
    # With a fixed lead point after the start (a re-plan's heading), the spline still starts
    # at A and its fit stays close to the route.
    lead = A + 15.0 * D
    with_lead = fit_control_points(dense, A, B, 5, lead_xy=lead)
    cp_all = np.vstack((lead, with_lead))
    path = sample_paths(A, B, cp_all, n_samples=401).points[0]
    np.testing.assert_array_equal(path[0], A)
    assert np.max(np.hypot(*(path - dense).T)) < 8.0


def test_jade_minimises_sphere_and_rosenbrock():
    lo, hi = np.full(10, -5.0), np.full(10, 5.0)
    rng = np.random.default_rng(0)
    s = JADESettings(population=30, iterations=300)

    def sphere(x):
        return np.sum(x * x, axis=1)

    res = jade(sphere, lo, hi, s, rng, rng.uniform(lo, hi, (30, 10)))
    assert res.best_cost < 1e-8 and res.n_evaluations == 30 * 301
    assert np.all(np.diff(res.history) <= 0)  # greedy selection never loses the best

    def rosen(x):
        return np.sum(100 * (x[:, 1:] - x[:, :-1] ** 2) ** 2 + (1 - x[:, :-1]) ** 2, axis=1)

    lo4, hi4 = np.full(4, -2.0), np.full(4, 2.0)
    res = jade(
        rosen, lo4, hi4, JADESettings(population=20, iterations=1500), rng,
        rng.uniform(lo4, hi4, (20, 4)),
    )  # fmt: skip
    assert res.best_cost < 1e-6


def test_polish_reaches_a_quadratic_minimum_and_never_enters_the_infeasible_set():
    centre = np.array([3.0, -2.0, 1.0])
    scales = np.array([1.0, 10.0, 100.0])  # ill-conditioned: BFGS, not steepest descent

    def quad(x):
        return np.sum(scales * (x - centre) ** 2, axis=1)

    lo, hi = np.full(3, -10.0), np.full(3, 10.0)
    x0 = np.zeros(3)
    out = polish(quad, x0, float(quad(x0[None])[0]), lo, hi, PolishSettings(iterations=60))
    np.testing.assert_allclose(out.x, centre, atol=5e-3)

    # x0 >= 2 is infeasible (penalty 1e9): the polish stops at the boundary, never beyond.
    def walled(x):
        return np.where(x[:, 0] >= 2.0, 1e9 + x[:, 0], quad(x))

    out = polish(walled, x0, float(walled(x0[None])[0]), lo, hi, PolishSettings(iterations=60))
    assert out.x[0] < 2.0 and out.cost < 1e9
    assert out.cost < float(quad(x0[None])[0])


def test_warm_start_survivors_enter_the_first_generation(monkeypatch):
    """Eq. 34 in the testbed: the best ⌊λn⌋ of the previous population lead the first one."""
    import planner.search.testbed as tb

    fm = vortex_maps()
    s = PlannerSettings()
    first = plan_path(A, B, 0.0, fm, None, REGION, s, np.random.default_rng(0))
    seen = {}
    real = tb.jade

    def spy(objective, lower, upper, settings, rng, initial_population):
        seen["init"] = np.array(initial_population)
        return real(objective, lower, upper, settings, rng, initial_population)

    monkeypatch.setattr(tb, "jade", spy)
    plan_path(
        A, B, 0.0, fm, None, REGION, s, np.random.default_rng(1),
        warm_start=(first.population, first.costs),
    )  # fmt: skip
    n_kept = int(np.floor(s.de.reuse_rate * s.testbed.de.population + 1e-9))
    best = first.population[np.argsort(first.costs, kind="stable")[:n_kept]]
    np.testing.assert_allclose(seen["init"][:n_kept], np.clip(best, 0.0, 500.0))
    assert n_kept == 9


def test_same_seed_same_plan():
    fm = vortex_maps()
    s = PlannerSettings()
    r1 = plan_path(A, B, 0.0, fm, None, REGION, s, np.random.default_rng(7))
    r2 = plan_path(A, B, 0.0, fm, None, REGION, s, np.random.default_rng(7))
    np.testing.assert_array_equal(r1.path, r2.path)
    assert r1.expected_time_s == r2.expected_time_s


def test_heading_constrained_replan_leaves_along_the_heading():
    fm = vortex_maps()
    heading = np.arctan2(D[1], D[0]) + 0.6
    res = plan_path(
        A, B, 0.0, fm, None, REGION, PlannerSettings(), np.random.default_rng(0),
        start_heading_rad=heading,
    )  # fmt: skip
    assert res.feasible and res.min_radius_m >= 15.0
    # The spline leaves along the heading: the first chord deviates from it by at most half
    # the turn a 15 m radius allows over its length (plus the resampling's slack).
    first_leg = res.path[1] - res.path[0]
    bound = 0.5 * np.hypot(*first_leg) / 15.0
    assert abs(np.arctan2(first_leg[1], first_leg[0]) - heading) < bound + 0.05


def test_testbed_settings_validation():
    with pytest.raises(ValueError, match="lattice_spacing_m"):
        TestbedSettings(lattice_spacing_m=0.0)
    with pytest.raises(ValueError, match="population"):
        JADESettings(population=2)
    with pytest.raises(ValueError, match="iterations"):
        PolishSettings(iterations=-1)
    with pytest.raises(ValueError, match="n_polished"):
        TestbedSettings(n_polished=-1)
    # A zero polish budget is allowed (DE stage only) and still plans.
    s = replace(PlannerSettings(), testbed=TestbedSettings(polish=PolishSettings(iterations=0)))
    fm = ForecastMaps.without_obstacles(ZeroCurrent())
    res = plan_path(A, B, 0.0, fm, None, REGION, s, np.random.default_rng(0))
    assert res.expected_time_s == pytest.approx(np.hypot(400, 350), rel=1e-3)
    assert control_points_to_chromosome(res.control_points).shape == (10,)
    assert set(res.stages) == {"lattice_time_s", "lattice_nodes", "de_best_s", "polish_iterations"}


def tiny_budget(polish_iterations: int = 25) -> PlannerSettings:
    """The testbed with a DE stage too small to search (10 individuals, 3 generations)."""
    tb = TestbedSettings(
        de=JADESettings(population=10, iterations=3),
        polish=PolishSettings(iterations=polish_iterations),
    )
    return replace(PlannerSettings(), testbed=tb)


def island_in_a_vortex():
    """A 50 m island 30 m right of the line's midpoint, inside a CCW vortex (Γ 500, δ 60).

    The shorter way round is the left (the chart-route seeds go there), but the flow runs
    against it there: the best left path takes about 1015 s, the best right one 437.7 s.
    """
    c = MID - 30.0 * LEFT
    state = np.array([[c[0], c[1], 0.0, 0.0, 500.0, 60.0]])
    fm = ForecastMaps.without_obstacles(MovingVortexField.constant_velocity(state))
    return fm, Chart.empty(500, 500, 5.0).with_disks(c, 50.0), c


def test_island_in_a_vortex_the_fast_side_with_every_seed():
    fm, chart, c = island_in_a_vortex()
    for k in range(10):
        res = plan_path(A, B, 0.0, fm, chart, REGION, PlannerSettings(), np.random.default_rng(k))
        r = res.path[50] - c
        assert D[0] * r[1] - D[1] * r[0] < 0  # right of the island, with the flow
        assert res.expected_time_s == pytest.approx(437.7, abs=0.5)
        assert bool(chart.path_free(res.path))


def test_global_stage_alone_finds_the_class_at_a_tiny_de_budget():
    # 30 DE evaluations cannot cross the island: only the lattice route gets to the fast side.
    fm, chart, _ = island_in_a_vortex()
    for k in range(5):
        res = plan_path(A, B, 0.0, fm, chart, REGION, tiny_budget(), np.random.default_rng(k))
        assert res.expected_time_s == pytest.approx(437.7, abs=0.5)


def test_local_stage_closes_the_gap_the_de_leaves():
    # Linear shear (curved optimum): lattice seed + 30 DE evaluations are about 1 % off; the
    # polish brings the plan to the closed form within 0.1 %.
    closed = zermelo_linear_shear(A, B, SHEAR, 1.0).time_s
    fm = ForecastMaps.without_obstacles(ShearCurrent(SHEAR))
    rough = plan_path(A, B, 0.0, fm, None, REGION, tiny_budget(0), np.random.default_rng(0))
    polished = plan_path(A, B, 0.0, fm, None, REGION, tiny_budget(), np.random.default_rng(0))
    assert rough.expected_time_s > closed * 1.002
    assert polished.expected_time_s == pytest.approx(closed, rel=1e-3)


def test_lattice_edge_shortcut_agrees_with_the_exact_walk():
    # The distance-transform shortcut must mark exactly the edges the supercover walk does.
    import planner.search.lattice as lat

    water = np.ones((100, 100), bool)
    water[30:60, 40:45] = False
    water[70:72, 10:90] = False
    chart = Chart(water, (0.0, 0.0), 5.0).with_disks((120.0, 380.0), 33.0)

    class WalkOnly:  # the same chart without its distance transform
        def __init__(self, c):
            self.water = c.water
            self.segment_free = c.segment_free

    x0, y0, nx, ny, _, _ = lat._lattice(A, REGION, 10.0)
    fast = lat._open_edges(chart, x0, y0, 10.0, nx, ny)
    exact = lat._open_edges(WalkOnly(chart), x0, y0, 10.0, nx, ny)
    np.testing.assert_array_equal(fast, exact)
    assert 0 < fast.sum() < fast.size
