"""Re-sensing for the unknown: a re-plan trigger for unexplored water ahead (issue 11, item 4).

The paper's trigger (Eq. 35) fires when a *track's* predicted covariance grows; with no
track at all (the H-ADCP saw no vortex before departure) it never fires, the sensors stay in
standby and nothing is discovered on the way. The paper expects the AUV to "approach the
undetected area gradually" and re-sense (Sec. 4.1). This module keeps the map of the water
the H-ADCP has covered and fires when the path ahead leaves it:

* :class:`CoverageMap` - a boolean grid over the chart (``coverage_cell_m`` cells); a cell is
  covered once its centre has lain within the footprint of an H-ADCP beam: within
  ``half_width`` of the segment from the vehicle to the beam tip (``range_m`` ahead), since a
  vortex centred there would have been sensed (``influence_factor × δ``);
* :func:`unexplored_share` - the share of the next ``lookahead_m`` metres of the remaining
  path whose points lie in uncovered cells;
* :class:`ResenseTrigger` - fires when that share exceeds ``unexplored_share``, or when
  ``max_interval_s`` has passed since the last plan (the forecast of what was seen also ages).
  The mission loop then wakes the sensors for ``replan.sensing_s`` and re-plans, as for
  Eq. 35; the reported expected time stays that of the last plan.

On by default only where the scenario says so (``scenario.resense_unexplored``: luxi), off for
the paper's open-water tables (``mission.replan.unexplored`` = auto | on | off).
"""

from __future__ import annotations

import numpy as np

__all__ = ["CoverageMap", "ResenseTrigger", "unexplored_share"]


class CoverageMap:
    """Which water the H-ADCP has covered: a boolean grid over the chart's bounds."""

    def __init__(
        self, bounds: tuple[tuple[float, float], tuple[float, float]], cell_m: float = 20.0
    ) -> None:
        if not cell_m > 0:
            raise ValueError(f"coverage cell size must be > 0 m; got {cell_m}")
        (x0, y0), (x1, y1) = bounds
        self.origin = np.array([x0, y0], dtype=float)
        self.cell_m = float(cell_m)
        self.shape = (
            max(1, int(np.ceil((y1 - y0) / cell_m))),
            max(1, int(np.ceil((x1 - x0) / cell_m))),
        )
        self.covered = np.zeros(self.shape, dtype=bool)
        iy, ix = np.indices(self.shape)
        self._centres = self.origin + (np.stack((ix, iy), axis=-1) + 0.5) * self.cell_m

    def mark_beam(
        self, own_xy: np.ndarray, heading_rad: float, range_m: float, half_width_m: float
    ) -> None:
        """Cover every cell whose centre lies within ``half_width_m`` of the beam segment."""
        a = np.asarray(own_xy, dtype=float)
        b = a + range_m * np.array([np.cos(heading_rad), np.sin(heading_rad)])
        # Only the cells around the beam can be covered: test the block of centres inside its
        # bounding box grown by the half width (a beam covers a few dozen of the thousands of
        # cells, and this runs every sensing tick). One cell of slack on each side.
        lo = (np.minimum(a, b) - half_width_m - self.origin) / self.cell_m - 1.5
        hi = (np.maximum(a, b) + half_width_m - self.origin) / self.cell_m + 1.5
        ny, nx = self.shape
        i0, i1 = max(0, int(np.floor(lo[0]))), min(nx, int(np.ceil(hi[0])))
        j0, j1 = max(0, int(np.floor(lo[1]))), min(ny, int(np.ceil(hi[1])))
        if i0 >= i1 or j0 >= j1:
            return
        ab = b - a
        ap = self._centres[j0:j1, i0:i1] - a
        L2 = float(ab @ ab)
        u = np.clip((ap @ ab) / L2, 0.0, 1.0) if L2 > 0 else np.zeros(ap.shape[:2])
        d = ap - u[..., None] * ab
        self.covered[j0:j1, i0:i1] |= (d[..., 0] ** 2 + d[..., 1] ** 2) <= half_width_m**2

    def is_covered(self, xy: np.ndarray) -> np.ndarray:
        """Covered flag of points ``xy`` (..., 2); points off the grid count as uncovered."""
        xy = np.asarray(xy, dtype=float)
        return self.is_covered_xy(xy[..., 0], xy[..., 1])

    def is_covered_xy(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """:meth:`is_covered` of points given as coordinate arrays ``x``, ``y`` (same shape)."""
        ix = np.floor((x - self.origin[0]) / self.cell_m).astype(int)
        iy = np.floor((y - self.origin[1]) / self.cell_m).astype(int)
        inside = (ix >= 0) & (iy >= 0) & (ix < self.shape[1]) & (iy < self.shape[0])
        if inside.all():  # the usual case: no masking needed
            return self.covered[iy, ix]
        out = np.zeros(np.shape(x), dtype=bool)
        out[inside] = self.covered[iy[inside], ix[inside]]
        return out

    @property
    def covered_fraction(self) -> float:
        return float(self.covered.mean())


def unexplored_share(
    path: np.ndarray, coverage: CoverageMap, lookahead_m: float, step_m: float = 5.0
) -> float:
    """Share of the first ``lookahead_m`` of ``path`` (n, 2) lying in uncovered water.

    The path is resampled every ``step_m`` along its length; 0 for a path shorter than a step.
    """
    path = np.asarray(path, dtype=float).reshape(-1, 2)
    if len(path) < 2:
        return 0.0
    s = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(path, axis=0).T))))
    end = min(float(lookahead_m), float(s[-1]))
    if end < step_m:
        return 0.0
    q = np.arange(0.5 * step_m, end, step_m)
    covered = coverage.is_covered_xy(np.interp(q, s, path[:, 0]), np.interp(q, s, path[:, 1]))
    return (q.size - int(np.count_nonzero(covered))) / q.size  # the mean of "not covered"


