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
windows and on the windows the trackers meet in a mission. A tracker runs this loop with
``PMHTTracker(..., compiled=True)`` (config ``tracker.compiled_em``: on in the Gymnasium env
and the dm_control suite); the numpy function stays the default and the reference.

Compiled with ``cache=True`` on the first call, and numba imported only then: the recorder's
child process unpickles tracks (this module's importers) and stays free of numba. The first
compile takes about 5 s (once per install; ``auvsim.mission.warmup.warm_tracker``), which is
why the main job does not use it by default: its first run would double.
"""

from __future__ import annotations

import functools
import math
from typing import Any, NamedTuple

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


def _newest_scan_weights_loop(
    zall, scan_of, anchor, ax, aP, X, P, Fs, Qs, R, idx, log_pd, log_c, iterations, out,
    w, w_prev, ll, Sinv, logdet, x_pred, P_pred, wsum, zt, eff, use,
    xf, Pf, xp, Pp, x, tmp, Pc, FP, LU, G, D, HP, S, nu, piv, pivn,
):  # fmt: skip
    """The EM of :func:`planner.tracking.pmht.pmht_weights` -> ``out`` (M, m_new) weights.

    One function, with each step written once (a kernel calling kernels is optimised again
    with its callees inlined: three times the compile time of a first run). ``X``, ``P`` are
    overwritten (the wrapper passes copies); the arrays after ``out`` are scratch
    (:class:`_Scratch`): nothing is allocated here, as a numpy allocation inside a kernel
    compiles numpy's own code.
    """
    M, W, n = X.shape[0], X.shape[1], X.shape[2]
    L, dz = zall.shape[0], zall.shape[1]
    it = 0
    final = False
    while True:
        if final:  # the newest scan is scored with the EM's forward prediction
            for m in range(M):
                for i in range(n):
                    X[m, W - 1, i] = x_pred[m, i]
                    for j in range(n):
                        P[m, W - 1, i, j] = P_pred[m, i, j]
        # E-step: innovation covariance, inverse and log-determinant per active (track, scan)
        for m in range(M):
            for k in range(anchor[m], W):
                for a in range(dz):
                    for b in range(dz):
                        S[a, b] = P[m, k, idx[a], idx[b]] + R[a, b]
                logdet[m, k] = lu_factor(S, piv)
                for a in range(dz):
                    for b in range(dz):
                        Sinv[m, k, a, b] = 1.0 if a == b else 0.0
                lu_solve(S, piv, Sinv[m, k])
        for m in range(M):
            for r in range(L):
                k = scan_of[r]
                if k < anchor[m]:
                    ll[m, r] = -math.inf
                    continue
                for a in range(dz):
                    nu[a] = zall[r, a] - X[m, k, idx[a]]
                maha = 0.0
                for a in range(dz):
                    t = 0.0
                    for b in range(dz):
                        t += Sinv[m, k, a, b] * nu[b]
                    maha += nu[a] * t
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
        if final:
            break
        if it > 0:  # converged once no weight moves by 1e-3
            moved = 0.0
            for m in range(M):
                for r in range(L):
                    d = abs(w[m, r] - w_prev[m, r])
                    if d > moved:
                        moved = d
            if moved < 1e-3:
                final = True
                continue
        # M-step: synthetic measurements and their capped weights per (track, scan)
        for m in range(M):
            for r in range(L):
                w_prev[m, r] = w[m, r]
            for k in range(W):
                wsum[m, k] = 0.0
                for a in range(dz):
                    zt[m, k, a] = 0.0
            for r in range(L):
                k = scan_of[r]
                wsum[m, k] += w[m, r]
                for a in range(dz):
                    zt[m, k, a] += w[m, r] * zall[r, a]
            for k in range(W):
                if wsum[m, k] > 0:
                    for a in range(dz):
                        zt[m, k, a] /= wsum[m, k]
                e = wsum[m, k]
                if e < 1e-12:
                    e = 1e-12
                if e > 1.0:
                    e = 1.0
                eff[m, k] = e
                use[m, k] = k >= anchor[m] and wsum[m, k] > 1e-6
        # Kalman filter + RTS smoother of each track from its anchor scan (Eq. 32-33)
        for m in range(M):
            first = anchor[m]
            for i in range(n):
                x[i] = ax[m, i]
                for j in range(n):
                    Pc[i, j] = aP[m, i, j]
            for k in range(first, W):
                if k > first:  # predict: x = F x, P = F P Fᵀ + Q
                    F = Fs[k]
                    for i in range(n):
                        t = 0.0
                        for j in range(n):
                            t += F[i, j] * x[j]
                        tmp[i] = t
                    for i in range(n):
                        x[i] = tmp[i]
                    for i in range(n):
                        for j in range(n):
                            t = 0.0
                            for q in range(n):
                                t += F[i, q] * Pc[q, j]
                            FP[i, j] = t
                    for i in range(n):
                        for j in range(n):
                            t = 0.0
                            for q in range(n):
                                t += FP[i, q] * F[j, q]
                            Pc[i, j] = t + Qs[k, i, j]
                for i in range(n):
                    xp[k, i] = x[i]
                    for j in range(n):
                        Pp[k, i, j] = Pc[i, j]
                if use[m, k]:  # update with the synthetic measurement (skipped: K = 0)
                    for a in range(dz):
                        for b in range(dz):
                            S[a, b] = Pc[idx[a], idx[b]] + R[a, b] / eff[m, k]
                    lu_factor(S, piv)
                    for a in range(dz):  # (P Hᵀ)ᵀ, then S⁻¹ (P Hᵀ)ᵀ = Kᵀ (S symmetric)
                        for j in range(n):
                            HP[a, j] = Pc[j, idx[a]]
                    lu_solve(S, piv, HP)
                    for a in range(dz):
                        nu[a] = zt[m, k, a] - x[idx[a]]
                    for i in range(n):
                        t = 0.0
                        for a in range(dz):
                            t += HP[a, i] * nu[a]
                        x[i] += t
                    for i in range(n):  # P - K (P Hᵀ)ᵀ with the prediction's P (in Pp[k])
                        for j in range(n):
                            t = 0.0
                            for a in range(dz):
                                t += HP[a, i] * Pp[k, j, idx[a]]
                            Pc[i, j] -= t
                for i in range(n):
                    xf[k, i] = x[i]
                    X[m, k, i] = x[i]
                    for j in range(n):
                        Pf[k, i, j] = Pc[i, j]
                        P[m, k, i, j] = Pc[i, j]
            for i in range(n):
                x_pred[m, i] = xp[W - 1, i]
                for j in range(n):
                    P_pred[m, i, j] = Pp[W - 1, i, j]
            for k in range(W - 2, first - 1, -1):
                F = Fs[k + 1]  # C = Pf Fᵀ Pp⁻¹, as (Pp⁻¹ F Pf)ᵀ
                for i in range(n):
                    for j in range(n):
                        LU[i, j] = Pp[k + 1, i, j]
                        t = 0.0
                        for q in range(n):
                            t += F[i, q] * Pf[k, q, j]
                        G[i, j] = t
                lu_factor(LU, pivn)
                lu_solve(LU, pivn, G)  # G = Cᵀ
                for i in range(n):
                    t = 0.0
                    for j in range(n):
                        t += G[j, i] * (X[m, k + 1, j] - xp[k + 1, j])
                    X[m, k, i] = xf[k, i] + t
                for i in range(n):  # D = C (Ps - Pp)
                    for j in range(n):
                        t = 0.0
                        for q in range(n):
                            t += G[q, i] * (P[m, k + 1, q, j] - Pp[k + 1, q, j])
                        D[i, j] = t
                for i in range(n):  # P = Pf + D Cᵀ
                    for j in range(n):
                        t = 0.0
                        for q in range(n):
                            t += D[i, q] * G[q, j]
                        P[m, k, i, j] = Pf[k, i, j] + t
        it += 1
        if it == iterations:
            final = True
    m_new = out.shape[1]
    for m in range(M):
        for r in range(m_new):
            out[m, r] = w[m, L - m_new + r]


class _Scratch(NamedTuple):
    """Every array the compiled EM writes, allocated by the caller (:func:`_scratch`)."""

    w: np.ndarray
    w_prev: np.ndarray
    ll: np.ndarray
    Sinv: np.ndarray
    logdet: np.ndarray
    x_pred: np.ndarray
    P_pred: np.ndarray
    wsum: np.ndarray
    zt: np.ndarray
    eff: np.ndarray
    use: np.ndarray
    xf: np.ndarray
    Pf: np.ndarray
    xp: np.ndarray
    Pp: np.ndarray
    x: np.ndarray
    tmp: np.ndarray
    Pc: np.ndarray
    FP: np.ndarray
    LU: np.ndarray
    G: np.ndarray
    D: np.ndarray
    HP: np.ndarray
    S: np.ndarray
    nu: np.ndarray
    piv: np.ndarray
    pivn: np.ndarray


def _scratch(M: int, W: int, n: int, dz: int, L: int) -> _Scratch:
    e = np.empty
    return _Scratch(
        w=e((M, L)), w_prev=e((M, L)), ll=e((M, L)), Sinv=e((M, W, dz, dz)), logdet=e((M, W)),
        x_pred=e((M, n)), P_pred=e((M, n, n)), wsum=e((M, W)), zt=e((M, W, dz)),
        eff=e((M, W)), use=np.zeros((M, W), dtype=np.bool_), xf=e((W, n)), Pf=e((W, n, n)),
        xp=e((W, n)), Pp=e((W, n, n)), x=e(n), tmp=e(n), Pc=e((n, n)), FP=e((n, n)),
        LU=e((n, n)), G=e((n, n)), D=e((n, n)), HP=e((dz, n)), S=e((dz, dz)), nu=e(dz),
        piv=np.zeros(dz, dtype=np.int64), pivn=np.zeros(n, dtype=np.int64),
    )  # fmt: skip


@functools.cache
def compiled_loop() -> Any:
    """The EM loop compiled (numba, on first call); the helpers it calls are rebound to their
    compiled versions, as numba needs compiled callees."""
    import numba

    jit = numba.njit(cache=True, nogil=True)
    names = ("lu_factor", "lu_solve")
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
    M, W, n = X.shape
    if m_new == 0 or M == 0:  # nothing to weigh: the EM cannot change an empty answer
        return np.zeros((M, m_new))
    zall = np.ascontiguousarray(np.concatenate(scans_z, axis=0), dtype=float)
    scan_of = np.repeat(np.arange(W, dtype=np.int64), [z.shape[0] for z in scans_z])
    f = np.ascontiguousarray
    out = np.empty((M, m_new))
    compiled_loop()(
        zall, scan_of, f(anchor, dtype=np.int64), f(ax, dtype=float), f(aP, dtype=float),
        np.array(X, dtype=float), np.array(P, dtype=float), f(Fs, dtype=float),
        f(Qs, dtype=float), f(R, dtype=float), f(meas_idx, dtype=np.int64),
        math.log(p_detect), math.log(clutter_density), int(iterations), out,
        *_scratch(M, W, n, zall.shape[1], zall.shape[0]),
    )  # fmt: skip
    return out
