"""The IMM obstacle tracker (issue 24): filterpy's IMM step against a hand computation, the
Markov chain, the coordinated turn, the mixture weights and the forecast's mixture reduction."""

import numpy as np
import pytest
from filterpy.kalman import KalmanFilter
from scipy.linalg import expm
from scipy.stats import multivariate_normal

from planner.forecast.providers import ForecastSettings, kalman_forecast, no_fly_radius
from planner.tracking.imm import (
    DEFAULT_TURN_RATE_Q,
    IMMObstacleTracker,
    IMMSettings,
    TimedIMM,
    ct_step,
    innovation_log_likelihood,
    markov_transition,
    mixture_from_modes,
    new_imm,
    predict_mixture,
)
from planner.tracking.pmht import mixture_weights
from planner.tracking.tracks import ModeMixture, Track, TrackerSettings


class _LinearMode(KalmanFilter):
    """A 1-D [p, v] mode with a velocity decay factor: two of them make a two-model IMM."""

    def __init__(self, decay: float, q: float) -> None:
        super().__init__(dim_x=2, dim_z=1)
        self.H = np.array([[1.0, 0.0]])
        self.R = np.array([[0.5]])
        self.decay, self.q = decay, q

    def set_interval(self, dt: float) -> None:
        self.F = np.array([[1.0, dt], [0.0, self.decay]])
        self.Q = self.q * np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]])


def _generator(t_straight: float, t_turn: float) -> np.ndarray:
    a, b = 1.0 / t_straight, 1.0 / t_turn
    return np.array([[-a, a], [b, -b]])


def test_one_imm_step_equals_the_hand_computed_two_model_case():
    """Mixing, mode-conditioned predictions, likelihoods, mode probabilities and the combined
    estimate of one TimedIMM step (filterpy's IMMEstimator) against the textbook formulas."""
    dt, z = 3.0, np.array([4.2])
    mu = np.array([0.7, 0.3])
    xs = [np.array([1.0, 1.0]), np.array([1.5, 0.2])]
    Ps = [np.array([[1.0, 0.2], [0.2, 0.5]]), np.array([[2.0, -0.1], [-0.1, 0.3]])]
    filters = [_LinearMode(1.0, 0.1), _LinearMode(0.5, 0.4)]
    for f, x, P in zip(filters, xs, Ps, strict=True):
        f.x, f.P = x.copy(), P.copy()
    imm = TimedIMM(filters, mu, IMMSettings(mean_straight_s=20.0, mean_turn_s=5.0))
    imm.predict_over(dt)
    predicted_modes = imm.mu.copy()
    imm.update(z)

    # By hand: M[i, j] = P(j after dt | i now) = expm(Λ dt); c̄_j = Σ_i M_ij μ_i.
    M = expm(_generator(20.0, 5.0) * dt)
    cbar = mu @ M
    w = M * mu[:, None] / cbar[None, :]  # w[i, j]: weight of mode i's state in mode j's start
    post_x, post_P, lik = [], [], []
    for j, f in enumerate(filters):
        x0 = sum(w[i, j] * xs[i] for i in range(2))
        P0 = sum(w[i, j] * (Ps[i] + np.outer(xs[i] - x0, xs[i] - x0)) for i in range(2))
        F, Q, H, R = f.F, f.Q, f.H, f.R
        xp, Pp = F @ x0, F @ P0 @ F.T + Q
        S = H @ Pp @ H.T + R
        K = Pp @ H.T @ np.linalg.inv(S)
        post_x.append(xp + K @ (z - H @ xp))
        post_P.append((np.eye(2) - K @ H) @ Pp)
        lik.append(multivariate_normal.pdf(z, H @ xp, S))
    mu_post = cbar * np.array(lik) / np.sum(cbar * np.array(lik))
    x = sum(mu_post[j] * post_x[j] for j in range(2))
    P = sum(mu_post[j] * (post_P[j] + np.outer(post_x[j] - x, post_x[j] - x)) for j in range(2))

    np.testing.assert_allclose(predicted_modes, cbar, rtol=1e-12)
    np.testing.assert_allclose(imm.mu, mu_post, rtol=1e-10)
    for j in range(2):
        np.testing.assert_allclose(filters[j].x, post_x[j], rtol=1e-10)
        np.testing.assert_allclose(filters[j].P, post_P[j], rtol=1e-9)
    np.testing.assert_allclose(imm.x, x, rtol=1e-10)
    np.testing.assert_allclose(imm.P, P, rtol=1e-9)
    assert abs(mu_post[1] - cbar[1]) > 0.02  # the measurement moved the mode probabilities


