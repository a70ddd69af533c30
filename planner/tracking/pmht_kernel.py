"""The compiled PMHT EM of :func:`planner.tracking.pmht.pmht_weights` (issue 26's throughput).

The numpy version is whole-array code over tiny arrays (4-10 tracks, a 4-scan window, 2-6
states), so its time is numpy's per-call overhead: some 60 small calls per EM iteration, a
third of a default Gymnasium step. This module runs the same EM as one numba loop per call,
step for step the numpy version's algebra:

* E-step (Streit and Luginbuhl's posterior assignment weights): per active (track, scan) the
  innovation covariance ``S = H P Hᵀ + R``, its inverse and log-determinant (LU with partial
  pivoting, as LAPACK's), the log-likelihood
  ``log p_d - ½ (νᵀ S⁻¹ ν + log|S| + d_z log 2π)`` of every measurement of that scan, and
  the weights normalised against the clutter density per measurement;
* M-step: per (track, scan) the weight sum, the synthetic measurement and the capped
  covariance ``R / min(1, Σ w)``, then the Kalman filter and RTS smoother over the window
  from each track's anchor (Eq. 32-33 per scan);
* the same stopping rule (no weight moves by 1e-3) and the same final scoring of the newest
  scan with the EM's forward prediction.

The two differ only in rounding (LU against LAPACK's blocked routines, sums in another
order): ``tests/planner/tracking/test_pmht_kernel.py`` holds them within 1e-9 on random
windows and on the windows the trackers meet in a mission; the trackers use this loop and keep
the numpy function as its reference (``PMHTTracker(..., compiled=False)``).

Compiled with ``cache=True`` on the first call, and numba imported only then: the recorder's
child process unpickles tracks (this module's importers) and stays free of numba.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np

__all__ = ["compiled_loop", "newest_scan_weights"]

_LOG_2PI = math.log(2.0 * math.pi)


def lu_factor(A: np.ndarray, piv: np.ndarray) -> float:
    """In-place LU with partial pivoting of the square ``A`` (row swaps in ``piv``) ->
    log |det A| (``-inf`` when a pivot is zero)."""
    n = A.shape[0]
    logdet = 0.0
    for c in range(n):
        p = c
        big = abs(A[c, c])
        for r in range(c + 1, n):
            if abs(A[r, c]) > big:
                big = abs(A[r, c])
                p = r
        piv[c] = p
        if p != c:
            for j in range(n):
                tmp = A[c, j]
                A[c, j] = A[p, j]
                A[p, j] = tmp
        if A[c, c] == 0.0:
            return -np.inf
        logdet += math.log(abs(A[c, c]))
        for r in range(c + 1, n):
            f = A[r, c] / A[c, c]
            A[r, c] = f
            for j in range(c + 1, n):
                A[r, j] -= f * A[c, j]
    return logdet


def lu_solve(LU: np.ndarray, piv: np.ndarray, B: np.ndarray) -> None:
    """Overwrite ``B`` (n, k) with ``A⁻¹ B`` from :func:`lu_factor`'s ``LU`` and ``piv``."""
    n, k = B.shape
    for c in range(n):
        p = piv[c]
        if p != c:
            for j in range(k):
                tmp = B[c, j]
                B[c, j] = B[p, j]
                B[p, j] = tmp
    for j in range(k):
        for r in range(n):  # forward: unit lower triangle
            s = B[r, j]
            for c in range(r):
                s -= LU[r, c] * B[c, j]
            B[r, j] = s
        for r in range(n - 1, -1, -1):  # backward: upper triangle
            s = B[r, j]
            for c in range(r + 1, n):
                s -= LU[r, c] * B[c, j]
            B[r, j] = s / LU[r, r]


def _e_step(zall, scan_of, anchor, X, P, R, idx, log_pd, log_c, w):
    """Fill ``w`` (M, L) with the posterior weights of every measurement to every track."""
    M, W = X.shape[0], X.shape[1]
    L, dz = zall.shape[0], zall.shape[1]
    Sinv = np.zeros((M, W, dz, dz))
    logdet = np.zeros((M, W))
    S = np.empty((dz, dz))
    piv = np.empty(dz, dtype=np.int64)
    for m in range(M):
        for k in range(anchor[m], W):
            for a in range(dz):
                for b in range(dz):
                    S[a, b] = P[m, k, idx[a], idx[b]] + R[a, b]
            logdet[m, k] = lu_factor(S, piv)
            inv = np.zeros((dz, dz))
            for a in range(dz):
                inv[a, a] = 1.0
            lu_solve(S, piv, inv)
            Sinv[m, k] = inv
    nu = np.empty(dz)
    ll = np.empty((M, L))
    for m in range(M):
        for r in range(L):
            k = scan_of[r]
            if k < anchor[m]:
                ll[m, r] = -np.inf
                continue
            for a in range(dz):
                nu[a] = zall[r, a] - X[m, k, idx[a]]
            maha = 0.0
            for a in range(dz):
                s = 0.0
                for b in range(dz):
                    s += Sinv[m, k, a, b] * nu[b]
                maha += nu[a] * s
            ll[m, r] = log_pd - 0.5 * (maha + logdet[m, k] + dz * _LOG_2PI)
    for r in range(L):
        top = log_c
        for m in range(M):
            if ll[m, r] > top:
                top = ll[m, r]
        den = 0.0
        for m in range(M):
            w[m, r] = math.exp(ll[m, r] - top)
            den += w[m, r]
        den += math.exp(log_c - top)
        for m in range(M):
            w[m, r] /= den


