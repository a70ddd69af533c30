"""Multi-target tracking of obstacles and vortices: PMHT association + Kalman filters.

Section 3.2 of the paper: measurements are associated with their sources by the
probabilistic multi-hypothesis tracker (PMHT, Streit & Luginbuhl 1995), the association
is made definite by Eq. 18 (each measurement goes to its most probable source), and every
target is then a single-target Kalman problem. Track initiation and termination are
logic based (M-of-N confirmation, deletion after missed scans).

One scan of :meth:`PMHTTracker.step` does:

1. predict every track's Kalman filter to the scan time with the exact
   constant-velocity model of Eq. 6-7 for the elapsed time (any gap: a long "coast" with
   the sensors off is one prediction, and the next update is Eq. 32-33);
2. PMHT over a sliding batch of the last ``pmht_window`` scans: EM with synthetic
   measurements, a vectorised Kalman filter + RTS smoother per iteration;
3. hard assignment of the newest scan's measurements (Eq. 18) with a chi-square gate;
4. a standard Kalman update of each track's filter with its single assigned measurement
   and the full measurement covariance R (:func:`planner.tracking.motion_model.kalman_update`, the
   Joseph form; nothing on a miss);
5. M-of-N confirmation, deletion, and new tentative tracks from unassigned measurements.

**Keeping the covariance honest.** PMHT's synthetic measurement of target m at scan t
has covariance ``R / Σ_r w_{m,r}``; when two measurements share a target (clutter next to
it, or a split) the sum exceeds one and the smoothed covariance claims more information
than one sensor return can carry (Willett, Ruan & Streit, IEEE TAES 38(3), 2002). Two
measures keep the reported covariance consistent:

* the covariance a track reports (and which the forecast, Eq. 8, and the re-plan trigger,
  Eq. 35, use) is that of an ordinary Kalman filter that received at most one measurement
  per scan with the full R (the hard assignment of Eq. 18); PMHT's soft covariances are
  used only inside the association;
* inside the EM the synthetic covariance is ``R / min(1, Σ_r w)``, never tighter than one
  measurement, and the E-step weights use ``N(z; H x̂, R + H P̂ Hᵀ)``, so a prediction that
  has coasted a long way (large P̂) still attracts its measurements.

States: obstacles ``[x, y, vx, vy]`` (the paper's Eq. 6 orders them ``[x, vx, y, vy]``;
here position comes first everywhere, as in Eq. 25 and the truth world); vortices
``[x, y, vx, vy, Γ, δ]`` (Eq. 25) with Γ, δ random walks. Measurements are ``[x, y]``
(sonar) and ``[x, y, Γ, δ]`` (H-ADCP), Eq. 17 with H selecting those states.

This module is the track management: the tracks and the tracker's scan loop (filters, window
bookkeeping, gating, M-of-N); its settings are :mod:`planner.tracking.tracker_settings`. The EM
of step 2 is :mod:`planner.tracking.pmht` (arrays in, weights out; run compiled by
:mod:`planner.tracking.pmht_kernel`) and the motion model of step 1 with the Kalman update of a
coasted prediction is :mod:`planner.tracking.motion_model`; their public names are re-exported
here.

**Why not filterpy's ``KalmanFilter``.** Each track's filter is two arrays (x, P) and the
two textbook steps: ``x = Φ x, P = Φ P Φᵀ + Q`` and the update of Eq. 32-33. filterpy's
``KalmanFilter`` computes the same (``tests/planner/tracking/test_tracking.py`` holds the two
equal),
but importing it imports all of ``scipy.stats`` (about 0.3 s, a tenth of the main job's
warm wall time, paid again by the recorder's child process, which unpickles tracks), so the
tracker keeps the arrays itself and filterpy is the tests' reference. The chi-square gates
use ``scipy.special.chdtri`` (the same values as ``scipy.stats.chi2.ppf``).
"""

from __future__ import annotations

