"""Forecast maps of the environment from the tracks (Sections 2.2, 3.2, 4.2; Eq. 8, 20-24, 35).

Three providers serve the same :class:`~planner.forecast.maps.ForecastMaps` interface, so the
paper's baselines are a one-argument change in the mission loop:

* :func:`kalman_forecast` - FCP/FEP: the N-step Kalman prediction (Eq. 20-24) of every
  obstacle and vortex track; map j holds the predicted current and the no-fly disks
  ``obstacle radius + safety margin + R_η(P(k+j|k))`` (Eq. 8);
* :func:`static_snapshot` - SCP/SEP: the environment frozen as sensed at ``t0``;
* :func:`oracle_forecast` - the truth, for ablations.

Plus the pieces: :func:`predict_n_steps` (Eq. 20-24, never touching a filter),
:func:`no_fly_radius` (Eq. 8, exact or conservative) and the re-plan trigger
:func:`replan_trigger` (Eq. 35).

Vortex current forecast: a CV prediction of the centres is linear in time and the
random-walk predictions of Γ and δ hold their mean, so the predicted field is a
:class:`~planner.currents.fields.MovingVortexField` drifting at constant velocity from the states
predicted at ``t0``. It is built from two exact CV samples (``t0`` and the horizon): linear
interpolation between them is the CV motion itself, at scalar and array times alike.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from planner.currents.fields import CurrentField, MovingVortexField, SumCurrent, ZeroCurrent
from planner.forecast.maps import ForecastMaps
from planner.settings import ForecastSettings
from planner.tracking.motion_model import cv_process_noise, cv_transition
from planner.tracking.tracks import Track

__all__ = [
    "ForecastSettings",
    "current_estimate_field",
    "kalman_forecast",
    "no_fly_radius",
    "oracle_forecast",
    "position_trace",
    "predict_n_steps",
    "predict_tracks",
    "replan_trigger",
    "static_snapshot",
    "trigger_time",
]

# Quadrature nodes for the exact radius. In polar form P(|e| <= R) =
# 1/(2π√(λ1λ2)) ∫ (1 - exp(-R² g/2))/g dθ, g = cos²θ/λ1 + sin²θ/λ2; the substitution
# tan θ = √(λ2/λ1) tan φ turns it into P = 1 - (2/π) ∫_0^{π/2} exp(-R² / (2 h(φ))) dφ with
# h = λ1 cos²φ + λ2 sin²φ, whose integrand is smooth and periodic for any anisotropy (even
# λ1 = 0), so a midpoint rule on [0, π/2] is spectrally accurate.
_N_THETA = 64
_PHI = (np.arange(_N_THETA) + 0.5) * (0.5 * np.pi / _N_THETA)
_COS2 = np.cos(_PHI) ** 2
_SIN2 = np.sin(_PHI) ** 2


# --------------------------------------------------------------------------------------
# Multi-step prediction (Eq. 20-24)
# --------------------------------------------------------------------------------------


def predict_n_steps(
    x: np.ndarray, P: np.ndarray, F: np.ndarray, Q: np.ndarray, n: int
) -> tuple[np.ndarray, np.ndarray]:
    """N-step prediction of mean and covariance (Eq. 20-24), on copies.

    ``x̂(k+i|k) = Φ^i x̂(k|k)`` and ``P(k+i|k) = Φ^i P (Φᵀ)^i + Σ_{j<i} Φ^j Q (Φᵀ)^j``,
    computed by the recursion ``P <- Φ P Φᵀ + Q`` (identical to Eq. 24, B = I).

    Args:
        x: (..., d) state(s) at step k; P: (..., d, d) covariance(s).
        F: (d, d) one-step transition Φ; Q: (d, d) one-step process noise.
        n: number of steps (>= 0).

    Returns:
        xs (..., n+1, d) and Ps (..., n+1, d, d); index 0 is the input.
    """
    if int(n) != n or n < 0:
        raise ValueError(f"predict_n_steps needs an integer n >= 0; got {n}")
    x = np.asarray(x, dtype=float)
    P = np.asarray(P, dtype=float)
    d = x.shape[-1]
    if P.shape != x.shape + (d,) or np.shape(F) != (d, d) or np.shape(Q) != (d, d):
        raise ValueError(
            f"predict_n_steps shapes: x {x.shape}, P {P.shape}, F {np.shape(F)}, Q "
            f"{np.shape(Q)}; need x (..., d), P (..., d, d), F and Q (d, d)"
        )
    xs = np.empty(x.shape[:-1] + (n + 1, d))
    Ps = np.empty(P.shape[:-2] + (n + 1, d, d))
    xs[..., 0, :], Ps[..., 0, :, :] = x, P
    FT = np.asarray(F).T
    for i in range(n):
        xs[..., i + 1, :] = xs[..., i, :] @ FT
        Ps[..., i + 1, :, :] = F @ Ps[..., i, :, :] @ FT + Q
    return xs, Ps


def predict_tracks(tracks: Sequence[Track], t_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Predict track snapshots to time ``t_s`` (>= each track's time) -> x (K, n), P (K, n, n).

    One exact CV step over the gap (Eq. 7 with T = gap), so it equals any number of
    smaller steps; an IMM track (``Track.modes``) is one IMM prediction over the gap, reduced
    to its mixture's mean and covariance. All tracks must share the state size.
    """
    if not tracks:
        return np.zeros((0, 4)), np.zeros((0, 4, 4))
    xs, Ps = [], []
    for tr in tracks:
        dt = float(t_s) - tr.t_s
        if dt < -1e-9:
            raise ValueError(f"cannot predict track {tr.id} at t={tr.t_s} back to {t_s}")
        dt = max(dt, 0.0)
        if tr.modes is not None:
            from planner.tracking.imm import predict_mixture  # filterpy: only for IMM tracks

            x, P = predict_mixture(tr.modes, dt, 0.0, 0)
            xs.append(x[0, :4])
            Ps.append(P[0, :4, :4])
            continue
        n_extra = tr.x.size - 4
        F = cv_transition(dt, n_extra)
        Q = cv_process_noise(dt, tr.q, tr.random_walk_q if n_extra else ())
        xs.append(F @ tr.x)
        Ps.append(F @ tr.P @ F.T + Q)
    return np.array(xs), np.array(Ps)


