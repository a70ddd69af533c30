"""Chart files: GeoJSON land polygons, PNG images and NPY arrays in, PNG and NPY out.

The file side of :class:`planner.chart.grid.Chart`'s builders (``from_geojson``, ``from_png``,
``from_npy``) and writers (``to_png``, ``to_npy``): each reader checks its file and returns
plain arrays (a water grid in chart order, row 0 = south, or polygons in lon/lat degrees),
or raises one ``ValueError`` (``FileNotFoundError`` for a missing file) that names the file
and what was expected. matplotlib, which reads and writes the PNG files, is imported only
when a PNG is read or written.
"""

from __future__ import annotations

import json
from os import PathLike
from pathlib import Path

import numpy as np

from planner.chart.raster import ring_array

__all__ = [
    "PathArg",
    "read_geojson_polygons",
    "read_npy_water",
    "read_png_water",
    "write_npy_water",
    "write_png_water",
]

PathArg = str | PathLike

#: Rec. 601 luminance weights of R, G, B.
_LUMA = np.array([0.299, 0.587, 0.114])


def read_png_water(path: PathArg) -> np.ndarray:
    """Water grid (ny, nx) bool in chart order from a PNG (light pixels = water)."""
    from matplotlib.image import imread

    p = _existing(path, "a PNG image (light pixels = water)")
    try:
        raw = np.asarray(imread(p))
    except Exception as err:  # PIL raises a zoo of types for a bad file
        raise ValueError(
            f"cannot read chart file {p}: expected a PNG image (light pixels = water); "
            f"{type(err).__name__}: {err}"
        ) from None
    # imread gives floats in [0, 1] for PNG but raw integers for other formats.
    img = raw.astype(float)
    if raw.dtype.kind in "ui":
        img /= float(np.iinfo(raw.dtype).max)
    if img.ndim == 3:
        img = img[..., :3] @ _LUMA if img.shape[2] >= 3 else img[..., 0]
    if img.ndim != 2:
        raise ValueError(f"cannot read chart file {p}: expected a 2-D image, got shape {img.shape}")
    return np.flipud(img >= 0.5)


def read_npy_water(path: PathArg, north_up: bool = False) -> np.ndarray:
    """Water grid (ny, nx) bool in chart order from a ``.npy`` 0-1 array (1 = water)."""
    p = _existing(path, "a .npy 2-D 0-1 array (1 = water)")
    try:
        arr = np.load(p, allow_pickle=False)
    except Exception as err:
        raise ValueError(
            f"cannot read chart file {p}: expected a .npy 2-D 0-1 array (1 = water); "
            f"{type(err).__name__}: {err}"
        ) from None
    if not isinstance(arr, np.ndarray) or arr.ndim != 2:
        raise ValueError(
            f"cannot read chart file {p}: expected a 2-D 0-1 array, got shape {np.shape(arr)}"
        )
    if arr.dtype != bool and (
        not np.issubdtype(arr.dtype, np.number) or not np.all(np.isin(arr, (0, 1)))
    ):
        raise ValueError(
            f"cannot read chart file {p}: expected a 0-1 array (1 = water), got dtype "
            f"{arr.dtype} with values outside {{0, 1}}"
        )
    arr = arr.astype(bool)
    return np.flipud(arr) if north_up else arr


def write_png_water(path: PathArg, water: np.ndarray) -> None:
    """Write a water grid as a black (land) and white (water) PNG in picture order."""
    from matplotlib.image import imsave

    imsave(Path(path), np.flipud(water).astype(float), cmap="gray", vmin=0.0, vmax=1.0)


def write_npy_water(path: PathArg, water: np.ndarray) -> None:
    """Write a water grid as a bool ``.npy`` array in chart order (row 0 = south)."""
    np.save(Path(path), np.asarray(water))


def _existing(path: PathArg, expected: str) -> Path:
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"chart file not found: {p} (expected {expected})")
    return p


def read_geojson_polygons(path: PathArg) -> list[tuple[np.ndarray, list[np.ndarray]]]:
    """Polygons of a GeoJSON file as [(exterior (n, 2), [holes]), ...] in lon/lat degrees."""
    expected = "GeoJSON with Polygon/MultiPolygon geometries in WGS84 lon/lat"
    p = _existing(path, expected)
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise ValueError(
            f"cannot read chart file {p}: expected {expected}; {type(err).__name__}: {err}"
        ) from None

    geoms: list[dict] = []

    def collect(obj: object) -> None:
        if not isinstance(obj, dict):
            raise ValueError(f"cannot read chart file {p}: expected {expected}; found {obj!r:.60}")
        kind = obj.get("type")
        if kind == "FeatureCollection":
            for f in obj.get("features", []):
                collect(f)
        elif kind == "Feature":
            if obj.get("geometry") is not None:
                collect(obj["geometry"])
        elif kind == "GeometryCollection":
            for g in obj.get("geometries", []):
                collect(g)
        elif kind in ("Polygon", "MultiPolygon"):
            geoms.append(obj)
        elif kind not in ("Point", "MultiPoint", "LineString", "MultiLineString"):
            raise ValueError(
                f"cannot read chart file {p}: expected {expected}; unknown GeoJSON type {kind!r}"
            )

    collect(doc)
    out = []
    for g in geoms:
        polys = [g["coordinates"]] if g["type"] == "Polygon" else g["coordinates"]
        for rings in polys:
            try:
                arrs = [np.asarray(r, dtype=float)[:, :2] for r in rings]
                arrs = [ring_array(r, "ring") for r in arrs]
            except (ValueError, IndexError, TypeError) as err:
                raise ValueError(f"cannot read chart file {p}: bad polygon ring; {err}") from None
            if not arrs:
                continue
            allc = np.vstack(arrs)
            if np.any(np.abs(allc[:, 0]) > 180) or np.any(np.abs(allc[:, 1]) > 90):
                raise ValueError(
                    f"cannot read chart file {p}: coordinates are not WGS84 lon/lat degrees "
                    f"(found x in [{allc[:, 0].min():.6g}, {allc[:, 0].max():.6g}], "
                    f"y in [{allc[:, 1].min():.6g}, {allc[:, 1].max():.6g}])"
                )
            out.append((arrs[0], arrs[1:]))
    if not out:
        raise ValueError(f"cannot read chart file {p}: expected {expected}; found no polygon")
    return out
