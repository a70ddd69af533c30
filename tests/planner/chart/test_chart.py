"""Tests of planner.chart.grid on hand-made grids (answers computed by hand or by brute force)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from planner.chart.grid import Chart, local_to_lonlat, lonlat_to_local, radii_of_curvature


def grid_with_land(cells, shape=(10, 10), res=1.0, origin=(0.0, 0.0)):
    """Chart of ``shape`` (ny, nx) with land at the (row j, column i) cells listed."""
    water = np.ones(shape, dtype=bool)
    for j, i in cells:
        water[j, i] = False
    return Chart(water, origin, res)


def segment_meets_box(a, b, lo, hi):
    """Liang-Barsky: does the closed segment a-b meet the closed box [lo, hi]? (brute force)"""
    t0, t1 = 0, 1
    d = [b[0] - a[0], b[1] - a[1]]
    for k in range(2):
        if d[k] == 0:
            if a[k] < lo[k] or a[k] > hi[k]:
                return False
            continue
        ta, tb = (lo[k] - a[k]) / d[k], (hi[k] - a[k]) / d[k]
        t0, t1 = max(t0, min(ta, tb)), min(t1, max(ta, tb))
    return t0 <= t1


# --------------------------------------------------------------------------------------
# Segments
# --------------------------------------------------------------------------------------


def test_diagonal_segment_clipping_a_corner_of_one_land_cell_is_not_free():
    c = grid_with_land([(5, 5)])  # land cell [5, 6] × [5, 6] m
    # x + y = 11.95 cuts the corner (6, 6) off the cell: a triangle of legs 0.05 m,
    # a chord of 0.07 m inside the cell. Sampling every 0.5 m along it would miss it.
    a, b = np.array([4.95, 7.0]), np.array([7.0, 4.95])
    assert not c.segment_free(a, b)
    assert not c.segment_free(b, a)  # direction does not matter
    # The same line shifted by 0.1 m (x + y = 12.05) misses the cell.
    assert c.segment_free(a + 0.05, b + 0.05)
    # Touching the corner exactly (x + y = 12 through (6, 6)) counts: cells are closed.
    assert not c.segment_free(np.array([5.0, 7.0]), np.array([7.0, 5.0]))
    # The cell's other corners, clipped from the outside at shallow and steep slopes.
    # Nearly horizontal, entering the bottom edge by at most 2 mm; 10 mm lower it is free.
    assert not c.segment_free(np.array([0.5, 4.99]), np.array([9.5, 5.01]))
    assert c.segment_free(np.array([0.5, 4.98]), np.array([9.5, 4.99]))
    assert not c.segment_free(np.array([5.99, 0.5]), np.array([6.01, 9.5]))  # right edge


def test_segment_through_water_gap_between_land_cells_is_free():
    c = grid_with_land([(5, 3), (5, 5)])  # land at columns 3 and 5 of row 5
    # Straight up the middle of column 4 (x in (4, 5)) between the two land cells.
    assert c.segment_free(np.array([4.5, 0.5]), np.array([4.5, 9.5]))
    assert c.segment_free(np.array([4.01, 0.5]), np.array([4.99, 9.5]))  # slanted, still inside
    # Leaving the gap by 0.02 m on either side hits land.
    assert not c.segment_free(np.array([3.98, 0.5]), np.array([3.98, 9.5]))
    assert not c.segment_free(np.array([5.02, 0.5]), np.array([5.02, 9.5]))
    assert c.segment_free(np.array([3.98, 0.5]), np.array([3.98, 4.99]))  # stops short of row 5
    # Running exactly along the gap's edge x = 4 touches land cell (5, 3).
    assert not c.segment_free(np.array([4.0, 0.5]), np.array([4.0, 9.5]))


def test_diagonally_adjacent_land_cells_form_a_barrier():
    # Land at (row 4, col 4) = [4, 5]² and (row 5, col 5) = [5, 6]²: they share only the
    # vertex (5, 5). There is no gap between them: the anti-diagonal through the vertex
    # touches both, and shifted by 0.01 m either way it enters one of them.
    c = grid_with_land([(4, 4), (5, 5)])
    assert not c.segment_free(np.array([3.0, 7.0]), np.array([7.0, 3.0]))
    assert not c.segment_free(np.array([3.0, 6.99]), np.array([6.99, 3.0]))
    assert not c.segment_free(np.array([3.01, 7.0]), np.array([7.0, 3.01]))
    # Parallel to the pair's own diagonal, beside it, is free.
    assert c.segment_free(np.array([3.0, 4.5]), np.array([4.5, 6.0]))


def test_segment_free_matches_brute_force_on_random_grid():
    rng = np.random.default_rng(0)
    ny, nx, res = 12, 15, 2.0
    water = rng.random((ny, nx)) > 0.15
    c = Chart(water, (10.0, -4.0), res)
    (x0, y0), (x1, y1) = c.bounds
    n = 3000
    # Mostly short segments (like the evaluator's) plus some long ones.
    a = np.column_stack((rng.uniform(x0, x1, n), rng.uniform(y0, y1, n)))
    step = rng.normal(0.0, 3.0, (n, 2)) * np.where(rng.random(n) < 0.8, 1.0, 6.0)[:, None]
    b = np.clip(a + step, (x0, y0), (x1, y1))
    got = c.segment_free(a, b)
    want = np.ones(n, dtype=bool)
    for s in range(n):
        for j, i in zip(*np.nonzero(~water), strict=True):
            lo = np.array([x0 + i * res, y0 + j * res])
            if segment_meets_box(a[s], b[s], lo, lo + res):
                want[s] = False
                break
    np.testing.assert_array_equal(got, want)
    assert 0.2 < want.mean() < 0.9  # both outcomes are well represented


def test_segment_free_matches_exact_brute_force_on_lattice_segments():
    # End points on a 0.5-cell lattice: many segments pass exactly through vertices or run
    # along grid lines, where "touching" decides. The reference uses exact rationals.
    from fractions import Fraction

    rng = np.random.default_rng(8)
    water = rng.random((8, 8)) > 0.2
    c = Chart(water, (0.0, 0.0), 1.0)
    pts = rng.integers(0, 17, size=(600, 2, 2)) / 2.0
    got = c.segment_free(pts[:, 0], pts[:, 1])
    land = list(zip(*np.nonzero(~water), strict=True))
    for s in range(pts.shape[0]):
        a = [Fraction(v) for v in pts[s, 0]]
        b = [Fraction(v) for v in pts[s, 1]]
        hit = any(
            segment_meets_box(
                a,
                b,
                (Fraction(int(i)), Fraction(int(j))),
                (Fraction(int(i) + 1), Fraction(int(j) + 1)),
            )
            for j, i in land
        )
        assert got[s] == (not hit), (pts[s], got[s])


def test_segment_free_with_axis_aligned_and_degenerate_segments():
    c = grid_with_land([(2, 7)])
    # Along the row through the land cell: blocked; along the next row: free.
    assert not c.segment_free(np.array([0.5, 2.5]), np.array([9.5, 2.5]))
    assert c.segment_free(np.array([0.5, 3.5]), np.array([9.5, 3.5]))
    # A zero-length segment is the point test.
    pts = np.array([[7.5, 2.5], [6.5, 2.5], [7.0, 2.5], [6.99, 2.5]])
    np.testing.assert_array_equal(c.segment_free(pts, pts), c.is_free(pts))
    np.testing.assert_array_equal(c.is_free(pts), [False, True, False, True])


def test_segment_free_broadcasts_and_rejects_outside():
    c = grid_with_land([(5, 5)])
    a = np.array([0.5, 0.5])
    b = np.array([[[9.5, 0.5], [9.5, 9.5]], [[0.5, 9.5], [5.5, 5.5]]])  # (2, 2, 2)
    got = c.segment_free(a, b)
    assert got.shape == (2, 2)
    np.testing.assert_array_equal(got, [[True, False], [True, False]])
    # Leaving the grid (even through water) is not free; so is a NaN end point.
    assert not c.segment_free(np.array([5.0, 9.5]), np.array([5.0, 10.5]))
    assert not c.segment_free(np.array([-0.1, 1.0]), np.array([3.0, 1.0]))
    assert not c.segment_free(np.array([np.nan, 1.0]), np.array([3.0, 1.0]))
    # The domain is closed: a segment along its outer edge away from land is free.
    assert c.segment_free(np.array([0.0, 0.0]), np.array([10.0, 0.0]))


def test_path_free():
    c = grid_with_land([(5, 5)])
    around = np.array([[0.5, 0.5], [9.5, 0.5], [9.5, 9.5]])
    through = np.array([[0.5, 0.5], [5.5, 5.5], [9.5, 9.5]])
    paths = np.stack([around, through, around[::-1]])  # (3, 3, 2)
    np.testing.assert_array_equal(c.path_free(paths), [True, False, True])
    batch = np.broadcast_to(paths, (4, 3, 3, 2))
    assert c.path_free(batch).shape == (4, 3)
    np.testing.assert_array_equal(c.path_free(np.array([[5.5, 5.5]])), False)  # one point
    with pytest.raises(ValueError, match=r"\(\.\.\., n >= 1, 2\)"):
        c.path_free(np.zeros((3, 3)))


# --------------------------------------------------------------------------------------
# Points and clearance
# --------------------------------------------------------------------------------------


def test_is_free_outside_grid_is_false():
    c = Chart.empty(20.0, 10.0, 2.0, origin_xy=(-5.0, 3.0))
    pts = np.array([[0.0, 5.0], [-5.1, 5.0], [15.1, 5.0], [0.0, 2.9], [0.0, 13.1], [np.nan, 5.0]])
    np.testing.assert_array_equal(c.is_free(pts), [True, False, False, False, False, False])
    assert c.is_free(np.zeros((3, 4, 2)) + [0.0, 5.0]).shape == (3, 4)


def test_clearance_equals_hand_computed_distances():
    c = grid_with_land([(5, 5), (0, 9)], res=2.0)  # land cell centres at (11, 11) and (19, 1) m
    pts = np.array(
        [
            [11.0, 11.0],  # on land
            [17.0, 19.0],  # cell (9, 8): (3, 4) cells from (5, 5) -> 5 cells = 10 m
            [17.9, 18.1],  # same cell -> same value (nearest-cell lookup)
            [19.0, 5.0],  # cell (2, 9): 2 cells above (0, 9) -> 4 m
            [1.0, 1.0],  # cell (0, 0): 5 cells from (5, 5) diagonally -> 2·√50 m; 9 from (0, 9)
            [-1.0, 1.0],  # outside -> 0
        ]
    )
    np.testing.assert_allclose(c.clearance(pts), [0.0, 10.0, 10.0, 4.0, 2 * np.sqrt(50), 0.0])
    assert np.all(np.isinf(Chart.empty(10, 10, 1.0).clearance(np.array([[3.0, 3.0]]))))
    assert c.clearance(np.zeros((2, 3, 2)) + 1.0).shape == (2, 3)
    # All points inside (the fast path) gives the same values as one point at a time (the
    # masked path, here forced by an outside point): cell edges, the far edge, the corners.
    ny, nx = c.water.shape
    edges = np.array([[0.0, 0.0], [2.0 * nx, 2.0 * ny], [2.0 * nx, 7.0], [6.0, 2.0 * ny],
                      [4.0, 6.0], [3.999999, 6.0]])  # fmt: skip
    rng = np.random.default_rng(1)
    pts = np.concatenate((edges, rng.uniform(0.0, 2.0 * nx, (200, 2))))
    fast = c.clearance(pts)
    outside = np.array([[-5.0, -5.0]])
    masked = np.array([c.clearance(np.concatenate((p[None], outside)))[0] for p in pts])
    np.testing.assert_array_equal(fast, masked)
    assert float(c.clearance(np.array([2.0 * nx, 2.0 * ny]))) == float(masked[1])


# --------------------------------------------------------------------------------------
# Builders
# --------------------------------------------------------------------------------------


def test_with_disks_area():
    r, res = 50.0, 1.0
    c = Chart.empty(200.0, 200.0, res).with_disks(np.array([[100.3, 99.6]]), r)
    # Cell-centre count of a disk: the lattice-point error is O(r^(2/3)) cells, well
    # inside 0.5 % for r = 50 cells.
    assert c.land_area_m2 == pytest.approx(np.pi * r**2, rel=5e-3)
    t = Chart.empty(200.0, 200.0, res).with_disks(np.array([[100.3, 99.6]]), r, touch=True)
    # Touch rule: covers the disk, and every marked cell is within r + √2·res of the centre.
    assert np.pi * r**2 < t.land_area_m2 < np.pi * (r + np.sqrt(2) * res) ** 2
    assert np.all(t.water <= c.water)  # touch marks a superset
    # Several disks, scalar or per-disk radii; a disk outside the grid changes nothing.
    two = Chart.empty(200.0, 200.0, 1.0).with_disks(np.array([[50, 50], [150, 150]]), [20, 30])
    assert two.land_area_m2 == pytest.approx(np.pi * (20**2 + 30**2), rel=1e-2)
    far = Chart.empty(200.0, 200.0, 2.0).with_disks(np.array([500.0, 500.0]), 10.0)
    assert far.water.all()
    with pytest.raises(ValueError, match="radii"):
        Chart.empty(10, 10, 1.0).with_disks(np.array([[1.0, 1.0]]), -1.0)


def test_with_polygons_area():
    base = Chart.empty(100.0, 100.0, 1.0)
    square = np.array([[10.0, 20.0], [40.0, 20.0], [40.0, 50.0], [10.0, 50.0]])
    # Edges on grid lines: centres are never on an edge, the count is exact: 30 × 30 cells.
    assert base.with_polygons([square]).land_area_m2 == 900.0
    tri = np.array([[5.2, 60.1], [95.7, 62.3], [50.4, 97.9]])
    x, y = tri[:, 0], tri[:, 1]
    area = 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
    assert base.with_polygons([tri]).land_area_m2 == pytest.approx(area, rel=1e-2)
    both = base.with_polygons([square, tri])
    assert both.land_area_m2 == pytest.approx(900.0 + area, rel=1e-2)
    # A thin strip (0.8 of a cell wide, at 30°, like the Luxi long-lines on a 5 m grid):
    # the centre rule leaves gaps that a crossing segment slips through; touch closes them.
    d = np.array([np.cos(np.pi / 6), np.sin(np.pi / 6)])
    n = np.array([-d[1], d[0]])
    p0 = np.array([20.0, 10.0])
    p1 = p0 + 60.0 * d
    strip = np.array([p0 - 0.4 * n, p1 - 0.4 * n, p1 + 0.4 * n, p0 + 0.4 * n])
    s = np.linspace(0.05, 0.95, 400)[:, None]
    a = p0 + s * (p1 - p0) - 3 * n
    b = p0 + s * (p1 - p0) + 3 * n
    assert base.with_polygons([strip]).segment_free(a, b).any()
    assert not base.with_polygons([strip], touch=True).segment_free(a, b).any()
    with pytest.raises(ValueError, match=r"\(n >= 3, 2\)"):
        base.with_polygons([np.zeros((2, 2))])


def test_empty_and_validation():
    c = Chart.empty(30.0, 20.0, 5.0, origin_xy=(100.0, 200.0))
    assert c.shape == (4, 6)
    assert (c.width_m, c.height_m) == (30.0, 20.0)
    assert c.bounds == ((100.0, 200.0), (130.0, 220.0))
    assert c.land_area_m2 == 0.0 and c.water_fraction == 1.0
    np.testing.assert_allclose(c.cell_centres()[0, 0], [102.5, 202.5])
    with pytest.raises(ValueError, match="whole number"):
        Chart.empty(31.0, 20.0, 5.0)
    with pytest.raises(ValueError, match="resolution_m"):
        Chart(np.ones((2, 2), bool), (0, 0), 0.0)
    with pytest.raises(ValueError, match="0-1 array"):
        Chart(np.full((2, 2), 3), (0, 0), 1.0)
    with pytest.raises(ValueError, match="2-D"):
        Chart(np.ones(4, bool), (0, 0), 1.0)
    with pytest.raises(ValueError):  # read-only: the chart is shared
        c.water[0, 0] = False
    assert c == Chart.empty(30.0, 20.0, 5.0, origin_xy=(100.0, 200.0))
    assert hash(c) == hash(Chart.empty(30.0, 20.0, 5.0, origin_xy=(100.0, 200.0)))
    assert c != c.with_disks(np.array([110.0, 210.0]), 4.0)


# --------------------------------------------------------------------------------------
# Geodesy and GeoJSON
# --------------------------------------------------------------------------------------


def test_radii_and_equirectangular_conversion():
    m, n = radii_of_curvature(0.0)
    assert n == pytest.approx(6378137.0)
    assert m == pytest.approx(6378137.0 * (1 - 0.00669437999014), rel=1e-12)
    origin = (121.189, 27.972)
    # The Luxi region's SE and NE corners (pyproj aeqd values from the data's metadata).
    got = lonlat_to_local(np.array([[121.2042459, 27.9719992], [121.2042474, 27.9828276]]), origin)
    np.testing.assert_allclose(got, [[1500.0, 0.0], [1500.0, 1200.0]], atol=0.2)
    xy = np.random.default_rng(1).uniform(-2000, 2000, size=(5, 3, 2))
    np.testing.assert_allclose(lonlat_to_local(local_to_lonlat(xy, origin), origin), xy, atol=1e-8)


def write_geojson(path, geometries, props=None):
    feats = [{"type": "Feature", "geometry": g, "properties": props or {}} for g in geometries]
    path.write_text(json.dumps({"type": "FeatureCollection", "features": feats}))
    return path


def ring_lonlat(xy, origin):
    closed = np.vstack((xy, xy[:1]))
    return local_to_lonlat(closed, origin).tolist()


def test_from_geojson_polygon_with_hole_and_multipolygon(tmp_path):
    origin = (10.0, 45.0)
    outer = np.array([[10.0, 10.0], [60.0, 10.0], [60.0, 50.0], [10.0, 50.0]])  # 50 × 40
    hole = np.array([[20.0, 20.0], [30.0, 20.0], [30.0, 30.0], [20.0, 30.0]])  # 10 × 10
    sq1 = np.array([[70.0, 0.0], [80.0, 0.0], [80.0, 10.0], [70.0, 10.0]])  # 10 × 10
    sq2 = np.array([[70.0, 60.0], [100.0, 60.0], [100.0, 80.0], [70.0, 80.0]])  # 30 × 20
    rings = [ring_lonlat(outer, origin), ring_lonlat(hole, origin)]
    poly = {"type": "Polygon", "coordinates": rings}
    multi = {
        "type": "MultiPolygon",
        "coordinates": [[ring_lonlat(sq1, origin)], [ring_lonlat(sq2, origin)]],
    }
    point = {"type": "Point", "coordinates": list(origin)}
    f = write_geojson(tmp_path / "land.geojson", [poly, multi, point])
    c = Chart.from_geojson(f, origin, 100.0, 80.0, 1.0)
    # Edges on grid lines (to ~1e-9 m after the lon/lat round trip): exact cell counts.
    assert c.land_area_m2 == 50 * 40 - 10 * 10 + 10 * 10 + 30 * 20
    assert c.is_free(np.array([25.0, 25.0]))  # in the hole
    assert not c.is_free(np.array([15.0, 15.0]))
    # Several files at once; a single path may be str or Path.
    f2 = write_geojson(tmp_path / "more.json", [multi])
    c2 = Chart.from_geojson([str(f2), f], origin, 100.0, 80.0, 1.0)
    assert c2 == c


# --------------------------------------------------------------------------------------
# PNG / NPY
# --------------------------------------------------------------------------------------


def test_png_round_trip(tmp_path):
    rng = np.random.default_rng(2)
    c = Chart(rng.random((17, 23)) > 0.3, (5.0, -10.0), 2.5)
    c.to_png(tmp_path / "chart.png")
    back = Chart.from_png(tmp_path / "chart.png", 2.5, (5.0, -10.0))
    assert back == c


def test_png_light_pixels_are_water_top_row_north(tmp_path):
    from matplotlib.image import imsave

    img = np.zeros((3, 4, 3), dtype=np.uint8)  # RGB, picture order
    img[0, :] = (255, 255, 255)  # top row (north): white -> water
    img[1, :] = (200, 180, 160)  # light grey-brown: luminance 0.73 -> water
    img[2, :] = (90, 60, 40)  # dark brown: land
    imsave(tmp_path / "rgb.png", img)
    c = Chart.from_png(tmp_path / "rgb.png", 10.0)
    assert c.shape == (3, 4)
    np.testing.assert_array_equal(c.water[:, 0], [False, True, True])  # row 0 = south


def test_npy_round_trip_and_orders(tmp_path):
    rng = np.random.default_rng(3)
    c = Chart(rng.random((9, 13)) > 0.5, (0.0, 0.0), 5.0)
    c.to_npy(tmp_path / "c.npy")
    assert Chart.from_npy(tmp_path / "c.npy", 5.0) == c
    ints = np.flipud(c.water).astype(np.uint8)  # picture order, 0-1 integers
    np.save(tmp_path / "ints.npy", ints)
    assert Chart.from_npy(tmp_path / "ints.npy", 5.0, north_up=True) == c


# --------------------------------------------------------------------------------------
# Bad files: one-line messages naming the path and what was expected
# --------------------------------------------------------------------------------------


def one_line_naming(excinfo, path):
    msg = str(excinfo.value)
    assert "\n" not in msg
    assert str(path) in msg
    return msg


def test_missing_files(tmp_path):
    for loader, name, expected in (
        (lambda p: Chart.from_png(p, 1.0), "nope.png", "PNG"),
        (lambda p: Chart.from_npy(p, 1.0), "nope.npy", ".npy"),
        (lambda p: Chart.from_geojson(p, (0.0, 0.0), 10.0, 10.0, 1.0), "nope.geojson", "GeoJSON"),
    ):
        with pytest.raises(FileNotFoundError) as e:
            loader(tmp_path / name)
        assert expected in one_line_naming(e, tmp_path / name)


def test_unreadable_files(tmp_path):
    bad_png = tmp_path / "bad.png"
    bad_png.write_text("this is not an image")
    with pytest.raises(ValueError) as e:
        Chart.from_png(bad_png, 1.0)
    assert "PNG" in one_line_naming(e, bad_png)

    bad_npy = tmp_path / "bad.npy"
    bad_npy.write_bytes(b"\x93NUMPY garbage")
    with pytest.raises(ValueError) as e:
        Chart.from_npy(bad_npy, 1.0)
    one_line_naming(e, bad_npy)

    np.save(tmp_path / "levels.npy", np.arange(12).reshape(3, 4))
    with pytest.raises(ValueError, match="0-1") as e:
        Chart.from_npy(tmp_path / "levels.npy", 1.0)
    one_line_naming(e, tmp_path / "levels.npy")

    np.save(tmp_path / "cube.npy", np.ones((2, 2, 2)))
    with pytest.raises(ValueError, match="2-D") as e:
        Chart.from_npy(tmp_path / "cube.npy", 1.0)

    bad_json = tmp_path / "bad.geojson"
    bad_json.write_text("{not json")
    with pytest.raises(ValueError, match="GeoJSON") as e:
        Chart.from_geojson(bad_json, (0.0, 0.0), 10.0, 10.0, 1.0)
    one_line_naming(e, bad_json)

    no_poly = write_geojson(tmp_path / "points.geojson", [{"type": "Point", "coordinates": [0, 0]}])
    with pytest.raises(ValueError, match="no polygon") as e:
        Chart.from_geojson(no_poly, (0.0, 0.0), 10.0, 10.0, 1.0)
    one_line_naming(e, no_poly)

    metres = write_geojson(
        tmp_path / "metres.geojson",
        [{"type": "Polygon", "coordinates": [[[0, 0], [500, 0], [500, 300], [0, 0]]]}],
    )
    with pytest.raises(ValueError, match="lon/lat") as e:
        Chart.from_geojson(metres, (0.0, 0.0), 10.0, 10.0, 1.0)
    one_line_naming(e, metres)


def test_with_margin_keeps_water_at_least_the_margin_from_land():
    # One land cell at (10, 10) on a 5 m grid. A 3 m margin (below the cell size) must still
    # take its 8 neighbours (gap 0: they touch it) and keep the cells two away (gap 5 m).
    water = np.ones((21, 21), bool)
    water[10, 10] = False
    chart = Chart(water, (0.0, 0.0), 5.0)
    grown = chart.with_margin(3.0)
    assert not grown.water[9:12, 9:12].any()
    assert grown.water[8, 10] and grown.water[10, 12] and grown.water[8, 8]
    assert int((~grown.water).sum()) == 9
    # Hand value for a larger margin: gaps are 5 m (axis, two cells away), 5*sqrt(2) = 7.07 m
    # (two cells away diagonally), 10 m; a 6 m margin keeps the 7.07 m and 10 m cells only.
    g6 = chart.with_margin(6.0)
    assert not g6.water[10, 12] and g6.water[8, 8] and g6.water[10, 13]
    # Every point of the kept water is at least the margin from the land square.
    rng = np.random.default_rng(0)
    pts = rng.uniform(0.0, 105.0, (20000, 2))
    pts = pts[grown.is_free(pts)]
    gap = np.hypot(
        np.maximum(np.abs(pts[:, 0] - 52.5) - 2.5, 0), np.maximum(np.abs(pts[:, 1] - 52.5) - 2.5, 0)
    )
    assert gap.min() >= 3.0
    assert chart.with_margin(0.0) is chart