def test_the_closed_form_innovation_likelihood_is_scipys_gaussian():
    rng = np.random.default_rng(4)
    for _ in range(200):
        A = rng.normal(size=(2, 2))
        S = A @ A.T + rng.uniform(0.01, 10.0) * np.eye(2)
        y = rng.normal(size=2) * rng.uniform(0.1, 30.0)
        want = multivariate_normal.logpdf(y, np.zeros(2), S)
        assert innovation_log_likelihood(y, S) == pytest.approx(want, rel=1e-12, abs=1e-12)
    # not positive definite: scipy's pseudo-determinant, as filterpy gave
    from filterpy.stats import logpdf

    singular = np.array([[1.0, 1.0], [1.0, 1.0]])
    assert innovation_log_likelihood(np.array([0.3, 0.3]), singular) == logpdf(
        x=np.array([0.3, 0.3]), cov=singular
    )


def test_both_mode_filters_report_the_likelihood_of_their_innovation():
    imm = new_imm(
        0.1, IMMSettings(), np.array([[0, 0, 1, 0, 0], [0, 0, 1, 0, 0.02]], float),
        np.stack([np.eye(5), np.eye(5)]), np.array([0.8, 0.2]),
    )  # fmt: skip
    for f in imm.filters:
        f.R = np.eye(2) * 2.0
    imm.predict_over(5.0)
    imm.update(np.array([5.5, 0.7]))
    for f in imm.filters:
        want = multivariate_normal.logpdf(np.ravel(f.y), np.zeros(2), f.S)
        assert f.log_likelihood == pytest.approx(want, rel=1e-12)
        assert f.likelihood == pytest.approx(np.exp(want), rel=1e-12)
    assert imm.likelihood[0] != imm.likelihood[1]


def test_markov_transition_is_the_matrix_exponential_of_the_chain():
    for dt in (0.5, 2.0, 50.0, 1e4):
        M = markov_transition(dt, 150.0, 100.0)
        np.testing.assert_allclose(M, expm(_generator(150.0, 100.0) * dt), atol=1e-13)
        np.testing.assert_allclose(M.sum(axis=1), 1.0, atol=1e-14)
    # Long gaps forget the mode: every row is the stationary distribution (150, 100) / 250.
    np.testing.assert_allclose(markov_transition(1e5, 150.0, 100.0)[1], [0.6, 0.4], atol=1e-12)
    assert markov_transition(2.0, 150.0, 100.0)[0, 1] == pytest.approx(2.0 / 150.0, rel=0.02)


def test_coasting_mode_probabilities_converge_to_the_stationary_distribution():
    s = IMMSettings(mean_straight_s=150.0, mean_turn_s=100.0)
    x = np.array([0.0, 0.0, 1.0, 0.0, 0.0])
    imm = new_imm(1e-3, s, np.stack([x, x]), np.stack([np.eye(5)] * 2), np.array([1.0, 0.0]))
    imm.predict_over(50.0)
    # From CV with certainty, P(CT after 50 s) = a (1 - e^{-(a+b) 50}) / (a + b).
    a, b = 1 / 150.0, 1 / 100.0
    assert imm.mu[1] == pytest.approx(a * (1 - np.exp(-(a + b) * 50.0)) / (a + b), rel=1e-12)
    for _ in range(40):
        imm.predict_over(50.0)
    np.testing.assert_allclose(imm.mu, [0.6, 0.4], atol=1e-6)


