"""Mesoscale eddies in altimetry maps: detection, the vortex model fit, tracking, forecast.

The paper's FCP chain (Sec. 2-3: vortices of Eq. 10 with the state of Eq. 25, tracked by
PMHT + Kalman filters and predicted by the CV model) applied to real eddies seen by
satellite altimetry, one map a day:

1. **Detection** (:func:`detect_eddies`): the Okubo-Weiss parameter of the geostrophic
   field, ``W = s_n² + s_s² - ω²`` (``s_n = ∂u/∂x - ∂v/∂y``, ``s_s = ∂v/∂x + ∂u/∂y``,
   ``ω = ∂v/∂x - ∂u/∂y``), is negative where rotation dominates strain; connected regions
   with ``W < -w_factor σ_W`` (σ_W its spatial standard deviation, ``w_factor`` 0.2 as in
   Isern-Fontanet et al. 2003) of at least ``min_cells`` nodes are eddy cores.
2. **Fit** (:func:`fit_vortex`): each core is fitted, by least squares on the velocity within
   ``fit_radius_factor`` core radii, with one Lamb-Oseen vortex (Eq. 10: centre, Γ, δ) plus a
   uniform local background (the jet or the neighbours it sits in); fits that explain less
   than ``min_r2`` of the velocity variance in their window are dropped.
3. **Tracking** (:class:`EddyTracker`): the fitted ``[x, y, Γ, δ]`` rows of each map are the
   scans of the project's :class:`planner.tracking.tracks.VortexTracker` (PMHT association,
   Kalman filters on ``[x, y, vx, vy, Γ, δ]``), with process and measurement noise at
   mesoscale (:func:`mesoscale_tracker_settings`).
4. **Forecast** (:func:`eddy_forecast_current`): the last map, minus its tracked eddies as
   filtered at that map's time, plus the same eddies moved at their estimated drift velocity
   to each forecast time. At the last map's time the forecast is that map exactly.

Units: metres, seconds, m/s; Γ in m²/s (positive: counter-clockwise, a cyclone in the north).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.currents.fields import (
    CurrentField,
    GriddedCurrent,
    MovingVortexField,
    SumCurrent,
    lamb_oseen_velocity,
)
from planner.tracking.tracks import TrackerSettings, VortexTracker

__all__ = [
    "DetectionSettings",
    "EddyTracker",
    "detect_eddies",
    "eddy_forecast_current",
    "fit_vortex",
    "mesoscale_tracker_settings",
    "okubo_weiss",
]


@dataclass(frozen=True)
class DetectionSettings:
    """Okubo-Weiss detection and vortex fit settings (see the module docstring)."""

    w_factor: float = 0.2
    min_cells: int = 4
    fit_radius_factor: float = 2.5
    min_r2: float = 0.3
    min_delta_m: float = 5.0e3
    max_delta_m: float = 80.0e3


def okubo_weiss(u: np.ndarray, v: np.ndarray, dx_m: float, dy_m: float):
    """(W [1/s²], ω [1/s]) of a gridded (ny, nx) velocity, centred differences (NaN edges)."""
    ux, uy = np.full_like(u, np.nan), np.full_like(u, np.nan)
    vx, vy = np.full_like(v, np.nan), np.full_like(v, np.nan)
    ux[:, 1:-1] = (u[:, 2:] - u[:, :-2]) / (2 * dx_m)
    vx[:, 1:-1] = (v[:, 2:] - v[:, :-2]) / (2 * dx_m)
    uy[1:-1] = (u[2:] - u[:-2]) / (2 * dy_m)
    vy[1:-1] = (v[2:] - v[:-2]) / (2 * dy_m)
    s_n, s_s, omega = ux - vy, vx + uy, vx - uy
    return s_n**2 + s_s**2 - omega**2, omega


def _vortex_and_background(params: np.ndarray, pts: np.ndarray) -> np.ndarray:
    x0, y0, gamma, delta, ub, vb = params
    return lamb_oseen_velocity(pts, np.array([x0, y0]), gamma, delta) + np.array([ub, vb])


def fit_vortex(
    pts: np.ndarray, vel: np.ndarray, guess: np.ndarray, settings: DetectionSettings
) -> tuple[np.ndarray, float] | None:
    """Least-squares Lamb-Oseen + uniform background fit to velocities ``vel`` (m, 2) at
    ``pts`` (m, 2) from ``guess`` = (x0, y0, Γ, δ) -> ((x0, y0, Γ, δ, u_b, v_b), R²) or None."""
    from scipy.optimize import least_squares

    def residual(p):
        return (_vortex_and_background(p, pts) - vel).ravel()

    g = np.asarray(guess, float)
    reach = 1.5 * g[3]
    lower = [g[0] - reach, g[1] - reach, -np.inf, settings.min_delta_m, -2.0, -2.0]
    upper = [g[0] + reach, g[1] + reach, np.inf, settings.max_delta_m, 2.0, 2.0]
    x0 = np.concatenate((g, vel.mean(axis=0)))
    x0[3] = np.clip(x0[3], settings.min_delta_m * 1.01, settings.max_delta_m * 0.99)
    scale = np.array([g[3], g[3], max(abs(g[2]), 1.0), g[3], 0.1, 0.1])
    sol = least_squares(residual, x0, bounds=(lower, upper), x_scale=scale, max_nfev=100)
    total = float(((vel - vel.mean(axis=0)) ** 2).sum())
    if total <= 0 or not sol.success:
        return None
    r2 = 1.0 - float((sol.fun**2).sum()) / total
    return sol.x, r2


def detect_eddies(
    x_m: np.ndarray,
    y_m: np.ndarray,
    u: np.ndarray,
    v: np.ndarray,
    settings: DetectionSettings | None = None,
) -> np.ndarray:
    """Eddies of one map -> (k, 7) rows ``[x, y, Γ, δ, u_b, v_b, R²]`` (metres, m²/s, m/s).

    ``u``, ``v``: (ny, nx) on the regular plane grid ``y_m`` x ``x_m``; NaN = land.
    """
    from scipy import ndimage

    s = settings or DetectionSettings()
    dx, dy = float(x_m[1] - x_m[0]), float(y_m[1] - y_m[0])
    w, omega = okubo_weiss(u, v, dx, dy)
    water = np.isfinite(w)
    if not water.any():
        return np.zeros((0, 7))
    threshold = -s.w_factor * float(np.nanstd(w))
    labels, n = ndimage.label(water & (np.nan_to_num(w, nan=0.0) < threshold))
    gx, gy = np.meshgrid(x_m, y_m)
    ok = np.isfinite(u) & np.isfinite(v)
    rows = []
    for k in range(1, n + 1):
        core = labels == k
        if core.sum() < s.min_cells:
            continue
        wgt = np.abs(omega[core])
        cx = float((gx[core] * wgt).sum() / wgt.sum())
        cy = float((gy[core] * wgt).sum() / wgt.sum())
        delta0 = float(np.sqrt(core.sum() * dx * dy / np.pi))
        # Lamb-Oseen: the mean vorticity within r < δ is Γ (1 - e⁻¹) / (π δ²).
        gamma0 = float(omega[core].mean()) * np.pi * delta0**2 / (1.0 - np.exp(-1.0))
        window = ok & (np.hypot(gx - cx, gy - cy) <= s.fit_radius_factor * delta0)
        if window.sum() < 8:
            continue
        pts = np.stack((gx[window], gy[window]), -1)
        vel = np.stack((u[window], v[window]), -1)
        fit = fit_vortex(pts, vel, np.array([cx, cy, gamma0, delta0]), s)
        if fit is None or fit[1] < s.min_r2 or np.sign(fit[0][2]) != np.sign(gamma0):
            continue
        rows.append(np.concatenate((fit[0], [fit[1]])))
    return np.asarray(rows).reshape(-1, 7)


def mesoscale_tracker_settings() -> TrackerSettings:
    """PMHT/Kalman settings for eddies seen once a day.

    Drift: a velocity random walk of about 2 cm/s per day (q = 0.02 / sqrt(86400 s)); Γ and
    δ random walks of 10⁴ m²/s and 2 km per day; fitted centres to 5 km, Γ to 10⁴ m²/s and
    δ to 4 km (the scatter of day-to-day fits of the same eddy); a new eddy is confirmed on
    2 of 3 maps and dropped after 3 maps without a fit.
    """
    per_day = 1.0 / np.sqrt(86400.0)
    return TrackerSettings(
        q=0.02 * per_day,
        random_walk_q=(1.0e4 * per_day, 2.0e3 * per_day),
        measurement_std=(5.0e3, 5.0e3, 1.0e4, 4.0e3),
        p_detect=0.8,
        clutter_density=1e-21,
        confirm_m=2,
        confirm_n=3,
        delete_misses=3,
        max_position_var_m2=(40.0e3) ** 2,
        init_speed_std_mps=0.05,
        init_diffuse_std=5.0e4,
        pmht_window=3,
    )


class EddyTracker:
    """Daily maps in, confirmed eddy tracks out (the PMHT/Kalman vortex tracker)."""

    def __init__(
        self,
        detection: DetectionSettings | None = None,
        tracking: TrackerSettings | None = None,
    ) -> None:
        self.detection = detection or DetectionSettings()
        self.tracker = VortexTracker(tracking or mesoscale_tracker_settings())
        self.last_t_s: float | None = None
        self.detections: list[tuple[float, np.ndarray]] = []

    def add_map(self, t_s: float, x_m, y_m, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Detect and fit the eddies of the map at ``t_s`` and feed them as one scan."""
        rows = detect_eddies(x_m, y_m, u, v, self.detection)
        return self.add_detections(t_s, rows)

    def add_detections(self, t_s: float, rows: np.ndarray) -> np.ndarray:
        """Feed the fitted rows (k, >= 4) ``[x, y, Γ, δ, ...]`` of one map as one scan."""
        rows = np.asarray(rows, float).reshape(-1, max(4, np.shape(rows)[-1]))
        self.tracker.step(float(t_s), rows[:, :4].copy())
        self.last_t_s = float(t_s)
        self.detections.append((float(t_s), rows))
        return rows

    def confirmed_states(self) -> np.ndarray:
        """(k, 6) ``[x, y, vx, vy, Γ, δ]`` of the confirmed tracks fitted in the last map."""
        states = [tr.x for tr in self.tracker.tracks if tr.confirmed and tr.misses == 0]
        return np.asarray(states, float).reshape(-1, 6)


def eddy_forecast_current(
    last_map: GriddedCurrent, eddy_states: np.ndarray, t_map_s: float
) -> CurrentField:
    """Forecast field: ``last_map`` - eddies at ``t_map_s`` + eddies drifted to time ``t``.

    Args:
        last_map: the newest available map, held steady (persistence of everything the
            eddy model does not explain).
        eddy_states: (k, 6) ``[x, y, vx, vy, Γ, δ]`` at ``t_map_s`` (filtered tracks).
        t_map_s: the last map's mission time [s].
    """
    states = np.asarray(eddy_states, float).reshape(-1, 6)
    if states.shape[0] == 0:
        return last_map
    held = states.copy()
    held[:, 2:4] = 0.0
    held[:, 4] = -held[:, 4]  # the same vortices with opposite sign: removes them
    removed = MovingVortexField.constant_velocity(held, t_map_s)
    moved = MovingVortexField.constant_velocity(states, t_map_s)
    return SumCurrent((last_map, removed, moved))
