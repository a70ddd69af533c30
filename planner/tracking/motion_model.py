"""How a track moves and how a measurement corrects it: the CV model and the Kalman update.

The one motion model of the onboard estimators (Eq. 6-7, 25): a constant-velocity centre
``[x, y, vx, vy]`` driven by white acceleration noise, plus optional random-walk states (a
vortex's Γ and δ), discretised exactly for any time step, so that one prediction over a long
gap equals many short ones (a track may coast any time). :func:`kalman_update` is the
measurement update after such a prediction (Eq. 32-33), in the Joseph form.

Used by the trackers (:mod:`planner.tracking.tracks`), the forecast (:mod:`planner.forecast`),
the mean-flow filter (:mod:`planner.tracking.background`) and the simulated truth
(``auvsim.world.truth``); numpy only.
"""

from __future__ import annotations

import numpy as np

__all__ = ["cv_process_noise", "cv_transition", "kalman_gain", "kalman_update"]


def cv_transition(dt_s: float, n_extra: int = 0) -> np.ndarray:
    """CV state transition Φ for ``[x, y, vx, vy, extra...]`` over ``dt_s`` (Eq. 7) -> (n, n).

    ``n_extra`` random-walk states (Γ, δ of a vortex, Eq. 25) are carried unchanged.
    """
    F = np.eye(4 + n_extra)
    F[0, 2] = F[1, 3] = dt_s
    return F


def cv_process_noise(
    dt_s: float, q: float, extra_q: tuple[float, ...] | np.ndarray = ()
) -> np.ndarray:
    """Process noise Q of the CV model over ``dt_s`` (Eq. 7), position-first order -> (n, n).

    ``q`` is the intensity of the white acceleration noise [m/s^1.5]: per axis
    ``q² [[dt³/3, dt²/2], [dt²/2, dt]]``. This is the exact discretisation of continuous
    white-noise acceleration, so one prediction over ``2 dt`` equals two over ``dt``
    (what lets a track coast any time). ``extra_q`` are the random-walk intensities of
    the extra states: variance ``extra_q² dt``.
    """
    extra = np.asarray(extra_q, dtype=float).reshape(-1)
    n = 4 + extra.size
    Q = np.zeros((n, n))
    q2 = q * q
    Q[0, 0] = Q[1, 1] = q2 * dt_s**3 / 3.0
    Q[0, 2] = Q[2, 0] = Q[1, 3] = Q[3, 1] = q2 * dt_s**2 / 2.0
    Q[2, 2] = Q[3, 3] = q2 * dt_s
    if extra.size:
        Q[4:, 4:] = np.diag(extra * extra * dt_s)
    return Q


def kalman_update(
    x_pred: np.ndarray, P_pred: np.ndarray, z: np.ndarray, H: np.ndarray, R: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Kalman update of a (possibly long-coasted) prediction (Eq. 32-33).

    ``x̂(k+N|k+N) = x̂(k+N|k) + K [z - H x̂(k+N|k)]``,
    ``K = P(k+N|k) Hᵀ [H P(k+N|k) Hᵀ + R]⁻¹``; the covariance uses the Joseph form
    ``(I - K H) P (I - K H)ᵀ + K R Kᵀ``, which stays symmetric positive definite even
    when P(k+N|k) is many orders of magnitude larger than R (a long coast).

    Shapes: x (n,), P (n, n), z (m,), H (m, n), R (m, m). Returns new arrays.
    """
    K, P = kalman_gain(P_pred, H, R)
    return x_pred + K @ (z - H @ x_pred), P


def kalman_gain(P_pred: np.ndarray, H: np.ndarray, R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The gain K (n, m) and updated covariance (n, n) of :func:`kalman_update`, which depend
    on the prediction's covariance only (a tracker's births share them: one per R)."""
    S = H @ P_pred @ H.T + R
    K = np.linalg.solve(S, H @ P_pred).T
    A = np.eye(K.shape[0]) - K @ H
    P = A @ P_pred @ A.T + K @ R @ K.T
    return K, 0.5 * (P + P.T)
