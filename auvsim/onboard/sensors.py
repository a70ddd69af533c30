"""Onboard sensors of the AUV: detecting sonar, H-ADCP and navigation (Sections 3.2, 4.1).

The sensors take plain arrays of the truth (never the world object) and return what the
vehicle would measure. Each owns an explicit ``numpy.random.Generator`` stream, so adding
or re-ordering sensors never changes another component's draws (spawn one stream per
sensor from the run's ``SeedSequence``).

* :class:`Sonar` - position detections of the moving obstacles within range and field of
  view, detection probability ``p_detect`` < 1, Poisson clutter uniform over the covered
  area, isotropic Gaussian position noise. Output rows are shuffled, so a tracker can not
  exploit the order.
* :class:`HADCP` - measurements ``[x, y, Γ, δ]`` of the vortices whose influence reaches
  the look-ahead beam (about 300 m ahead, Section 3.2) with the paper's noise (Section 5.1).
  How the measurement is produced from the truth is a strategy object
  (:class:`VortexParameterEstimator`); the default adds Gaussian noise to the true
  parameters, a later version can simulate the along-beam velocity bins and fit the
  parameters (as Ref. [21] of the paper) without changing the sensor or its callers.
* :class:`Navigation` - the vehicle's own position and velocity, with optional noise.

Duty cycle (Section 4.1): every sensor has a ``period_s`` and an ``enabled`` switch;
:meth:`Sonar.due` / :meth:`HADCP.due` tell the mission loop when a measurement is due. A
switched-off sensor is simply not called: the tracker then coasts (no scan at all), which
is different from a scan that detects nothing (an empty ``(0, d)`` array).

Units: SI, ENU frame (x east, y north), headings counter-clockwise from east [rad].
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Protocol

import numpy as np

from planner.intervals import check_intervals

__all__ = [
    "HADCP",
    "HADCP_MODELS",
    "DirectParameterEstimator",
    "HADCPSettings",
    "Navigation",
    "NavigationSettings",
    "Sonar",
    "SonarSettings",
    "VortexParameterEstimator",
    "segment_distance",
]


def _wrap_pi(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2.0 * np.pi) - np.pi


def _check_xy(name: str, xy: np.ndarray) -> np.ndarray:
    xy = np.asarray(xy, dtype=float)
    if xy.shape != (2,):
        raise ValueError(f"{name} must be a point of shape (2,); got shape {xy.shape}")
    return xy


class _Periodic:
    """Shared duty-cycle bookkeeping: ``enabled`` switch and a fixed period."""

    period_s: float
    enabled: bool
    _next_due_s: float

    def due(self, t_s: float) -> bool:
        """True if the sensor is on and a measurement is due at ``t_s``; then it is scheduled.

        The first call while enabled is always due; afterwards every ``period_s``. Switching
        the sensor back on (``enabled = True``) after standby makes it due at once.
        """
        if not self.enabled:
            self._next_due_s = -np.inf
            return False
        if t_s + 1e-9 >= self._next_due_s:
            self._next_due_s = t_s + self.period_s
            return True
        return False


# --------------------------------------------------------------------------------------
# Detecting sonar
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SonarSettings:
    """Detecting sonar.

    Attributes:
        range_m: maximum detection range [m] (paper: "hundreds of metres").
        fov_deg: field of view centred on the heading [deg]; 360 = all round.
        p_detect: probability of detecting an obstacle inside the coverage, per scan.
        clutter_rate: mean number of false alarms per scan over the covered area (Poisson).
        sigma_m: standard deviation of the position noise per axis [m].
        period_s: time between scans [s].
    """

    range_m: float = 300.0
    fov_deg: float = 360.0
    p_detect: float = 0.9
    clutter_rate: float = 2.0
    sigma_m: float = 1.0
    period_s: float = 2.0

    #: Accepted intervals (the one table: ``scenario.sensors.sonar.*`` reads it too). A sonar
    #: that never detects, or detects without noise, would make the PMHT likelihoods singular.
    RULES: ClassVar[dict[str, str]] = {
        "range_m": "(0, inf)",
        "fov_deg": "(0, 360]",
        "p_detect": "(0, 1]",
        "clutter_rate": "[0, inf)",
        "sigma_m": "(0, inf)",
        "period_s": "(0, inf)",
    }

    def __post_init__(self) -> None:
        check_intervals(self, self.RULES, "sonar")

    @classmethod
    def paper(cls) -> SonarSettings:
        return cls()

    @property
    def area_m2(self) -> float:
        """Covered area (a disk sector) [m²]: divides the clutter rate into a density."""
        return 0.5 * np.deg2rad(self.fov_deg) * self.range_m**2

    @property
    def clutter_density(self) -> float:
        """Mean false alarms per scan per square metre [1/m²] (for the tracker)."""
        return self.clutter_rate / self.area_m2


class Sonar(_Periodic):
    """Detecting sonar: obstacle position detections with misses, clutter and noise."""

    def __init__(self, settings: SonarSettings, rng: np.random.Generator) -> None:
        if not isinstance(rng, np.random.Generator):
            raise ValueError(f"Sonar needs a numpy.random.Generator; got {type(rng).__name__}")
        self.settings = settings
        self.rng = rng
        self.period_s = settings.period_s
        self.enabled = True
        self._next_due_s = -np.inf

    def covers(self, own_xy: np.ndarray, own_heading_rad: float, xy: np.ndarray) -> np.ndarray:
        """Which points ``xy`` (..., 2) lie inside the coverage (range and FOV) -> (...,) bool."""
        s = self.settings
        rel = np.asarray(xy, dtype=float) - _check_xy("own_xy", own_xy)
        r = np.hypot(rel[..., 0], rel[..., 1])
        inside = r <= s.range_m
        if s.fov_deg < 360.0:
            bearing = _wrap_pi(np.arctan2(rel[..., 1], rel[..., 0]) - own_heading_rad)
            inside &= np.abs(bearing) <= 0.5 * np.deg2rad(s.fov_deg)
        return inside

    def scan(
        self,
        own_xy: np.ndarray,
        own_heading_rad: float,
        obstacle_xy: np.ndarray,
        return_sources: bool = False,
    ) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
        """One sonar scan.

        Args:
            own_xy: vehicle position (2,) [m].
            own_heading_rad: vehicle heading [rad] (centre of the field of view).
            obstacle_xy: true obstacle centres (K, 2) [m]; K may be 0.
            return_sources: also return, per detection, the index of the obstacle that
                produced it (-1 for clutter); for evaluation only, a tracker must not see it.

        Returns:
            detections (m, 2) [m], rows shuffled; with ``return_sources`` also (m,) int.
        """
        s = self.settings
        obs = np.asarray(obstacle_xy, dtype=float).reshape(-1, 2)
        own = _check_xy("own_xy", own_xy)
        rng = self.rng
        # Fixed draw order (detection, noise, clutter count, clutter positions, shuffle)
        # so the same seed always gives the same scan.
        seen = self.covers(own, own_heading_rad, obs) & (rng.random(obs.shape[0]) < s.p_detect)
        idx = np.flatnonzero(seen)
        det = obs[idx] + rng.normal(0.0, s.sigma_m, size=(idx.size, 2))
        n_c = rng.poisson(s.clutter_rate)
        # Uniform over the sector's area: radius ~ R sqrt(u), angle uniform in the FOV.
        rad = s.range_m * np.sqrt(rng.random(n_c))
        ang = own_heading_rad + (rng.random(n_c) - 0.5) * np.deg2rad(s.fov_deg)
        clutter = own + np.stack((rad * np.cos(ang), rad * np.sin(ang)), axis=-1)
        z = np.concatenate((det, clutter.reshape(-1, 2)), axis=0)
        src = np.concatenate((idx, np.full(n_c, -1, dtype=np.intp)))
        perm = rng.permutation(z.shape[0])
        if return_sources:
            return z[perm], src[perm]
        return z[perm]


# --------------------------------------------------------------------------------------
# H-ADCP
# --------------------------------------------------------------------------------------


def segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from points ``p`` (..., 2) to the segment from ``a`` (2,) to ``b`` (2,) [m]."""
    ab = b - a
    L2 = float(ab @ ab)
    ap = np.asarray(p, dtype=float) - a
    u = np.clip((ap @ ab) / L2, 0.0, 1.0) if L2 > 0 else np.zeros(ap.shape[:-1])
    d = ap - u[..., None] * ab
    return np.hypot(d[..., 0], d[..., 1])