# --------------------------------------------------------------------------------------
# No-fly radius (Eq. 8)
# --------------------------------------------------------------------------------------


def _inside_probability(R: np.ndarray, l1: np.ndarray, l2: np.ndarray):
    """P(|e| <= R) for e ~ N(0, diag(l1, l2)) and its derivative in R (see _PHI)."""
    h = l1[..., None] * _COS2 + l2[..., None] * _SIN2  # (..., J), > 0 for l2 > 0
    e = np.exp(-0.5 * (R * R)[..., None] / h)
    p = 1.0 - e.mean(axis=-1)
    dp = R * (e / h).mean(axis=-1)
    return p, dp


def no_fly_radius(P_xy: np.ndarray, eta: float, method: str = "exact") -> np.ndarray:
    """Radius R with P(|e| < R) = 1 - η for a position error e ~ N(0, P_xy) (Eq. 8).

    Args:
        P_xy: (..., 2, 2) position covariance(s) [m²].
        eta: tolerable collision probability η in (0, 1).
        method: ``"exact"`` - the 2-D Gaussian radius, solved by safeguarded Newton on the
            integral ``1 - (2/π) ∫_0^{π/2} exp(-R² / (2 (λ1 cos²φ + λ2 sin²φ))) dφ``
            (all matrices at once; accurate for any eigenvalue ratio); ``"conservative"`` -
            ``sqrt(-2 ln η · λ_max)``, the radius of the isotropic Gaussian with the
            largest eigenvalue (never smaller than the exact one).

    Returns:
        (...) radii [m]. For P = σ² I both equal ``σ sqrt(-2 ln η)``.
    """
    if not 0.0 < eta < 1.0:
        raise ValueError(f"collision probability eta must be in (0, 1); got {eta}")
    P_xy = np.asarray(P_xy, dtype=float)
    if P_xy.shape[-2:] != (2, 2):
        raise ValueError(f"P_xy must have shape (..., 2, 2); got {P_xy.shape}")
    lam = np.linalg.eigvalsh(0.5 * (P_xy + np.swapaxes(P_xy, -1, -2)))
    l2 = np.maximum(lam[..., 1], 0.0)
    k = -2.0 * np.log(eta)
    hi = np.sqrt(k * l2)
    if method == "conservative":
        return hi
    if method != "exact":
        raise ValueError(f"radius method must be 'exact' or 'conservative'; got {method!r}")
    tiny = l2 <= 0
    l2s = np.where(tiny, 1.0, l2)
    l1 = np.clip(lam[..., 0], 0.0, None)  # rank-1 (λ1 = 0) is fine in this form
    lo = np.sqrt(k * l1)  # the isotropic radius of the smaller eigenvalue is a lower bound
    hi_s = np.where(tiny, 1.0, hi)
    target = 1.0 - eta
    R = hi_s.copy()
    lo = lo.copy()
    for _ in range(60):
        p, dp = _inside_probability(R, l1, l2s)
        f = p - target
        if np.all(np.abs(f) < 1e-13):
            break
        # Keep the bracket [lo, hi] around the root, take Newton where it stays inside.
        hi_s = np.where(f > 0, R, hi_s)
        lo = np.where(f < 0, R, lo)
        step = R - f / np.where(dp > 0, dp, 1.0)
        inside = (step > lo) & (step < hi_s)
        R = np.where(inside, step, 0.5 * (lo + hi_s))
    return np.where(tiny, 0.0, R)


