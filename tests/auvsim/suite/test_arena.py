"""The MJCF scene (issue 26): land boxes, what the top camera shows and where."""

from types import SimpleNamespace

import numpy as np
import pytest

pytest.importorskip("dm_control")

from auvsim import suite  # noqa: E402, F401  (MUJOCO_GL defaults to egl)
from auvsim.suite.arena import build_arena, land_rectangles, top_view_option  # noqa: E402
from auvsim.suite.physics import AUVPhysics  # noqa: E402
from planner.chart.grid import Chart  # noqa: E402

H, W = 240, 320


def _world(chart, n_obstacles=0):
    return SimpleNamespace(
        chart=chart,
        start=np.array([50.0, 50.0]),
        goal=np.array([450.0, 400.0]),
        obstacle_radii=np.full(n_obstacles, 5.0),
        n_vortices=0,
    )


def _top(physics):
    return physics.render(H, W, camera_id="top", scene_option=top_view_option()).astype(int)


def _pixel_of(physics, xy):
    """(row, col) of world point ``xy`` in the orthographic, north-up top view."""
    m = physics.model
    cam = m.name2id("top", "camera")
    extent = m.cam_fovy[cam]  # vertical extent [m]
    cx, cy = physics.data.cam_xpos[cam][:2]
    s = H / extent  # px per m
    return (H / 2 - (xy[1] - cy) * s - 0.5, W / 2 + (xy[0] - cx) * s - 0.5), s


@pytest.mark.parametrize("seed", range(5))
def test_land_rectangles_cover_exactly_the_land_cells(seed):
    rng = np.random.default_rng(seed)
    water = rng.random((37, 53)) > 0.3
    water[5:20, 10:30] = False  # a block: merged into few boxes
    rects = land_rectangles(water)
    cover = np.zeros(water.shape, int)
    for i0, j0, i1, j1 in rects:
        cover[j0:j1, i0:i1] += 1
    np.testing.assert_array_equal(cover, (~water).astype(int))  # every land cell once
    assert len(rects) < (~water).sum() / 2


def test_the_top_camera_shows_the_hull_where_it_is_posed():
    """The hull (its top-view marker) at two known positions: the changed pixels' centroid is
    where the orthographic north-up projection puts each, and moves by the expected amount."""
    physics = AUVPhysics.from_arena(build_arena(_world(Chart.empty(500.0, 500.0, 5.0))))

    def image_with_hull_at(xy):
        physics.pose_hull(0.0, xy, 0.0, (0.0, 0.0), 0.0, (0.0, 0.0))
        physics.forward()
        return _top(physics)

    away = image_with_hull_at((-1e4, -1e4))  # out of the frame
    centroids = []
    for xy in ((150.0, 200.0), (350.0, 120.0)):
        changed = np.abs(image_with_hull_at(xy) - away).sum(-1) > 30
        assert 5 < changed.sum() < 200
        rows, cols = np.nonzero(changed)
        centroids.append(np.array([rows.mean(), cols.mean()]))
        expected, s = _pixel_of(physics, xy)
        np.testing.assert_allclose(centroids[-1], expected, atol=1.5)
    # 200 m east and 80 m south: right by 200 s px, down by 80 s px.
    np.testing.assert_allclose(centroids[1] - centroids[0], [80.0 * s, 200.0 * s], atol=1.0)
    np.testing.assert_array_equal(physics.hull_position(), [350.0, 120.0])


def test_land_is_drawn_where_the_chart_has_it_north_up():
    water = np.ones((100, 100), bool)
    water[60:, 70:] = False  # north-east corner (rows are north-increasing)
    chart = Chart(water, (0.0, 0.0), 5.0)
    physics = AUVPhysics.from_arena(build_arena(_world(chart)))
    physics.forward()
    img = _top(physics)
    (r_land, c_land), _ = _pixel_of(physics, (425.0, 400.0))
    (r_sea, c_sea), _ = _pixel_of(physics, (100.0, 100.0))
    (r_sw, c_sw), _ = _pixel_of(physics, (425.0, 100.0))  # south-east: water
    land = img[int(r_land), int(c_land)]
    assert land[1] > land[2]  # land is green over blue
    for r, c in ((r_sea, c_sea), (r_sw, c_sw)):
        sea = img[int(r), int(c)]
        assert sea[2] > sea[1] and np.abs(sea - land).sum() > 60


def test_obstacles_and_plan_are_posed_in_the_scene():
    world = _world(Chart.empty(500.0, 500.0, 5.0), n_obstacles=2)
    track = np.array([[100.0, 100.0, 0.5, 0.0], [300.0, 300.0, 0.0, -0.5]])
    world.obstacle_states = lambda t: track + np.c_[track[:, 2:] * t, np.zeros((2, 2))]
    physics = AUVPhysics.from_arena(build_arena(world))
    physics.pose_world(world, 10.0)
    path = np.array([[0.0, 0.0], [300.0, 0.0], [300.0, 400.0]])
    physics.pose_plan(path)
    physics.forward()
    np.testing.assert_allclose(physics.named.data.mocap_pos["obstacle_0"], [105.0, 100.0, 0.0])
    np.testing.assert_allclose(physics.named.data.mocap_pos["obstacle_1"], [300.0, 295.0, 0.0])
    sites = np.array([physics.named.data.site_xpos[f"plan_{k}"] for k in range(120)])
    np.testing.assert_allclose(sites[0, :2], [0.0, 0.0])
    np.testing.assert_allclose(sites[-1, :2], [300.0, 400.0])
    # Evenly along the 700 m polyline: the 300 m corner at index 119 * 3 / 7 = 51 and 0.
    step = np.hypot(*np.diff(sites[:, :2], axis=0).T)
    assert step.max() == pytest.approx(700.0 / 119, rel=1e-9) and step.min() > 0.5 * step.max()
    physics.pose_plan(None)
    physics.forward()
    assert physics.named.data.site_xpos["plan_0"][2] < -20.0  # parked under the floor