def test_ct_step_turns_counter_clockwise_on_the_circle():
    """A quarter turn at ω = +0.1 rad/s from heading east at 1 m/s ends at (10, 10) heading
    north (the circle of radius v/ω = 10 m centred at (0, 10))."""
    T = 0.5 * np.pi / 0.1
    np.testing.assert_allclose(
        ct_step(np.array([0.0, 0.0, 1.0, 0.0, 0.1]), T), [10, 10, 0, 1, 0.1], atol=1e-12
    )
    np.testing.assert_allclose(
        ct_step(np.array([0.0, 0.0, 1.0, 0.0, -0.1]), T), [10, -10, 0, -1, -0.1], atol=1e-12
    )
    # ω -> 0 is the CV step, and the series branch meets the exact one at |ωT| = 1e-4.
    np.testing.assert_allclose(ct_step(np.array([1.0, 2.0, 0.3, -0.2, 0.0]), 7.0)[:2], [3.1, 0.6])
    w, v = 0.999e-5, 1.0 + 0.5j
    series = ct_step(np.array([0.0, 0.0, v.real, v.imag, w]), 10.0)
    exact = v * (np.exp(1j * w * 10.0) - 1.0) / (1j * w)
    np.testing.assert_allclose(series[:2], [exact.real, exact.imag], rtol=1e-12)


def _turning_scans(omega: float, n: int, dt: float = 2.0, seed: int = 0):
    """Returns of one boat on a circle (written with complex numbers), σ 1 m, no clutter."""
    rng = np.random.default_rng(seed)
    v0 = 0.5 * np.exp(0.3j)
    for k in range(1, n + 1):
        t = k * dt
        p = 100.0 + v0 * (np.exp(1j * omega * t) - 1.0) / (1j * omega)
        yield t, np.array([[p.real, p.imag]]) + rng.normal(size=(1, 2))


@pytest.mark.parametrize("omega", [0.015, -0.015])
def test_imm_tracker_finds_the_turn_and_its_rate(omega):
    # A small turn-rate noise, so that the CT mode's ω settles on the circle's rate; the
    # calibrated default (2e-3) lets it wander by about 0.004 rad/s scan to scan, which the
    # consistency test below holds honest.
    settings = IMMSettings(turn_rate_std_rad_s=0.0127, turn_rate_q=1e-4)
    trk = IMMObstacleTracker(TrackerSettings(), settings)
    for t, z in _turning_scans(omega, 150):
        trk.step(t, z)
    (tr,) = trk.tracks
    assert tr.modes.probabilities[1] > 0.75  # the CT mode explains a circle (stationary 0.4)
    assert tr.modes.x[1, 4] == pytest.approx(omega, rel=0.1)  # its rate, with its sign
    assert tr.x.shape == (4,) and tr.P.shape == (4, 4)  # the combined [x, y, vx, vy]


def test_mixture_weights_match_the_explicit_mixture_e_step():
    rng = np.random.default_rng(3)
    z = rng.normal(0, 3, (4, 2))
    means = rng.normal(0, 2, (2, 2, 2))
    covs = np.array([[np.diag(rng.uniform(0.5, 3, 2)) for _ in range(2)] for _ in range(2)])
    probs = np.array([[0.7, 0.3], [0.2, 0.8]])
    R, pd, c = np.eye(2) * 0.5, 0.9, 0.01
    w = mixture_weights(z, means, covs, probs, R, pd, c)
    f = np.array(
        [
            [
                pd
                * sum(
                    probs[m, j] * multivariate_normal.pdf(zr, means[m, j], covs[m, j] + R)
                    for j in range(2)
                )
                for zr in z
            ]
            for m in range(2)
        ]
    )
    np.testing.assert_allclose(w, f / (f.sum(axis=0) + c), rtol=1e-10)
    assert np.all(w.sum(axis=0) < 1)


