"""IMM obstacle tracking on filterpy: a constant-velocity and a coordinated-turn model (issue 24).

The paper's obstacles move at constant velocity (Eq. 6-7) and its tracker assumes so. A boat
that turns leaves a CV filter's N-step prediction wrong by more than its covariance admits, so
the no-fly disks of Eq. 8 sit in the wrong place. The interacting multiple model (IMM) filter
(Blom & Bar-Shalom 1988; Bar-Shalom, Li & Kirubarajan 2001, Sec. 11.6) runs one filter per
motion mode and mixes them through a Markov chain of mode switches. Here:

* state ``[x, y, vx, vy, ω]`` [m, m/s, rad/s] in both modes (filterpy's IMM mixes states of
  one size);
* mode 0, **CV** (:class:`filterpy.kalman.KalmanFilter`): Eq. 7 on the kinematics; ω is not
  part of the motion, so it is *reset* to the turn-rate prior ``N(0, σ_ω²)`` each prediction
  (``F[4, 4] = 0``, ``Q[4, 4] = σ_ω²``): what a turn that begins now would turn at;
* mode 1, **CT** (:class:`CoordinatedTurnUKF`, a filterpy ``UnscentedKalmanFilter``): the
  velocity rotates at ω, exact over any interval (:func:`ct_step`), the covariance carried
  by sigma points; ω a random walk of intensity ``turn_rate_q``; the same white
  acceleration noise as CV on the kinematics;
* the Markov chain is the continuous-time two-state chain of the truth's ``switching``
  obstacles, mean sojourn ``mean_straight_s`` in CV and ``mean_turn_s`` in CT, so the
  transition over any gap is the closed form :func:`markov_transition` (row-stochastic:
  ``M[i, j] = P(mode j after dt | mode i now)``, filterpy's convention in code).

Mixing, mode probabilities and the combined estimate are filterpy's
(:class:`filterpy.kalman.IMMEstimator`); :class:`TimedIMM` only sets the interval's transition
matrix before each prediction and, after it, makes the predicted mode probabilities (filterpy's
``cbar``) the current ones, so that a scan without a measurement (a miss, or coasting with the
sonar off) advances the chain one interval as the textbook prediction does.

:class:`IMMObstacleTracker` puts the IMM inside the PMHT association of
:class:`planner.tracking.tracks.PMHTTracker`: the newest scan's posterior weights score each
return against the IMM's *predicted mixture* (``Σ_j c̄_j N(z; H x_j, H P_j Hᵀ + R)``, against
clutter and the other tracks, :func:`planner.tracking.pmht.mixture_weights`), and the gates
use its moment-matched prediction. The window EM of the CV tracker is not run: its smoother
is a CV model, and its forward prediction would replace the mixture (an IMM smoother over the
window is the step not taken). Confirmation and deletion are the CV tracker's.

This module imports filterpy (and through it scipy.stats, about 0.3 s); import it only where
an IMM is asked for (``tracker.obstacle_model=imm``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import cast

import numpy as np
from filterpy.kalman import IMMEstimator, JulierSigmaPoints, KalmanFilter, UnscentedKalmanFilter

from planner.tracking.motion_model import cv_process_noise, cv_transition
from planner.tracking.pmht import mixture_weights
from planner.tracking.tracks import ModeMixture, PMHTTracker, TrackerSettings

__all__ = [
    "DEFAULT_TURN_RATE_Q",
    "CoordinatedTurnUKF",
    "IMMObstacleTracker",
    "IMMSettings",
    "TimedIMM",
    "ct_step",
    "markov_transition",
    "mixture_from_modes",
    "new_imm",
    "predict_mixture",
]

#: Longest IMM prediction step of a forecast [s] (longer gaps are cut into equal steps).
MAX_PREDICTION_STEP_S = 10.0
#: Random-walk intensity of the CT mode's ω [rad/s^1.5] (see :class:`IMMSettings`). Chosen
#: on the calibration worlds 100-119 of ``manoeuvring_obstacles``
#: (``benchmarks/bench_imm_prediction.py 20 100``): 1e-3, 1.5e-3, 2e-3 and 3e-3 gave 200 s
#: NEES 2.58, 2.13, 1.86 and 1.64. 2e-3 is the value that also puts the 100 s NEES (2.28)
#: inside the band there.
DEFAULT_TURN_RATE_Q = 2e-3
#: State size of both modes: [x, y, vx, vy, ω].
N_STATE = 5
_H = np.eye(2, N_STATE)  # the sonar measures x, y


@dataclass(frozen=True)
class IMMSettings:
    """The IMM's motion modes and their Markov chain.

    Attributes:
        mean_straight_s: mean sojourn in the CV mode [s].
        mean_turn_s: mean sojourn in the CT mode [s].
        turn_rate_std_rad_s: σ_ω, the prior of a turn's rate [rad/s] (the CV mode's ω).
        turn_rate_q: random-walk intensity of ω in the CT mode [rad/s^1.5]. The truth's ω
            is constant within a turn, so any value is model-mismatch noise; it is what
            the IMM needs for honest covariances. One Gaussian per mode cannot hold the
            jump of ω at a turn's onset (0 to ±[low, high]) or the spread of the merged
            mixture. With too little of it, the CT mode's ω locks onto a stale rate and
            both modes' velocities grow overconfident during long turns: at 1e-4, the
            200 s prediction NEES was 3.5 on worlds 100-119. :data:`DEFAULT_TURN_RATE_Q`
            is calibrated on those worlds and tested on worlds 0-19 (README).
        turn_q_scale: the CT mode's white acceleration noise as a multiple of the CV mode's
            (the tracker's ``q``).
    """

    mean_straight_s: float = 150.0
    mean_turn_s: float = 100.0
    turn_rate_std_rad_s: float = 0.0127
    turn_rate_q: float = DEFAULT_TURN_RATE_Q
    turn_q_scale: float = 1.0

    def __post_init__(self) -> None:
        if not (self.mean_straight_s > 0 and self.mean_turn_s > 0):
            raise ValueError(
                f"IMM sojourn times must be > 0 s; got {self.mean_straight_s}, {self.mean_turn_s}"
            )
        if not (self.turn_rate_std_rad_s > 0 and self.turn_rate_q >= 0):
            raise ValueError(
                f"IMM needs turn_rate_std_rad_s > 0 and turn_rate_q >= 0; got "
                f"{self.turn_rate_std_rad_s}, {self.turn_rate_q}"
            )

    @classmethod
    def for_turn_rates(
        cls,
        low: float,
        high: float,
        mean_straight_s: float,
        mean_turn_s: float,
        turn_rate_q: float = DEFAULT_TURN_RATE_Q,
    ) -> IMMSettings:
        """The chain of the truth's ``switching`` obstacles: σ_ω² = E[ω²] of a rate uniform in
        ``±[low, high]``, i.e. ``(low² + low high + high²) / 3``."""
        std = float(np.sqrt((low * low + low * high + high * high) / 3.0))
        return cls(mean_straight_s, mean_turn_s, max(std, 1e-6), turn_rate_q)

    @property
    def stationary(self) -> np.ndarray:
        """The chain's stationary mode probabilities (CV, CT) -> (2,)."""
        total = self.mean_straight_s + self.mean_turn_s
        return np.array([self.mean_straight_s, self.mean_turn_s]) / total


def markov_transition(dt_s: float, mean_straight_s: float, mean_turn_s: float) -> np.ndarray:
    """Mode transition matrix over ``dt_s`` of the two-state chain -> (2, 2), rows sum to 1.

    Generator ``Λ = [[-a, a], [b, -b]]`` with ``a = 1/mean_straight_s`` (CV -> CT) and
    ``b = 1/mean_turn_s``; ``expm(Λ dt) = (1/s) [[b + a e, a (1 - e)], [b (1 - e), a + b e]]``,
    ``s = a + b``, ``e = exp(-s dt)``. ``M[i, j]`` = P(mode j after dt | mode i now).
    """
    a, b = 1.0 / mean_straight_s, 1.0 / mean_turn_s
    s = a + b
    e = float(np.exp(-s * dt_s))
    return np.array([[b + a * e, a * (1.0 - e)], [b * (1.0 - e), a + b * e]]) / s


def ct_step(x: np.ndarray, dt_s: float) -> np.ndarray:
    """Coordinated turn over ``dt_s``: the state after it -> (5,).

    ``x = [x, y, vx, vy, ω]``; with ``s = sin ωT``, ``c = cos ωT``:
    ``x' = x + (s/ω) vx - ((1-c)/ω) vy``, ``y' = y + ((1-c)/ω) vx + (s/ω) vy``,
    ``vx' = c vx - s vy``, ``vy' = s vx + c vy``, ``ω' = ω`` (ω > 0 turns counter-clockwise;
    the limit ω -> 0, taken by its series below ``|ωT| < 1e-4``, is the CV step).
    """
    px, py, vx, vy, w = np.asarray(x, dtype=float).tolist()
    T = float(dt_s)
    wT = w * T
    s, c = math.sin(wT), math.cos(wT)  # the sigma points call this 10 times per prediction
    if abs(wT) < 1e-4:
        a, b = T * (1.0 - wT * wT / 6.0), 0.5 * w * T * T  # sin(ωT)/ω, (1 - cos ωT)/ω
    else:
        a, b = s / w, (1.0 - c) / w
    return np.array(
        [px + a * vx - b * vy, py + b * vx + a * vy, c * vx - s * vy, s * vx + c * vy, w]
    )


def innovation_log_likelihood(y: np.ndarray, S: np.ndarray) -> float:
    """log N(y; 0, S) of a 2-D innovation y (2,) with covariance S (2, 2), in closed form.

    ``-½ (2 log 2π + log det S + yᵀ S⁻¹ y)``: what filterpy's ``log_likelihood`` returns
    through scipy's ``multivariate_normal.logpdf`` (an eigendecomposition per call, a sixth of
    the IMM's scan time), to rounding; an S that is not positive definite goes to scipy's
    pseudo-determinant as before.
    """
    a, b, c, d = S[0, 0], S[0, 1], S[1, 0], S[1, 1]
    det = a * d - b * c
    if not (det > 0.0 and a > 0.0 and math.isfinite(det)):
        from filterpy.stats import logpdf

        return float(logpdf(x=y, cov=S))
    y0, y1 = float(y[0]), float(y[1])
    maha = (d * y0 * y0 - (b + c) * y0 * y1 + a * y1 * y1) / det
    return -0.5 * (2.0 * _LOG_2PI + math.log(det) + maha)


_LOG_2PI = math.log(2.0 * math.pi)


class _ClosedFormLikelihood:
    """The 2-D closed form for filterpy's ``log_likelihood`` (mixed into both mode filters;
    filterpy resets ``_log_likelihood`` to None at every update)."""

    _log_likelihood: float | None
    y: np.ndarray
    S: np.ndarray

    @property
    def log_likelihood(self) -> float:
        if self._log_likelihood is None:
            self._log_likelihood = innovation_log_likelihood(np.asarray(self.y).reshape(-1), self.S)
        return self._log_likelihood


class ConstantVelocityKF(_ClosedFormLikelihood, KalmanFilter):
    """Mode 0: filterpy's linear Kalman filter with Eq. 7 and the turn-rate prior reset."""

    def __init__(self, q: float, turn_rate_std: float) -> None:
        super().__init__(dim_x=N_STATE, dim_z=2)
        self.H = _H.copy()
        self.q, self.turn_rate_std = q, turn_rate_std

    def set_interval(self, dt_s: float) -> None:
        F = np.zeros((N_STATE, N_STATE))
        F[:4, :4] = cv_transition(dt_s)
        Q = np.zeros((N_STATE, N_STATE))
        Q[:4, :4] = cv_process_noise(dt_s, self.q)
        Q[4, 4] = self.turn_rate_std**2
        self.F, self.Q = F, Q


class CoordinatedTurnUKF(_ClosedFormLikelihood, UnscentedKalmanFilter):
    """Mode 1: filterpy's UKF with the exact CT step (:func:`ct_step`) on Julier's sigma
    points (κ = 0: 2n points at ±√n σ, equal positive weights).

    Why not the EKF: linearised at a straight run (ω ≈ 0), the CT step's first-order effect
    of an unknown ω is purely cross-track; that a turning boat also falls *behind* the CV
    prediction (along-track, second order in ω) is lost, and the 200 s predictions of boats
    that began to turn came out with NEES near 50 (the EKF, 3 seeds); the sigma points keep it.
    """

    def __init__(self, q: float, turn_rate_q: float) -> None:
        points = JulierSigmaPoints(N_STATE, kappa=0.0)
        super().__init__(
            dim_x=N_STATE, dim_z=2, dt=1.0, hx=lambda x: x[:2], fx=ct_step, points=points
        )
        self.q, self.turn_rate_q = q, turn_rate_q
        self._interval = 0.0

    def set_interval(self, dt_s: float) -> None:
        self._interval = float(dt_s)
        Q = np.zeros((N_STATE, N_STATE))
        Q[:4, :4] = cv_process_noise(dt_s, self.q)
        Q[4, 4] = self.turn_rate_q**2 * dt_s
        self.Q = Q

    def predict(self, u=None) -> None:  # the IMM calls predict(u)
        super().predict(dt=self._interval)


class TimedIMM(IMMEstimator):
    """filterpy's IMM over scans at any interval (the Markov matrix of each gap)."""

    def __init__(self, filters, mu, settings: IMMSettings) -> None:
        self.settings = settings
        super().__init__(filters, mu, markov_transition(1.0, *self._sojourns))

    @property
    def _sojourns(self) -> tuple[float, float]:
        return self.settings.mean_straight_s, self.settings.mean_turn_s

    def predict_over(self, dt_s: float) -> None:
        """IMM prediction over ``dt_s``: mixing with M(dt), mode-conditioned predictions, and
        the predicted mode probabilities c̄ = μ M become the current ones."""
        self.M = markov_transition(dt_s, *self._sojourns)
        self._compute_mixing_probabilities()  # filterpy's mixing, for this interval's M
        for f in self.filters:
            f.set_interval(dt_s)
        # filterpy's IMM.predict, step for step, without its combined estimate under the old
        # probabilities (recomputed below under c̄, so it was work thrown away).
        mixed = []
        for w in self.omega.T:
            x = np.zeros(self.x.shape)
            for kf, wj in zip(self.filters, w, strict=True):
                x += kf.x * wj
            P = np.zeros(self.P.shape)
            for kf, wj in zip(self.filters, w, strict=True):
                y = kf.x - x
                P += wj * (np.outer(y, y) + kf.P)
            mixed.append((x, P))
        for f, (x, P) in zip(self.filters, mixed, strict=True):
            f.x, f.P = x, P
            f.predict()
        self.mu = self.cbar.copy()
        self._compute_state_estimate()  # filterpy's combined estimate, weighed by c̄
        self.x_prior, self.P_prior = self.x.copy(), self.P.copy()


def new_imm(q: float, s: IMMSettings, x: np.ndarray, P: np.ndarray, mu: np.ndarray) -> TimedIMM:
    """An IMM whose two modes start from states x (2, 5), covariances P (2, 5, 5)."""
    filters: list[ConstantVelocityKF | CoordinatedTurnUKF] = [
        ConstantVelocityKF(q, s.turn_rate_std_rad_s),
        CoordinatedTurnUKF(q * s.turn_q_scale, s.turn_rate_q),
    ]
    for f, xj, Pj in zip(filters, x, P, strict=True):
        f.x, f.P = np.array(xj, float), np.array(Pj, float)
    return TimedIMM(filters, np.asarray(mu, float), s)


def mixture_from_modes(imm: TimedIMM, q: float) -> ModeMixture:
    """The snapshot of an IMM's modes (plain arrays: no filterpy needed to read it)."""
    s = imm.settings
    return ModeMixture(
        x=np.array([f.x for f in imm.filters]),
        P=np.array([f.P for f in imm.filters]),
        probabilities=np.array(imm.mu, float),
        mean_sojourn_s=(s.mean_straight_s, s.mean_turn_s),
        q=q,
        turn_rate_std_rad_s=s.turn_rate_std_rad_s,
        turn_rate_q=s.turn_rate_q,
        turn_q_scale=s.turn_q_scale,
    )


def predict_mixture(
    modes: ModeMixture, first_dt_s: float, interval_s: float, n_steps: int
) -> tuple[np.ndarray, np.ndarray]:
    """The IMM's prediction without measurements: one step of ``first_dt_s`` (to the forecast
    start; 0 = none), then ``n_steps`` of ``interval_s``, each an IMM prediction (the Markov
    transition applied per step) reduced to the mixture's mean and covariance.

    Returns the combined means (n_steps + 1, 5) and covariances (n_steps + 1, 5, 5).
    """
    s = IMMSettings(
        *modes.mean_sojourn_s, modes.turn_rate_std_rad_s, modes.turn_rate_q, modes.turn_q_scale
    )
    imm = new_imm(modes.q, s, modes.x, modes.P, modes.probabilities)
    _predict_in_substeps(imm, first_dt_s)
    xs, Ps = [imm.x.copy()], [imm.P.copy()]
    for _ in range(n_steps):
        _predict_in_substeps(imm, interval_s)
        xs.append(imm.x.copy())
        Ps.append(imm.P.copy())
    return np.array(xs), np.array(Ps)


def _predict_in_substeps(imm: TimedIMM, dt_s: float) -> None:
    """IMM predictions over ``dt_s`` in equal sub-steps of at most
    :data:`MAX_PREDICTION_STEP_S`: the modes re-mix at each, so a turn may begin or end
    inside a long forecast step, and the CT linearisation stays local."""
    if dt_s <= 0:
        return
    n = int(np.ceil(dt_s / MAX_PREDICTION_STEP_S - 1e-9))
    for _ in range(n):
        imm.predict_over(dt_s / n)


class IMMObstacleTracker(PMHTTracker):
    """Obstacle tracks from sonar detections (m, 2), each an IMM (CV + CT) on filterpy.

    Tracks report the combined estimate's ``[x, y, vx, vy]`` block as ``x``/``P`` (what the
    mission, the metrics and Eq. 35 read) and the modes in ``Track.modes`` (what the forecast
    predicts from). Tentative tracks run the CV filter (``modes`` None) until confirmed.
    """

    def __init__(
        self, settings: TrackerSettings | None = None, imm: IMMSettings | None = None
    ) -> None:
        settings = settings or TrackerSettings.paper()
        if settings.random_walk_q:
            raise ValueError("IMMObstacleTracker takes settings without random_walk_q")
        super().__init__(settings)
        self.imm_settings = imm or IMMSettings()

    # -- the per-track filter (hooks of PMHTTracker.step) ------------------------------
    # A tentative track keeps the CV tracker's Kalman filter; its IMM starts from that filter
    # at the first prediction after confirmation. Tentative tracks are mostly clutter (10
    # false alarms a scan keep about 30 of them alive, each for up to confirm_n scans): an IMM
    # for each made the tracker 3 x slower than the CV one, and over their few scans (10 s) a
    # boat's turn is not yet visible.

    def _predict_track(self, tr, t_s: float) -> None:
        if tr.filter is None and tr.confirmed:
            tr.filter = self._imm_from_cv(tr.x, tr.P)
        if tr.filter is None:
            super()._predict_track(tr, t_s)
            return
        tr.filter.predict_over(t_s - tr.t_s)
        tr.x, tr.P = tr.filter.x[:4].copy(), tr.filter.P[:4, :4].copy()
        tr.t_s = t_s

    def _update_track(self, tr, z: np.ndarray, R: np.ndarray) -> None:
        if tr.filter is None:
            super()._update_track(tr, z, R)
            return
        for f in tr.filter.filters:
            f.R = R
        tr.filter.update(z)
        tr.x, tr.P = tr.filter.x[:4].copy(), tr.filter.P[:4, :4].copy()

    def _imm_from_cv(self, x4: np.ndarray, P4: np.ndarray) -> TimedIMM:
        """Both modes start from the CV filter, ω from its prior, μ the chain's stationary."""
        s = self.imm_settings
        x = np.append(x4, 0.0)
        P = np.zeros((N_STATE, N_STATE))
        P[:4, :4] = P4
        P[4, 4] = s.turn_rate_std_rad_s**2
        return new_imm(self.settings.q, s, np.stack([x, x]), np.stack([P, P]), s.stationary)

    def _modes(self, tr) -> ModeMixture | None:
        return None if tr.filter is None else mixture_from_modes(tr.filter, self.settings.q)

    # -- association -------------------------------------------------------------------

    def _newest_weights(self, z_new: np.ndarray) -> np.ndarray:
        """PMHT posterior weights (M, m) of the newest returns against each track's predicted
        mixture (mode means, covariances, c̄), clutter and p_detect as in the CV tracker."""
        M = len(self._tracks)
        means, covs, probs = np.zeros((M, 2, 2)), np.zeros((M, 2, 2, 2)), np.zeros((M, 2))
        for m, tr in enumerate(self._tracks):
            if tr.filter is None:  # a tentative track: its CV prediction, one mode
                means[m], covs[m], probs[m] = tr.x[:2], tr.P[:2, :2], (1.0, 0.0)
            else:  # a confirmed track's filter is the IMM this class gave it (_imm_from_cv)
                imm = cast(TimedIMM, tr.filter)
                means[m] = [f.x[:2] for f in imm.filters]
                covs[m] = [f.P[:2, :2] for f in imm.filters]
                probs[m] = imm.mu
        s = self.settings
        return mixture_weights(z_new, means, covs, probs, self.R, s.p_detect, s.clutter_density)
