"""Tests of planner.tracking.tracks: CV model, Eq. 32-33, NEES, PMHT on crossing targets, M-of-N."""

from __future__ import annotations

import numpy as np
import pytest
from filterpy.kalman import KalmanFilter
from scipy.stats import chi2

from planner.tracking.tracks import (
    ObstacleTracker,
    TrackerSettings,
    VortexTracker,
    cv_process_noise,
    cv_transition,
    kalman_update,
    synthetic_measurements,
)

SQUARE = 500.0


def _clutter(rng, n_mean, lo=0.0, hi=SQUARE):
    return rng.uniform(lo, hi, size=(rng.poisson(n_mean), 2))


def _simulate_cv(rng, x0, q, dt, n):
    """Truth CV trajectory (n, 4) with the exact Eq. 7 process noise."""
    F, Q = cv_transition(dt), cv_process_noise(dt, q)
    L = np.linalg.cholesky(Q + 1e-300 * np.eye(4)) if q > 0 else np.zeros((4, 4))
    out = np.empty((n, 4))
    x = np.asarray(x0, float)
    for k in range(n):
        out[k] = x
        x = F @ x + L @ rng.standard_normal(4)
    return out


# --------------------------------------------------------------------------------------
# Model pieces
# --------------------------------------------------------------------------------------


def test_cv_noise_composes_exactly_and_matches_eq7():
    q, dt = 0.3, 1.7
    Q = cv_process_noise(dt, q)
    # Eq. 7 per axis (position-first order): q² [[T³/3, T²/2], [T²/2, T]].
    np.testing.assert_allclose(
        Q[[0, 0, 2], [0, 2, 2]], q * q * np.array([dt**3 / 3, dt**2 / 2, dt])
    )
    assert Q[0, 1] == Q[0, 3] == 0.0
    # Two steps of dt == one step of 2 dt (continuous white-noise acceleration).
    F = cv_transition(dt)
    np.testing.assert_allclose(F @ Q @ F.T + Q, cv_process_noise(2 * dt, q), rtol=1e-13)
    np.testing.assert_allclose(F @ F, cv_transition(2 * dt))
    # Random-walk extras: variance q_e² dt, carried unchanged by F.
    Qv = cv_process_noise(dt, q, (0.05, 0.01))
    np.testing.assert_allclose(np.diag(Qv)[4:], [0.05**2 * dt, 0.01**2 * dt])
    np.testing.assert_array_equal(cv_transition(dt, 2)[4:, 4:], np.eye(2))


def test_kalman_update_of_long_coast_matches_eq_32_33_and_filterpy():
    rng = np.random.default_rng(3)
    x = np.array([10.0, -5.0, 0.3, 0.1])
    P = np.diag([1.0, 1.0, 0.01, 0.01])
    F, Q = cv_transition(300.0), cv_process_noise(300.0, 1e-3)
    xp, Pp = F @ x, F @ P @ F.T + Q  # 300 s coast (Eq. 20-24)
    H = np.eye(2, 4)
    R = np.eye(2)
    z = xp[:2] + rng.normal(size=2) * 5
    xu, Pu = kalman_update(xp, Pp, z, H, R)
    K = Pp @ H.T @ np.linalg.inv(H @ Pp @ H.T + R)  # Eq. 33 by hand
    np.testing.assert_allclose(xu, xp + K @ (z - H @ xp), rtol=1e-12)  # Eq. 32
    np.testing.assert_allclose(Pu, (np.eye(4) - K @ H) @ Pp, rtol=1e-9, atol=1e-12)
    kf = KalmanFilter(dim_x=4, dim_z=2)
    kf.x, kf.P, kf.H, kf.R = xp.copy(), Pp.copy(), H, R
    kf.update(z)
    np.testing.assert_allclose(xu, kf.x, rtol=1e-12)
    np.testing.assert_allclose(Pu, kf.P, rtol=1e-9, atol=1e-12)


def test_synthetic_measurement_covariance_never_tighter_than_one_return():
    R = np.diag([1.0, 4.0])
    z = np.array([[0.0, 0.0], [2.0, 2.0], [100.0, 100.0]])
    w = np.array([[0.9, 0.9, 0.0], [0.0, 0.0, 0.25], [0.0, 0.0, 0.0]])
    zt, Rt, wsum = synthetic_measurements(w, z, R)
    np.testing.assert_allclose(zt[0], [1.0, 1.0])
    np.testing.assert_allclose(wsum, [1.8, 0.25, 0.0])
    # Textbook PMHT would give R / 1.8 for target 0; the cap gives R.
    np.testing.assert_allclose(Rt[0], R)
    np.testing.assert_allclose(Rt[1], R / 0.25)


