"""Kalman filter of the background mean flow, and its forecast (issue 11, item 3).

The vortex tracker (Eq. 25) explains the current as moving Lamb-Oseen vortices only; a real
sea adds a mean flow: a steady stream, a tidal stream that turns over hours, the error of an
ocean-model forecast. :class:`MeanFlowFilter` estimates it from the H-ADCP as a spatially
uniform, slowly varying flow ``b(t)`` with a trend:

* state ``[u, v, u̇, v̇]`` (m/s, m/s²): the CV model of Eq. 6-7 written for a velocity
  instead of a position, Φ = :func:`planner.tracking.motion_model.cv_transition`, Q =
  :func:`planner.tracking.motion_model.cv_process_noise` with intensity ``q`` [m/s^2.5] (white
  noise on the trend's rate; a tide of amplitude A has ``|b̈| <= A ω²`` ≈ 2·10⁻⁸ A m/s³ for M2);
* measurement ``z = [u, v] + noise`` (H selects the velocity), the mean water velocity over
  the beam after the vortices (and any onboard prior) are taken out, Eq. 32-33;
* prior: zero mean flow with ``prior_speed_std_mps`` per axis and zero trend with
  ``prior_trend_std_mps2``: the pre-departure sensing lasts minutes, a tide turns in hours,
  so the trend is weakly observable at departure and its prior keeps an unseen trend from
  being extrapolated over the whole horizon; re-sensing in flight sharpens it.

The forecast (:meth:`MeanFlowFilter.forecast_field`) is the mean prediction, exactly linear in
time: :class:`planner.currents.fields.LinearCurrent` ``b(t0) + ḃ (t - t0)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.currents.fields import LinearCurrent
from planner.tracking.motion_model import cv_process_noise, cv_transition, kalman_update

__all__ = ["MeanFlowFilter", "MeanFlowSettings"]

_H = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]])


@dataclass(frozen=True)
class MeanFlowSettings:
    """Model of the background mean flow (see the module docstring).

    Attributes:
        q: intensity of the white noise on the trend's rate [m/s^2.5].
        prior_speed_std_mps: prior standard deviation of each velocity component [m/s].
        prior_trend_std_mps2: prior standard deviation of each trend component [m/s²].
    """

    q: float = 3e-7
    prior_speed_std_mps: float = 1.0
    prior_trend_std_mps2: float = 3e-5

    def __post_init__(self) -> None:
        for name in ("q", "prior_speed_std_mps", "prior_trend_std_mps2"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"mean-flow {name} must be >= 0; got {getattr(self, name)}")


class MeanFlowFilter:
    """Kalman filter of a uniform mean flow with a trend, ``[u, v, u̇, v̇]``."""

    def __init__(self, settings: MeanFlowSettings | None = None, t0_s: float = 0.0) -> None:
        self.settings = settings or MeanFlowSettings()
        s = self.settings
        self.x = np.zeros(4)
        self.P = np.diag([s.prior_speed_std_mps**2] * 2 + [s.prior_trend_std_mps2**2] * 2).astype(
            float
        )
        self.t_s = float(t0_s)
        self.n_updates = 0

    def predicted(self, t_s: float) -> tuple[np.ndarray, np.ndarray]:
        """Mean (4,) and covariance (4, 4) predicted to ``t_s`` (>= the last update)."""
        dt = max(float(t_s) - self.t_s, 0.0)
        F = cv_transition(dt)
        return F @ self.x, F @ self.P @ F.T + cv_process_noise(dt, self.settings.q)

    def update(self, t_s: float, z_mps: np.ndarray, R: np.ndarray) -> None:
        """Absorb one measurement of the mean flow ``z`` (2,) [m/s] with covariance R (2, 2)."""
        z = np.asarray(z_mps, dtype=float).reshape(2)
        R = np.asarray(R, dtype=float).reshape(2, 2)
        if not (np.all(np.isfinite(z)) and np.all(np.isfinite(R))):
            raise ValueError(f"mean-flow measurement must be finite; got {z}, {R.tolist()}")
        x, P = self.predicted(t_s)
        self.x, self.P = kalman_update(x, P, z, _H, R)
        self.t_s = max(float(t_s), self.t_s)
        self.n_updates += 1

    def velocity_std(self, t_s: float) -> np.ndarray:
        """Standard deviation of the predicted mean flow at ``t_s`` per axis (2,) [m/s]."""
        _, P = self.predicted(t_s)
        return np.sqrt(np.diag(P)[:2])

    def forecast_field(self, t0_s: float, with_trend: bool = True) -> LinearCurrent:
        """The mean forecast from ``t0_s``: ``b(t0) + ḃ (t - t0)`` (frozen when not with_trend)."""
        x, _ = self.predicted(t0_s)
        rate = (float(x[2]), float(x[3])) if with_trend else (0.0, 0.0)
        return LinearCurrent((float(x[0]), float(x[1])), rate_mps2=rate, t_ref_s=float(t0_s))