# --------------------------------------------------------------------------------------
# Forecast maps
# --------------------------------------------------------------------------------------


def _vortex_field(states: np.ndarray, t0_s: float, t1_s: float) -> CurrentField:
    """CV drift of vortex states (V, 6) from ``t0_s``; exact two-sample representation."""
    if states.shape[0] == 0:
        return ZeroCurrent()
    s0 = np.array(states, dtype=float)
    s0[:, 5] = np.maximum(s0[:, 5], 1e-3)  # a radius must stay positive
    s1 = s0.copy()
    s1[:, 0:2] += s0[:, 2:4] * (t1_s - t0_s)
    return MovingVortexField(np.array([t0_s, t1_s]), np.stack([s0, s1]))


def _with_background(current: CurrentField, background: CurrentField | None) -> CurrentField:
    """``current + background``, flattened so the evaluator's fast path still sees the parts."""
    if background is None or isinstance(background, ZeroCurrent):
        return current
    if isinstance(current, ZeroCurrent):
        return background
    parts = background.fields if isinstance(background, SumCurrent) else (background,)
    return SumCurrent((current, *parts))


def current_estimate_field(
    vortex_tracks: Sequence[Track],
    t0_s: float,
    background: CurrentField | None = None,
    until_s: float | None = None,
) -> CurrentField:
    """The current the vehicle believes in at ``t0_s``, the field FCP's forecast starts from.

    The Lamb-Oseen field (Eq. 10) of the vortex tracks predicted to ``t0_s`` (CV centres, held
    Γ and δ, drifting on after it), plus ``background`` (the onboard prior and the mean-flow
    estimate); the vortices drift on at their CV velocity, represented by two exact samples at
    ``t0_s`` and ``until_s`` (the forecast's horizon; default ``t0_s`` + 1 s). Zero without
    tracks or background.
    """
    if vortex_tracks:
        xv, _ = predict_tracks(vortex_tracks, t0_s)
        end = t0_s + 1.0 if until_s is None else float(until_s)
        current: CurrentField = _vortex_field(xv, t0_s, end)
    else:
        current = ZeroCurrent()
    return _with_background(current, background)


def _radii(tracks: Sequence[Track], radii, settings: ForecastSettings) -> np.ndarray:
    if radii is None:
        return np.full(len(tracks), settings.obstacle_radius_m)
    radii = np.asarray(radii, dtype=float).reshape(-1)
    if radii.shape[0] != len(tracks):
        raise ValueError(f"need one radius per obstacle track: {radii.shape[0]} vs {len(tracks)}")
    return radii


def _replace_mixture_predictions(
    tracks: Sequence[Track], t0_s: float, s: ForecastSettings, xs: np.ndarray, Ps: np.ndarray
) -> None:
    """Overwrite, in ``xs`` (K, N, 4) and ``Ps`` (K, N, 4, 4), the rows of IMM tracks.

    An IMM track (``Track.modes``, issue 24) is predicted as its mixture: one IMM prediction
    to ``t0_s``, then N - 1 of T_s, each mixing its modes through the Markov chain of that
    step before the mode-conditioned predictions (CV, CT), reduced to the mixture's mean and
    covariance ``Σ μ_j (P_j + (x_j - x̄)(x_j - x̄)ᵀ)`` (:func:`planner.tracking.imm.predict_mixture`).
    One disk per track and map: the spread between the modes is in that covariance, so the
    Eq. 8 radius grows to cover where a turning and a straight-running boat would part; a disk
    per mode would be tighter while the modes overlap but doubles the obstacles the path
    evaluator checks, and ForecastMaps keeps one disk per track.
    """
    for k, tr in enumerate(tracks):
        if tr.modes is None:
            continue
        from planner.tracking.imm import predict_mixture  # filterpy: only for IMM tracks

        gap = float(t0_s) - tr.t_s
        if gap < -1e-9:
            raise ValueError(f"cannot predict track {tr.id} at t={tr.t_s} back to {t0_s}")
        x, P = predict_mixture(tr.modes, max(gap, 0.0), s.interval_s, s.n_maps - 1)
        xs[k], Ps[k] = x[:, :4], P[:, :4, :4]