import itertools
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from planner.tracking.motion_model import (
    cv_process_noise,
    cv_transition,
    kalman_gain,
    kalman_update,
)
from planner.tracking.pmht import pmht_weights, synthetic_measurements
from planner.tracking.pmht_kernel import newest_scan_weights
from planner.tracking.tracker_settings import TrackerSettings

__all__ = [
    "ModeMixture",
    "ObstacleTracker",
    "PMHTTracker",
    "Track",
    "TrackerSettings",
    "VortexTracker",
    "cv_process_noise",
    "cv_transition",
    "kalman_update",
    "synthetic_measurements",
]


# --------------------------------------------------------------------------------------
# Settings and tracks
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Track:
    """A snapshot of one track (frozen, its arrays read-only: the tracker hands the same
    snapshot to every caller until its next scan).

    Attributes:
        id: track identity (stable over its life).
        t_s: time of ``x``/``P`` (last scan that included this track) [s].
        x: state (n,) (obstacle ``[x, y, vx, vy]``; vortex ``[x, y, vx, vy, Γ, δ]``).
        P: covariance (n, n).
        confirmed: passed M-of-N.
        hits: scans with an assigned measurement; misses: consecutive misses now.
        n_scans: scans since birth (birth included).
        q, random_walk_q: the track's process-noise model (Eq. 7), for predictions.
    """

    id: int
    t_s: float
    x: np.ndarray
    P: np.ndarray
    confirmed: bool
    hits: int
    misses: int
    n_scans: int
    q: float = 0.0
    random_walk_q: tuple[float, ...] = ()
    #: The motion modes of an IMM track (issue 24; ``planner.tracking.imm``), None for CV.
    modes: ModeMixture | None = None

    @property
    def position(self) -> np.ndarray:
        return self.x[:2]

    @property
    def velocity(self) -> np.ndarray:
        return self.x[2:4]

    @property
    def position_cov(self) -> np.ndarray:
        return self.P[:2, :2]


@dataclass(frozen=True)
class ModeMixture:
    """The modes of an IMM track (:mod:`planner.tracking.imm`), plain arrays for the forecast.

    Attributes:
        x: (r, 5) mode-conditioned states ``[x, y, vx, vy, ω]`` (r = 2: CV, CT).
        P: (r, 5, 5) their covariances.
        probabilities: (r,) mode probabilities μ (sum 1).
        mean_sojourn_s: mean time in each mode [s] (the Markov chain).
        q: white acceleration noise of both modes [m/s^1.5] (Eq. 7).
        turn_rate_std_rad_s: σ_ω, the CV mode's turn-rate prior [rad/s].
        turn_rate_q: random-walk intensity of ω in the CT mode [rad/s^1.5].
        turn_q_scale: the CT mode's acceleration noise as a multiple of ``q``.
    """

    x: np.ndarray
    P: np.ndarray
    probabilities: np.ndarray
    mean_sojourn_s: tuple[float, float]
    q: float
    turn_rate_std_rad_s: float
    turn_rate_q: float
    turn_q_scale: float = 1.0


