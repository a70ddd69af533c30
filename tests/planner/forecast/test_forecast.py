"""Tests of planner.forecast: Eq. 24 closed form, Eq. 8 radius, map providers, Eq. 35."""

from __future__ import annotations

import numpy as np
import pytest

from planner.currents.fields import MovingVortexField, lamb_oseen_velocity
from planner.forecast.providers import (
    ForecastSettings,
    kalman_forecast,
    no_fly_radius,
    oracle_forecast,
    position_trace,
    predict_n_steps,
    predict_tracks,
    replan_trigger,
    static_snapshot,
    trigger_time,
)
from planner.tracking.tracks import Track, cv_process_noise, cv_transition


def _rot(a):
    return np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])


def _track(tid, x, P, t_s=0.0, q=1e-3, rw=()):
    return Track(tid, t_s, np.asarray(x, float), np.asarray(P, float), True, 10, 0, 10, q, rw)


def test_n_step_covariance_equals_eq24_closed_form():
    rng = np.random.default_rng(0)
    A = rng.normal(size=(4, 4))
    P = A @ A.T + np.eye(4)
    x = rng.normal(size=4)
    T, q, N = 5.0, 0.03, 12
    F, Q = cv_transition(T), cv_process_noise(T, q)
    xs, Ps = predict_n_steps(x, P, F, Q, N)
    FN = np.linalg.matrix_power(F, N)
    # Eq. 24: F^N P (F^T)^N + Σ_{i=k+1}^{k+N} F^{k+N-i} Q (F^T)^{k+N-i}.
    eq24 = FN @ P @ FN.T + sum(
        np.linalg.matrix_power(F, j) @ Q @ np.linalg.matrix_power(F, j).T for j in range(N)
    )
    np.testing.assert_allclose(Ps[N], eq24, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(xs[N], FN @ x, rtol=1e-12)  # Eq. 20
    # Continuous white-noise acceleration: N steps of T == one step of N T, exactly.
    np.testing.assert_allclose(Ps[N], FN @ P @ FN.T + cv_process_noise(N * T, q), rtol=1e-9)
    # Position variance of a perfectly known state grows like q² t³ / 3 (N³ growth).
    _, P0 = predict_n_steps(np.zeros(4), np.zeros((4, 4)), F, Q, N)
    np.testing.assert_allclose(P0[N, 0, 0], q * q * (N * T) ** 3 / 3, rtol=1e-12)
    # Batched input and no side effects.
    xb, Pb = predict_n_steps(np.stack([x, x]), np.stack([P, P]), F, Q, 3)
    assert xb.shape == (2, 4, 4) and Pb.shape == (2, 4, 4, 4)
    np.testing.assert_allclose(Pb[1, 3], Ps[3])
    with pytest.raises(ValueError, match="n >= 0"):
        predict_n_steps(x, P, F, Q, -1)


def test_no_fly_radius_isotropic_closed_form():
    for sigma in (0.5, 3.0):
        P = sigma**2 * np.eye(2)
        for eta, factor in ((0.05, 2.447747), (0.01, 3.034854)):
            for m in ("exact", "conservative"):
                assert no_fly_radius(P, eta, m) == pytest.approx(sigma * factor, rel=1e-6)


@pytest.mark.parametrize("eta", [0.05, 0.01])
def test_no_fly_radius_monte_carlo_anisotropic(eta):
    rng = np.random.default_rng(1)
    P = _rot(0.6) @ np.diag([1.5, 15.0]) @ _rot(0.6).T  # eigenvalue ratio 10
    R = no_fly_radius(P, eta)
    e = rng.multivariate_normal(np.zeros(2), P, size=2_000_000)
    inside = np.mean(np.hypot(e[:, 0], e[:, 1]) < R)
    assert abs(inside - (1 - eta)) < 0.003, inside  # ±0.3 percentage points
    assert no_fly_radius(P, eta, "conservative") > R


def test_conservative_radius_is_never_smaller():
    rng = np.random.default_rng(2)
    A = rng.normal(size=(500, 2, 2)) * rng.uniform(0.01, 10, (500, 1, 1))
    P = A @ np.swapaxes(A, 1, 2) + 1e-9 * np.eye(2)
    for eta in (0.2, 0.05, 0.01, 1e-4):
        ex = no_fly_radius(P, eta)
        assert ex.shape == (500,)
        assert np.all(no_fly_radius(P, eta, "conservative") >= ex * (1 - 1e-12))
    # Rank-1 limit: the two-sided 1-D quantile (2.5758 σ at η = 0.01).
    assert no_fly_radius(np.diag([0.0, 4.0]), 0.01) == pytest.approx(2 * 2.5758293, rel=1e-6)
    with pytest.raises(ValueError, match="eta"):
        no_fly_radius(np.eye(2), 1.5)
    with pytest.raises(ValueError, match="method"):
        no_fly_radius(np.eye(2), 0.1, "fast")


def test_kalman_forecast_maps_match_hand_prediction():
    s = ForecastSettings(
        interval_s=50.0, n_maps=5, eta=0.05, obstacle_radius_m=4.0, safety_margin_m=1.0
    )
    P = np.diag([2.0, 1.0, 0.01, 0.02])
    tr = _track(3, [10.0, 20.0, 0.1, -0.2], P, t_s=90.0, q=2e-3)
    P_before = tr.P.copy()
    vt = _track(
        7, [100.0, 100.0, 0.1, 0.05, 200.0, 50.0], np.eye(6), t_s=95.0, q=5e-4, rw=(0.05, 0.01)
    )
    fm = kalman_forecast([tr], [vt], 100.0, s)
    assert fm.kind == "kalman" and fm.n_maps == 5 and fm.n_obstacles == 1
    np.testing.assert_array_equal(tr.P, P_before)  # the track is untouched
    for j in range(5):
        dt = 100.0 + 50.0 * j - 90.0
        F = cv_transition(dt)
        xj, Pj = F @ tr.x, F @ P @ F.T + cv_process_noise(dt, 2e-3)
        np.testing.assert_allclose(fm.obstacle_xy[j, 0], xj[:2], rtol=1e-12)
        np.testing.assert_allclose(fm.obstacle_v[j, 0], xj[2:], rtol=1e-12)
        assert fm.no_fly_radius[j, 0] == pytest.approx(
            5.0 + no_fly_radius(Pj[:2, :2], 0.05), rel=1e-9
        )
    # Current: Lamb-Oseen of the CV-predicted vortex, Γ and δ held.
    xy = np.array([[130.0, 80.0], [60.0, 140.0]])
    for t in (100.0, 250.0, 400.0):
        c = np.array([100.0, 100.0]) + np.array([0.1, 0.05]) * (t - 95.0)
        np.testing.assert_allclose(
            fm.current.velocity(xy, t), lamb_oseen_velocity(xy, c, 200.0, 50.0), rtol=1e-12
        )
    # Array times (what the evaluator passes) work and agree with scalar queries.
    ts = np.array([100.0, 175.0, 330.0])
    many = fm.current_at(xy[:1].repeat(3, 0), ts)
    np.testing.assert_allclose(many[1], fm.current_at(xy[0], 175.0), rtol=1e-12)


def test_static_snapshot_is_frozen_and_oracle_is_truth():
    s = ForecastSettings(n_maps=4)
    P = np.diag([1.0, 1.0, 0.01, 0.01])
    tr = _track(1, [0.0, 0.0, 1.0, 0.0], P, t_s=0.0)
    vt = _track(2, [50.0, 0.0, 0.2, 0.0, 100.0, 30.0], np.eye(6), rw=(0.05, 0.01))
    sm = static_snapshot([tr], [vt], 0.0, s)
    assert sm.kind == "static"
    np.testing.assert_array_equal(sm.obstacle_xy, np.zeros((4, 1, 2)))
    np.testing.assert_array_equal(sm.obstacle_v, 0.0)
    assert np.all(sm.no_fly_radius == sm.no_fly_radius[0, 0])
    r_eta = 3.034854  # Eq. 8 for P = I (m²), eta = 0.01
    expected = s.obstacle_radius_m + s.safety_margin_m + r_eta
    assert sm.no_fly_radius[0, 0] == pytest.approx(expected, rel=1e-6)
    xy = np.array([[80.0, 10.0]])
    np.testing.assert_allclose(sm.current.velocity(xy, 0.0), sm.current.velocity(xy, 1000.0))

    truth = MovingVortexField.constant_velocity(vt.x[None], 0.0)
    fn = lambda t: np.array([[t, 2 * t, 1.0, 2.0]])  # noqa: E731
    om = oracle_forecast(truth, fn, np.array([3.0]), 10.0, s)
    np.testing.assert_allclose(om.obstacle_xy[:, 0, 0], 10.0 + 50.0 * np.arange(4))
    np.testing.assert_allclose(om.no_fly_radius, 3.0 + s.safety_margin_m)
    assert om.current is truth and om.kind == "oracle"


def test_replan_trigger_eq35_position_trace_closed_form():
    q = 0.01
    tr = _track(1, [0, 0, 0, 0], np.zeros((4, 4)), t_s=0.0, q=q)
    # trace of the position block after t: 2 q² t³ / 3  ->  fires after (3 S / (2 q²))^(1/3).
    S = 50.0
    t_star = (3 * S / (2 * q * q)) ** (1 / 3)
    assert position_trace([tr], 100.0)[0] == pytest.approx(2 * q * q * 100.0**3 / 3)
    assert not replan_trigger([tr], 0.99 * t_star, S)
    assert replan_trigger([tr], 1.01 * t_star, S)
    s = ForecastSettings(interval_s=50.0, n_maps=30)
    assert trigger_time([tr], 0.0, S, s) == 50.0 * np.ceil(t_star / 50.0)
    assert trigger_time([tr], 0.0, 1e12, s) is None
    assert not replan_trigger([], 10.0, S)
    with pytest.raises(ValueError, match="threshold"):
        replan_trigger([tr], 1.0, 0.0)


def test_position_trace_equals_the_trace_of_the_full_prediction():
    """position_trace's six-entry closed form = trace of the position block of Φ P Φᵀ + Q
    (predict_tracks), for obstacle and vortex tracks with correlated covariances."""
    rng = np.random.default_rng(5)
    tracks = []
    for k, (n, rw) in enumerate([(4, ()), (6, (0.05, 0.01)), (4, ()), (6, (0.05, 0.01))]):
        A = rng.normal(size=(n, n))
        tracks.append(_track(k, rng.normal(size=n), A @ A.T, t_s=10.0 * k, q=0.002 * (k + 1),
                             rw=rw))  # fmt: skip
    for t in (30.0, 95.5, 1000.0):
        for tr in tracks:
            _, P = predict_tracks([tr], t)
            assert position_trace([tr], t)[0] == pytest.approx(np.trace(P[0, :2, :2]), rel=1e-12)
    assert position_trace(tracks[:1], tracks[0].t_s)[0] == pytest.approx(
        np.trace(tracks[0].P[:2, :2])
    )
    with pytest.raises(ValueError, match="back to"):
        position_trace(tracks[3:], 5.0)


def test_a_lost_track_leaves_the_maps_instead_of_covering_the_region():
    """R_η above max_uncertainty_radius_m: the disk is dropped (radius 0), others are kept."""
    s = ForecastSettings(
        interval_s=50.0,
        n_maps=4,
        eta=0.01,
        obstacle_radius_m=5.0,
        safety_margin_m=2.0,
        max_uncertainty_radius_m=60.0,
    )
    good = _track(1, [0.0, 0.0, 0.1, 0.0], np.diag([1.0, 1.0, 1e-4, 1e-4]), q=0.0)
    lost = _track(2, [300.0, 300.0, 0.0, 0.0], np.diag([900.0, 900.0, 0.01, 0.01]), q=0.0)
    fm = kalman_forecast([good, lost], [], 0.0, s)
    # Lost: σ = sqrt(900 + 0.01 t²) per axis, R_η = 3.035 σ: 91 m at t = 0 > 60 m -> dropped.
    np.testing.assert_array_equal(fm.no_fly_radius[:, 1], 0.0)
    # Good: σ² = 1 + 1e-4 t², isotropic: R = obstacle + margin + σ sqrt(-2 ln η).
    t = 50.0 * np.arange(4)
    expected = 7.0 + np.sqrt(1.0 + 1e-4 * t**2) * np.sqrt(-2.0 * np.log(0.01))
    np.testing.assert_allclose(fm.no_fly_radius[:, 0], expected, rtol=1e-9)
    snap = static_snapshot([good, lost], [], 0.0, s)
    assert snap.no_fly_radius[0, 1] == 0.0 and snap.no_fly_radius[0, 0] > 7.0