# --------------------------------------------------------------------------------------
# Kalman consistency (NEES) with Pd < 1 and clutter
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("clutter_rate", [0.0, pytest.param(5.0, marks=pytest.mark.slow)])
def test_nees_of_track_inside_95_percent_band(clutter_rate):
    """200 seeded runs of a CV target: mean NEES at the last scan within χ²(4·200)/200 band.

    With clutter this also checks that PMHT does not make the reported covariance
    over-confident (it is the hard-assignment filter's, see planner.tracking.tracks).
    """
    runs, n_scans, dt, q = 200, 30, 2.0, 0.05
    s = TrackerSettings(
        q=q, clutter_density=max(clutter_rate, 1e-3) / SQUARE**2, init_speed_std_mps=1.0
    )
    nees = []
    for seed in range(runs):
        rng = np.random.default_rng(seed)
        x0 = np.r_[rng.uniform(150, 350, 2), rng.normal(0, 1.0, 2)]
        truth = _simulate_cv(rng, x0, q, dt, n_scans)
        trk = ObstacleTracker(s)
        for k in range(n_scans):
            z = truth[k, :2][None] + rng.normal(size=(1, 2))
            z = z[rng.random(1) < 0.9]
            z = np.concatenate([z, _clutter(rng, clutter_rate)])
            trk.step(k * dt, rng.permutation(z))
        tracks = [t for t in trk.tracks if np.hypot(*(t.position - truth[-1, :2])) < 20]
        assert len(tracks) == 1, f"seed {seed}: {len(tracks)} tracks on the target"
        e = truth[-1] - tracks[0].x
        nees.append(e @ np.linalg.solve(tracks[0].P, e))
    lo, hi = chi2.ppf([0.025, 0.975], 4 * runs) / runs
    assert lo <= np.mean(nees) <= hi, (np.mean(nees), lo, hi)


# --------------------------------------------------------------------------------------
# PMHT association on two crossing targets
# --------------------------------------------------------------------------------------


def _crossing_scenario(seed, n_scans=75, dt=2.0, speed=2.0, half_angle_deg=15.0):
    rng = np.random.default_rng(seed)
    a = np.deg2rad(half_angle_deg)
    v = speed * np.array([[np.cos(a), np.sin(a)], [np.cos(a), -np.sin(a)]])
    t_cross = 0.5 * n_scans * dt
    x0 = np.array([250.0, 250.0]) - v * t_cross
    truth = np.array([np.hstack([x0 + v * k * dt, v]) for k in range(n_scans)])  # (n, 2, 4)
    scans, sources = [], []
    for k in range(n_scans):
        det = rng.random(2) < 0.9
        z = truth[k, det, :2] + rng.normal(size=(det.sum(), 2))
        c = _clutter(rng, 5.0)
        zz = np.concatenate([z, c])
        src = np.concatenate([np.flatnonzero(det), np.full(len(c), -1)])
        perm = rng.permutation(len(zz))
        scans.append(zz[perm])
        sources.append(src[perm])
    return truth, scans, sources, dt


def _run_crossing(seed):
    truth, scans, sources, dt = _crossing_scenario(seed)
    trk = ObstacleTracker(TrackerSettings(clutter_density=5.0 / SQUARE**2))
    owner: dict[int, int] = {}  # track id -> target, fixed when the track is confirmed
    correct = total = 0
    for k, (z, src) in enumerate(zip(scans, sources, strict=True)):
        trk.step(k * dt, z)
        for t in trk.tracks:
            d = np.hypot(*(truth[k, :, :2] - t.position).T)
            if t.id not in owner and d.min() < 10.0:  # a far track is a false (clutter) one
                owner[t.id] = int(np.argmin(d))
        if len(owner) < 2:
            continue
        for r in np.flatnonzero(src >= 0):
            total += 1
            tid = trk.last_assignment[r]
            correct += tid in owner and owner[tid] == src[r]
    final = {owner[t.id]: t for t in trk.tracks if t.id in owner}
    return truth[-1], final, correct, total, owner, trk


def test_pmht_crossing_targets_assignment_no_swap_and_accuracy():
    correct = total = 0
    for seed in range(10):
        last, final, c, n, owner, trk = _run_crossing(seed)
        correct += c
        total += n
        assert sorted(final) == [0, 1], f"seed {seed}: both targets keep a track"
        assert len(set(owner.values())) == len(owner) == 2, f"seed {seed}: one track each"
        for j, t in final.items():  # no swap: track of target j ends on target j
            err = np.hypot(*(t.position - last[j, :2]))
            assert err < 3.0, f"seed {seed} target {j}: final error {err:.2f} m > 3σ"
    assert correct / total >= 0.95, correct / total


