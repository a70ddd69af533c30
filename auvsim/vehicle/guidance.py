"""Path following for the hull: LOS-family guidance, a rate-limited heading autopilot and a
speed loop (the "ideal path follower" the paper assumes, made real).

Geometry (ENU, yaw counter-clockwise from east). For the path segment through the
projection of the vehicle, at angle π_p, the cross-track error is

    y_e = -(x - x_k) sin π_p + (y - y_k) cos π_p        (positive: vehicle left of path)

Guidance laws (``GuidanceSettings.law``), Δ the lookahead [m]:

* ``"los"``:  ψ_d = π_p - atan(y_e/Δ). Leaves a steady offset in a cross current.
* ``"ilos"``: Børhaug, Pavlov & Pettersen (2008): ψ_d = π_p - atan((y_e + κ y_int)/Δ),
  ẏ_int = Δ y_e / (Δ² + (y_e + κ y_int)²).
* ``"alos"``: Fossen (2023, IEEE TCST 31(6)): ψ_d = π_p - β̂ - atan(y_e/Δ),
  β̂̇ = γ Δ y_e / sqrt(Δ² + y_e²).
* ``"clos"``: course LOS with crab compensation: the LOS law commands the course
  χ_d = π_p - atan(y_e/Δ) and the heading command is ψ_d = χ_d - β_c, with the crab angle
  β_c = χ - ψ measured from the velocity over ground (a DVL bottom-track / navigation
  solution), low-pass filtered.

**Default: ``"clos"``, chosen by measurement** (``benchmarks/bench_vehicle.py`` prints the
comparison, key ``guidance_laws``): on a straight path in a 0.3 m/s cross current and on a
lawnmower through a four-vortex field it has the smallest cross-track error, because it
cancels the current's drift as soon as it is measured instead of integrating the error
first (ILOS/ALOS need tens of seconds to build their integral and lag every change of the
current along a path through moving vortices). Measured (Δ = 15 m, 100 Hz physics):
steady max |y_e| in a 0.3 m/s cross current LOS 4.72 m, ILOS 0.15 m, ALOS 0.10 m,
course-LOS 0.0003 m; RMS |y_e| on a 4-lane lawnmower (25 m arcs) in four moving vortices
LOS 5.12 m, ILOS 2.87 m, ALOS 2.56 m, course-LOS 0.20 m. Its cost: it needs the velocity
over ground (DVL bottom lock or a navigation filter), which the simulator provides.

Heading reference: ψ_ref moves toward ψ_d at most at r_max = U/R_min (U the commanded
water speed, R_min = 15 m), so no commanded turn is tighter than R_min in still water.
Autopilot (cascade): r_cmd = clip(r_ref - k_ψ e_ψ, ±r_max) with e_ψ = ψ - ψ_ref, then
rudder δ = r_cmd/K + K_r (r_cmd - r) + K_ir ∫(r_cmd - r) (positive rudder turns
counter-clockwise), saturated at the rudder limit with conditional integration. Clipping
the total rate command (not only the reference) is what keeps the measured turning radius
at or above R_min: a PID on heading alone overshoots the rate cap by about 20 % after a
corner (measured 12.6 m radius). Speed: propeller
rpm = k_ff U_d + K_p,u (U_d - u_r) + K_i,u ∫(U_d - u_r), holding the water-relative surge
speed u_r.

The arithmetic of one control period is compiled (:mod:`auvsim.vehicle.guidance_kernels`), so the
hull's loop calls it without leaving compiled code; :class:`PathFollower` is its Python face.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from auvsim.vehicle import guidance_kernels as gk
from planner.settings import EvaluatorSettings, PlannerSettings

__all__ = ["GUIDANCE_LAWS", "GuidanceSettings", "PathFollower", "lawnmower_path", "wrap_angle"]

GUIDANCE_LAWS = ("los", "ilos", "alos", "clos")


def lawnmower_path(
    length_m: float = 200.0, spacing_m: float = 50.0, lanes: int = 4, ds_m: float = 1.0
) -> np.ndarray:
    """A survey lawnmower (n, 2) [m]: ``lanes`` lanes along +x/-x, ``spacing_m`` apart, joined
    by semicircles of radius ``spacing_m / 2``, sampled every ``ds_m``; starts at the origin.

    The standard test of a path follower: straight runs, 180° turns at a fixed radius (25 m
    by default, above R_min) and neighbouring lanes that must not capture the projection.
    """
    rad = spacing_m / 2
    pts = []
    for k in range(lanes):
        y = k * spacing_m
        xs = np.arange(0.0, length_m, ds_m)
        xs = xs if k % 2 == 0 else length_m - xs
        pts.append(np.stack((xs, np.full_like(xs, y)), -1))
        if k < lanes - 1:
            th = np.arange(0.0, math.pi, ds_m / rad)
            sx = 1.0 if k % 2 == 0 else -1.0
            cx = length_m if k % 2 == 0 else 0.0
            pts.append(np.stack((cx + sx * rad * np.sin(th), y + rad - rad * np.cos(th)), -1))
    return np.concatenate(pts)


def wrap_angle(a: float) -> float:
    """Angle wrapped to [-π, π) [rad]."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class GuidanceSettings:
    """Guidance, heading autopilot and speed loop settings (SI units, radians).

    Attributes:
        lookahead_m: LOS lookahead distance Δ [m] (10-20 m; LOS needs Δ >= 0.385 R_min).
        r_min_m: minimum turning radius R_min enforced by the yaw-rate cap U/R_min [m].
        speed_mps: commanded water-relative surge speed U_d [m/s].
        law: "los" | "ilos" | "alos" | "clos" (see the module docstring).
        ilos_kappa: ILOS integral gain κ [-].
        alos_gamma: ALOS adaptation gain γ [1/s... rad/(m s) scaled by Δ/sqrt(Δ²+y_e²)].
        crab_filter_s: time constant of the crab-angle low-pass for "clos" [s].
        crab_min_speed_mps: below this speed over ground the crab angle is held [m/s].
        heading_gain_per_s: heading loop gain, r_cmd = r_ref - k e_ψ [1/s].
        rate_kp, rate_ki: yaw-rate PI gains [rad/(rad/s), rad/rad].
        yaw_accel_max: slew limit of the yaw-rate command [rad/s²].
        nomoto_k_per_s: Nomoto gain K of the rudder feedforward r_cmd/K [1/s] (the hull's
            steady r/δ near the cap: 25° gives 0.062 rad/s, K ≈ 0.14-0.15 /s, measured).
        rudder_max_rad: rudder command limit [rad] (30°).
        rpm_per_mps: speed feedforward [rpm per m/s] (600 rpm -> 1.0 m/s, measured).
        speed_kp, speed_ki: speed loop gains [rpm/(m/s), rpm/m].
        rpm_max: shaft speed command limit [rpm].
        end_tolerance_m: path end is reached within this arc length of the end [m].
    """

    lookahead_m: float = 15.0
    r_min_m: float = PlannerSettings.r_min_m  # the hull's, that the planner's paths respect
    speed_mps: float = EvaluatorSettings.speed_mps  # the cruise speed the planner assumes
    law: str = "clos"
    ilos_kappa: float = 0.5
    alos_gamma: float = 0.002
    crab_filter_s: float = 2.0
    crab_min_speed_mps: float = 0.2
    heading_gain_per_s: float = 0.5
    rate_kp: float = 3.0
    rate_ki: float = 1.0
    yaw_accel_max: float = 0.03
    nomoto_k_per_s: float = 0.15
    rudder_max_rad: float = math.radians(30.0)
    rpm_per_mps: float = 600.0
    speed_kp: float = 800.0
    speed_ki: float = 150.0
    rpm_max: float = 1525.0
    end_tolerance_m: float = 1.0

    def __post_init__(self) -> None:
        if self.law not in GUIDANCE_LAWS:
            raise ValueError(f"guidance law must be one of {GUIDANCE_LAWS}; got {self.law!r}")
        for name in ("lookahead_m", "r_min_m", "speed_mps", "crab_filter_s", "rudder_max_rad"):
            if not getattr(self, name) > 0:
                raise ValueError(f"GuidanceSettings.{name} must be > 0; got {getattr(self, name)}")
        if self.lookahead_m < 0.385 * self.r_min_m:
            raise ValueError(
                f"lookahead_m={self.lookahead_m} is below 0.385 R_min = {0.385 * self.r_min_m:.2f}"
                " m: LOS would command turns tighter than R_min"
            )

    @classmethod
    def paper(cls) -> GuidanceSettings:
        """The testbed default: Δ = 15 m, R_min = 15 m, 1.0 m/s, course LOS."""
        return cls()

    @property
    def yaw_rate_max(self) -> float:
        """Yaw-rate cap r_max = U/R_min [rad/s]."""
        return self.speed_mps / self.r_min_m

    def kernel_vector(self) -> np.ndarray:
        """These settings as the compiled law's vector (``auvsim.vehicle.guidance_kernels.S_*``)."""
        v = np.zeros(gk.N_SETTINGS)
        v[gk.S_LAW] = GUIDANCE_LAWS.index(self.law)
        v[gk.S_LOOKAHEAD] = self.lookahead_m
        v[gk.S_WINDOW] = 3.0 * self.lookahead_m + 5.0
        v[gk.S_KAPPA] = self.ilos_kappa
        v[gk.S_GAMMA] = self.alos_gamma
        v[gk.S_CRAB_TAU] = self.crab_filter_s
        v[gk.S_CRAB_MIN_SPEED] = self.crab_min_speed_mps
        v[gk.S_HEADING_GAIN] = self.heading_gain_per_s
        v[gk.S_RATE_MAX] = self.yaw_rate_max
        v[gk.S_YAW_ACCEL_MAX] = self.yaw_accel_max
        v[gk.S_NOMOTO_K] = self.nomoto_k_per_s
        v[gk.S_RATE_KP] = self.rate_kp
        v[gk.S_RATE_KI] = self.rate_ki
        v[gk.S_RUDDER_MAX] = self.rudder_max_rad
        v[gk.S_RPM_PER_MPS] = self.rpm_per_mps
        v[gk.S_SPEED] = self.speed_mps
        v[gk.S_SPEED_KP] = self.speed_kp
        v[gk.S_SPEED_KI] = self.speed_ki
        v[gk.S_RPM_MAX] = self.rpm_max
        v[gk.S_END_TOLERANCE] = self.end_tolerance_m
        return v


