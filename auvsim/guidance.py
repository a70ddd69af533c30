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
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from auvsim.hydro_kernels import project_on_path

__all__ = ["GUIDANCE_LAWS", "GuidanceSettings", "PathFollower", "wrap_angle"]

GUIDANCE_LAWS = ("los", "ilos", "alos", "clos")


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
    r_min_m: float = 15.0
    speed_mps: float = 1.0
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


class PathFollower:
    """Follows a sampled path (n, 2) [m]: guidance + heading autopilot + speed loop.

    Call :meth:`update` once per control period with the navigation state; it returns the
    rudder and rpm commands and updates :attr:`cross_track_m`, :attr:`progress_m` (arc length
    of the projection along the path) and :attr:`done`.
    """

    def __init__(self, path_xy: np.ndarray, settings: GuidanceSettings | None = None) -> None:
        path = np.asarray(path_xy, dtype=float)
        if path.ndim != 2 or path.shape[1] != 2 or path.shape[0] < 2:
            raise ValueError(f"path_xy must have shape (n >= 2, 2); got {path.shape}")
        if not np.all(np.isfinite(path)):
            raise ValueError("path_xy contains non-finite values")
        seg = np.diff(path, axis=0)
        length = np.hypot(seg[:, 0], seg[:, 1])
        keep = np.concatenate(([True], length > 1e-9))  # drop repeated samples
        path = path[keep]
        if path.shape[0] < 2:
            raise ValueError("path_xy has fewer than two distinct points")
        self.settings = settings or GuidanceSettings()
        self.path = path
        self._seg = np.diff(path, axis=0)
        self._len = np.hypot(self._seg[:, 0], self._seg[:, 1])
        self._angle = np.arctan2(self._seg[:, 1], self._seg[:, 0])
        self._s = np.concatenate(([0.0], np.cumsum(self._len)))
        self.length_m = float(self._s[-1])
        self._i = 0
        self._proj = np.zeros(3)
        self.cross_track_m = 0.0
        self.progress_m = 0.0
        self.path_angle = float(self._angle[0])
        self.done = False
        self.heading_ref: float | None = None
        self.yaw_rate_ref = 0.0
        self._y_int = 0.0
        self._beta_hat = 0.0
        self._crab = 0.0
        self._r_int = 0.0
        self.yaw_rate_cmd = 0.0
        self._u_int = 0.0

    def continue_from(self, previous: PathFollower) -> None:
        """Take over the autopilot state of the follower of the previous path.

        Heading reference, commanded yaw rate, crab-angle estimate (``clos``/``alos``) and the
        rate and speed integrators carry over, so a path swapped in every few seconds (the
        Gymnasium environment's actions) does not restart the loops; the cross-track
        integral of ILOS belongs to the old path and starts from zero.
        """
        self.heading_ref = previous.heading_ref
        self.yaw_rate_ref = previous.yaw_rate_ref
        self.yaw_rate_cmd = previous.yaw_rate_cmd
        self._beta_hat = previous._beta_hat
        self._crab = previous._crab
        self._r_int = previous._r_int
        self._u_int = previous._u_int

    # -- geometry -------------------------------------------------------------------------
    def _project(self, x: float, y: float) -> None:
        """Nearest point on the path in a window ahead of the last segment (keeps progress
        monotone and stops a lawnmower's neighbouring lane from capturing the projection)."""
        s_now = self._s[self._i]
        hi = int(np.searchsorted(self._s, s_now + 3.0 * self.settings.lookahead_m + 5.0))
        lo = max(self._i - 1, 0)
        hi = min(max(hi, self._i + 2), self._seg.shape[0])
        out = self._proj
        project_on_path(self.path, self._seg, self._len, lo, hi, x, y, out)
        i = int(out[0])
        self._i = i
        self.path_angle = float(self._angle[i])
        self.cross_track_m = float(out[2])
        self.progress_m = float(self._s[i] + out[1] * self._len[i])
        if self.progress_m >= self.length_m - self.settings.end_tolerance_m:
            self.done = True

    # -- control --------------------------------------------------------------------------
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
        st = self.settings
        self._project(x, y)
        ye = self.cross_track_m
        delta_l = st.lookahead_m
        pi_p = self.path_angle
        if st.law == "los":
            psi_d = pi_p - math.atan(ye / delta_l)
        elif st.law == "ilos":
            e = ye + st.ilos_kappa * self._y_int
            psi_d = pi_p - math.atan(e / delta_l)
            self._y_int += dt * delta_l * ye / (delta_l * delta_l + e * e)
        elif st.law == "alos":
            psi_d = pi_p - self._beta_hat - math.atan(ye / delta_l)
            self._beta_hat += dt * st.alos_gamma * delta_l * ye / math.hypot(delta_l, ye)
        else:  # "clos"
            if math.hypot(vg_x, vg_y) > st.crab_min_speed_mps:
                crab = wrap_angle(math.atan2(vg_y, vg_x) - psi)
                self._crab += (1.0 - math.exp(-dt / st.crab_filter_s)) * wrap_angle(
                    crab - self._crab
                )
            psi_d = pi_p - math.atan(ye / delta_l) - self._crab

        # Rate-limited heading reference (the R_min cap).
        if self.heading_ref is None:
            self.heading_ref = psi
        r_max = st.yaw_rate_max
        step = min(max(wrap_angle(psi_d - self.heading_ref), -r_max * dt), r_max * dt)
        self.heading_ref = self.heading_ref + step
        self.yaw_rate_ref = step / dt

        # Heading autopilot, a cascade: the heading loop asks for a yaw rate that is clipped to
        # the cap (so corrections never command a turn tighter than R_min either), and a PI
        # yaw-rate loop with a Nomoto feedforward turns it into rudder.
        e_psi = wrap_angle(psi - self.heading_ref)
        r_cmd = min(max(self.yaw_rate_ref - st.heading_gain_per_s * e_psi, -r_max), r_max)
        # Slew-limit the rate command: the hull's first response to rudder is a fast yaw
        # before the sway drift builds up, so a rate step overshoots the cap.
        a = st.yaw_accel_max * dt
        r_cmd = min(max(r_cmd, self.yaw_rate_cmd - a), self.yaw_rate_cmd + a)
        self.yaw_rate_cmd = r_cmd
        e_r = r_cmd - r
        rud = r_cmd / st.nomoto_k_per_s + st.rate_kp * e_r + st.rate_ki * self._r_int
        if abs(rud) < st.rudder_max_rad:  # conditional integration = anti-windup
            self._r_int += e_r * dt
        rud = min(max(rud, -st.rudder_max_rad), st.rudder_max_rad)

        # Speed loop on the water-relative surge speed.
        e_u = st.speed_mps - u_r
        rpm = st.rpm_per_mps * st.speed_mps + st.speed_kp * e_u + st.speed_ki * self._u_int
        if abs(rpm) < st.rpm_max:
            self._u_int += e_u * dt
        rpm = min(max(rpm, -st.rpm_max), st.rpm_max)
        return rud, rpm