#: How the H-ADCP is simulated: the paper's vortex-parameter sensor, or along-beam bins.
HADCP_MODELS = ("parameters", "beams")


@dataclass(frozen=True)
class HADCPSettings:
    """Horizontal ADCP used as a vortex-parameter sensor (Sections 3.2, 5.1).

    The paper writes the observation errors as centre ``N(0, 1)``, strength ``(0, 0.5)``
    and radius ``(0, 0.5)``. We read them in the usual ``N(mean, variance)`` convention:
    **variances** of 1 m² per centre axis, 0.5 (m²/s)² for Γ and 0.5 m² for δ (standard
    deviations 1 m, 0.707 m²/s, 0.707 m).

    Attributes:
        range_m: length of the look-ahead beam along the heading [m] (paper: 300 m).
        influence_factor: a vortex is sensed when its centre lies within
            ``influence_factor * δ`` of the beam segment (its influence reaches the beam;
            at 2 δ the Lamb-Oseen speed is still 44 % of its peak).
        p_detect: probability that a sensed vortex yields a measurement per period.
        centre_var_m2, gamma_var, delta_var: noise variances (see above).
        period_s: time between measurements [s].
        model: ``"parameters"`` (the paper's sensor: vortex parameters with the noise above,
            plus the mean water velocity along the beam with ``background_std_mps``) or
            ``"beams"`` (:meth:`HADCP.ping`: along-beam velocities in range cells, fitted by
            :mod:`planner.tracking.beam_estimator`).
        background_std_mps: noise of the parameter sensor's mean-flow reading per axis [m/s].
        beam_angles_deg: horizontal beam directions relative to the heading [deg] (2-3 beams,
            as a real H-ADCP's Janus pair plus a centre beam).
        cell_size_m, n_cells, blanking_m: range cells: centres at
            ``blanking + (k + 1/2) cell_size``, k = 0..n_cells-1 [m].
        cell_noise_mps: Doppler noise of one cell (independent per cell and ping) [m/s].
        nav_velocity_sigma_mps: error of the vehicle velocity the instrument removes from
            every cell of a ping (one draw per ping and axis, common to all cells) [m/s].
        mean_flow: estimate the background mean flow onboard (``on``/``off``; ``auto`` = on
            when the scenario's current has parts besides the vortices).
    """

    range_m: float = 300.0
    influence_factor: float = 2.0
    p_detect: float = 1.0
    centre_var_m2: float = 1.0
    gamma_var: float = 0.5
    delta_var: float = 0.5
    period_s: float = 10.0
    model: str = "parameters"
    background_std_mps: float = 0.02
    beam_angles_deg: tuple[float, ...] = (-30.0, 0.0, 30.0)
    cell_size_m: float = 10.0
    n_cells: int = 30
    blanking_m: float = 5.0
    cell_noise_mps: float = 0.02
    nav_velocity_sigma_mps: float = 0.01
    mean_flow: str = "auto"

    #: Accepted intervals (the one table: ``scenario.sensors.hadcp.*`` reads it too).
    RULES: ClassVar[dict[str, str]] = {
        "range_m": "(0, inf)",
        "influence_factor": "(0, inf)",
        "p_detect": "(0, 1]",
        "centre_var_m2": "[0, inf)",
        "gamma_var": "[0, inf)",
        "delta_var": "[0, inf)",
        "period_s": "(0, inf)",
        "background_std_mps": "[0, inf)",
        "beam_angles_deg": "[-180, 180]",
        "cell_size_m": "(0, inf)",
        "n_cells": "int [1, 1000]",
        "blanking_m": "[0, inf)",
        "cell_noise_mps": "[0, inf)",
        "nav_velocity_sigma_mps": "[0, inf)",
    }

    def __post_init__(self) -> None:
        if self.mean_flow not in ("auto", "on", "off"):
            raise ValueError(
                f"H-ADCP mean_flow {self.mean_flow!r} unknown; accepted: auto, on, off"
            )
        object.__setattr__(
            self, "beam_angles_deg", tuple(float(a) for a in np.atleast_1d(self.beam_angles_deg))
        )
        if self.model not in HADCP_MODELS:
            raise ValueError(
                f"H-ADCP model {self.model!r} unknown; accepted: {', '.join(HADCP_MODELS)}"
            )
        if not 1 <= len(self.beam_angles_deg) <= 4:
            raise ValueError(
                f"H-ADCP beam_angles_deg needs 1 to 4 beams; got {list(self.beam_angles_deg)}"
            )
        check_intervals(self, self.RULES, "H-ADCP")

    @classmethod
    def paper(cls) -> HADCPSettings:
        return cls()

    @property
    def measurement_std(self) -> tuple[float, float, float, float]:
        """Standard deviations of ``[x, y, Γ, δ]`` (for the tracker's R)."""
        c = float(np.sqrt(self.centre_var_m2))
        return (c, c, float(np.sqrt(self.gamma_var)), float(np.sqrt(self.delta_var)))