def _smooth_track(m, ax, aP, anchor, Fs, Qs, zt, eff, use, R, idx, X, P, x_pred, P_pred):
    """Kalman filter + RTS smoother of track ``m`` from its anchor scan on the synthetic
    measurements ``zt[m]`` (covariance ``R / eff[m]`` where ``use[m]``) -> ``X[m]``, ``P[m]``
    smoothed, ``x_pred[m]``, ``P_pred[m]`` the forward prediction at the newest scan."""
    W, n, dz = Fs.shape[0], ax.shape[1], R.shape[0]
    first = anchor[m]
    xf = np.zeros((W, n))
    Pf = np.zeros((W, n, n))
    xp = np.zeros((W, n))
    Pp = np.zeros((W, n, n))
    x = ax[m].copy()
    Pc = aP[m].copy()
    FP = np.empty((n, n))
    S = np.empty((dz, dz))
    piv = np.empty(dz, dtype=np.int64)
    for k in range(first, W):
        if k > first:  # predict: x = F x, P = F P Fᵀ + Q
            F = Fs[k]
            xn = np.zeros(n)
            for i in range(n):
                s = 0.0
                for j in range(n):
                    s += F[i, j] * x[j]
                xn[i] = s
            x = xn
            for i in range(n):
                for j in range(n):
                    s = 0.0
                    for q in range(n):
                        s += F[i, q] * Pc[q, j]
                    FP[i, j] = s
            Pn = np.empty((n, n))
            for i in range(n):
                for j in range(n):
                    s = 0.0
                    for q in range(n):
                        s += FP[i, q] * F[j, q]
                    Pn[i, j] = s + Qs[k, i, j]
            Pc = Pn
        xp[k] = x
        Pp[k] = Pc
        if use[m, k]:  # update with the synthetic measurement (skipped: K = 0)
            for a in range(dz):
                for b in range(dz):
                    S[a, b] = Pc[idx[a], idx[b]] + R[a, b] / eff[m, k]
            lu_factor(S, piv)
            # K = P Hᵀ S⁻¹, computed as (S⁻ᵀ (P Hᵀ)ᵀ)ᵀ; S is symmetric, so S⁻¹ (H P).
            HP = np.empty((dz, n))
            for a in range(dz):
                for j in range(n):
                    HP[a, j] = Pc[j, idx[a]]  # (P Hᵀ)ᵀ
            lu_solve(S, piv, HP)  # S⁻¹ (P Hᵀ)ᵀ = Kᵀ
            nu = np.empty(dz)
            for a in range(dz):
                nu[a] = zt[m, k, a] - x[idx[a]]
            xn = x.copy()
            for i in range(n):
                s = 0.0
                for a in range(dz):
                    s += HP[a, i] * nu[a]
                xn[i] += s
            x = xn
            Pn = Pc.copy()
            for i in range(n):
                for j in range(n):
                    s = 0.0
                    for a in range(dz):
                        s += HP[a, i] * Pc[j, idx[a]]
                    Pn[i, j] -= s
            Pc = Pn
        xf[k] = x
        Pf[k] = Pc
    X[m, first:] = xf[first:]
    P[m, first:] = Pf[first:]
    x_pred[m] = xp[W - 1]
    P_pred[m] = Pp[W - 1]
    LU = np.empty((n, n))
    pivn = np.empty(n, dtype=np.int64)
    G = np.empty((n, n))
    D = np.empty((n, n))
    for k in range(W - 2, first - 1, -1):
        # C = Pf Fᵀ Pp⁻¹, as (Pp⁻¹ F Pf)ᵀ
        F = Fs[k + 1]
        for i in range(n):
            for j in range(n):
                LU[i, j] = Pp[k + 1, i, j]
                s = 0.0
                for q in range(n):
                    s += F[i, q] * Pf[k, q, j]
                G[i, j] = s
        lu_factor(LU, pivn)
        lu_solve(LU, pivn, G)  # G = Cᵀ
        for i in range(n):
            s = 0.0
            for j in range(n):
                s += G[j, i] * (X[m, k + 1, j] - xp[k + 1, j])
            X[m, k, i] = xf[k, i] + s
        for i in range(n):  # D = C (Ps - Pp)
            for j in range(n):
                s = 0.0
                for q in range(n):
                    s += G[q, i] * (P[m, k + 1, q, j] - Pp[k + 1, q, j])
                D[i, j] = s
        for i in range(n):  # P = Pf + D Cᵀ
            for j in range(n):
                s = 0.0
                for q in range(n):
                    s += D[i, q] * G[q, j]
                P[m, k, i, j] = Pf[k, i, j] + s


