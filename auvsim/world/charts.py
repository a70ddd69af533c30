"""Charts shipped with the testbed, and loading a chart from a scenario's ``chart`` field.

The Luxi Island chart (paper Section 5.4) is rebuilt from the GeoJSON layers in
``models/charts/luxi/`` (see the README there for the frame, the licences and the fact
that the cage layout is SYNTHETIC): OpenStreetMap land, plus the synthetic aquaculture
no-go areas marked as land.

The default chart (5 m cells, OSM land, cages) also ships rasterised,
``models/charts/luxi/luxi_chart_5m.npz``, with the SHA-256 of the GeoJSON files it was made
from: a run loads it (a few milliseconds) instead of rasterising (about 0.25 s with the
import of matplotlib), and falls back to rasterising if the GeoJSON no longer matches.
``python -m auvsim.world.charts`` writes it again; a test holds it equal to the rasterisation.
"""

from __future__ import annotations

import hashlib
from functools import lru_cache
from pathlib import Path

import numpy as np

from auvsim.resources import models_dir
from planner.chart.grid import Chart

__all__ = [
    "LUXI_CAGES_FILE",
    "LUXI_DIR",
    "LUXI_GOAL_XY",
    "LUXI_ORIGIN_LONLAT",
    "LUXI_SIZE_M",
    "LUXI_START_XY",
    "MODELS_DIR",
    "load_chart",
    "luxi_chart",
    "rasterise_luxi",
    "write_luxi_raster",
]

#: The shipped data folder (``auvsim/models`` package data; ``models/`` in a checkout).
MODELS_DIR = models_dir()
LUXI_DIR = MODELS_DIR / "charts" / "luxi"

#: (lon, lat) [deg] of the Luxi region's SW corner = local origin (0, 0).
LUXI_ORIGIN_LONLAT = (121.1890, 27.9720)
#: Region size (east, north) [m].
LUXI_SIZE_M = (1500.0, 1200.0)
#: Start in the south-west open water and goal = the centre node of cage block A [m].
LUXI_START_XY = (40.0, 60.0)
LUXI_GOAL_XY = (850.0, 500.0)

_LAND_FILES = {"osm": "luxi_land_osm.geojson", "gshhg": "luxi_land_gshhg.geojson"}
_CAGES_FILE = "luxi_synthetic_cages.geojson"
#: The synthetic cage polygons (lon/lat GeoJSON; the figures draw them apart from the land).
LUXI_CAGES_FILE = LUXI_DIR / _CAGES_FILE
#: The shipped raster of the default chart, and the settings it was made with.
LUXI_RASTER = LUXI_DIR / "luxi_chart_5m.npz"
_RASTER_KEY = (5.0, True, "osm")


def luxi_chart(resolution_m: float = 5.0, include_cages: bool = True, land: str = "osm") -> Chart:
    """The Luxi Island mission chart: 1500 m × 1200 m, origin 27.9720 N 121.1890 E.

    Args:
        resolution_m: cell size [m]; must divide 1500 and 1200.
        include_cages: also mark the SYNTHETIC cage / raft / long-line areas as land. They
            are rasterised with ``touch=True`` (every cell they touch), because the 4 m
            long-line strips are thinner than a 5 m cell and the cell-centre rule would
            leave gaps in them. Land uses the cell-centre rule.
        land: "osm" (the chart's land, ODbL) or "gshhg" (sensitivity variant, LGPL).

    The result is cached (a :class:`Chart` is immutable), so calling this per run is cheap.
    """
    if land not in _LAND_FILES:
        raise ValueError(f"luxi land must be one of {sorted(_LAND_FILES)}; got {land!r}")
    return _luxi_chart_cached(float(resolution_m), bool(include_cages), land)


@lru_cache(maxsize=8)
def _luxi_chart_cached(resolution_m: float, include_cages: bool, land: str) -> Chart:
    if (resolution_m, include_cages, land) == _RASTER_KEY:
        shipped = _shipped_raster()
        if shipped is not None:
            return Chart(shipped, (0.0, 0.0), resolution_m)
    return rasterise_luxi(resolution_m, include_cages, land)


