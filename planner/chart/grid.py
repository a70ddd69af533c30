"""The chart: a 0-1 occupancy grid of land and static no-go areas (Section 2, "land L").

The paper converts satellite imagery or charts into a 0-1 map in which 1 is accessible
water and 0 is the no-fly zone (land, reefs, islands, and static obstacles such as fish
cages). :class:`Chart` is that map: a boolean grid ``water`` of shape (ny, nx) whose row
index is the y (north-increasing) index, with the world coordinates of the lower-left
corner of cell [0, 0] and a square cell size. Everything is in the local ENU frame
(x east, y north, metres).

Cell (row j, column i) covers the closed square
``[x0 + i·res, x0 + (i+1)·res] × [y0 + j·res, y0 + (j+1)·res]``. Queries treat cells as
*closed* squares, so a point or segment that touches a land cell, even only on its
boundary, is not free. The chart's domain is the closed rectangle ``bounds``; anything
outside it is not free.

Builders: :meth:`Chart.empty`, :meth:`Chart.with_disks`, :meth:`Chart.with_polygons`,
:meth:`Chart.from_geojson` (WGS84 lon/lat polygons, converted to the local frame by
:func:`lonlat_to_local`), :meth:`Chart.from_png`, :meth:`Chart.from_npy`; writers
:meth:`Chart.to_png`, :meth:`Chart.to_npy`.

The class keeps the chart's API in one place and leans on three modules: the grid geometry
(the closed-cell supercover of points and segments, rasterising disks and polygons) is
:mod:`planner.chart.raster`, reading and writing the files is :mod:`planner.chart.files`, and
the lon/lat conversion is :mod:`planner.chart.lonlat` (re-exported here).

Rasterisation rule: by default a cell is land when its *centre* lies inside a polygon or
disk (``matplotlib.path.Path.contains_points``), which preserves area on average and is
what the shipped Luxi metadata uses. ``touch=True`` instead marks every cell that the
shape touches at all; that is conservative and is the right rule for no-go areas that
are thin compared with the cell (a 4 m long-line strip on a 5 m grid would otherwise
come out with gaps).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from functools import cached_property
from os import PathLike

import numpy as np

from planner.chart.files import (
    PathArg,
    read_geojson_polygons,
    read_npy_water,
    read_png_water,
    write_npy_water,
    write_png_water,
)
from planner.chart.lonlat import (
    WGS84_A_M,
    WGS84_F,
    local_to_lonlat,
    lonlat_to_local,
    radii_of_curvature,
)
from planner.chart.raster import (
    closed_range,
    rasterise_disks,
    rasterise_polygons,
    ring_array,
    segment_cells,
)

__all__ = [
    "WGS84_A_M",
    "WGS84_F",
    "Chart",
    "lonlat_to_local",
    "local_to_lonlat",
    "radii_of_curvature",
]


@dataclass(frozen=True)
class Chart:
    """A 0-1 map of the mission region (1 / True = water, 0 / False = land or no-go).

    Attributes:
        water: (ny, nx) bool; ``water[j, i]`` is the cell in row j (y, north-increasing)
            and column i (x, east-increasing). Stored as a read-only copy.
        origin_xy: world coordinates [m] of the lower-left (south-west) corner of cell [0, 0].
        resolution_m: cell size [m].
    """

    water: np.ndarray
    origin_xy: tuple[float, float] = (0.0, 0.0)
    resolution_m: float = 5.0

    def __post_init__(self) -> None:
        w = np.asarray(self.water)
        if w.ndim != 2 or w.shape[0] < 1 or w.shape[1] < 1:
            raise ValueError(f"Chart.water must be a non-empty 2-D array; got shape {w.shape}")
        if w.dtype != bool:
            if not np.issubdtype(w.dtype, np.number) or not np.all(np.isin(w, (0, 1))):
                raise ValueError(
                    "Chart.water must be bool or a 0-1 array (1 = water); got dtype "
                    f"{w.dtype} with values in [{w.min()}, {w.max()}]"
                )
        w = np.array(w, dtype=bool, copy=True)
        w.setflags(write=False)  # the chart is shared between planner, world and recorder
        res = float(self.resolution_m)
        if not np.isfinite(res) or res <= 0:
            raise ValueError(f"Chart.resolution_m must be finite and > 0; got {self.resolution_m}")
        o = tuple(float(c) for c in np.asarray(self.origin_xy, dtype=float).ravel())
        if len(o) != 2 or not all(np.isfinite(o)):
            raise ValueError(f"Chart.origin_xy must be two finite numbers; got {self.origin_xy}")
        object.__setattr__(self, "water", w)
        object.__setattr__(self, "origin_xy", o)
        object.__setattr__(self, "resolution_m", res)

    # Arrays make the generated __eq__/__hash__ unusable; compare by content instead.
    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Chart):
            return NotImplemented
        return (
            self.origin_xy == other.origin_xy
            and self.resolution_m == other.resolution_m
            and np.array_equal(self.water, other.water)
        )

    def __hash__(self) -> int:
        return hash((self.origin_xy, self.resolution_m, self.water.shape, self.water.tobytes()))

    # ---- geometry ----------------------------------------------------------------------

    @property
    def shape(self) -> tuple[int, int]:
        """(ny, nx)."""
        return self.water.shape

    @property
    def width_m(self) -> float:
        return self.water.shape[1] * self.resolution_m

    @property
    def height_m(self) -> float:
        return self.water.shape[0] * self.resolution_m

    @property
    def bounds(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """((xmin, ymin), (xmax, ymax)) of the closed domain [m]."""
        x0, y0 = self.origin_xy
        return (x0, y0), (x0 + self.width_m, y0 + self.height_m)

    @property
    def land_area_m2(self) -> float:
        return float((~self.water).sum()) * self.resolution_m**2

    @property
    def water_fraction(self) -> float:
        return float(self.water.mean())

    def cell_centres(self) -> np.ndarray:
        """World coordinates of every cell centre, (ny, nx, 2) [m]."""
        ny, nx = self.water.shape
        x0, y0 = self.origin_xy
        xs = x0 + (np.arange(nx) + 0.5) * self.resolution_m
        ys = y0 + (np.arange(ny) + 0.5) * self.resolution_m
        gx, gy = np.meshgrid(xs, ys)
        return np.stack((gx, gy), axis=-1)

    def _grid_uv(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        xy = np.asarray(xy, dtype=float)
        if xy.shape[-1:] != (2,):
            raise ValueError(f"points must have shape (..., 2); got {xy.shape}")
        u = (xy[..., 0] - self.origin_xy[0]) / self.resolution_m
        v = (xy[..., 1] - self.origin_xy[1]) / self.resolution_m
        return u, v

    def _inside(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        ny, nx = self.water.shape
        # NaN compares False, so NaN points are outside.
        return (u >= 0) & (u <= nx) & (v >= 0) & (v <= ny)

    def _water_at(self, i: np.ndarray, j: np.ndarray) -> np.ndarray:
        ny, nx = self.water.shape
        return self.water[np.clip(j, 0, ny - 1), np.clip(i, 0, nx - 1)]

    # ---- queries -----------------------------------------------------------------------

    def is_free(self, xy: np.ndarray) -> np.ndarray:
        """Whether points are in navigable water: (..., 2) [m] -> bool (...).

        A point is free when it lies in the closed domain and every closed cell that
        contains it is water (so a point on the edge of a land cell is not free). Points
        outside the grid, and NaN points, are not free. Agrees with
        ``segment_free(p, p)``.
        """
        u, v = self._grid_uv(xy)
        inside = self._inside(u, v)
        u = np.where(inside, u, 0.5)
        v = np.where(inside, v, 0.5)
        ilo, ihi = closed_range(u)
        jlo, jhi = closed_range(v)
        ok = inside
        for i in (ilo, ihi):
            for j in (jlo, jhi):
                ok = ok & self._water_at(i, j)
        return ok

    def segment_free(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Whether straight segments a -> b stay in water: a, b (..., 2) [m] -> bool (...).

        Exact on the grid: the segment is free iff it lies in the domain and no closed
        land cell meets it, so clipping a corner of a single land cell by any positive
        length (or touching it) makes it not free. Implemented as a vectorised supercover
        traversal (see ``_segment_cells``): the cells met are those containing an end
        point or a grid-line crossing; all crossings of all segments are generated at
        once, so the cost is proportional to the total number of cells crossed, with no
        per-segment Python loop. Exact up to floating-point rounding of the crossing
        positions (~1e-15 of a cell).
        """
        ua, va = self._grid_uv(a)
        ub, vb = self._grid_uv(b)
        ua, va, ub, vb = np.broadcast_arrays(ua, va, ub, vb)
        shape = ua.shape
        ua, va, ub, vb = (np.ravel(c) for c in (ua, va, ub, vb))
        # A segment is inside the convex domain iff both end points are.
        ok = self._inside(ua, va) & self._inside(ub, vb)
        # Collapse rejected segments to a harmless point so they add no crossings.
        ua, va, ub, vb = (np.where(ok, c, 0.5) for c in (ua, va, ub, vb))
        seg, i, j = segment_cells(ua, va, ub, vb)
        land_hits = np.bincount(seg, weights=~self._water_at(i, j), minlength=ok.size)
        return (ok & (land_hits == 0)).reshape(shape)

    def path_free(self, paths: np.ndarray) -> np.ndarray:
        """Whether polylines stay in water: (..., n, 2) [m] -> bool (...).

        Every consecutive segment must be :meth:`segment_free`; a one-point path is free
        iff its point is.
        """
        p = np.asarray(paths, dtype=float)
        if p.ndim < 2 or p.shape[-1] != 2 or p.shape[-2] < 1:
            raise ValueError(f"paths must have shape (..., n >= 1, 2); got {p.shape}")
        if p.shape[-2] == 1:
            return np.asarray(self.is_free(p[..., 0, :]))
        return np.asarray(self.segment_free(p[..., :-1, :], p[..., 1:, :]).all(axis=-1))

    @cached_property
    def clearance_grid_m(self) -> np.ndarray:
        """(ny, nx) distance [m] from each cell to the nearest land cell (0 on land, inf when
        there is none): the Euclidean distance transform, computed once per chart."""
        if self.water.all():
            return np.full(self.water.shape, np.inf)
        from scipy.ndimage import distance_transform_edt  # here: unpickling a chart needs no scipy

        return distance_transform_edt(self.water) * self.resolution_m

    @cached_property
    def derived(self) -> dict:
        """Results other modules compute from this chart (the lattice's open edges, the water
        routes' graph), held here so they live and die with it; keyed by what they depend
        on besides the chart. Not pickled (:meth:`__getstate__`)."""
        return {}

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state.pop("derived", None)  # caches are rebuilt on demand, never sent through a pipe
        return state

    def clearance(self, xy: np.ndarray) -> np.ndarray:
        """Distance to the nearest land cell [m]: (..., 2) -> (...).

        Nearest-cell lookup of the Euclidean distance transform of the grid
        (``scipy.ndimage.distance_transform_edt``): the value for a point is the distance
        from the centre of the cell that contains it to the centre of the nearest land
        cell, so it is a multiple of the cell geometry (``res·√(di² + dj²)``), 0 in land
        cells, ``inf`` on a chart without land, and 0 outside the grid (not free). It is
        not interpolated: it is meant for margins and metrics, not for gradients.
        """
        u, v = self._grid_uv(xy)
        ny, nx = self.water.shape
        inside = self._inside(u, v)
        if inside.all():  # the usual case (every tick of a mission): no masking needed
            # u, v >= 0 here, so truncation is the floor; the far edge maps to the last cell.
            i = np.minimum(u.astype(np.intp), nx - 1)
            j = np.minimum(v.astype(np.intp), ny - 1)
            return self.clearance_grid_m[j, i]
        i = np.clip(np.floor(np.where(inside, u, 0.0)).astype(np.intp), 0, nx - 1)
        j = np.clip(np.floor(np.where(inside, v, 0.0)).astype(np.intp), 0, ny - 1)
        return np.where(inside, self.clearance_grid_m[j, i], 0.0)

    # ---- builders ----------------------------------------------------------------------

    @classmethod
    def empty(
        cls,
        width_m: float,
        height_m: float,
        resolution_m: float = 5.0,
        origin_xy: tuple[float, float] = (0.0, 0.0),
    ) -> Chart:
        """All-water chart of ``width_m × height_m`` (each a whole number of cells)."""
        nx = _cells(width_m, resolution_m, "width_m")
        ny = _cells(height_m, resolution_m, "height_m")
        return cls(np.ones((ny, nx), dtype=bool), origin_xy, resolution_m)

    def _with_land(self, land: np.ndarray) -> Chart:
        return Chart(self.water & ~land, self.origin_xy, self.resolution_m)

    def with_margin(self, margin_m: float) -> Chart:
        """A copy whose water keeps every point at least ``margin_m`` from the original land.

        A water cell stays water only if the gap between it and the nearest land cell (the
        distance between the two squares, not between their centres) is at least
        ``margin_m``: for a land cell ``(di, dj)`` cells away the gap is
        ``res * hypot(max(|di| - 1, 0), max(|dj| - 1, 0))``. So a path the planner keeps
        inside the water of the result passes no nearer than ``margin_m`` to land (with the
        5 m luxi cells and the 3 m safety margin: one cell of land is added all round). The
        nearest land cell is taken by centre distance (``distance_transform_edt``'s
        indices), which can differ from the nearest by gap by at most one cell's diagonal.
        """
        if not margin_m > 0 or self.water.all():
            return self
        from scipy.ndimage import distance_transform_edt  # here: unpickling a chart needs no scipy

        _, (near_j, near_i) = distance_transform_edt(self.water, return_indices=True)
        jj, ii = np.indices(self.water.shape)
        di = np.maximum(np.abs(ii - near_i) - 1, 0)
        dj = np.maximum(np.abs(jj - near_j) - 1, 0)
        gap = float(self.resolution_m) * np.hypot(di, dj)
        return Chart(self.water & (gap >= float(margin_m)), self.origin_xy, self.resolution_m)

    def with_disks(
        self, centres: np.ndarray, radii: float | np.ndarray, touch: bool = False
    ) -> Chart:
        """A copy with static no-fly disks marked as land.

        Args:
            centres: (K, 2) or (2,) disk centres [m].
            radii: (K,) or scalar radii [m] (>= 0).
            touch: False: cells whose centre is within the radius (closed disk);
                True: every cell the closed disk meets (conservative).
        """
        c = np.atleast_2d(np.asarray(centres, dtype=float))
        if c.ndim != 2 or c.shape[1] != 2:
            raise ValueError(f"disk centres must have shape (K, 2); got {np.shape(centres)}")
        r = np.broadcast_to(np.asarray(radii, dtype=float), c.shape[:1])
        if not (np.all(np.isfinite(c)) and np.all(np.isfinite(r)) and np.all(r >= 0)):
            raise ValueError(f"disk centres must be finite and radii finite and >= 0; got {radii}")
        land = rasterise_disks(self.water.shape, self.origin_xy, self.resolution_m, c, r, touch)
        return self._with_land(land)

    def with_polygons(self, polygons_xy: Iterable[np.ndarray], touch: bool = False) -> Chart:
        """A copy with polygons (local frame, each an (n, 2) ring [m]) marked as land.

        ``touch=False`` marks cells whose centre is inside a polygon
        (``matplotlib.path.Path.contains_points``); ``touch=True`` marks every cell that
        a polygon meets (centre inside, or the outline passes through the cell).
        """
        shapes: list[tuple[np.ndarray, list[np.ndarray]]] = [
            (ring_array(p, "polygon"), []) for p in polygons_xy
        ]
        return self._with_land(self._rasterise(shapes, touch))

    def _rasterise(
        self, shapes: Sequence[tuple[np.ndarray, Sequence[np.ndarray]]], touch: bool
    ) -> np.ndarray:
        """Land mask of polygons-with-holes [(exterior (n, 2), [hole (m, 2), ...]), ...]."""
        return rasterise_polygons(
            self.water.shape, self.origin_xy, self.resolution_m, shapes, touch
        )

    @classmethod
    def from_geojson(
        cls,
        paths: PathArg | Sequence[PathArg],
        origin_lonlat: tuple[float, float],
        width_m: float,
        height_m: float,
        resolution_m: float = 5.0,
        touch: bool = False,
    ) -> Chart:
        """Chart of the region ``[0, width_m] × [0, height_m]`` from GeoJSON land polygons.

        Args:
            paths: one GeoJSON file or several (their polygons are all land). Each holds a
                FeatureCollection, a Feature or a bare geometry; Polygon and MultiPolygon
                geometries (holes respected) in WGS84 lon/lat degrees are used, other
                geometry types (points, lines) are ignored. A file with no polygon at all
                is an error.
            origin_lonlat: (lon, lat) [deg] of the local origin = SW corner of the region.
            width_m, height_m: region size [m], whole multiples of ``resolution_m``.
            resolution_m: cell size [m].
            touch: rasterisation rule (see :meth:`with_polygons`).
        """
        if isinstance(paths, (str, PathLike)):
            paths = [paths]
        chart = cls.empty(width_m, height_m, resolution_m)
        shapes = []
        for p in paths:
            for ext, holes in read_geojson_polygons(p):
                shapes.append(
                    (
                        lonlat_to_local(ext, origin_lonlat),
                        [lonlat_to_local(h, origin_lonlat) for h in holes],
                    )
                )
        return chart._with_land(chart._rasterise(shapes, touch))

    @classmethod
    def from_png(
        cls, path: PathArg, resolution_m: float, origin_xy: tuple[float, float] = (0.0, 0.0)
    ) -> Chart:
        """Chart from an image: light pixels (luminance >= 0.5) are water.

        The image is in picture order (top row = northern edge); one pixel is one cell.
        Colour images are reduced to luminance (Rec. 601 weights); alpha is ignored.
        """
        return cls(read_png_water(path), origin_xy, resolution_m)

    @classmethod
    def from_npy(
        cls,
        path: PathArg,
        resolution_m: float,
        origin_xy: tuple[float, float] = (0.0, 0.0),
        north_up: bool = False,
    ) -> Chart:
        """Chart from a NumPy ``.npy`` 0-1 (or bool) array, 1 = water.

        By default the array is in chart order (row 0 = southern edge, like
        :attr:`water` and :meth:`to_npy`); ``north_up=True`` reads picture order (row 0 =
        northern edge, like the shipped ``luxi_grid_meta.json`` grid).
        """
        return cls(read_npy_water(path, north_up), origin_xy, resolution_m)

    def to_png(self, path: PathArg) -> None:
        """Write the chart as a black (land) and white (water) PNG in picture order."""
        write_png_water(path, self.water)

    def to_npy(self, path: PathArg) -> None:
        """Write ``water`` as a bool ``.npy`` array in chart order (row 0 = south)."""
        write_npy_water(path, self.water)


# --------------------------------------------------------------------------------------
# Helpers
# --------------------------------------------------------------------------------------


def _cells(length_m: float, resolution_m: float, what: str) -> int:
    res = float(resolution_m)
    if not np.isfinite(res) or res <= 0:
        raise ValueError(f"resolution_m must be finite and > 0; got {resolution_m}")
    n = float(length_m) / res
    k = int(round(n))
    if not np.isfinite(n) or k < 1 or abs(n - k) > 1e-9 * max(1.0, n):
        raise ValueError(f"{what} = {length_m} m must be a positive whole number of {res} m cells")
    return k