def _newest_scan_weights_loop(
    zall, scan_of, anchor, ax, aP, X, P, Fs, Qs, R, idx, log_pd, log_c, iterations, m_new
):
    """The EM of :func:`planner.tracking.pmht.pmht_weights` -> (M, m_new) weights."""
    M, W, n = X.shape[0], X.shape[1], X.shape[2]
    L, dz = zall.shape[0], zall.shape[1]
    X = X.copy()
    P = P.copy()
    w = np.zeros((M, L))
    w_prev = np.zeros((M, L))
    x_pred = np.zeros((M, n))
    P_pred = np.zeros((M, n, n))
    wsum = np.zeros((M, W))
    zt = np.zeros((M, W, dz))
    eff = np.zeros((M, W))
    use = np.zeros((M, W), dtype=np.bool_)
    for it in range(iterations):
        _e_step(zall, scan_of, anchor, X, P, R, idx, log_pd, log_c, w)
        if it > 0:
            moved = 0.0
            for m in range(M):
                for r in range(L):
                    d = abs(w[m, r] - w_prev[m, r])
                    if d > moved:
                        moved = d
            if L == 0 or moved < 1e-3:
                break
        w_prev[:, :] = w
        wsum[:, :] = 0.0
        zt[:, :, :] = 0.0
        for m in range(M):
            for r in range(L):
                k = scan_of[r]
                wsum[m, k] += w[m, r]
                for a in range(dz):
                    zt[m, k, a] += w[m, r] * zall[r, a]
            for k in range(W):
                if wsum[m, k] > 0:
                    for a in range(dz):
                        zt[m, k, a] /= wsum[m, k]
                eff[m, k] = min(max(wsum[m, k], 1e-12), 1.0)
                use[m, k] = k >= anchor[m] and wsum[m, k] > 1e-6
        for m in range(M):
            _smooth_track(m, ax, aP, anchor, Fs, Qs, zt, eff, use, R, idx, X, P, x_pred, P_pred)
    X[:, W - 1] = x_pred
    P[:, W - 1] = P_pred
    _e_step(zall, scan_of, anchor, X, P, R, idx, log_pd, log_c, w)
    return w[:, L - m_new :].copy()


@functools.cache
def compiled_loop() -> Any:
    """The EM loop compiled (numba, on first call); the helpers it calls are rebound to their
    compiled versions, as numba needs compiled callees."""
    import numba

    jit = numba.njit(cache=True, nogil=True)
    names = ("lu_factor", "lu_solve", "_e_step", "_smooth_track")
    module = globals()
    for name in names:
        module[name] = jit(module[name])
    return jit(_newest_scan_weights_loop)


def newest_scan_weights(
    scans_z: list[np.ndarray],
    anchor: np.ndarray,
    ax: np.ndarray,
    aP: np.ndarray,
    X: np.ndarray,
    P: np.ndarray,
    Fs: np.ndarray,
    Qs: np.ndarray,
    R: np.ndarray,
    meas_idx: np.ndarray,
    p_detect: float,
    clutter_density: float,
    iterations: int,
) -> np.ndarray:
    """:func:`planner.tracking.pmht.pmht_weights` compiled: the same arguments, with ``Fs``
    and ``Qs`` stacked (W, n, n) -> (M, m) weights of the newest scan's measurements."""
    m_new = scans_z[-1].shape[0]
    M = X.shape[0]
    if m_new == 0 or M == 0:  # nothing to weigh: the EM cannot change an empty answer
        return np.zeros((M, m_new))
    zall = np.ascontiguousarray(np.concatenate(scans_z, axis=0), dtype=float)
    scan_of = np.repeat(np.arange(len(scans_z), dtype=np.int64), [z.shape[0] for z in scans_z])
    f = np.ascontiguousarray
    return compiled_loop()(
        zall, scan_of, f(anchor, dtype=np.int64), f(ax, dtype=float), f(aP, dtype=float),
        f(X, dtype=float), f(P, dtype=float), f(Fs, dtype=float), f(Qs, dtype=float),
        f(R, dtype=float), f(meas_idx, dtype=np.int64), math.log(p_detect),
        math.log(clutter_density), int(iterations), m_new,
    )  # fmt: skip
