"""The TH-B050R stand-in hull: its 3-DOF parameters and its MuJoCo model.

:class:`HullParams` holds the parameters of the Fossen-style planar model (mass and added
mass of a prolate spheroid, drag, rudder and propeller; sources in
``models/th_b050r/README.md``), and :func:`load_physics` loads ``models/th_b050r/scene.xml``
with MuJoCo's own model-editing API (``mujoco.MjSpec``), writing the inertial and actuator
settings from the parameters so the MJCF and the Python model cannot disagree. The dynamics
that use them are in :mod:`auvsim.vehicle.hydro_kernels` and the simulator in
:mod:`auvsim.vehicle.simulator`.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, fields
from typing import Any, NamedTuple

import numpy as np

from auvsim.resources import models_dir
from auvsim.vehicle import hydro_kernels as hk

__all__ = [
    "MODEL_DIR", "NAMED_ELEMENTS", "HullParams", "HullPhysics", "lamb_added_mass", "load_physics",
]  # fmt: skip

#: The hull's MJCF folder (package data in a wheel, ``models/`` in a checkout).
MODEL_DIR = models_dir() / "th_b050r"

#: Every named MJCF element this module relies on, by kind (tests check they exist).
NAMED_ELEMENTS = {
    "body": ("hull",),
    "joint": ("surge_x", "sway_y", "yaw"),
    "actuator": ("rudder", "propeller"),
    "site": ("hull_centre", "nose", "rudder", "propeller", "dvl"),
    "sensor": ("hull_pos", "hull_vel", "hull_gyro", "rudder_angle"),
}


def lamb_added_mass(a: float, b: float, mass: float, iz: float) -> tuple[float, float, float]:
    """Added mass of a prolate spheroid (semi-axes a > b) from Lamb's k-factors.

    Returns (X_u̇, Y_v̇, N_ṙ) magnitudes [kg, kg, kg m²] = (k1 m, k2 m, k' Iz) with
    e = sqrt(1 - b²/a²), α0 = 2(1 - e²)/e³ (½ ln((1+e)/(1-e)) - e),
    β0 = 1/e² - (1 - e²)/(2e³) ln((1+e)/(1-e)), k1 = α0/(2 - α0), k2 = β0/(2 - β0),
    k' = e⁴(β0 - α0) / ((2 - e²)(2e² - (2 - e²)(β0 - α0))).
    """
    e = math.sqrt(1.0 - (b / a) ** 2)
    lg = math.log((1.0 + e) / (1.0 - e))
    alpha0 = 2.0 * (1.0 - e * e) / e**3 * (0.5 * lg - e)
    beta0 = 1.0 / e**2 - (1.0 - e * e) / (2.0 * e**3) * lg
    k1 = alpha0 / (2.0 - alpha0)
    k2 = beta0 / (2.0 - beta0)
    db = beta0 - alpha0
    kp = e**4 * db / ((2.0 - e * e) * (2.0 * e * e - (2.0 - e * e) * db))
    return k1 * mass, k2 * mass, kp * iz


@dataclass(frozen=True)
class HullParams:
    """Parameters of the 3-DOF hull model (SI units). Sources: ``models/th_b050r/README.md``.

    Attributes:
        rho: water density [kg/m³].
        length_m, diameter_m: hull length L and diameter D (spheroid a = L/2, b = D/2) [m].
        mass_kg: m = (4/3) π ρ a b² (neutrally buoyant) [kg].
        iz_kgm2: I_z = m (a² + b²)/5 [kg m²].
        added_mass: (X_u̇, Y_v̇, N_ṙ) magnitudes [kg, kg, kg m²] (Lamb's k-factors).
        cd_axial: axial drag coefficient on the frontal area π b² [-].
        cd_crossflow: 2-D cross-flow drag coefficient of the circular section (Hoerner) [-].
        n_strips: strips for the cross-flow integral over the hull length [-].
        t_surge_s, t_sway_s, t_yaw_s: linear-damping time constants, D_lin = M_ii / T [s].
        lin_damping_fade_spm: surge/sway linear damping scaled by exp(-fade U_r) [s/m].
        rudder_area_m2: total rudder area (two fins) [m²]; rudder_cl: CL_δ [1/rad].
        rudder_x_m: rudder position on the body x axis [m].
        rudder_max_rad: rudder limit [rad]; rudder_tau_s: rudder servo time constant [s].
        prop_diameter_m, thrust_deduction, wake_fraction: propeller geometry and hull
            interaction [m, -, -].
        kt0, kq0, kt_max, kq_max, j_max: Wageningen B-series fit (thrust/torque
            coefficients at J = 0 and at J_max) [-].
        rpm_max: shaft-speed limit [rpm]; rpm_tau_s: shaft-speed time constant [s].
        munk_moment: keep the destabilising Munk moment (False as in Fossen's REMUS).
        max_speed_mps, max_yaw_rate: divergence bounds [m/s, rad/s].
    """

    rho: float = 1026.0
    length_m: float = 1.6
    diameter_m: float = 0.19
    mass_kg: float = 31.03
    iz_kgm2: float = 4.028
    added_mass: tuple[float, float, float] = (0.839, 29.438, 3.426)
    cd_axial: float = 0.42
    cd_crossflow: float = 1.198
    n_strips: int = 20
    t_surge_s: float = 20.0
    t_sway_s: float = 20.0
    t_yaw_s: float = 1.0
    lin_damping_fade_spm: float = 3.0
    rudder_area_m2: float = 2 * 0.00665
    rudder_cl: float = 0.5
    rudder_x_m: float = -0.8
    rudder_max_rad: float = math.radians(30.0)
    rudder_tau_s: float = 0.1
    prop_diameter_m: float = 0.14
    thrust_deduction: float = 0.1
    wake_fraction: float = 0.056
    kt0: float = 0.4566
    kq0: float = 0.0700
    kt_max: float = 0.1798
    kq_max: float = 0.0312
    j_max: float = 0.6632
    rpm_max: float = 1525.0
    rpm_tau_s: float = 1.0
    munk_moment: bool = False
    max_speed_mps: float = 20.0
    max_yaw_rate: float = 10.0

    def __post_init__(self) -> None:
        for f in fields(self):
            val = getattr(self, f.name)
            if f.name in ("added_mass", "munk_moment"):
                continue
            if not (isinstance(val, (int, float)) and math.isfinite(val)):
                raise ValueError(f"HullParams.{f.name} must be a finite number; got {val!r}")
        positive = (
            "rho length_m diameter_m mass_kg iz_kgm2 t_surge_s t_sway_s t_yaw_s rudder_tau_s "
            "prop_diameter_m rpm_tau_s j_max n_strips rudder_max_rad rpm_max"
        ).split()
        for name in positive:
            if getattr(self, name) <= 0:
                raise ValueError(f"HullParams.{name} must be > 0; got {getattr(self, name)}")
        if len(self.added_mass) != 3 or min(self.added_mass) < 0:
            raise ValueError(f"HullParams.added_mass must be 3 values >= 0; got {self.added_mass}")

    @classmethod
    def remus100(cls) -> HullParams:
        """REMUS-100-class stand-in for the TH-B050R (Fossen's PythonVehicleSimulator)."""
        a, b, rho = 0.8, 0.095, 1026.0
        m = 4.0 / 3.0 * math.pi * rho * a * b * b
        iz = m * (a * a + b * b) / 5.0
        return cls(
            rho=rho,
            length_m=2 * a,
            diameter_m=2 * b,
            mass_kg=m,
            iz_kgm2=iz,
            added_mass=lamb_added_mass(a, b, m, iz),
        )

    @property
    def mass_matrix(self) -> np.ndarray:
        """diag(M_RB + M_A) for (surge, sway, yaw) [kg, kg, kg m²], shape (3,)."""
        xa, ya, na = self.added_mass
        return np.array([self.mass_kg + xa, self.mass_kg + ya, self.iz_kgm2 + na])

    def kernel_vector(self) -> np.ndarray:
        """The flat parameter vector of :mod:`auvsim.vehicle.hydro_kernels` (N_KERNEL_PARAMS,)."""
        mm = self.mass_matrix
        b = 0.5 * self.diameter_m
        p = np.zeros(hk.N_KERNEL_PARAMS)
        p[hk.P_RHO] = self.rho
        p[hk.P_M11], p[hk.P_M22], p[hk.P_M33] = mm
        p[hk.P_XUU] = 0.5 * self.rho * math.pi * b * b * self.cd_axial
        p[hk.P_D11] = mm[0] / self.t_surge_s
        p[hk.P_D22] = mm[1] / self.t_sway_s
        p[hk.P_D33] = mm[2] / self.t_yaw_s
        p[hk.P_FADE] = self.lin_damping_fade_spm
        p[hk.P_CF] = 0.5 * self.rho * self.diameter_m * self.cd_crossflow
        p[hk.P_L] = self.length_m
        p[hk.P_NSTRIP] = self.n_strips
        p[hk.P_RUD] = 0.5 * self.rho * self.rudder_area_m2 * self.rudder_cl
        p[hk.P_XR] = self.rudder_x_m
        p[hk.P_DPROP] = self.prop_diameter_m
        p[hk.P_TDED] = self.thrust_deduction
        p[hk.P_WAKE] = self.wake_fraction
        p[hk.P_KT0] = self.kt0
        p[hk.P_KQ0] = self.kq0
        p[hk.P_KTMAX] = self.kt_max
        p[hk.P_KQMAX] = self.kq_max
        p[hk.P_JMAX] = self.j_max
        p[hk.P_MUNK] = 1.0 if self.munk_moment else 0.0
        p[hk.P_TAU_RUD] = self.rudder_tau_s
        p[hk.P_TAU_RPM] = self.rpm_tau_s
        return p


class HullPhysics(NamedTuple):
    """The compiled hull scene: MuJoCo's model and its data (``mujoco.MjModel``, ``MjData``)."""

    model: Any
    data: Any


def load_physics(params: HullParams | None = None, physics_dt_s: float = 0.01) -> HullPhysics:
    """Load ``scene.xml``, write the parameters into it, compile -> :class:`HullPhysics`.

    The MJCF inertial and actuator settings are overwritten from ``params`` (so the XML and
    the Python model cannot disagree) and the timestep set to ``physics_dt_s``. The edits go
    through ``mujoco.MjSpec`` (MuJoCo >= 3.2) rather than dm_control's ``mjcf``: the same
    edits, but loading takes about 3 ms instead of about 0.1 s, and dm_control's import
    (about 0.2 s, with a GL-backend probe) leaves the main job's start-up.
    """
    import mujoco

    params = params or HullParams.remus100()
    spec = mujoco.MjSpec.from_file(os.fspath(MODEL_DIR / "scene.xml"))
    spec.option.timestep = physics_dt_s
    a = 0.5 * params.length_m
    b = 0.5 * params.diameter_m
    ixx = 0.4 * params.mass_kg * b * b
    hull = spec.body("hull")
    hull.mass = params.mass_kg
    hull.inertia = [ixx, params.iz_kgm2, params.iz_kgm2]
    spec.geom("hull_shell").size = [a, b, b]
    for name, tau, limit in (
        ("rudder", params.rudder_tau_s, params.rudder_max_rad),
        ("propeller", params.rpm_tau_s, params.rpm_max),
    ):
        act = spec.actuator(name)
        dynprm = np.array(act.dynprm)
        dynprm[0] = tau  # filterexact: the first dynamics parameter is the time constant
        act.dynprm = dynprm
        act.ctrlrange = act.actrange = [-limit, limit]
    model = spec.compile()
    return HullPhysics(model, mujoco.MjData(model))