def test_pmht_agrees_with_stonesoup_pmht_on_same_data():
    """Cross-check with Stone Soup's PMHTTracker (fixed 2 targets, given priors)."""
    pytest.importorskip("stonesoup")
    from datetime import datetime, timedelta

    from stonesoup.models.measurement.linear import LinearGaussian
    from stonesoup.models.transition.linear import (
        CombinedLinearGaussianTransitionModel,
        ConstantVelocity,
    )
    from stonesoup.predictor.kalman import KalmanPredictor
    from stonesoup.smoother.kalman import KalmanSmoother
    from stonesoup.tracker.pmht import PMHTTracker as SSPMHT
    from stonesoup.types.detection import Detection
    from stonesoup.types.state import GaussianState
    from stonesoup.updater.kalman import KalmanUpdater

    seed = 4
    truth, scans, _, dt = _crossing_scenario(seed)
    q = 1e-3
    # Stone Soup state order is [x, vx, y, vy] (the paper's Eq. 6 order).
    tm = CombinedLinearGaussianTransitionModel([ConstantVelocity(q * q)] * 2)
    mm = LinearGaussian(ndim_state=4, mapping=(0, 2), noise_covar=np.eye(2))
    t0 = datetime(2024, 1, 1)

    class Reader:
        def __iter__(self):
            for k, z in enumerate(scans):
                ts = t0 + timedelta(seconds=k * dt)
                yield (
                    ts,
                    {Detection(zz.reshape(2, 1), timestamp=ts, measurement_model=mm) for zz in z},
                )

    priors = [
        GaussianState(
            np.array([[x[0]], [x[2]], [x[1]], [x[3]]]), np.diag([4.0, 0.1, 4.0, 0.1]), timestamp=t0
        )
        for x in truth[0]
    ]
    ss = SSPMHT(
        detector=Reader(),
        predictor=KalmanPredictor(tm),
        smoother=KalmanSmoother(tm),
        updater=KalmanUpdater(mm),
        meas_range=np.array([[0.0, SQUARE], [0.0, SQUARE]]),
        clutter_rate=5.0,
        batch_len=4,
        overlap_len=2,
        update_log_pi=True,
        detection_probability=0.9,
        init_priors=priors,
        max_num_iterations=4,
    )
    for _ in ss:
        pass
    ss_final = {}
    for track in ss.tracks:
        j = int(
            np.argmin(
                [np.linalg.norm(track[0].state_vector.ravel()[[0, 2]] - x[:2]) for x in truth[0]]
            )
        )
        ss_final[j] = track[-1].state_vector.ravel()[[0, 2]]
    last, final, *_ = _run_crossing(seed)
    assert sorted(ss_final) == [0, 1]
    for j in (0, 1):
        # Both trackers end on the right target, within 3σ of the truth and of each other.
        assert np.hypot(*(ss_final[j] - last[j, :2])) < 3.0
        assert np.hypot(*(final[j].position - ss_final[j])) < 3.0


# --------------------------------------------------------------------------------------
# Initiation, termination, clutter, coasting, determinism
# --------------------------------------------------------------------------------------


def test_target_entering_is_confirmed_within_m_of_n_and_leaving_is_dropped():
    s = TrackerSettings(clutter_density=5.0 / (np.pi * 300.0**2))
    dt, rng = 2.0, np.random.default_rng(11)
    trk = ObstacleTracker(s)
    first_in = left = None
    confirmed_at = dropped_at = None
    for k in range(400):
        p = np.array([-320.0 + 2.0 * k * dt, 0.0])  # crosses a 300 m disk at 2 m/s
        inside = np.hypot(*p) <= 300.0
        if inside and first_in is None:
            first_in = k
        if not inside and first_in is not None and left is None:
            left = k
        z = p[None] + rng.normal(size=(1, 2)) if inside and rng.random() < 0.9 else np.zeros((0, 2))
        ang, rad = rng.uniform(0, 2 * np.pi, 5), 300 * np.sqrt(rng.random(5))
        z = np.concatenate([z, np.c_[rad * np.cos(ang), rad * np.sin(ang)]])
        trk.step(k * dt, rng.permutation(z))
        on = [t for t in trk.tracks if np.hypot(*(t.position - p)) < 10]
        if on and confirmed_at is None:
            confirmed_at = k
        if confirmed_at is not None and left is not None and not on and dropped_at is None:
            dropped_at = k
        if dropped_at is not None:
            break
    assert confirmed_at is not None and confirmed_at - first_in <= s.confirm_n - 1
    assert dropped_at is not None and dropped_at - left <= s.delete_misses
    assert len(trk.tracks) == 0


