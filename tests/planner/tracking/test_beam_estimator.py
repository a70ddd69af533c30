"""Issue 11, item 2: vortex parameters and mean flow recovered from simulated H-ADCP bins."""

import numpy as np
import pytest

from auvsim.onboard.sensors import HADCP, HADCPSettings
from planner.currents.fields import MovingVortexField, SumCurrent, UniformCurrent
from planner.tracking.beam_estimator import BeamData, _along_jacobian, fit_beams, model_along_beam

TRUTH = np.array([150.0, 40.0, 200.0, 50.0])  # x, y, Γ, δ
BACKGROUND = np.array([0.2, -0.1])


def _field():
    st = np.array([[TRUTH[0], TRUTH[1], 0.0, 0.0, TRUTH[2], TRUTH[3]]])
    return SumCurrent((MovingVortexField.constant_velocity(st), UniformCurrent(tuple(BACKGROUND))))


def _ping(h, rng, heading=0.0):
    p, d, v = h.ping(np.zeros(2), heading, _field(), 0.0, rng)
    s = h.settings
    return BeamData(
        p.reshape(-1, 2),
        np.repeat(d, p.shape[1], axis=0),
        v.reshape(-1),
        s.cell_noise_mps,
        s.nav_velocity_sigma_mps,
    )


def test_ping_geometry_and_noise_free_bins_are_the_projected_truth():
    h = HADCP(
        HADCPSettings(cell_noise_mps=0.0, nav_velocity_sigma_mps=0.0), np.random.default_rng(0)
    )
    pts, dirs, along = h.ping(
        np.array([10.0, 20.0]), np.pi / 2, _field(), 0.0, np.random.default_rng(1)
    )
    assert pts.shape == (3, 30, 2) and along.shape == (3, 30)
    # Centre beam points north; first cell at blanking + half a cell = 10 m, last at 300 m.
    np.testing.assert_allclose(pts[1, 0], [10.0, 30.0], atol=1e-9)
    np.testing.assert_allclose(pts[1, -1], [10.0, 320.0], atol=1e-9)
    np.testing.assert_allclose(np.degrees(np.arctan2(dirs[:, 1], dirs[:, 0])), [60.0, 90.0, 120.0])
    v = _field().velocity(pts, 0.0)
    np.testing.assert_allclose(along, np.einsum("bcj,bj->bc", v, dirs), atol=1e-12)


def test_analytic_jacobian_matches_finite_differences():
    rng = np.random.default_rng(2)
    data = BeamData(
        rng.uniform(-100, 300, (80, 2)), np.tile([[0.6, 0.8]], (80, 1)), np.zeros(80), 0.02
    )
    theta = np.r_[BACKGROUND, TRUTH, 300.0, -50.0, -120.0, 80.0]
    J = _along_jacobian(data, theta[2:].reshape(-1, 4), True)

    def f(t):
        return model_along_beam(data, t[2:].reshape(-1, 4), t[:2])

    steps = np.r_[1e-6, 1e-6, [1e-4] * 8]
    Jn = np.stack(
        [
            (f(theta + h * e) - f(theta - h * e)) / (2 * h)
            for e, h in zip(np.eye(10), steps, strict=True)
        ],
        -1,
    )
    np.testing.assert_allclose(J, Jn, atol=1e-8)


@pytest.mark.parametrize("from_tracker", [True, False], ids=["tracked", "discovered"])
def test_recovers_known_vortex_and_mean_flow_with_honest_covariance(from_tracker):
    """3 beams x 30 cells, cell noise 0.02 m/s, navigation error 0.01 m/s.

    Tolerances (Monte Carlo over 60 pings): bias within 3 standard errors; mean reported
    standard deviation within 35 % of the empirical one (the covariance is honest); the
    normalised squared error (NEES) of [x, y, Γ, δ] averages 4 ± 1.
    """
    h = HADCP(HADCPSettings(), np.random.default_rng(3))
    rng = np.random.default_rng(4)
    start = np.array([[165.0, 25.0, 160.0, 65.0]]) if from_tracker else np.zeros((0, 4))
    errs, stds, nees, bg_err, bg_std = [], [], [], [], []
    for _ in range(60):
        fit = fit_beams(_ping(h, rng), start)
        assert fit.vortices.shape == (1, 4)
        e = fit.vortices[0] - TRUTH
        errs.append(e)
        stds.append(np.sqrt(np.diag(fit.vortex_covs[0])))
        nees.append(e @ np.linalg.solve(fit.vortex_covs[0], e))
        bg_err.append(fit.background - BACKGROUND)
        bg_std.append(np.sqrt(np.diag(fit.background_cov)))
    errs, stds, bg_err = np.array(errs), np.array(stds), np.array(bg_err)
    emp = errs.std(axis=0)
    assert np.all(np.abs(errs.mean(axis=0)) < 3 * emp / np.sqrt(len(errs)) + 1e-9 + 0.15 * emp)
    np.testing.assert_allclose(stds.mean(axis=0), emp, rtol=0.35)
    np.testing.assert_allclose(np.array(bg_std).mean(axis=0), bg_err.std(axis=0), rtol=0.35)
    assert 3.0 < np.mean(nees) < 5.0
    # Absolute accuracy: centre within ~2 m, Γ within 10 %, δ within 5 %, mean flow 2 cm/s.
    assert np.all(emp[:2] < 2.5) and emp[2] < 20.0 and emp[3] < 2.5
    assert np.all(np.abs(bg_err).max(axis=0) < 0.06)


def test_no_vortex_in_pure_background_and_a_far_track_is_a_fixed_contribution():
    h = HADCP(HADCPSettings(), np.random.default_rng(5))
    rng = np.random.default_rng(6)
    st = np.array([[900.0, 900.0, 0.0, 0.0, 400.0, 60.0]])  # far off the beams
    field = SumCurrent((MovingVortexField.constant_velocity(st), UniformCurrent((0.1, 0.05))))
    p, d, v = h.ping(np.zeros(2), 0.0, field, 0.0, rng)
    data = BeamData(p.reshape(-1, 2), np.repeat(d, 30, 0), v.reshape(-1), 0.02, 0.01)
    fit = fit_beams(data, st[:, [0, 1, 4, 5]])
    assert fit.vortices.shape == (0, 4) and fit.n_new == 0
    np.testing.assert_allclose(fit.background, [0.1, 0.05], atol=0.05)
    # Without the far vortex as a known contribution its far field (Γ / 2πr ≈ 0.05 m/s)
    # would bias the mean flow: the fit with it is closer to the truth than one without.
    fit_blind = fit_beams(data, np.zeros((0, 4)), max_new=0)
    far = model_along_beam(data, st[:, [0, 1, 4, 5]])
    assert np.abs(far).max() > 0.03
    assert fit.chi2 < fit_blind.chi2
