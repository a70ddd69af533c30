"""PMHT association: EM over a sliding batch of scans (Streit and Luginbuhl 1995).

The probabilistic multi-hypothesis tracker treats the assignment of measurements to targets
as missing data: the E-step weighs every measurement of every scan in the window against
every track (and clutter), the M-step turns the weights into one synthetic measurement per
track and scan, and a Kalman filter with RTS smoother over the window re-estimates each
track's trajectory from them. :func:`pmht_weights` runs that EM and returns the weights of
the newest scan's measurements, from which :class:`planner.tracking.tracks.PMHTTracker` makes the
hard assignment of Eq. 18 and keeps its tracks.

Two measures keep the weights honest (see :mod:`planner.tracking.tracks`): a synthetic
measurement's covariance is ``R / min(1, Σ_r w)``, never tighter than one return
(:func:`synthetic_measurements`), and the E-step scores with ``N(z; H x̂, R + H P̂ Hᵀ)``.
Everything here is arrays: tracks are rows, H only selects the measured states
(``meas_idx``), and the motion model comes in as the per-scan ``Fs`` and ``Qs``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["batch_smoother", "mixture_weights", "pmht_weights", "synthetic_measurements"]

_LOG_2PI = float(np.log(2.0 * np.pi))


def synthetic_measurements(
    w: np.ndarray, z: np.ndarray, R: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """PMHT M-step synthetic measurements of one scan, covariance capped at one return.

    Args:
        w: (M, m) posterior assignment weights of the m measurements to the M targets.
        z: (m, d) measurements.
        R: (d, d) measurement covariance.

    Returns:
        z_tilde (M, d) = Σ_r w z_r / Σ_r w (zeros where Σ w = 0), R_tilde (M, d, d)
        = R / min(1, Σ_r w) (the textbook PMHT uses R / Σ w, which is over-confident
        when Σ w > 1), and the weight sums (M,).
    """
    wsum = w.sum(axis=1)
    safe = np.where(wsum > 0, wsum, 1.0)
    zt = (w @ z) / safe[:, None]
    eff = np.clip(wsum, 1e-12, 1.0)
    Rt = R[None] / eff[:, None, None]
    return zt, Rt, wsum


def pmht_weights(
    scans_z: list[np.ndarray],
    anchor: np.ndarray,
    ax: np.ndarray,
    aP: np.ndarray,
    X: np.ndarray,
    P: np.ndarray,
    Fs: list[np.ndarray],
    Qs: list[np.ndarray],
    R: np.ndarray,
    meas_idx: np.ndarray,
    p_detect: float,
    clutter_density: float,
    iterations: int,
) -> np.ndarray:
    """PMHT EM over a window of W scans -> weights (M, m) of the newest scan's measurements.

    Args:
        scans_z: the measurements (m_k, dz) of each scan of the window, oldest first.
        anchor: (M,) index of the first window scan of each track (its birth or the oldest).
        ax, aP: (M, n), (M, n, n) each track's prior at its anchor scan.
        X, P: (M, W, n), (M, W, n, n) the initial trajectories (used from the anchor on).
        Fs, Qs: W transitions and process noises from the previous scan (index 0 unused).
        R: (dz, dz) measurement covariance; meas_idx: (dz,) the states H selects.
        p_detect, clutter_density: the assignment priors (clutter per unit volume).
        iterations: at most this many EM iterations (>= 1); stops once no weight moves by
            more than 1e-3.

    Returns:
        (M, m) posterior probability that measurement r of the newest scan came from track m
        (one minus a column's sum is its clutter weight).
    """
    M, W, dz = X.shape[0], len(scans_z), R.shape[0]
    active = np.arange(W)[None, :] >= anchor[:, None]  # (M, W)

    zall = np.concatenate(scans_z, axis=0)  # (L, dz)
    scan_of = np.concatenate([np.full(zz.shape[0], k) for k, zz in enumerate(scans_z)])
    L = zall.shape[0]
    onehot = np.zeros((L, W))
    onehot[np.arange(L), scan_of] = 1.0
    log_c = np.log(clutter_density)
    log_pd = np.log(p_detect)

    idx = meas_idx
    act_l = active[:, scan_of]

    def e_step(X: np.ndarray, P: np.ndarray) -> np.ndarray:
        if L == 0:
            return np.zeros((M, 0))
        # Innovation covariance per (track, scan), then gathered per measurement.
        S = P[:, :, idx[:, None], idx] + R  # (M, W, dz, dz)
        Sinv = np.linalg.inv(S)
        _, logdet = np.linalg.slogdet(S)
        nu = zall[None] - X[:, scan_of][..., idx]  # (M, L, dz)
        maha = np.einsum("mld,mlde,mle->ml", nu, Sinv[:, scan_of], nu)
        ll = log_pd - 0.5 * (maha + logdet[:, scan_of] + dz * _LOG_2PI)
        ll = np.where(act_l, ll, -np.inf)
        top = np.maximum(ll.max(axis=0), log_c)
        num = np.exp(ll - top)
        den = num.sum(axis=0) + np.exp(log_c - top)
        return num / den  # (M, L); clutter weight = 1 - column sum

    w_prev = None
    for _ in range(iterations):
        w = e_step(X, P)
        # EM has converged when the assignments stop moving (usually 1-2 iterations).
        if w_prev is not None and (w.size == 0 or np.max(np.abs(w - w_prev)) < 1e-3):
            break
        w_prev = w
        # M-step: synthetic measurements per (track, scan), covariance capped.
        wsum = w @ onehot  # (M, W)
        zsum = np.einsum("ml,ld,lk->mkd", w, zall, onehot)
        zt = zsum / np.where(wsum > 0, wsum, 1.0)[..., None]
        eff = np.clip(wsum, 1e-12, 1.0)
        use = active & (wsum > 1e-6)
        X, P, x_pred, P_pred = batch_smoother(ax, aP, anchor, Fs, Qs, zt, eff, use, R, idx)

    # The newest scan is scored with the EM's forward prediction (past scans only),
    # not with the smoothed state: a young track with a free velocity would otherwise
    # bend its smoothed trajectory through a return and "fit" it perfectly (PMHT's
    # self-fitting at initiation), stealing it from an established track.
    X[:, -1], P[:, -1] = x_pred, P_pred
    w = e_step(X, P)
    return w[:, scan_of == W - 1]


def batch_smoother(ax, aP, anchor, Fs, Qs, zt, eff, use, R, meas_idx):
    """Kalman filter + RTS smoother over the window, vectorised over tracks (the M-step).

    The synthetic measurements ``zt`` (M, W, dz) enter with covariance ``R / eff`` (M, W)
    where ``use`` (M, W) is True; a track's filter starts at its ``anchor`` scan from
    ``ax``, ``aP``, with ``Fs``, ``Qs`` and ``meas_idx`` as in :func:`pmht_weights`.

    Returns the smoothed states (M, W, n), covariances (M, W, n, n) and the forward
    prediction at the newest scan (M, n), (M, n, n).
    """
    M, W, n = zt.shape[0], len(Fs), ax.shape[1]
    idx = meas_idx
    xf = np.zeros((M, W, n))
    Pf = np.zeros((M, W, n, n))
    xp = np.zeros((M, W, n))
    Pp = np.zeros((M, W, n, n))
    x, Pc = ax.copy(), aP.copy()
    for k in range(W):
        if k:
            x = x @ Fs[k].T
            Pc = Fs[k] @ Pc @ Fs[k].T + Qs[k]
        start = (anchor == k)[:, None]
        x = np.where(start, ax, x)
        Pc = np.where(start[..., None], aP, Pc)
        xp[:, k], Pp[:, k] = x, Pc
        PHt = Pc[:, :, idx]  # P Hᵀ (M, n, dz): H only selects states
        S = PHt[:, idx, :] + R / eff[:, k, None, None]
        K = PHt @ np.linalg.inv(S)  # (M, n, dz)
        K = K * use[:, k, None, None]
        nu = zt[:, k] - x[:, idx]
        x = x + (K @ nu[..., None])[..., 0]
        Pc = Pc - K @ PHt.transpose(0, 2, 1)
        xf[:, k], Pf[:, k] = x, Pc
    xs, Ps = xf.copy(), Pf.copy()
    for k in range(W - 2, -1, -1):
        valid = (k >= anchor)[:, None]
        C = np.linalg.solve(Pp[:, k + 1], Fs[k + 1] @ Pf[:, k]).transpose(0, 2, 1)
        xk = xf[:, k] + (C @ (xs[:, k + 1] - xp[:, k + 1])[..., None])[..., 0]
        Pk = Pf[:, k] + C @ (Ps[:, k + 1] - Pp[:, k + 1]) @ C.transpose(0, 2, 1)
        xs[:, k] = np.where(valid, xk, xs[:, k])
        Ps[:, k] = np.where(valid[..., None], Pk, Ps[:, k])
    return xs, Ps, xp[:, -1], Pp[:, -1]


def mixture_weights(
    z: np.ndarray,
    means: np.ndarray,
    covs: np.ndarray,
    probs: np.ndarray,
    R: np.ndarray,
    p_detect: float,
    clutter_density: float,
) -> np.ndarray:
    """PMHT's E-step of one scan against Gaussian-mixture predictions (the IMM's, issue 24).

    Each track's predicted measurement density is ``Σ_j c̄_j N(z; μ_j, Σ_j + R)``, a mixture
    over its motion modes; a return's weight to track m is ``p_d f_m(z)`` over the sum of
    all tracks' and the clutter density (the single-scan form of :func:`pmht_weights`).

    Args:
        z: (m, d) returns; means: (M, r, d) mode-predicted positions; covs: (M, r, d, d) their
            covariances; probs: (M, r) predicted mode probabilities; R: (d, d).

    Returns:
        (M, m) posterior weights (one minus a column's sum is the clutter weight).
    """
    M, m, d = means.shape[0], z.shape[0], z.shape[1]
    if m == 0 or M == 0:
        return np.zeros((M, m))
    S = covs + R  # (M, r, d, d)
    _, logdet = np.linalg.slogdet(S)
    nu = z[None, None] - means[:, :, None, :]  # (M, r, m, d)
    maha = np.einsum("krmd,krmd->krm", nu, np.linalg.solve(S[:, :, None], nu[..., None])[..., 0])
    with np.errstate(divide="ignore"):
        log_mode = np.log(probs)[..., None] - 0.5 * (maha + logdet[..., None] + d * _LOG_2PI)
    top_mode = log_mode.max(axis=1, keepdims=True)
    ll = np.log(p_detect) + top_mode[:, 0] + np.log(np.exp(log_mode - top_mode).sum(axis=1))
    log_c = np.log(clutter_density)
    top = np.maximum(ll.max(axis=0), log_c)
    num = np.exp(ll - top)
    return num / (num.sum(axis=0) + np.exp(log_c - top))
