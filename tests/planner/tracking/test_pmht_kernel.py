"""The compiled PMHT EM (planner.tracking.pmht_kernel) against its numpy reference
(planner.tracking.pmht.pmht_weights), piece by piece and on the windows a tracker meets."""

from __future__ import annotations

import numpy as np
import pytest

import planner.tracking.pmht_kernel as kernel
import planner.tracking.tracks as tracks_module
from planner.tracking.pmht import pmht_weights
from planner.tracking.pmht_kernel import newest_scan_weights
from planner.tracking.tracks import (
    ObstacleTracker,
    TrackerSettings,
    VortexTracker,
    cv_process_noise,
    cv_transition,
)

SQUARE = 500.0


def _spd(rng, n, scale):
    A = rng.normal(size=(n, n))
    return scale * (A @ A.T + n * np.eye(n))


@pytest.mark.parametrize("n", [2, 4, 6])
def test_lu_gives_numpys_log_determinant_and_solution(n):
    rng = np.random.default_rng(n)
    A = rng.normal(size=(n, n)) + 0.1 * np.eye(n)  # general: pivoting matters
    B = rng.normal(size=(n, 3))
    kernel.compiled_loop()  # the helpers compiled, as the loop calls them
    LU, piv, X = A.copy(), np.zeros(n, dtype=np.int64), B.copy()
    logdet = kernel.lu_factor(LU, piv)
    kernel.lu_solve(LU, piv, X)
    np.testing.assert_allclose(logdet, np.linalg.slogdet(A)[1], rtol=1e-12)
    np.testing.assert_allclose(X, np.linalg.solve(A, B), rtol=1e-10, atol=1e-12)
    assert kernel.lu_factor(np.zeros((n, n)), piv) == -np.inf  # singular: no division by zero


def _random_window(rng, M, W, n_extra, m_scan):
    """A PMHT window as a tracker builds it: tracks with anchors, filter trajectories,
    scans of returns near the tracks and clutter."""
    n, dz = 4 + n_extra, 2 + n_extra
    idx = np.array([0, 1] + list(range(4, n)))
    times = np.cumsum(rng.uniform(0.5, 3.0, size=W))
    Fs = [np.eye(n)] + [cv_transition(times[k] - times[k - 1], n_extra) for k in range(1, W)]
    extra = tuple(0.05 for _ in range(n_extra))
    Qs = [np.zeros((n, n))] + [
        cv_process_noise(times[k] - times[k - 1], 0.3, extra) for k in range(1, W)
    ]
    anchor = rng.integers(0, W - 1, size=M)
    ax = rng.normal(scale=50.0, size=(M, n))
    aP = np.stack([_spd(rng, n, 2.0) for _ in range(M)])
    X = ax[:, None, :] + rng.normal(scale=2.0, size=(M, W, n))
    P = np.stack([[_spd(rng, n, 1.0) for _ in range(W)] for _ in range(M)])
    scans = []
    for k in range(W):
        near = X[rng.integers(0, M, size=m_scan), k][:, idx] + rng.normal(size=(m_scan, dz))
        clutter = rng.normal(scale=60.0, size=(rng.integers(0, 3), dz))
        scans.append(np.concatenate([near, clutter]))
    R = np.diag(rng.uniform(0.5, 2.0, size=dz))
    return scans, anchor, ax, aP, X, P, Fs, Qs, R, idx


@pytest.mark.parametrize("n_extra", [0, 2])
@pytest.mark.parametrize("iterations", [1, 3, 10])
def test_compiled_em_gives_the_numpy_weights_on_random_windows(n_extra, iterations):
    rng = np.random.default_rng(10 * n_extra + iterations)
    for trial in range(30):
        M, W = int(rng.integers(1, 7)), int(rng.integers(2, 6))
        scans, anchor, ax, aP, X, P, Fs, Qs, R, idx = _random_window(
            rng, M, W, n_extra, int(rng.integers(1, 5))
        )
        kw = dict(p_detect=0.9, clutter_density=1e-4, iterations=iterations)
        want = pmht_weights(scans, anchor, ax, aP, X.copy(), P.copy(), Fs, Qs, R, idx, **kw)
        got = newest_scan_weights(
            scans, anchor, ax, aP, X, P, np.stack(Fs), np.stack(Qs), R, idx, **kw
        )
        assert got.shape == want.shape == (M, scans[-1].shape[0])
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-9, err_msg=f"trial {trial}")
        # not a degenerate case: the weights are spread, and they move with the EM
        assert 0.0 < want.max() <= 1.0