def _state_slot(slot: int, doc: str, optional: bool = False) -> property:
    """An attribute of :class:`PathFollower` that is a view of one slot of its state vector."""

    def get(self):
        v = float(self.state[slot])
        return None if optional and math.isnan(v) else v

    def set(self, value) -> None:
        self.state[slot] = math.nan if value is None else value

    return property(get, set, doc=doc)


class PathFollower:
    """Follows a sampled path (n, 2) [m]: guidance + heading autopilot + speed loop.

    Call :meth:`update` once per control period with the navigation state; it returns the
    rudder and rpm commands and updates :attr:`cross_track_m`, :attr:`progress_m` (arc length
    of the projection along the path) and :attr:`done`. The arithmetic is compiled
    (:func:`auvsim.vehicle.guidance_kernels.follow_path`); the follower's state is the vector
    :attr:`state`, and the attributes below are views of it, so the hull's compiled loop
    and a Python caller share one follower.
    """

    cross_track_m = _state_slot(gk.G_YE, "Cross-track error y_e [m], positive left of the path.")
    progress_m = _state_slot(gk.G_PROGRESS, "Arc length of the projection along the path [m].")
    path_angle = _state_slot(gk.G_ANGLE, "Angle π_p of the segment of the projection [rad].")
    heading_ref = _state_slot(
        gk.G_HEADING_REF, "Heading reference ψ_ref [rad] (None: unset).", True
    )
    yaw_rate_ref = _state_slot(gk.G_RATE_REF, "Rate of the heading reference [rad/s].")
    yaw_rate_cmd = _state_slot(gk.G_RATE_CMD, "Slew-limited yaw-rate command [rad/s].")
    _y_int = _state_slot(gk.G_Y_INT, "ILOS cross-track integral [m].")
    _beta_hat = _state_slot(gk.G_BETA_HAT, "ALOS crab estimate [rad].")
    _crab = _state_slot(gk.G_CRAB, "Filtered crab angle of course LOS [rad].")
    _r_int = _state_slot(gk.G_R_INT, "Yaw-rate loop integral [rad].")
    _u_int = _state_slot(gk.G_U_INT, "Speed loop integral [m].")

    def __init__(self, path_xy: np.ndarray, settings: GuidanceSettings | None = None) -> None:
        path = np.asarray(path_xy, dtype=float)
        if path.ndim != 2 or path.shape[1] != 2 or path.shape[0] < 2:
            raise ValueError(f"path_xy must have shape (n >= 2, 2); got {path.shape}")
        if not np.all(np.isfinite(path)):
            raise ValueError("path_xy contains non-finite values")
        seg = np.diff(path, axis=0)
        length = np.hypot(seg[:, 0], seg[:, 1])
        keep = np.concatenate(([True], length > 1e-9))  # drop repeated samples
        path = np.ascontiguousarray(path[keep])
        if path.shape[0] < 2:
            raise ValueError("path_xy has fewer than two distinct points")
        self.settings = settings or GuidanceSettings()
        self.path = path
        self.table = gk.path_table(path)
        self.length_m = float(self.table[-1, gk.T_S])
        self.settings_vector = self.settings.kernel_vector()
        self.state = gk.new_state(float(self.table[0, gk.T_ANGLE]))
        self._cmd = np.zeros(2)

    @property
    def done(self) -> bool:
        """The projection is within ``end_tolerance_m`` of the path end."""
        return bool(self.state[gk.G_DONE])

    def continue_from(self, previous: PathFollower) -> None:
        """Take over the autopilot state of the follower of the previous path.

        Heading reference, commanded yaw rate, crab-angle estimate (``clos``/``alos``) and the
        rate and speed integrators carry over, so a path swapped in every few seconds (the
        Gymnasium environment's actions) does not restart the loops; the cross-track
        integral of ILOS belongs to the old path and starts from zero.
        """
        for slot in (gk.G_HEADING_REF, gk.G_RATE_REF, gk.G_RATE_CMD, gk.G_BETA_HAT, gk.G_CRAB,
                     gk.G_R_INT, gk.G_U_INT):  # fmt: skip
            self.state[slot] = previous.state[slot]

    def update(
        self,
        x: float,
        y: float,
        psi: float,
        r: float,
        u_r: float,
        vg_x: float,
        vg_y: float,
        dt: float,
    ) -> tuple[float, float]:
        """One control period.

        Args:
            x, y: position [m]; psi: heading [rad]; r: yaw rate [rad/s];
            u_r: water-relative surge speed [m/s] (speed log / DVL water track);
            vg_x, vg_y: velocity over ground [m/s] (for the crab angle); dt: period [s].

        Returns:
            (rudder command [rad], propeller command [rpm]).
        """
        cmd = self._cmd
        gk.follow_path(
            self.state, self.settings_vector, self.table, x, y, psi, r, u_r, vg_x, vg_y, dt, cmd
        )
        return float(cmd[0]), float(cmd[1])