def kalman_forecast(
    obstacle_tracks: Sequence[Track],
    vortex_tracks: Sequence[Track],
    t0_s: float,
    settings: ForecastSettings | None = None,
    obstacle_radii: np.ndarray | None = None,
    background: CurrentField | None = None,
) -> ForecastMaps:
    """FCP/FEP forecast maps M_1..M_N from the tracks (Eq. 8, 20-24).

    Every track is predicted to ``t0_s`` (one exact CV step from its last scan), then
    N - 1 steps of T_s (Eq. 20-24); an IMM track (issue 24) as its mode mixture instead.
    Map j: obstacle centre and velocity = predicted mean;
    no-fly radius = obstacle radius + safety margin + R_η(P_xy(k+j|k)); current = the
    Lamb-Oseen field (Eq. 10) of the predicted vortex parameters (CV centres, held Γ, δ).
    Plus ``background`` when given: the non-vortex part (the onboard prior and the
    mean-flow forecast of :class:`planner.tracking.background.MeanFlowFilter`, issue 11).
    The tracks are not modified.
    """
    s = settings or ForecastSettings()
    n = s.n_maps
    horizon = t0_s + n * s.interval_s
    # Obstacles.
    K = len(obstacle_tracks)
    if K:
        x0, P0 = predict_tracks(obstacle_tracks, t0_s)
        xs, Ps = predict_n_steps(
            x0, P0, cv_transition(s.interval_s), cv_process_noise(s.interval_s, 0.0), n - 1
        )
        # Process noise differs per track (q is the track's own): add Σ Φ^j Q (Φᵀ)^j.
        q2 = np.array([tr.q**2 for tr in obstacle_tracks])
        if np.any(q2 > 0):
            _, Pq = predict_n_steps(
                np.zeros(4),
                np.zeros((4, 4)),
                cv_transition(s.interval_s),
                cv_process_noise(s.interval_s, 1.0),
                n - 1,
            )  # unit-intensity accumulation, scaled by q² below
            Ps = Ps + q2[:, None, None, None] * Pq[None]
        _replace_mixture_predictions(obstacle_tracks, t0_s, s, xs, Ps)
        r_eta = no_fly_radius(Ps[..., :2, :2], s.eta, s.radius_method)  # (K, N)
        xy = np.swapaxes(xs[..., :2], 0, 1)
        v = np.swapaxes(xs[..., 2:4], 0, 1)
        rad = (_radii(obstacle_tracks, obstacle_radii, s) + s.safety_margin_m)[None] + r_eta.T
        rad = np.where(r_eta.T > s.max_uncertainty_radius_m, 0.0, rad)
    else:
        xy = v = np.zeros((n, 0, 2))
        rad = np.zeros((n, 0))
    # Vortices: mean prediction to t0, CV drift afterwards; plus the background.
    current = current_estimate_field(vortex_tracks, t0_s, background, until_s=horizon)
    return ForecastMaps(current, float(t0_s), s.interval_s, xy, v, rad, kind="kalman")


def static_snapshot(
    obstacle_tracks: Sequence[Track],
    vortex_tracks: Sequence[Track],
    t0_s: float,
    settings: ForecastSettings | None = None,
    obstacle_radii: np.ndarray | None = None,
    background: CurrentField | None = None,
) -> ForecastMaps:
    """SCP/SEP maps: the environment frozen as sensed at ``t0_s`` (every map the same).

    Obstacles stand still at their estimated position with the no-fly radius of their
    covariance at ``t0_s``; vortices keep their estimated centre, strength and radius.
    ``background`` (the non-vortex part, frozen by the caller) is added when given.
    """
    s = settings or ForecastSettings()
    n = s.n_maps
    K = len(obstacle_tracks)
    if K:
        x0, P0 = predict_tracks(obstacle_tracks, t0_s)
        r0 = no_fly_radius(P0[:, :2, :2], s.eta, s.radius_method)
        r = _radii(obstacle_tracks, obstacle_radii, s) + s.safety_margin_m + r0
        r = np.where(r0 > s.max_uncertainty_radius_m, 0.0, r)
        xy = np.broadcast_to(x0[:, :2], (n, K, 2)).copy()
        v = np.zeros((n, K, 2))
        rad = np.broadcast_to(r, (n, K)).copy()
    else:
        xy = v = np.zeros((n, 0, 2))
        rad = np.zeros((n, 0))
    if vortex_tracks:
        xv, _ = predict_tracks(vortex_tracks, t0_s)
        xv[:, 2:4] = 0.0  # frozen: no drift
        current = _vortex_field(xv, t0_s, t0_s + n * s.interval_s)
    else:
        current = ZeroCurrent()
    current = _with_background(current, background)
    return ForecastMaps(current, float(t0_s), s.interval_s, xy, v, rad, kind="static")


