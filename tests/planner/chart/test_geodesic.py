"""The chart-route seed: shortest 8-connected route through water cells."""

import numpy as np

from planner.chart.geodesic import control_points_along, grid_route
from planner.chart.grid import Chart


def test_route_in_open_water_is_the_straight_line_length():
    chart = Chart.empty(100.0, 100.0, 1.0)
    route = grid_route(chart, (0.5, 0.5), (90.5, 0.5))
    assert np.allclose(route[0], (0.5, 0.5)) and np.allclose(route[-1], (90.5, 0.5))
    assert np.hypot(*np.diff(route, axis=0).T).sum() == np.float64(90.0)


def test_route_goes_around_a_wall_through_its_gap_without_cutting_corners():
    water = np.ones((50, 50), bool)
    water[:45, 25] = False  # a wall from the south edge with a gap at the north end
    chart = Chart(water, (0.0, 0.0), 1.0)
    a, b = np.array([10.5, 10.5]), np.array([40.5, 10.5])
    route = grid_route(chart, a, b)
    assert route is not None
    assert bool(np.all(chart.is_free(route)))
    assert bool(chart.path_free(route))  # diagonal steps never clip a land corner
    assert route[:, 1].max() >= 45.0  # through the gap
    # Lower bound by hand: two straight legs from a up to the gap corner (25, 45) and down to
    # b (the 1.5 m allows for the cell-centre discretisation).
    lower = np.hypot(15.0, 34.5) + np.hypot(15.0, 34.5)
    assert np.hypot(*np.diff(route, axis=0).T).sum() >= lower - 1.5


def test_no_route_when_enclosed_or_on_land():
    water = np.ones((30, 30), bool)
    water[10:20, 10] = water[10:20, 19] = water[10, 10:20] = water[19, 10:20] = False
    chart = Chart(water, (0.0, 0.0), 1.0)
    assert grid_route(chart, (15.5, 15.5), (2.5, 2.5)) is None
    assert grid_route(chart, (10.5, 12.5), (2.5, 2.5)) is None


def test_control_points_along_a_polyline():
    line = np.array([[0.0, 0.0], [60.0, 0.0], [60.0, 60.0]])
    cp = control_points_along(line, 5)
    np.testing.assert_allclose(cp, [[20, 0], [40, 0], [60, 0], [60, 20], [60, 40]])


def test_margin_routes_keep_clear_of_land_and_join_from_inside_the_margin():
    from planner.chart.geodesic import route_seeds

    water = np.ones((60, 60), bool)
    water[20:40, 20:40] = False  # a 20 m block in the middle
    chart = Chart(water, (0.0, 0.0), 1.0)
    a, b = np.array([5.5, 30.5]), np.array([55.5, 30.5])
    plain = grid_route(chart, a, b)
    wide = grid_route(chart, a, b, margin_m=8.0)
    assert plain is not None and wide is not None
    inner = wide[1:-1]
    assert float(chart.clearance(inner).min()) > 8.0  # the route keeps the margin
    assert float(chart.clearance(plain[1:-1]).min()) <= 1.5  # the plain one hugs the block
    # A start inside the margin still gets a route (it joins the nearest kept cell).
    near = grid_route(chart, np.array([18.5, 30.5]), b, margin_m=8.0)
    assert near is not None and np.allclose(near[0], (18.5, 30.5))
    # Margins 0 and 10 m have routes; no cell of this 60 m chart is 25 m from the block.
    seeds = route_seeds(chart, a, b, 5)
    assert len(seeds) == 2 and all(s.shape == (5, 2) for s in seeds)