class ResenseTrigger:
    """Fires for unexplored water ahead or an old plan (see the module docstring)."""

    def __init__(
        self,
        enabled: bool,
        share: float,
        max_interval_s: float,
        lookahead_m: float,
        min_gap_s: float = 60.0,
    ) -> None:
        if not 0.0 <= share <= 1.0:
            raise ValueError(f"unexplored_share must be in [0, 1]; got {share}")
        if not max_interval_s > 0:
            raise ValueError(f"max_interval_s must be > 0; got {max_interval_s}")
        self.enabled = bool(enabled)
        self.share = float(share)
        self.max_interval_s = float(max_interval_s)
        self.lookahead_m = float(lookahead_m)
        # The unexplored test waits this long after a plan: a re-sense covers the water the
        # beam can reach, and what it cannot reach would otherwise fire again at once.
        self.min_gap_s = float(min_gap_s)
        self.last_reason = ""

    @classmethod
    def from_config(cls, cfg, lookahead_m: float) -> ResenseTrigger:
        rp = cfg.mission.replan
        mode = str(rp.get("unexplored", "auto"))
        if mode not in ("auto", "on", "off"):
            raise ValueError(f"mission.replan.unexplored {mode!r} unknown; accepted: auto, on, off")
        enabled = mode == "on" or (
            mode == "auto" and bool(cfg.scenario.get("resense_unexplored", False))
        )
        return cls(
            enabled,
            float(rp.get("unexplored_share", 0.25)),
            float(rp.get("max_interval_s", 300.0)),
            lookahead_m,
            min_gap_s=3.0 * float(rp.sensing_s),
        )

    def due(self, t_s: float, last_plan_t_s: float, remaining_path, coverage) -> bool:
        """True when the path ahead leaves the sensed water, or the plan is too old.

        ``remaining_path``: the path ahead (n, 2) or None, or a callable giving it, called
        only once the minimum gap after the last plan has passed (the mission asks every
        tick, and in the gap the answer is no anyway).
        """
        if not self.enabled:
            return False
        if t_s - last_plan_t_s >= self.max_interval_s:
            self.last_reason = "max_interval"
            return True
        if t_s - last_plan_t_s < self.min_gap_s:
            return False
        if callable(remaining_path):
            remaining_path = remaining_path()
        if remaining_path is not None:
            share = unexplored_share(remaining_path, coverage, self.lookahead_m)
            if share > self.share:
                self.last_reason = f"unexplored {share:.2f}"
                return True
        return False