@dataclass
class _TrackState:
    id: int
    x: np.ndarray  # (n,) the filter's state estimate
    P: np.ndarray  # (n, n) its covariance
    t_s: float
    hits: list[bool]
    misses: int = 0
    confirmed: bool = False
    # Per scan serial in the window: prior (x⁻, P⁻) and posterior (x⁺, P⁺) of the filter.
    prior: dict[int, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    post: dict[int, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    #: A filter object of a subclass (the IMM of planner.tracking.imm); None: x, P are it.
    filter: object | None = None


# --------------------------------------------------------------------------------------
# The tracker
# --------------------------------------------------------------------------------------


class PMHTTracker:
    """PMHT association + M-of-N logic + a Kalman filter per track (Section 3.2).

    Use :class:`ObstacleTracker` or :class:`VortexTracker`; this class holds the shared
    machinery for a CV centre plus optional random-walk states.
    """

    def __init__(self, settings: TrackerSettings, *, compiled: bool = False) -> None:
        self.settings = settings
        #: True: the PMHT EM as one compiled loop (:mod:`planner.tracking.pmht_kernel`; numba
        #: compiles it once per install, about 5 s); False (the default): its numpy reference
        #: :func:`planner.tracking.pmht.pmht_weights`. The weights agree to 1e-9 and only
        #: decide the hard assignment, so the tracks are the same unless two sources tie.
        self.compiled = compiled
        self.n_extra = len(settings.random_walk_q)
        self.n = 4 + self.n_extra
        self.dz = 2 + self.n_extra
        meas_idx = [0, 1] + list(range(4, self.n))
        self._meas_idx = np.array(meas_idx)
        self.H = np.zeros((self.dz, self.n))
        self.H[np.arange(self.dz), meas_idx] = 1.0
        self._gate = settings.gate  # chi-square quantiles, computed once
        self._tentative_gate = settings.tentative_gate
        self.R = np.diag(np.square(settings.measurement_std))
        self._ids = itertools.count(1)
        self._tracks: list[_TrackState] = []
        self._window: deque[tuple[int, float, np.ndarray]] = deque(maxlen=settings.pmht_window)
        self._serial = 0
        self._cv_models: dict[float, tuple[np.ndarray, np.ndarray]] = {}
        self._birth_gain: tuple[np.ndarray, np.ndarray] | None = None
        self._scan_d2 = np.zeros((0, 0))  # gate distances (tracks, rows) of the last scan
        self.t_s: float | None = None
        #: Track id assigned to each row of the last scan (-1 = clutter / new track).
        self.last_assignment = np.zeros(0, dtype=np.intp)
        #: PMHT posterior weights of the last scan: (tracks + 1, m), row 0 = clutter.
        self.last_weights = np.zeros((1, 0))
        #: Snapshots of every track, made on first demand after a scan (the mission asks
        #: for them at every tick, and they change only in :meth:`step`).
        self._snapshots: list[Track] | None = None

    # -- public -------------------------------------------------------------------------

    @property
    def tracks(self) -> list[Track]:
        """Confirmed tracks (snapshots), in order of birth."""
        return [t for t in self.all_tracks if t.confirmed]

    @property
    def all_tracks(self) -> list[Track]:
        """Confirmed and tentative tracks (snapshots), in order of birth."""
        if self._snapshots is None:
            self._snapshots = [self._snapshot(t) for t in self._tracks]
        return list(self._snapshots)

    def step(
        self,
        t_s: float,
        measurements: np.ndarray,
        in_view: Callable[[np.ndarray], np.ndarray] | None = None,
        measurement_covs: np.ndarray | None = None,
    ) -> None:
        """Process one scan taken at ``t_s`` [s].

        Args:
            t_s: scan time, strictly after the previous scan (any gap: coasting).
            measurements: (m, d) rows; a scan that detected nothing is a (0, d) array.
            in_view: optional callable ``predicted states (M, n) -> (M,) bool`` telling
                which tracks the sensor covered; a track out of view is neither hit nor
                missed (behind a sonar sector, off a swept H-ADCP beam; for the H-ADCP pass
                ``lambda x: hadcp.senses(own_xy, heading, x)``, the state is a vortex row).
            measurement_covs: optional (m, d, d) covariance of each row (a fitted estimate,
                e.g. the beam H-ADCP's vortex parameters); the Kalman update of a track then
                uses its measurement's own R instead of the settings' fixed R (association
                keeps the fixed R).
        """
        z = np.asarray(measurements, dtype=float)
        if z.size == 0:
            z = z.reshape(0, self.dz)
        if z.ndim != 2 or z.shape[1] != self.dz:
            raise ValueError(f"measurements must have shape (m, {self.dz}); got {z.shape}")
        if measurement_covs is not None:
            measurement_covs = np.asarray(measurement_covs, dtype=float)
            if measurement_covs.shape != (z.shape[0], self.dz, self.dz):
                raise ValueError(
                    f"measurement_covs must have shape ({z.shape[0]}, {self.dz}, {self.dz}); "
                    f"got {measurement_covs.shape}"
                )
        if self.t_s is not None and not t_s > self.t_s:
            raise ValueError(f"scan time must increase; got {t_s} after {self.t_s}")
        self._snapshots = None  # the scan changes the tracks
        self._serial += 1
        serial = self._serial
        self._window.append((serial, float(t_s), z))
        keep = {s for s, _, _ in self._window}

        # 1. Predict every filter to the scan time (exact for any gap).
        for tr in self._tracks:
            self._predict_track(tr, float(t_s))
            tr.prior[serial] = (tr.x.copy(), tr.P.copy())
            for d in (tr.prior, tr.post):
                for old in [k for k in d if k not in keep]:
                    del d[old]

        # 2.-3. PMHT over the window and hard assignment of this scan (Eq. 18).
        assigned = self._associate(z) if self._tracks else np.full(z.shape[0], -1, np.intp)

        # 4. Kalman update with the single assigned measurement (full R), or a miss.
        if in_view is not None and self._tracks:
            pred = np.array([tr.x for tr in self._tracks])
            visible = np.asarray(in_view(pred), dtype=bool).reshape(-1)
        else:
            visible = np.ones(len(self._tracks), dtype=bool)
        s = self.settings
        survivors: list[_TrackState] = []
        survivor_rows: list[int] = []
        ids_by_old: dict[int, int] = {}
        row_of: dict[int, int] = {}  # track index -> its (first) assigned measurement row
        for r, j in enumerate(assigned.tolist()):
            if j >= 0:
                row_of.setdefault(j, r)
        for j, tr in enumerate(self._tracks):
            taken = row_of.get(j)
            if taken is not None:
                R = self.R if measurement_covs is None else measurement_covs[taken]
                self._update_track(tr, z[taken], R)
                tr.hits.append(True)
                tr.misses = 0
            else:  # a miss: the prediction stands
                if visible[j]:
                    tr.hits.append(False)
                    tr.misses += 1
            tr.post[serial] = (tr.x.copy(), tr.P.copy())
            # 5. Logic: M-of-N confirmation, deletion.
            n_scans = len(tr.hits)
            pos_var = float(np.trace(tr.P[:2, :2]))
            if not tr.confirmed:
                if sum(tr.hits[: s.confirm_n]) >= s.confirm_m:
                    tr.confirmed = True
                elif n_scans >= s.confirm_n or (s.confirm_m - sum(tr.hits) > s.confirm_n - n_scans):
                    continue  # cannot reach M of N any more: drop
            elif tr.misses >= s.delete_misses:
                continue
            if pos_var > s.max_position_var_m2:
                continue
            survivors.append(tr)
            survivor_rows.append(j)
            ids_by_old[j] = tr.id  # the surviving track's identity by its row this scan
        self._tracks = list(survivors)

        # New tentative tracks from measurements no track took and no track gates.
        births = np.flatnonzero(assigned < 0)
        if births.size and survivors:
            # The survivors' gates on this scan, from the association's distances (the same
            # predictions and measurements; each entry is computed on its own).
            d2 = self._scan_d2[np.array(survivor_rows)][:, births]
            births = births[~np.any(d2 <= self._gate, axis=0)]
        for b in births:
            R_r = None if measurement_covs is None else measurement_covs[b]
            self._tracks.append(self._birth(float(t_s), serial, z[b], R_r))

        # Report the assignment by track id.
        out = np.full(z.shape[0], -1, dtype=np.intp)
        for row in range(z.shape[0]):
            if assigned[row] >= 0 and assigned[row] in ids_by_old:
                out[row] = ids_by_old[assigned[row]]
        self.last_assignment = out
        self.t_s = float(t_s)

    # -- the per-track filter (a subclass may run another filter: planner.tracking.imm) --

    def _predict_track(self, tr: _TrackState, t_s: float) -> None:
        """Predict one track's filter to ``t_s`` (Eq. 6-7, exact for any gap)."""
        F, Q = self._cv_model(t_s - tr.t_s)
        tr.x = F @ tr.x
        tr.P = F @ tr.P @ F.T + Q
        tr.t_s = t_s

    def _cv_model(self, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
        """Φ and Q of the CV model over ``dt_s`` (Eq. 7), read-only, remembered per gap: every
        track is predicted over the same gap each scan, and the window reuses the gaps."""
        model = self._cv_models.get(dt_s)
        if model is None:
            if len(self._cv_models) >= 64:  # irregular scan times: keep the memory bounded
                self._cv_models.clear()
            F = cv_transition(dt_s, self.n_extra)
            Q = cv_process_noise(dt_s, self.settings.q, self.settings.random_walk_q)
            F.setflags(write=False)
            Q.setflags(write=False)
            model = self._cv_models[dt_s] = (F, Q)
        return model

    def _update_track(self, tr: _TrackState, z: np.ndarray, R: np.ndarray) -> None:
        """Update one track's filter with its assigned measurement (Eq. 32-33, Joseph form)."""
        tr.x, tr.P = kalman_update(tr.x, tr.P, z, self.H, R)

    def _modes(self, tr: _TrackState) -> ModeMixture | None:
        """The motion modes a snapshot carries (None: a single CV filter)."""
        return None

    # -- internals ----------------------------------------------------------------------

    def _snapshot(self, tr: _TrackState) -> Track:
        x, P = tr.x.copy(), tr.P.copy()
        x.setflags(write=False)  # shared by every caller until the next scan
        P.setflags(write=False)
        return Track(
            id=tr.id,
            t_s=tr.t_s,
            x=x,
            P=P,
            confirmed=tr.confirmed,
            hits=int(sum(tr.hits)),
            misses=tr.misses,
            n_scans=len(tr.hits),
            q=self.settings.q,
            random_walk_q=self.settings.random_walk_q,
            modes=self._modes(tr),
        )

    def _birth(
        self, t_s: float, serial: int, z: np.ndarray, R: np.ndarray | None = None
    ) -> _TrackState:
        s = self.settings
        x0 = np.zeros(self.n)
        x0[[0, 1] + list(range(4, self.n))] = z
        # Diffuse on the measured states (the measurement sets them), the speed prior on
        # the velocity: after the update the track holds z with covariance ≈ R.
        P0 = np.diag(np.full(self.n, s.init_diffuse_std**2))
        P0[2, 2] = P0[3, 3] = s.init_speed_std_mps**2
        if R is None:
            # The settings' R: the gain and covariance of a birth depend on P0, H and R only
            # (most births are clutter: 10 false alarms a scan), so they are computed once;
            # x is formed as kalman_update forms it, to the same bits.
            if self._birth_gain is None:
                self._birth_gain = kalman_gain(P0, self.H, self.R)
            K, P_born = self._birth_gain
            x, P = x0 + K @ (z - self.H @ x0), P_born.copy()
        else:
            x, P = kalman_update(x0, P0, z, self.H, R)
        tr = _TrackState(id=next(self._ids), x=x, P=P, t_s=t_s, hits=[True])
        tr.prior[serial] = (x0.copy(), P0.copy())
        tr.post[serial] = (x.copy(), P.copy())
        return tr

    def _gate_d2(self, tracks: list[_TrackState], z: np.ndarray) -> np.ndarray:
        """Squared Mahalanobis distance of measurements to each track's prediction (M, m)."""
        x = np.array([tr.prior[self._serial][0] for tr in tracks])
        P = np.array([tr.prior[self._serial][1] for tr in tracks])
        S = self.H @ P @ self.H.T + self.R
        nu = z[None, :, :] - (x @ self.H.T)[:, None, :]
        sol = np.linalg.solve(S[:, None], nu[..., None])[..., 0]
        return np.einsum("mrd,mrd->mr", nu, sol)

    def _associate(self, z_new: np.ndarray) -> np.ndarray:
        """PMHT weights of the newest scan, then Eq. 18 on it.

        Returns the index of the track each row of ``z_new`` is assigned to (-1: none).
        """
        tracks = self._tracks
        w_new = self._newest_weights(z_new)
        self.last_weights = np.vstack([1.0 - w_new.sum(axis=0, keepdims=True), w_new])
        # Eq. 18: each measurement to its most probable source (clutter included), within
        # the gate of that track's filter prediction; one measurement per track per scan.
        d2 = self._scan_d2 = self._gate_d2(tracks, z_new)
        best = np.argmax(self.last_weights, axis=0) - 1  # -1 = clutter
        assigned = np.full(z_new.shape[0], -1, dtype=np.intp)
        gates = np.array([self._gate if t.confirmed else self._tentative_gate for t in tracks])
        candidate = (best[None, :] == np.arange(len(tracks))[:, None]) & (d2 <= gates[:, None])
        for m in np.flatnonzero(candidate.any(axis=1)).tolist():  # tracks with a candidate
            rows = np.flatnonzero(candidate[m])
            assigned[rows[np.argmax(w_new[m, rows])]] = m
        return assigned

    def _newest_weights(self, z_new: np.ndarray) -> np.ndarray:
        """PMHT EM over the window (:mod:`planner.tracking.pmht`) -> the newest scan's
        weights (M, m), row = track."""
        s = self.settings
        tracks = self._tracks
        M, n = len(tracks), self.n
        if z_new.shape[0] == 0:  # no returns to weigh (the EM's answer is empty)
            return np.zeros((M, 0))
        scans = list(self._window)
        W = len(scans)
        times = np.array([t for _, t, _ in scans])
        models = [self._cv_model(float(times[k] - times[k - 1])) for k in range(1, W)]
        Fs = [np.eye(n)] + [F for F, _ in models]
        Qs = [np.zeros((n, n))] + [Q for _, Q in models]

        # Anchor (prior at the first window scan of each track) and initial trajectory:
        # the filter's posteriors on old scans, its prediction on the newest.
        anchor = np.zeros(M, dtype=np.intp)
        ax = np.zeros((M, n))
        aP = np.zeros((M, n, n))
        X = np.zeros((M, W, n))
        P = np.tile(np.eye(n), (M, W, 1, 1))
        for m, tr in enumerate(tracks):
            first = next(k for k, (ser, _, _) in enumerate(scans) if ser in tr.prior)
            anchor[m] = first
            ax[m], aP[m] = tr.prior[scans[first][0]]
            for k in range(first, W):
                ser = scans[k][0]
                X[m, k], P[m, k] = tr.post[ser] if ser in tr.post else tr.prior[ser]
        # PMHT's EM over the window: the newest scan's weights (M, m_new), row = track.
        if self.compiled:
            return newest_scan_weights(
                [zz for _, _, zz in scans], anchor, ax, aP, X, P, np.stack(Fs), np.stack(Qs),
                self.R, self._meas_idx, p_detect=s.p_detect, clutter_density=s.clutter_density,
                iterations=s.pmht_iterations,
            )  # fmt: skip
        return pmht_weights(
            [zz for _, _, zz in scans], anchor, ax, aP, X, P, Fs, Qs, self.R, self._meas_idx,
            p_detect=s.p_detect, clutter_density=s.clutter_density, iterations=s.pmht_iterations,
        )  # fmt: skip


class ObstacleTracker(PMHTTracker):
    """Obstacle tracks ``[x, y, vx, vy]`` from sonar detections ``(m, 2)`` (Eq. 6-7, 18)."""

    def __init__(self, settings: TrackerSettings | None = None, *, compiled: bool = False) -> None:
        settings = settings or TrackerSettings.paper()
        if settings.random_walk_q:
            raise ValueError("ObstacleTracker takes settings without random_walk_q")
        super().__init__(settings, compiled=compiled)


class VortexTracker(PMHTTracker):
    """Vortex tracks ``[x, y, vx, vy, Γ, δ]`` (Eq. 25) from H-ADCP rows ``[x, y, Γ, δ]``."""

    def __init__(self, settings: TrackerSettings | None = None, *, compiled: bool = False) -> None:
        settings = settings or TrackerSettings.vortices()
        if len(settings.random_walk_q) != 2:
            raise ValueError(
                f"VortexTracker needs random_walk_q for (Γ, δ); got {settings.random_walk_q}"
            )
        super().__init__(settings, compiled=compiled)