def test_the_em_iterations_change_the_weights_the_kernel_gives():
    """The kernel runs the EM, not one E-step: one iteration and ten give weights apart by
    far more than the kernel's 1e-9 agreement with numpy; a scan with no returns gives (M, 0)."""
    rng = np.random.default_rng(3)
    scans, anchor, ax, aP, X, P, Fs, Qs, R, idx = _random_window(rng, 4, 4, 0, 3)
    kw = dict(p_detect=0.9, clutter_density=1e-4)
    Fs_, Qs_ = np.stack(Fs), np.stack(Qs)
    one = newest_scan_weights(scans, anchor, ax, aP, X, P, Fs_, Qs_, R, idx, iterations=1, **kw)
    ten = newest_scan_weights(scans, anchor, ax, aP, X, P, Fs_, Qs_, R, idx, iterations=10, **kw)
    assert np.max(np.abs(one - ten)) > 1e-4
    assert newest_scan_weights(
        scans[:-1] + [np.zeros((0, 2))], anchor, ax, aP, X, P, Fs_, Qs_, R, idx, iterations=3, **kw
    ).shape == (4, 0)


def _crossing_scans(seed, n_scans=60, dt=2.0):
    rng = np.random.default_rng(seed)
    x0 = np.array([[0.0, 0.0], [0.0, 300.0]]) + 100.0
    v = np.array([[3.0, 2.5], [3.0, -2.5]])
    scans = []
    for k in range(n_scans):
        det = rng.random(2) < 0.9
        z = (x0 + v * k * dt)[det] + rng.normal(size=(int(det.sum()), 2))
        scans.append(np.concatenate([z, rng.uniform(0.0, SQUARE, size=(rng.poisson(5.0), 2))]))
    return scans, dt


@pytest.mark.parametrize("seed", range(4))
def test_a_tracker_on_the_compiled_em_keeps_the_numpy_trackers_tracks_to_the_bit(seed):
    """Weights decide only the hard assignment (Eq. 18), so the two trackers agree exactly,
    and each window they met gives the numpy weights within 1e-9."""
    scans, dt = _crossing_scans(seed)
    settings = TrackerSettings(clutter_density=5.0 / SQUARE**2)
    fast, slow = ObstacleTracker(settings, compiled=True), ObstacleTracker(settings)
    assert fast.compiled and not slow.compiled
    worst, calls = 0.0, 0
    original = tracks_module.newest_scan_weights

    def checked(scans_z, anchor, ax, aP, X, P, Fs, Qs, R, idx, **kw):
        nonlocal worst, calls
        got = original(scans_z, anchor, ax, aP, X, P, Fs, Qs, R, idx, **kw)
        want = pmht_weights(scans_z, anchor, ax, aP, X, P, list(Fs), list(Qs), R, idx, **kw)
        worst, calls = max(worst, float(np.max(np.abs(got - want), initial=0.0))), calls + 1
        return got

    tracks_module.newest_scan_weights = checked
    try:
        for k, z in enumerate(scans):
            fast.step(k * dt, z)
            slow.step(k * dt, z)
            np.testing.assert_array_equal(fast.last_assignment, slow.last_assignment)
            assert [t.id for t in fast.all_tracks] == [t.id for t in slow.all_tracks]
            for a, b in zip(fast.all_tracks, slow.all_tracks, strict=True):
                np.testing.assert_array_equal(a.x, b.x)
                np.testing.assert_array_equal(a.P, b.P)
    finally:
        tracks_module.newest_scan_weights = original
    assert calls > 40 and worst < 1e-9
    assert len(fast.tracks) >= 2


def test_a_vortex_tracker_on_the_compiled_em_matches_the_numpy_one():
    rng = np.random.default_rng(7)
    fast, slow = VortexTracker(compiled=True), VortexTracker()
    centre = np.array([200.0, 150.0])
    for k in range(40):
        z = np.array([[*(centre + [1.0 * k, 0.5 * k]), 5.0, 30.0]])
        z = z + rng.normal(scale=[3.0, 3.0, 0.2, 2.0], size=z.shape)
        if k % 5 == 4:  # a stray fit now and then
            z = np.concatenate([z, [[rng.uniform(0, 500), rng.uniform(0, 500), 1.0, 20.0]]])
        fast.step(10.0 * k, z)
        slow.step(10.0 * k, z)
        np.testing.assert_array_equal(fast.last_assignment, slow.last_assignment)
    for a, b in zip(fast.all_tracks, slow.all_tracks, strict=True):
        np.testing.assert_array_equal(a.x, b.x)
    assert len(fast.tracks) == 1
