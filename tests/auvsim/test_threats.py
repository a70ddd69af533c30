"""The threat monitor's land check (auvsim/threats.py): exact, near land and far from it."""

from types import SimpleNamespace

import numpy as np

from auvsim.threats import ThreatMonitor
from planner.chart import Chart


def _monitor(chart: Chart) -> ThreatMonitor:
    return ThreatMonitor(world=SimpleNamespace(chart=chart), safety_distance_m=0.0, penalty_s=30.0)


def _rows(xy: np.ndarray) -> SimpleNamespace:
    return SimpleNamespace(t_s=np.arange(len(xy), dtype=float), x=xy[:, 0], y=xy[:, 1])


def test_hits_land_equals_the_exact_free_test_and_tracks_the_clearance():
    """Random ticks of 10 rows over a chart with scattered land: True exactly when a row is
    not free (Chart.is_free, edges of land cells included), else the clearance minimum."""
    rng = np.random.default_rng(7)
    water = rng.random((40, 50)) > 0.03
    chart = Chart(water, (0.0, 0.0), 5.0)
    hits = 0
    for _ in range(400):
        mon = _monitor(chart)
        start = rng.uniform(0.0, 250.0, 2)
        xy = start + np.cumsum(rng.normal(0.0, 1.0, (10, 2)), axis=0)
        if rng.random() < 0.2:  # some rows exactly on cell edges
            xy = np.round(xy / 5.0) * 5.0
        hit = mon.hits_land(_rows(xy))
        assert hit == (not bool(np.all(chart.is_free(xy))))
        if not hit:
            assert mon.min_land_clearance_m == float(chart.clearance(xy).min())
        hits += hit
    assert 0 < hits < 400  # both branches and both answers are exercised


def test_a_row_on_the_far_edge_of_a_land_cell_hits():
    water = np.ones((10, 10), bool)
    water[4, 5] = False  # the land cell x in [25, 30], y in [20, 25]
    chart = Chart(water, (0.0, 0.0), 5.0)
    mon = _monitor(chart)
    assert mon.hits_land(_rows(np.array([[40.0, 22.0], [30.0, 22.0]])))  # its east edge
    assert not mon.hits_land(_rows(np.array([[40.0, 22.0], [31.0, 22.0]])))
    assert mon.min_land_clearance_m == 5.0  # the cell east of it: one cell from land