def _parting_track() -> Track:
    """An IMM snapshot whose modes disagree: CV straight on, CT already 20 m to the side."""
    x = np.array([[0.0, 0.0, 0.2, 0.0, 0.0], [0.0, 20.0, 0.0, 0.2, 0.01]])
    P = np.stack([np.diag([4.0, 4.0, 0.01, 0.01, 1.6e-4]), np.diag([9.0, 1.0, 0.01, 0.01, 1e-5])])
    mu = np.array([0.65, 0.35])
    modes = ModeMixture(x, P, mu, (150.0, 100.0), 3e-4, 0.0127, 1e-4)
    xc = mu @ x
    Pc = sum(mu[j] * (P[j] + np.outer(x[j] - xc, x[j] - xc)) for j in range(2))
    return Track(1, 10.0, xc[:4], Pc[:4, :4], True, 10, 0, 10, 3e-4, (), modes)


def test_forecast_disk_covers_the_whole_mixture_not_its_likeliest_mode():
    """Map 0 at the track's own time: the disk's uncertainty radius is Eq. 8 of the mixture's
    covariance Σ μ_j (P_j + d_j d_jᵀ), which holds the 20 m between the modes."""
    tr = _parting_track()
    s = ForecastSettings(n_maps=3, safety_margin_m=2.0)
    maps = kalman_forecast([tr], [], 10.0, s, obstacle_radii=np.array([5.0]))
    m = tr.modes
    xc = m.probabilities @ m.x
    Pc = sum(m.probabilities[j] * (m.P[j] + np.outer(m.x[j] - xc, m.x[j] - xc)) for j in range(2))
    expected = 5.0 + 2.0 + no_fly_radius(Pc[:2, :2], s.eta)
    assert maps.no_fly_radius[0, 0] == pytest.approx(expected, rel=1e-9)
    np.testing.assert_allclose(maps.obstacle_xy[0, 0], xc[:2], atol=1e-12)
    likeliest = 5.0 + 2.0 + no_fly_radius(m.P[0, :2, :2], s.eta)
    assert maps.no_fly_radius[0, 0] > likeliest + 10.0
    # Later maps are the IMM's predictions (the Markov chain applied per step).
    x, P = predict_mixture(m, 0.0, s.interval_s, 2)
    np.testing.assert_allclose(maps.obstacle_xy[:, 0], x[:, :2], atol=1e-9)
    np.testing.assert_allclose(
        maps.no_fly_radius[:, 0], 7.0 + no_fly_radius(P[:, :2, :2], s.eta), rtol=1e-9
    )


def _switching_boats(
    rng, n_boats: int, t_end: int, q: float, heading: float | None = None
) -> np.ndarray:
    """Truth for the consistency test, written apart from auvsim's: each boat at 0.2 m/s
    alternates straight runs (mean 150 s) and turns (mean 100 s, |ω| uniform in 0.005-0.02
    rad/s, random sign), 1 s steps, the Eq. 7 acceleration noise -> (t_end + 1, n, 2) [m].
    ``heading`` [rad]: every boat's initial heading (default: uniform)."""
    p = np.zeros(n_boats, complex)
    angle = rng.uniform(0.0, 2.0 * np.pi, n_boats) if heading is None else np.full(n_boats, heading)
    v = 0.2 * np.exp(1j * angle)
    turning = rng.random(n_boats) < 0.4
    rate = np.where(turning, rng.uniform(0.005, 0.02, n_boats), 0.0)
    rate *= rng.choice([-1.0, 1.0], n_boats)
    out = [np.stack([p.real, p.imag], -1)]
    for _ in range(t_end):
        switch = rng.random(n_boats) < np.where(turning, 1.0 / 100.0, 1.0 / 150.0)
        new_rate = rng.uniform(0.005, 0.02, n_boats) * rng.choice([-1.0, 1.0], n_boats)
        rate = np.where(switch, np.where(turning, 0.0, new_rate), rate)
        turning ^= switch
        rot = np.exp(1j * rate)
        safe = np.where(rate == 0.0, 1.0, rate)
        p = p + v * np.where(rate == 0.0, 1.0, (rot - 1.0) / (1j * safe))
        v = v * rot + q * (rng.normal(size=n_boats) + 1j * rng.normal(size=n_boats))
        out.append(np.stack([p.real, p.imag], -1))
    return np.array(out)


