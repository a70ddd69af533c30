"""The planner's view of the future: a series of forecast maps M_1..M_N (Section 3.2-3.3).

This module is the contract between whoever predicts the environment (the Kalman forecast,
the static snapshot of the SCP/SEP baselines, the truth oracle; see ``planner.forecast``)
and whoever consumes it (the path evaluator of Algorithm 1, the mission loop).

A :class:`ForecastMaps` holds, for N maps spaced ``interval_s`` (T_s) apart starting at
``start_time_s``:

* the predicted current, as any :class:`~planner.currents.fields.CurrentField` evaluated at
  absolute mission time;
* the predicted no-fly disks of the moving obstacles: centre (N, K, 2), velocity (N, K, 2)
  and radius (N, K) per map. The radius already contains the obstacle's own radius, the
  safety margin and the uncertainty radius R_η(P(k+i|k)) of Eq. 8.

Map ``j`` (0-based) describes the environment at ``t_j = start_time_s + j * T_s`` and is
"in force" over ``[t_j, t_j + T_s)`` (Eq. 28: the map index is the integer part of the
accumulated time over T_s, plus one in the paper's 1-based numbering). After the last map
the last one stays in force. Static obstacles (land, cages, fixed no-fly zones) are not
here: they live in the chart (``planner.chart.grid``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.currents.fields import CurrentField

__all__ = ["ForecastMaps"]


@dataclass(frozen=True)
class ForecastMaps:
    """Forecast maps M_1..M_N of current and moving no-fly disks.

    Attributes:
        current: predicted current field (absolute time) [m/s].
        start_time_s: time of map 0 [s].
        interval_s: T_s, spacing of the maps [s] (paper: 50 s).
        obstacle_xy: (N, K, 2) predicted obstacle centres at each map time [m].
        obstacle_v: (N, K, 2) predicted obstacle velocities [m/s] (for continuous time).
        no_fly_radius: (N, K) radius of each no-fly disk at each map time [m].
        kind: provenance label ("kalman", "static", "oracle", ...), for logs only.
    """

    current: CurrentField
    start_time_s: float
    interval_s: float
    obstacle_xy: np.ndarray
    obstacle_v: np.ndarray
    no_fly_radius: np.ndarray
    kind: str = "forecast"

    def __post_init__(self) -> None:
        xy = np.asarray(self.obstacle_xy, float)
        v = np.asarray(self.obstacle_v, float)
        r = np.asarray(self.no_fly_radius, float)
        if self.interval_s <= 0:
            raise ValueError(f"forecast interval_s must be > 0; got {self.interval_s}")
        if xy.ndim != 3 or xy.shape[-1] != 2 or v.shape != xy.shape or r.shape != xy.shape[:2]:
            raise ValueError(
                "ForecastMaps needs obstacle_xy (N, K, 2), obstacle_v (N, K, 2) and "
                f"no_fly_radius (N, K); got {xy.shape}, {v.shape}, {r.shape}"
            )
        if xy.shape[0] < 1:
            raise ValueError("ForecastMaps needs at least one map")
        object.__setattr__(self, "obstacle_xy", xy)
        object.__setattr__(self, "obstacle_v", v)
        object.__setattr__(self, "no_fly_radius", r)

    @property
    def n_maps(self) -> int:
        return self.obstacle_xy.shape[0]

    @property
    def n_obstacles(self) -> int:
        return self.obstacle_xy.shape[1]

    @property
    def horizon_s(self) -> float:
        """Time up to which the maps predict (end of the last map's interval) [s]."""
        return self.start_time_s + self.n_maps * self.interval_s

    def map_index(self, t_s: float | np.ndarray) -> np.ndarray:
        """0-based index of the map in force at time(s) ``t_s`` (Eq. 28), clipped to [0, N-1]."""
        j = np.floor((np.asarray(t_s, float) - self.start_time_s) / self.interval_s)
        return np.clip(j, 0, self.n_maps - 1).astype(np.intp)

    def map_time(self, t_s: float | np.ndarray) -> np.ndarray:
        """Time of the map in force at ``t_s`` (piecewise-constant maps) [s]."""
        return self.start_time_s + self.map_index(t_s) * self.interval_s

    def current_at(
        self, xy: np.ndarray, t_s: float | np.ndarray, piecewise: bool = True
    ) -> np.ndarray:
        """Forecast current at ``xy`` (..., 2) and time(s) ``t_s`` -> (..., 2) [m/s].

        ``piecewise=True`` uses the map in force (the paper's evaluator); ``False`` evaluates
        the predicted field at the exact time (continuous-time option).
        """
        t = self.map_time(t_s) if piecewise else np.asarray(t_s, float)
        return self.current.velocity(xy, t)

    def no_fly_at(
        self, t_s: float | np.ndarray, piecewise: bool = True
    ) -> tuple[np.ndarray, np.ndarray]:
        """No-fly disks at time(s) ``t_s`` (...,) -> centres (..., K, 2) [m], radii (..., K) [m].

        ``piecewise=True`` freezes each disk at its map time; ``False`` moves the centre with
        the predicted velocity from the map time to ``t_s`` (radius of the map in force).
        """
        t = np.asarray(t_s, float)
        j = self.map_index(t)
        centres = self.obstacle_xy[j]
        if not piecewise:
            dt = (t - (self.start_time_s + j * self.interval_s))[..., None, None]
            centres = centres + self.obstacle_v[j] * dt
        return centres, self.no_fly_radius[j]

    @classmethod
    def without_obstacles(
        cls,
        current: CurrentField,
        start_time_s: float = 0.0,
        interval_s: float = 50.0,
        n_maps: int = 30,
        kind: str = "forecast",
    ) -> ForecastMaps:
        """Maps with a current and no moving obstacles (e.g. the open-water scenario)."""
        empty = np.zeros((n_maps, 0, 2))
        return cls(current, start_time_s, interval_s, empty, empty, np.zeros((n_maps, 0)), kind)