class VortexParameterEstimator(Protocol):
    """How the H-ADCP turns the truth into vortex-parameter measurements.

    This is the boundary for a later, physical version: simulate the along-beam velocity
    bins from the whole field (all of ``vortex_states``, not only the sensed ones), add
    Doppler noise, and fit ``[x, y, Γ, δ]`` per vortex (Ref. [21] of the paper).
    """

    def estimate(
        self,
        own_xy: np.ndarray,
        own_heading_rad: float,
        vortex_states: np.ndarray,
        sensed: np.ndarray,
        rng: np.random.Generator,
    ) -> np.ndarray:
        """Truth ``vortex_states`` (V, 6) and mask ``sensed`` (V,) -> measurements (m, 4)."""
        ...


@dataclass(frozen=True)
class DirectParameterEstimator:
    """The paper's model (Eq. 17 with H = I on [x, y, Γ, δ]): truth plus Gaussian noise."""

    std: tuple[float, float, float, float] = (1.0, 1.0, 0.5**0.5, 0.5**0.5)

    def estimate(
        self,
        own_xy: np.ndarray,
        own_heading_rad: float,
        vortex_states: np.ndarray,
        sensed: np.ndarray,
        rng: np.random.Generator,
    ) -> np.ndarray:
        truth = vortex_states[sensed][:, [0, 1, 4, 5]]
        z = truth + rng.normal(size=truth.shape) * np.asarray(self.std)
        # A radius must stay positive for the field model; the noise (0.7 m) is tiny beside
        # any real core radius, so this clip only guards degenerate inputs.
        z[:, 3] = np.maximum(z[:, 3], 1e-3)
        return z


