"""Current fields drawn as arrows on a grid: the true current and each forecast's.

Two choices make the arrows readable and the file small:

* one display scale for the whole recording, fixed by the first field drawn, so arrow
  lengths compare across time and between the truth and the forecasts (an arrow's length
  is speed times that scale in seconds, not metres);
* the grid is the same at every time and Rerun joins components latest-at, so an
  entity's origins are logged once and later rows carry only the vectors: that halves
  the bytes of the largest entities of a recording.
"""

from __future__ import annotations

import numpy as np

from auvsim.recording.entities import Bounds
from auvsim.recording.shapes import grid_points


class CurrentArrows:
    """Samples current fields on a grid (land cells dropped) and logs them as arrows."""

    def __init__(self) -> None:
        #: The chart whose land cells get no arrow (set by the recorder's ``log_setup``).
        self.chart = None
        self.scale_s: float | None = None  # display seconds per (m/s), fixed at first use
        self._origins: dict[str, np.ndarray] = {}  # last origins logged per entity

    def sample(
        self, field, bounds: Bounds, t_s: float, grid_n: int
    ) -> tuple[np.ndarray, np.ndarray]:
        """Grid origins and display vectors of a current field at ``t_s`` (land cells dropped)."""
        pts = grid_points(bounds, grid_n)
        if self.chart is not None:
            pts = pts[self.chart.is_free(pts)]
        vel = np.asarray(field.velocity(pts, float(t_s)), float).reshape(-1, 2)
        if self.scale_s is None:
            vmax = float(np.max(np.hypot(vel[:, 0], vel[:, 1]), initial=0.0))
            if vmax > 0.0:
                (x0, y0), (x1, y1) = bounds
                spacing = min(x1 - x0, y1 - y0) / grid_n
                # The fastest arrow of the first field logged spans 80 % of a grid cell.
                self.scale_s = 0.8 * spacing / vmax
        scale = 1.0 if self.scale_s is None else self.scale_s
        return pts, vel * scale

    def log(self, rec, rr, entity: str, pts: np.ndarray, vec: np.ndarray, colour) -> None:
        """Arrows at the stream's current time; origins (and colour) only when the grid changed."""
        last = self._origins.get(entity)
        if last is not None and last.shape == pts.shape and np.array_equal(last, pts):
            rec.log(entity, rr.Arrows2D.from_fields(vectors=vec))
        else:
            rec.log(entity, rr.Arrows2D(origins=pts, vectors=vec, colors=colour))
            self._origins[entity] = pts

    def forget(self, entity: str) -> None:
        """The entity was cleared: its next row must carry the origins again."""
        self._origins.pop(entity, None)