def test_imm_predictions_of_switching_boats_are_consistent_at_200_s():
    """The IMM filtered on 10 s scans (σ 1 m) of boats that switch between straight runs and
    turns, then predicted 200 s ahead without measurements: the mean NEES of the position
    error lies inside the 95 % chi-square band of 96 samples. With the CT mode's turn-rate
    noise at 1e-4 (the value before the calibration) it is 3.65, above the band (the
    CT mode's ω locks onto stale rates and the velocities grow overconfident in long turns)."""
    from scipy.stats import chi2

    q, sigma, dt, horizon = 3e-4, 1.0, 10.0, 200.0
    settings = IMMSettings.for_turn_rates(0.005, 0.02, 150.0, 100.0)
    rng = np.random.default_rng(0)
    truth = _switching_boats(rng, 32, 800, q)
    nees = []
    for b in range(truth.shape[1]):
        z0 = truth[0, b] + rng.normal(0.0, sigma, 2)
        x = np.array([*z0, 0.0, 0.0, 0.0])
        P = np.diag([sigma**2, sigma**2, 0.04, 0.04, settings.turn_rate_std_rad_s**2])
        imm = new_imm(q, settings, np.stack([x, x]), np.stack([P, P]), settings.stationary)
        for f in imm.filters:
            f.R = np.eye(2) * sigma**2
        for k in range(1, 61):
            imm.predict_over(dt)
            imm.update(truth[int(k * dt), b] + rng.normal(0.0, sigma, 2))
            if k % 20 == 0:  # at 200, 400 and 600 s
                modes = mixture_from_modes(imm, q)
                xs, Ps = predict_mixture(modes, horizon, 0.0, 0)
                e = truth[int(k * dt + horizon), b] - xs[0, :2]
                nees.append(float(e @ np.linalg.solve(Ps[0, :2, :2], e)))
    n = len(nees)
    low, high = chi2.ppf([0.025, 0.975], 2 * n) / n
    assert n == 96
    assert low <= np.mean(nees) <= high, (np.mean(nees), low, high)


def test_imm_prediction_from_a_known_straight_run_matches_a_monte_carlo_of_the_chain():
    """Started from a known state (a boat running straight at 0.2 m/s, the mode unknown in the
    chain's stationary proportions), the IMM's 200 s prediction with the truth's own model
    (ω constant within a turn: no turn-rate noise) has the spread of 4000 sampled futures of
    the switching truth: their mean NEES under it is 2.2, near the 2 of a consistent 2-dof
    prediction (merging the modes at each step leaves it a little narrower than the truth's
    mixture of histories). The prediction step is right; the calibrated turn-rate noise makes it cautious from a known state (its job is
    the filter's overconfidence in long turns, see the test above)."""
    q, horizon = 3e-4, 200
    rng = np.random.default_rng(3)
    futures = _switching_boats(rng, 4000, horizon, q, heading=0.0)[-1]
    means = {}
    for turn_rate_q in (0.0, DEFAULT_TURN_RATE_Q):
        settings = IMMSettings.for_turn_rates(0.005, 0.02, 150.0, 100.0, turn_rate_q)
        x = np.array([0.0, 0.0, 0.2, 0.0, 0.0])
        P = np.diag([0.3, 0.3, 1e-4, 1e-4, settings.turn_rate_std_rad_s**2])
        imm = new_imm(q, settings, np.stack([x, x]), np.stack([P, P]), settings.stationary)
        xs, Ps = predict_mixture(mixture_from_modes(imm, q), float(horizon), 0.0, 0)
        e = futures - xs[0, :2]
        means[turn_rate_q] = np.einsum("ni,ij,nj->n", e, np.linalg.inv(Ps[0, :2, :2]), e).mean()
    assert means[0.0] == pytest.approx(2.0, abs=0.3)
    assert 1.2 < means[DEFAULT_TURN_RATE_Q] < means[0.0]