def _sources_digest(land: str = "osm") -> str:
    """SHA-256 over the GeoJSON files the default chart is made from."""
    h = hashlib.sha256()
    for name in (_LAND_FILES[land], _CAGES_FILE):
        h.update((LUXI_DIR / name).read_bytes())
    return h.hexdigest()


def _shipped_raster() -> np.ndarray | None:
    """The shipped water grid of the default chart, or None if missing or out of date."""
    try:
        with np.load(LUXI_RASTER) as f:
            if str(f["sources_sha256"]) != _sources_digest():
                return None
            shape = tuple(int(n) for n in f["shape"])
            bits = np.unpackbits(f["water_bits"], count=shape[0] * shape[1])
    except (OSError, KeyError, ValueError):
        return None
    return bits.reshape(shape).astype(bool)


def write_luxi_raster(path: Path = LUXI_RASTER) -> Path:
    """Rasterise the default chart from its GeoJSON and write it where runs look for it."""
    water = rasterise_luxi(*_RASTER_KEY).water
    np.savez_compressed(
        path,
        water_bits=np.packbits(water.ravel()),
        shape=np.array(water.shape),
        sources_sha256=np.array(_sources_digest()),
    )
    return path


def rasterise_luxi(resolution_m: float, include_cages: bool, land: str) -> Chart:
    """The Luxi chart rasterised from its GeoJSON layers (what :func:`luxi_chart` documents)."""
    width, height = LUXI_SIZE_M
    chart = Chart.from_geojson(
        LUXI_DIR / _LAND_FILES[land], LUXI_ORIGIN_LONLAT, width, height, resolution_m
    )
    if include_cages:
        cages = Chart.from_geojson(
            LUXI_DIR / _CAGES_FILE, LUXI_ORIGIN_LONLAT, width, height, resolution_m, touch=True
        )
        chart = Chart(chart.water & cages.water, chart.origin_xy, chart.resolution_m)
    return chart


def load_chart(
    spec: str,
    resolution_m: float = 5.0,
    origin_xy: tuple[float, float] = (0.0, 0.0),
    origin_lonlat: tuple[float, float] | None = None,
    size_m: tuple[float, float] | None = None,
    include_cages: bool = True,
) -> Chart:
    """A chart from a scenario's ``chart`` field.

    Args:
        spec: ``"luxi"`` (the shipped chart, :func:`luxi_chart`) or a path to a
            ``.geojson``/``.json`` (lon/lat land polygons; needs ``origin_lonlat`` and
            ``size_m``), ``.png`` (light = water, one pixel per cell, top row north) or
            ``.npy`` (0-1 array, 1 = water, row 0 south) file. A relative path that does
            not exist from the working directory is also tried under ``MODELS_DIR``.
        resolution_m: cell size [m].
        origin_xy: world position of the grid's SW corner [m] (PNG/NPY).
        origin_lonlat: (lon, lat) [deg] of the local origin (GeoJSON).
        size_m: (width, height) of the region [m] (GeoJSON).
        include_cages: for ``"luxi"`` only.
    """
    if not isinstance(spec, str) or not spec.strip():
        raise ValueError(
            f"chart spec must be 'luxi' or a path to a .geojson/.png/.npy file; got {spec!r}"
        )
    if spec.strip().lower() == "luxi":
        return luxi_chart(resolution_m, include_cages)
    path = Path(spec).expanduser()
    if not path.is_absolute() and not path.exists() and (MODELS_DIR / path).exists():
        path = MODELS_DIR / path
    suffix = path.suffix.lower()
    if suffix in (".geojson", ".json"):
        if origin_lonlat is None or size_m is None:
            raise ValueError(
                f"chart {path}: a GeoJSON chart needs origin_lonlat=(lon, lat) and "
                f"size_m=(width, height); got origin_lonlat={origin_lonlat}, size_m={size_m}"
            )
        return Chart.from_geojson(path, origin_lonlat, size_m[0], size_m[1], resolution_m)
    if suffix == ".png":
        return Chart.from_png(path, resolution_m, origin_xy)
    if suffix == ".npy":
        return Chart.from_npy(path, resolution_m, origin_xy)
    raise ValueError(
        f"unknown chart spec {spec!r}: expected 'luxi' or a path ending in .geojson, .png or .npy"
    )


if __name__ == "__main__":
    print(f"wrote {write_luxi_raster()}")
