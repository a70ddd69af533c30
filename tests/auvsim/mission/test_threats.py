"""The threat monitor's land check (auvsim/mission/threats.py): exact, near land and far from it."""

from types import SimpleNamespace

import numpy as np

from auvsim.mission.threats import ThreatMonitor
from planner.chart.grid import Chart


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


class _StillObstacles:
    """A world of obstacles standing still at ``xy`` (K, 2) with radius 3 m."""

    def __init__(self, xy):
        self.xy = np.asarray(xy, float)
        self.n_obstacles = len(self.xy)
        self.obstacle_radii = np.full(self.n_obstacles, 3.0)

    def obstacle_states_many(self, times_s):
        states = np.concatenate((self.xy, np.zeros_like(self.xy)), axis=1)
        return np.broadcast_to(states, (len(times_s),) + states.shape)


def test_obstacle_checks_threat_collision_and_rearm():
    """The emergency state machine by hand: clearance = distance - 3 m, safety 10 m, re-arm
    10 m beyond it. A threat starts one manoeuvre (30 s penalty); the same obstacle cannot
    start another until it has been farther than 20 m; contact counts one collision per
    contact; far away nothing happens and the minimum clearance is still tracked."""
    world = _StillObstacles([[0.0, 0.0], [200.0, 0.0]])
    mon = ThreatMonitor(world=world, safety_distance_m=10.0, penalty_s=30.0)
    events = []

    def at(t, x):  # one tick of 10 rows at distance x from obstacle 0 (x from 0)
        return mon.check(t, _rows(np.column_stack((np.full(10, x), np.zeros(10)))),
                         lambda *e: events.append(e))  # fmt: skip

    assert at(0.0, 60.0) is None and mon.manoeuvres == 0
    assert mon.min_obstacle_clearance_m == 57.0
    assert at(1.0, 12.5) == 0  # clearance 9.5 <= 10: a threat, the manoeuvre starts
    assert (mon.manoeuvres, mon.penalty_total_s, mon.evading) == (1, 30.0, 0)
    mon.emergency_until_s = -1.0  # the manoeuvre is over (as emergency_ends would say)
    assert at(40.0, 12.0) is None  # still in cooldown: no second manoeuvre
    assert at(41.0, 2.0) is None and mon.collisions == 1  # contact: one collision, logged
    assert at(42.0, 1.0) is None and mon.collisions == 1  # the same contact
    assert events == [(41.0, "collision with obstacle 0", "WARN")]
    assert mon.min_obstacle_clearance_m == -2.0
    assert at(50.0, 22.5) is None  # clearance 19.5: not yet re-armed
    assert at(51.0, 12.5) is None and mon.manoeuvres == 1
    assert at(60.0, 23.5) is None  # clearance 20.5 > 20: re-armed
    assert at(61.0, 12.5) == 0 and mon.manoeuvres == 2 and mon.penalty_total_s == 60.0
    mon.emergency_until_s = -1.0
    assert at(100.0, 1.0) is None and mon.collisions == 2  # a new contact (in cooldown)