def _false_tracks(seed, n_scans=200):
    s = TrackerSettings(clutter_density=5.0 / (np.pi * 300.0**2))
    rng = np.random.default_rng(seed)
    trk = ObstacleTracker(s)
    ever = set()
    for k in range(n_scans):
        ang = rng.uniform(0, 2 * np.pi, rng.poisson(5))
        rad = 300 * np.sqrt(rng.random(ang.size))
        trk.step(2.0 * k, np.c_[rad * np.cos(ang), rad * np.sin(ang)])
        ever |= {t.id for t in trk.tracks}
    return len(ever)


def test_clutter_alone_false_track_rate_is_bounded():
    """5 false alarms per scan in a 300 m disk: no confirmed track in 200 scans (seed 0);
    over 2000 scans (10 seeds) at most 3 false tracks (measured: 1, i.e. 0.5 per 1000 scans).
    """
    assert _false_tracks(0) == 0
    assert sum(_false_tracks(seed) for seed in range(10)) <= 3


def test_out_of_view_track_is_not_missed():
    s = TrackerSettings(delete_misses=2)
    trk = ObstacleTracker(s)
    for k in range(5):
        trk.step(float(k), np.array([[0.0, 0.0]]))
    (t,) = trk.tracks
    for k in range(5, 15):  # nothing in view of the track: it must survive
        trk.step(float(k), np.zeros((0, 2)), in_view=lambda p: np.zeros(len(p), bool))
    assert [x.id for x in trk.tracks] == [t.id] and trk.tracks[0].misses == 0
    for k in range(15, 17):  # in view and missed twice: deleted
        trk.step(float(k), np.zeros((0, 2)))
    assert trk.tracks == []