def oracle_forecast(
    current: CurrentField,
    obstacle_states_fn: Callable[[float], np.ndarray],
    obstacle_radii: np.ndarray,
    t0_s: float,
    settings: ForecastSettings | None = None,
) -> ForecastMaps:
    """Maps from the truth (ablations): the true current and true obstacle states.

    Args:
        current: the true current field (absolute time).
        obstacle_states_fn: ``t_s -> (K, 4)`` true ``[x, y, vx, vy]``.
        obstacle_radii: (K,) true radii [m]; the disk adds only the safety margin.
    """
    s = settings or ForecastSettings()
    times = s.map_times(t0_s)
    st = np.array(
        [np.asarray(obstacle_states_fn(float(t)), dtype=float).reshape(-1, 4) for t in times]
    )  # (N, K, 4)
    radii = np.asarray(obstacle_radii, dtype=float).reshape(-1)
    if radii.shape[0] != st.shape[1]:
        raise ValueError(f"need one radius per obstacle: {radii.shape[0]} vs {st.shape[1]}")
    rad = np.broadcast_to(radii + s.safety_margin_m, st.shape[:2]).copy()
    return ForecastMaps(
        current, float(t0_s), s.interval_s, st[..., :2], st[..., 2:4], rad, kind="oracle"
    )


# --------------------------------------------------------------------------------------
# Re-plan trigger (Eq. 35)
# --------------------------------------------------------------------------------------


def position_trace(tracks: Sequence[Track], t_s: float) -> np.ndarray:
    """trace of the position block of P(t|k) for each track [m²] -> (K,).

    k is the track's last scan; P(t|k) is its exact CV prediction to ``t_s``.
    """
    if not tracks:
        return np.zeros(0)
    # The position block of Φ P Φᵀ + Q in closed form (Eq. 7 with T = dt, position first):
    # P_pp + dt (P_pv + P_vp) + dt² P_vv + q² dt³/3 I, so its trace needs six entries of P,
    # not the full prediction (the mission asks this for every track at every tick).
    out = np.empty(len(tracks))
    for k, tr in enumerate(tracks):
        dt = float(t_s) - tr.t_s
        if dt < -1e-9:
            raise ValueError(f"cannot predict track {tr.id} at t={tr.t_s} back to {t_s}")
        dt = max(dt, 0.0)
        P = tr.P
        out[k] = (
            P[0, 0] + P[1, 1]
            + 2.0 * dt * (P[0, 2] + P[1, 3])
            + dt * dt * (P[2, 2] + P[3, 3])
            + 2.0 * tr.q * tr.q * dt**3 / 3.0
        )  # fmt: skip
    return out


def replan_trigger(tracks: Sequence[Track], t_s: float, S_m2: float) -> bool:
    """Eq. 35: re-plan when ``tr P(k+i|k) > S`` for a track, evaluated now.

    Which P: the 2 × 2 **position** block of each track's covariance (obstacles and/or
    vortex centres; the caller passes the tracks it cares about), because the full state
    mixes m², (m/s)² and (m²/s)² and only the position enters the no-fly radius (Eq. 8).
    Which i: the prediction in force at ``t_s``, i.e. ``P(t_s|k)`` with k the track's last
    scan (i = elapsed time / period, not rounded: the CV prediction is exact for any gap).
    The paper's i = 1..N is then the running check the mission loop makes at every map
    time; :func:`trigger_time` gives the first map at which the trigger fires.
    """
    if not S_m2 > 0:
        raise ValueError(f"re-plan threshold S must be > 0 m²; got {S_m2}")
    tr = position_trace(tracks, t_s)
    return bool(tr.size and np.any(tr > S_m2))


def trigger_time(
    tracks: Sequence[Track], t0_s: float, S_m2: float, settings: ForecastSettings | None = None
) -> float | None:
    """First map time ``t0 + i T_s`` (i = 1..N) at which Eq. 35 fires, or None."""
    s = settings or ForecastSettings()
    for i in range(1, s.n_maps + 1):
        t = t0_s + i * s.interval_s
        if replan_trigger(tracks, t, S_m2):
            return t
    return None