class HADCP(_Periodic):
    """H-ADCP vortex-parameter sensor: measures the vortices whose influence is ahead."""

    def __init__(
        self,
        settings: HADCPSettings,
        rng: np.random.Generator,
        estimator: VortexParameterEstimator | None = None,
    ) -> None:
        if not isinstance(rng, np.random.Generator):
            raise ValueError(f"HADCP needs a numpy.random.Generator; got {type(rng).__name__}")
        self.settings = settings
        self.rng = rng
        self.estimator = estimator or DirectParameterEstimator(settings.measurement_std)
        self.period_s = settings.period_s
        self.enabled = True
        self._next_due_s = -np.inf

    def senses(
        self, own_xy: np.ndarray, own_heading_rad: float, vortex_states: np.ndarray
    ) -> np.ndarray:
        """Which vortices (V, 6) have their influence disk on the look-ahead beam -> (V,) bool."""
        own = _check_xy("own_xy", own_xy)
        st = np.asarray(vortex_states, dtype=float).reshape(-1, 6)
        tip = own + self.settings.range_m * np.array(
            [np.cos(own_heading_rad), np.sin(own_heading_rad)]
        )
        d = segment_distance(st[:, 0:2], own, tip)
        return d <= self.settings.influence_factor * st[:, 5]

    def measure(
        self,
        own_xy: np.ndarray,
        own_heading_rad: float,
        vortex_states: np.ndarray,
        return_sources: bool = False,
    ) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
        """One H-ADCP measurement set.

        Args:
            own_xy: vehicle position (2,) [m]; own_heading_rad: heading [rad].
            vortex_states: true vortex states (V, 6) ``[x, y, vx, vy, Γ, δ]``.
            return_sources: also return the vortex index of each row (evaluation only).

        Returns:
            (m, 4) rows ``[x, y, Γ, δ]`` (m, m, m²/s, m), shuffled; optionally (m,) indices.
        """
        st = np.asarray(vortex_states, dtype=float).reshape(-1, 6)
        rng = self.rng
        sensed = self.senses(own_xy, own_heading_rad, st)
        sensed &= rng.random(st.shape[0]) < self.settings.p_detect
        z = np.asarray(
            self.estimator.estimate(np.asarray(own_xy, float), own_heading_rad, st, sensed, rng),
            dtype=float,
        ).reshape(-1, 4)
        src = np.flatnonzero(sensed)
        perm = rng.permutation(z.shape[0])
        if return_sources:
            return z[perm], src[perm]
        return z[perm]

    # ---------------------------------------------------------------- beams / mean flow
    def beam_geometry(
        self, own_xy: np.ndarray, own_heading_rad: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Cell centres (B, C, 2) [m] and beam unit vectors (B, 2) of one ping."""
        s = self.settings
        own = _check_xy("own_xy", own_xy)
        ang = own_heading_rad + np.deg2rad(np.asarray(s.beam_angles_deg, dtype=float))
        dirs = np.stack((np.cos(ang), np.sin(ang)), axis=-1)
        ranges = s.blanking_m + (np.arange(int(s.n_cells)) + 0.5) * s.cell_size_m
        return own + ranges[None, :, None] * dirs[:, None, :], dirs

    def ping(
        self,
        own_xy: np.ndarray,
        own_heading_rad: float,
        water_velocity,
        t_s: float,
        rng: np.random.Generator,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One beam ping: along-beam water velocity per cell.

        The instrument measures the water relative to itself; removing the vehicle's velocity
        as navigated leaves ``d_b · V_water(p) + d_b · e_nav + n``, with ``e_nav`` the
        navigation velocity error (one per ping) and ``n`` the cell noise.

        Args:
            water_velocity: the true current (a ``CurrentField``).
            rng: the stream of the beam noise.

        Returns:
            cell centres (B, C, 2) [m], beam directions (B, 2), along-beam velocities (B, C)
            [m/s], positive away from the vehicle.
        """
        s = self.settings
        pts, dirs = self.beam_geometry(own_xy, own_heading_rad)
        v = np.asarray(water_velocity.velocity(pts, t_s), dtype=float)
        nav_err = (
            rng.normal(0.0, s.nav_velocity_sigma_mps, size=2) if s.nav_velocity_sigma_mps else 0
        )
        along = np.einsum("bcj,bj->bc", v + nav_err, dirs)
        along = along + rng.normal(0.0, s.cell_noise_mps, size=along.shape)
        return pts, dirs, along

    def measure_mean_flow(
        self, points: np.ndarray, background_velocity: np.ndarray, rng: np.random.Generator
    ) -> tuple[np.ndarray, np.ndarray]:
        """The parameter sensor's mean-flow reading: the mean of the non-vortex water velocity
        ``background_velocity`` (n, 2) over the beam's cells ``points`` (n, 2), plus noise.

        Returns ``z`` (2,) [m/s] and its covariance (2, 2).
        """
        sd = float(self.settings.background_std_mps)
        z = np.asarray(background_velocity, float).reshape(-1, 2).mean(axis=0)
        z = z + rng.normal(0.0, sd, size=2)
        return z, np.eye(2) * max(sd * sd, 1e-12)


# --------------------------------------------------------------------------------------
# Navigation
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class NavigationSettings:
    """Own-ship navigation (INS/DVL class). Zero noise = perfect navigation (the default).

    Attributes:
        position_sigma_m: position noise per axis [m] (white, per call).
        velocity_sigma_mps: velocity noise per axis [m/s].
    """

    position_sigma_m: float = 0.0
    velocity_sigma_mps: float = 0.0

    def __post_init__(self) -> None:
        if self.position_sigma_m < 0 or self.velocity_sigma_mps < 0:
            raise ValueError(
                "navigation noise must be >= 0; got "
                f"{self.position_sigma_m}, {self.velocity_sigma_mps}"
            )


class Navigation:
    """The vehicle's own position and velocity as the onboard navigation reports them."""

    def __init__(self, settings: NavigationSettings, rng: np.random.Generator) -> None:
        if not isinstance(rng, np.random.Generator):
            raise ValueError(f"Navigation needs a numpy.random.Generator; got {type(rng).__name__}")
        self.settings = settings
        self.rng = rng

    def measure(self, true_xy: np.ndarray, true_v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """True position (2,) [m] and velocity (2,) [m/s] -> navigated (xy, v)."""
        xy = _check_xy("true_xy", true_xy)
        v = _check_xy("true_v", true_v)
        s = self.settings
        # Always draw, so switching noise on or off does not shift later draws of the stream.
        n = self.rng.normal(size=4)
        return xy + s.position_sigma_m * n[:2], v + s.velocity_sigma_mps * n[2:]