def test_long_coast_then_resense_updates_same_track_by_eq_32_33():
    rng = np.random.default_rng(2)
    q, dt = 1e-3, 2.0
    truth = _simulate_cv(rng, [100.0, 50.0, 0.08, -0.05], q, dt, 400)
    s = TrackerSettings(q=q)
    trk = ObstacleTracker(s)
    for k in range(40):  # 80 s of sensing
        trk.step(k * dt, truth[k, :2][None] + rng.normal(size=(1, 2)))
    (before,) = trk.tracks
    k_re = 40 + 150  # sensors off for 300 s, then one scan
    z = truth[k_re, :2][None] + rng.normal(size=(1, 2))
    F = cv_transition(k_re * dt - before.t_s)
    Q = cv_process_noise(k_re * dt - before.t_s, q)
    xp, Pp = F @ before.x, F @ before.P @ F.T + Q
    x_hand, P_hand = kalman_update(xp, Pp, z[0], np.eye(2, 4), np.eye(2))
    trk.step(k_re * dt, z)
    (after,) = trk.tracks
    assert after.id == before.id and after.misses == 0
    np.testing.assert_allclose(after.x, x_hand, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(after.P, P_hand, rtol=1e-7, atol=1e-12)
    assert np.hypot(*(after.position - truth[k_re, :2])) < 3.0


def test_same_input_gives_identical_tracks():
    def run():
        _, scans, _, dt = _crossing_scenario(7, n_scans=30)
        trk = ObstacleTracker(TrackerSettings(clutter_density=5.0 / SQUARE**2))
        for k, z in enumerate(scans):
            trk.step(k * dt, z)
        return [(t.id, t.x, t.P) for t in trk.all_tracks], trk.last_assignment

    a, b = run(), run()
    np.testing.assert_array_equal(a[1], b[1])
    assert [x[0] for x in a[0]] == [x[0] for x in b[0]]
    for (_, xa, Pa), (_, xb, Pb) in zip(a[0], b[0], strict=True):
        np.testing.assert_array_equal(xa, xb)
        np.testing.assert_array_equal(Pa, Pb)


def test_vortex_tracker_state_and_errors():
    rng = np.random.default_rng(0)
    truth = np.array(
        [[100.0, 200.0, 0.1, 0.0, 200.0, 60.0], [400.0, 100.0, 0.0, -0.1, -150.0, 50.0]]
    )
    std = np.sqrt([1.0, 1.0, 0.5, 0.5])
    trk = VortexTracker()
    for k in range(30):
        t = 10.0 * k
        st = truth.copy()
        st[:, :2] += st[:, 2:4] * t
        z = st[:, [0, 1, 4, 5]] + rng.normal(size=(2, 4)) * std
        trk.step(t, rng.permutation(z))
    assert len(trk.tracks) == 2
    for tr in trk.tracks:
        j = int(np.argmin(np.abs(tr.x[4] - truth[:, 4])))
        st = truth[j].copy()
        st[:2] += st[2:4] * 290.0
        err = tr.x - st
        # NEES-style bound per run: each component within 4σ of its own covariance.
        assert np.all(np.abs(err) < 4 * np.sqrt(np.diag(tr.P))), (err, np.sqrt(np.diag(tr.P)))
    with pytest.raises(ValueError, match=r"\(m, 4\)"):
        trk.step(400.0, np.zeros((1, 2)))
    with pytest.raises(ValueError, match="scan time must increase"):
        trk.step(100.0, np.zeros((0, 4)))
    with pytest.raises(ValueError, match="random_walk_q"):
        VortexTracker(TrackerSettings())


def test_each_track_filter_equals_filterpy_kalman_filter():
    """The tracker keeps each track's (x, P) itself (no filterpy import at run time); fed the
    same scans it must match filterpy's KalmanFilter: births, hits, misses and a 60 s coast,
    on the 6-state vortex model (random-walk Γ, δ measured directly)."""
    s = TrackerSettings.vortices()
    tracker = VortexTracker(s)
    rng = np.random.default_rng(11)
    truth = np.array([100.0, 50.0, 0.2, -0.1, 8.0, 12.0])
    times = [0.0, 5.0, 10.0, 15.0, 20.0, 80.0, 85.0, 90.0]
    seen = [True, True, True, False, True, True, False, True]  # misses at 15 s and 85 s
    kf = None
    for t, hit in zip(times, seen, strict=True):
        x_true = cv_transition(t, 2) @ truth
        z = x_true[[0, 1, 4, 5]] + rng.normal(size=4) * np.sqrt([1.0, 1.0, 0.5, 0.5])
        tracker.step(t, z[None] if hit else np.zeros((0, 4)))
        if kf is None:  # the birth: diffuse prior on the measured states, speed prior
            kf = KalmanFilter(dim_x=6, dim_z=4)
            kf.x = np.zeros(6)
            kf.x[[0, 1, 4, 5]] = z
            kf.P = np.diag(np.full(6, s.init_diffuse_std**2))
            kf.P[2, 2] = kf.P[3, 3] = s.init_speed_std_mps**2
            kf.H, kf.R = tracker.H, tracker.R
            t_prev = t
        else:
            kf.F = cv_transition(t - t_prev, 2)
            kf.Q = cv_process_noise(t - t_prev, s.q, s.random_walk_q)
            kf.predict()
            t_prev = t
        kf.update(z if hit else None)
        (track,) = tracker.all_tracks
        np.testing.assert_allclose(track.x, kf.x, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(track.P, kf.P, rtol=1e-7, atol=1e-9)
    assert track.confirmed and track.hits == 6 and track.n_scans == 8
    # The gates are chi-square quantiles (scipy.special.chdtri = scipy.stats.chi2.ppf).
    assert s.gate == pytest.approx(chi2.ppf(s.gate_prob, 4), rel=1e-12)
    assert s.tentative_gate == pytest.approx(chi2.ppf(s.tentative_gate_prob, 4), rel=1e-12)


def test_snapshots_are_shared_until_the_next_scan_and_read_only():
    """The mission asks for the tracks at every tick: the tracker makes the snapshots once per
    scan. They are frozen with read-only arrays (so sharing them is safe), and a scan
    replaces them with its own."""
    import dataclasses

    trk = ObstacleTracker(TrackerSettings(confirm_m=1, confirm_n=1))
    trk.step(0.0, np.array([[0.0, 0.0]]))
    first = trk.all_tracks
    assert len(first) == 1 and trk.all_tracks[0] is first[0] and trk.all_tracks is not first
    with pytest.raises(ValueError, match="read-only"):
        first[0].x[0] = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        first[0].t_s = 5.0
    trk.step(1.0, np.array([[1.0, 0.0]]))
    second = trk.all_tracks
    assert second[0] is not first[0] and second[0].t_s == 1.0 and first[0].t_s == 0.0
    assert second[0].x[0] != first[0].x[0]  # the update moved it; the old snapshot did not
