"""Tests of the shipped Luxi chart (auvsim.world.charts) against independent computations.

The reference land area is the OSM polygon projected to the local frame, clipped to the
region rectangle analytically (Sutherland-Hodgman against each of the four half-planes;
for a non-convex subject polygon this can leave zero-width bridges along the window
edges, which add no area) and measured with the shoelace formula.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from auvsim.world.charts import (
    LUXI_DIR,
    LUXI_GOAL_XY,
    LUXI_ORIGIN_LONLAT,
    LUXI_SIZE_M,
    LUXI_START_XY,
    MODELS_DIR,
    load_chart,
    luxi_chart,
)
from planner.chart.grid import Chart, lonlat_to_local


def clip_half_plane(poly: np.ndarray, axis: int, value: float, keep_above: bool) -> np.ndarray:
    out = []
    n = len(poly)
    for k in range(n):
        p, q = poly[k], poly[(k + 1) % n]
        p_in = p[axis] >= value if keep_above else p[axis] <= value
        q_in = q[axis] >= value if keep_above else q[axis] <= value
        if p_in:
            out.append(p)
        if p_in != q_in:
            t = (value - p[axis]) / (q[axis] - p[axis])
            out.append(p + t * (q - p))
    return np.array(out).reshape(-1, 2)


def shoelace(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def clipped_area(ring_lonlat: np.ndarray) -> float:
    poly = lonlat_to_local(ring_lonlat, LUXI_ORIGIN_LONLAT)[:-1]  # drop the closing vertex
    w, h = LUXI_SIZE_M
    for axis, value, above in ((0, 0.0, True), (0, w, False), (1, 0.0, True), (1, h, False)):
        poly = clip_half_plane(poly, axis, value, above)
    return shoelace(poly) if len(poly) >= 3 else 0.0


def osm_clipped_area() -> float:
    doc = json.loads((LUXI_DIR / "luxi_land_osm.geojson").read_text())
    total = 0.0
    for feat in doc["features"]:
        g = feat["geometry"]
        polys = [g["coordinates"]] if g["type"] == "Polygon" else g["coordinates"]
        for rings in polys:
            total += clipped_area(np.array(rings[0]))
            total -= sum(clipped_area(np.array(r)) for r in rings[1:])  # holes
    return total


def test_shipped_files_and_attribution():
    assert MODELS_DIR.is_dir() and MODELS_DIR.name == "models"
    for name in (
        "luxi_land_osm.geojson",
        "luxi_synthetic_cages.geojson",
        "luxi_mission_region.geojson",
        "luxi_grid_meta.json",
        "luxi_preview.png",
        "README.md",
    ):
        assert (LUXI_DIR / name).is_file(), name
    readme = (LUXI_DIR / "README.md").read_text()
    for phrase in ("SYNTHETIC", "© OpenStreetMap contributors", "ODbL", "LGPL", "27.9720 N"):
        assert phrase in readme, phrase
    cages = json.loads((LUXI_DIR / "luxi_synthetic_cages.geojson").read_text())
    assert all(f["properties"]["SYNTHETIC"] is True for f in cages["features"])
    assert cages["features"][-1]["geometry"]["type"] == "Point"  # the centre node (goal)
    goal = lonlat_to_local(np.array(cages["features"][-1]["geometry"]["coordinates"]),
                           LUXI_ORIGIN_LONLAT)  # fmt: skip
    np.testing.assert_allclose(goal, LUXI_GOAL_XY, atol=0.05)


def test_region_corners_map_to_the_local_rectangle():
    meta = json.loads((LUXI_DIR / "luxi_grid_meta.json").read_text())
    corners = meta["corners_lon_lat"]
    want = {"SW(0,0)": (0, 0), "SE(1500,0)": (1500, 0), "NE(1500,1200)": (1500, 1200),
            "NW(0,1200)": (0, 1200)}  # fmt: skip
    for key, xy in want.items():
        got = lonlat_to_local(np.array(corners[key]), LUXI_ORIGIN_LONLAT)
        np.testing.assert_allclose(got, xy, atol=0.2)  # aeqd vs equirectangular


def test_land_area_matches_clipped_osm_polygon():
    reference = osm_clipped_area()
    chart = luxi_chart(5.0, include_cages=False)
    assert chart.shape == (240, 300)
    assert chart.bounds == ((0.0, 0.0), LUXI_SIZE_M)
    # Measured: reference 285 894 m², chart 285 900 m² (relative difference 2e-5).
    assert chart.land_area_m2 == pytest.approx(reference, rel=0.02)
    assert chart.land_area_m2 == pytest.approx(reference, rel=1e-3)  # what it actually does
    # The water fraction agrees with the data preparer's grid (0.84119) to 2 cells in 72 000.
    meta = json.loads((LUXI_DIR / "luxi_grid_meta.json").read_text())
    assert chart.water_fraction == pytest.approx(meta["water_fraction"]["osm"], abs=1e-4)
    print(f"luxi 5 m land-only water fraction {chart.water_fraction:.5f}, "
          f"land {chart.land_area_m2:.0f} m² vs clipped polygon {reference:.0f} m²")  # fmt: skip


def test_synthetic_features_are_fully_covered():
    land_only = luxi_chart(5.0, include_cages=False)
    full = luxi_chart(5.0)
    doc = json.loads((LUXI_DIR / "luxi_synthetic_cages.geojson").read_text())
    feats = [f for f in doc["features"] if f["geometry"]["type"] == "Polygon"]
    assert len(feats) == 16  # 8 cages, B, B2, C0-C5 (plus the centre-node Point)
    exact = sum(clipped_area(np.array(f["geometry"]["coordinates"][0])) for f in feats)
    added = full.land_area_m2 - land_only.land_area_m2
    # Touch rule: at least the features' area (≈ 18 270 m²), at most their area grown by a
    # cell all round; measured 32 000 m² (water fraction 0.82340).
    assert exact == pytest.approx(8 * np.pi * 10**2 + 100 * 60 + 80 * 50 + 6 * 240 * 4, rel=2e-3)
    assert exact < added < 2.0 * exact
    assert full.water_fraction == pytest.approx(0.8234, abs=1e-4)
    # No-go: each feature's centroid is land, and no straight crossing of a 4 m long-line
    # strip slips through the raster.
    for f in feats:
        assert not full.is_free(np.array(f["properties"]["centroid_enu_m"])), f["properties"]["id"]
    for f in feats:
        if f["properties"]["block"] != "C":
            continue
        p = lonlat_to_local(np.array(f["geometry"]["coordinates"][0]), LUXI_ORIGIN_LONLAT)
        along = p[2] - p[1]
        d = along / np.linalg.norm(along)
        n = np.array([-d[1], d[0]])
        s = np.linspace(0.02, 0.98, 500)[:, None]
        mid = p[1] + s * along + 0.5 * (p[0] - p[1])
        assert not full.segment_free(mid - 8 * n, mid + 8 * n).any(), f["properties"]["id"]


def test_start_and_goal_on_water():
    chart = luxi_chart()
    pts = np.array([LUXI_START_XY, LUXI_GOAL_XY, (600.0, 200.0)])
    assert chart.is_free(pts).all()
    clearance = chart.clearance(pts)
    # Goal: the centre node of block A, 31.8 m from the centres of the four inner cages
    # (radius 10 m) -> 21.8 m to their rims; the grid's cell-centre value is 18.0 m.
    assert clearance[1] == pytest.approx(np.hypot(15.0, 10.0), abs=1e-9)
    assert 90.0 < clearance[0] < 100.0  # start: ~97 m from the coast
    # The goal is enclosed by cages on the grid only diagonally: it can be reached.
    assert chart.segment_free(np.array(LUXI_GOAL_XY), np.array([850.0, 300.0]))
    # The straight line start -> goal crosses the synthetic cluster B2 (560, 325).
    assert not chart.segment_free(np.array(LUXI_START_XY), np.array(LUXI_GOAL_XY))


def test_luxi_other_resolutions_and_variants():
    fine = luxi_chart(2.5)
    assert fine.shape == (480, 600)
    assert fine.is_free(np.array([LUXI_START_XY, LUXI_GOAL_XY])).all()
    gshhg = luxi_chart(5.0, include_cages=False, land="gshhg")
    assert gshhg.water_fraction == pytest.approx(0.64315, abs=1e-3)  # metadata: 0.64315
    assert luxi_chart() is luxi_chart()  # cached
    with pytest.raises(ValueError, match="land must be one of"):
        luxi_chart(land="nope")
    with pytest.raises(ValueError, match="whole number"):
        luxi_chart(7.0)


def test_load_chart(tmp_path):
    assert load_chart("luxi") == luxi_chart()
    assert load_chart("LUXI", include_cages=False) == luxi_chart(include_cages=False)
    c = luxi_chart()
    c.to_png(tmp_path / "c.png")
    c.to_npy(tmp_path / "c.npy")
    assert load_chart(str(tmp_path / "c.png"), resolution_m=5.0) == c
    assert load_chart(str(tmp_path / "c.npy"), resolution_m=5.0) == c
    geo = load_chart(
        "charts/luxi/luxi_land_osm.geojson",  # relative to MODELS_DIR
        origin_lonlat=LUXI_ORIGIN_LONLAT,
        size_m=LUXI_SIZE_M,
    )
    assert geo == luxi_chart(include_cages=False)
    for bad in ("atlantis", "chart.tif", ""):
        with pytest.raises(ValueError) as e:
            load_chart(bad)
        assert "\n" not in str(e.value) and "luxi" in str(e.value)
    with pytest.raises(ValueError, match="origin_lonlat"):
        load_chart(str(LUXI_DIR / "luxi_land_osm.geojson"))
    with pytest.raises(FileNotFoundError, match="missing.png"):
        load_chart(str(tmp_path / "missing.png"))
    assert isinstance(c, Chart)


def test_the_shipped_luxi_raster_is_the_rasterised_geojson(monkeypatch):
    """The default chart loads from models/charts/luxi/luxi_chart_5m.npz; that grid must be
    what rasterising the GeoJSON gives, and an out-of-date raster must not be used."""
    from auvsim.world import charts as charts

    shipped = charts._shipped_raster()
    assert shipped is not None, "run `python -m auvsim.world.charts` after changing the GeoJSON"
    np.testing.assert_array_equal(shipped, charts.rasterise_luxi(5.0, True, "osm").water)
    monkeypatch.setattr(charts, "_sources_digest", lambda land="osm": "changed")
    assert charts._shipped_raster() is None
