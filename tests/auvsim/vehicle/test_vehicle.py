"""Acceptance tests of issue 3: the MuJoCo hull in a current (figures asserted, not timed)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvsim.vehicle import hydro_kernels as hk
from auvsim.vehicle.guidance import GuidanceSettings, lawnmower_path
from auvsim.vehicle.simulator import (
    HullParams,
    SimulationDiverged,
    Trajectory,
    VehicleSimulator,
    fly_path,
    lamb_added_mass,
)
from planner.currents.fields import MovingVortexField, SumCurrent, UniformCurrent, ZeroCurrent


def straight(length=400.0, angle=0.0, n=401):
    s = np.linspace(0.0, length, n)
    return np.stack((s * math.cos(angle), s * math.sin(angle)), axis=-1)


def lawnmower(length=200.0, spacing=50.0, lanes=4, ds=1.0):
    """Lanes along x joined by semicircles of radius spacing/2 (25 m)."""
    return lawnmower_path(length, spacing, lanes, ds)


def four_vortices():
    st = np.array(
        [
            [40, 60, 0.05, 0.02, 120, 30],
            [160, 20, -0.04, 0.03, -100, 25],
            [100, 140, 0.02, -0.05, 90, 35],
            [220, 100, -0.03, 0.0, -110, 30],
        ],
        float,
    )
    return MovingVortexField.constant_velocity(st, 0.0)


def track_radius(tr: Trajectory) -> np.ndarray:
    """Radius of curvature of the ground track |V_g| / |χ̇| [m] per row."""
    speed = np.hypot(tr.vg[:, 0], tr.vg[:, 1])
    chi = np.unwrap(np.arctan2(tr.vg[:, 1], tr.vg[:, 0]))
    return speed / np.maximum(np.abs(np.gradient(chi, tr.t_s)), 1e-12)


# -- parameters ------------------------------------------------------------------------------
def test_remus_preset_matches_published_values():
    p = HullParams.remus100()
    assert p.mass_kg == pytest.approx(31.03, abs=0.01)
    assert p.iz_kgm2 == pytest.approx(4.028, abs=0.001)
    np.testing.assert_allclose(p.added_mass, (0.839, 29.438, 3.426), atol=2e-3)
    np.testing.assert_allclose(p.mass_matrix, (31.868, 60.467, 7.454), atol=2e-3)
    kv = p.kernel_vector()
    assert kv[hk.P_XUU] == pytest.approx(6.108, abs=0.01)  # axial drag at 1 m/s [N]
    assert kv[hk.P_CF] * p.length_m == pytest.approx(186.8, abs=0.5)  # sideways at 1 m/s [N]


def test_lamb_added_mass_sphere_limit():
    # A nearly spherical spheroid: k1 = k2 -> 1/2 (added mass = half the displaced mass).
    m = 1.0
    xa, ya, _ = lamb_added_mass(1.0, 0.999, m, 1.0)
    assert xa == pytest.approx(0.5, abs=2e-3) and ya == pytest.approx(0.5, abs=2e-3)


def test_bad_params_raise():
    with pytest.raises(ValueError, match="mass_kg"):
        HullParams(mass_kg=-1.0)
    with pytest.raises(ValueError, match="force_hold"):
        VehicleSimulator(ZeroCurrent(), (0, 0), 0.0, force_hold="nope")
    with pytest.raises(ValueError, match="multiple"):
        VehicleSimulator(ZeroCurrent(), (0, 0), 0.0, control_dt_s=0.105)
    with pytest.raises(ValueError, match="set_path"):
        VehicleSimulator(ZeroCurrent(), (0, 0), 0.0).advance(1.0)


# -- the coupling ----------------------------------------------------------------------------
def test_compensated_effort_gives_added_mass_acceleration():
    """MuJoCo's qacc equals the Fossen acceleration with M = M_RB + M_A (hand computed)."""
    sim = VehicleSimulator(ZeroCurrent(), (0, 0), 0.0, force_hold="per_step")
    sim.data.act[:] = (0.0, 0.0)  # coasting at 1 m/s, no thrust
    p = sim._p
    aux = np.zeros(hk.N_AUX)
    hk.step_force(sim._qpos, sim._qvel, sim._act, 0, 0.01, sim._cur.kind, sim._cur.nodes,
                  sim._cur.uniform, sim._cur.taylor, p, sim._mdiag, sim._qfrc, aux)  # fmt: skip
    import mujoco

    mujoco.mj_step(sim.model, sim.data)
    x_drag = 0.5 * 1026 * math.pi * 0.095**2 * 0.42 + 31.868 / 20.0 * math.exp(-3.0)
    assert sim.data.qacc[0] == pytest.approx(-x_drag / 31.868, rel=1e-4)
    assert sim.data.qacc[1] == pytest.approx(0.0, abs=1e-12)


def test_per_step_and_interval_mean_forces_agree():
    kw = dict(guidance=GuidanceSettings(), max_time_s=120.0)
    a = fly_path(lawnmower(), four_vortices(), force_hold="per_step", **kw)
    b = fly_path(lawnmower(), four_vortices(), force_hold="interval_mean", **kw)
    assert len(a) == len(b) == 1200
    assert np.max(np.hypot(a.x - b.x, a.y - b.y)) < 0.01  # [m]
    assert np.max(np.abs(a.energy_j - b.energy_j)) < 1e-6 * a.energy_j[-1] + 1e-9


# -- acceptance figures ----------------------------------------------------------------------
def test_cruise_600_rpm_gives_one_metre_per_second():
    sim = VehicleSimulator(ZeroCurrent(), (0, 0), 0.0)
    tr = sim.advance_open_loop(120.0, 0.0, 600.0)
    assert tr.u_r[-1] == pytest.approx(1.00, abs=0.02)
    assert tr.u_r[-1] == pytest.approx(1.001, abs=0.002)  # measured figure
    # Shaft power at cruise ~10.6 W: energy slope [J/s].
    assert (tr.energy_j[-1] - tr.energy_j[-101]) / 10.0 == pytest.approx(10.58, abs=0.1)


def test_speed_loop_holds_one_metre_per_second():
    tr = fly_path(straight(), ZeroCurrent(), start_speed_mps=0.0)
    steady = tr.u_r[tr.t_s > 100.0]
    assert np.all(np.abs(steady - 1.00) < 0.02)
    assert abs(steady.mean() - 1.0) < 0.002


def test_full_rudder_turning_radius():
    """30° rudder at 600 rpm: within 10 % of the documented 14.3 m (6-DOF REMUS model)."""
    sim = VehicleSimulator(ZeroCurrent(), (0, 0), 0.0)
    tr = sim.advance_open_loop(200.0, math.radians(30.0), 600.0)
    k = tr.t_s > 100.0
    radius = np.hypot(tr.vg[k, 0], tr.vg[k, 1]).mean() / tr.r[k].mean()
    assert abs(radius - 14.3) / 14.3 < 0.10
    assert radius == pytest.approx(13.53, abs=0.05)  # this model's documented value
    # 15° -> 22.7 m (6-DOF: 23.9 m): the radius grows as the rudder angle falls.
    sim = VehicleSimulator(ZeroCurrent(), (0, 0), 0.0)
    tr = sim.advance_open_loop(200.0, math.radians(15.0), 600.0)
    k = tr.t_s > 100.0
    r15 = np.hypot(tr.vg[k, 0], tr.vg[k, 1]).mean() / tr.r[k].mean()
    assert abs(r15 - 23.9) / 23.9 < 0.10


@pytest.mark.parametrize("turn", ["corner_90", "u_turn"])
def test_yaw_rate_cap_keeps_radius_above_r_min(turn):
    lead = straight(60.0, n=61)
    if turn == "corner_90":
        tail = np.stack((np.full(80, 60.0), np.linspace(0, 80, 81)[1:]), -1)
    else:
        tail = np.stack((np.linspace(60, -100, 161)[1:], np.full(160, 5.0)), -1)
    tr = fly_path(np.concatenate((lead, tail)), ZeroCurrent())
    assert tr.reached_end
    assert track_radius(tr).min() >= 14.0
    # The steady turn sits at the cap: r = U/R_min.
    assert np.max(np.abs(tr.r)) > 0.9 / 15.0


def test_passive_hull_drifts_with_the_current():
    c = np.array([0.3, 0.1])
    sim = VehicleSimulator(
        UniformCurrent(tuple(c)), (0, 0), 0.3, start_speed_mps=0.0, start_ground_velocity=(0, 0)
    )
    tr = sim.advance_open_loop(400.0, 0.0, 0.0)
    err = np.hypot(*(tr.vg[-1] - c)) / np.hypot(*c)
    assert err < 0.02
    assert tr.energy_j[-1] == 0.0


def test_cross_current_straight_path():
    tr = fly_path(straight(), UniformCurrent((0.0, 0.3)))
    k = tr.t_s > 200.0
    assert np.max(np.abs(tr.cross_track_m[k])) < 0.5
    sog = np.hypot(tr.vg[k, 0], tr.vg[k, 1]).mean()
    expected = math.sqrt(1.0 - 0.3**2) + 0.0  # sqrt(V_a² - c_n²) + c_t
    assert abs(sog - expected) / expected < 0.03
    # Along-track current adds: 45° path, current (0.3, 0): c_t = c_n = 0.212.
    tr = fly_path(straight(angle=math.pi / 4), UniformCurrent((0.3, 0.0)))
    k = tr.t_s > 200.0
    ct = cn = 0.3 / math.sqrt(2)
    sog = np.hypot(tr.vg[k, 0], tr.vg[k, 1]).mean()
    expected = math.sqrt(1.0 - cn**2) + ct
    assert abs(sog - expected) / expected < 0.03
    assert np.max(np.abs(tr.cross_track_m[k])) < 0.5


def test_lawnmower_in_moving_vortices():
    tr = fly_path(lawnmower(), four_vortices())
    assert tr.reached_end
    rms = math.sqrt(np.mean(tr.cross_track_m**2))
    assert rms < 1.5
    assert tr.progress_m[-1] > lawnmower().shape[0] - 5.0
    assert np.max(np.hypot(tr.current[:, 0], tr.current[:, 1])) > 0.1  # the field mattered


def test_current_at_hull_is_the_fields_velocity():
    field = four_vortices()
    tr = fly_path(lawnmower(), field, max_time_s=100.0)
    ref = field.velocity(tr.xy, tr.t_s)
    np.testing.assert_allclose(tr.current, ref, atol=1e-10)


def test_same_inputs_bit_identical():
    a = fly_path(lawnmower(), four_vortices(), max_time_s=200.0)
    b = fly_path(lawnmower(), four_vortices(), max_time_s=200.0)
    for name in Trajectory._ARRAYS:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


def test_chunked_advance_equals_one_advance():
    path = lawnmower()
    one = VehicleSimulator(four_vortices(), path[0], 0.0)
    one.set_path(path)
    full = one.advance(60.0)
    two = VehicleSimulator(four_vortices(), path[0], 0.0)
    two.set_path(path)
    parts = Trajectory.concatenate([two.advance(2.5) for _ in range(24)])
    assert len(parts) == len(full) == 600
    assert np.array_equal(parts.xy, full.xy) and np.array_equal(parts.energy_j, full.energy_j)
    assert two.t_s == pytest.approx(60.0) and two.energy_j == full.energy_j[-1]


def test_set_path_resets_progress_and_stops_at_end():
    sim = VehicleSimulator(ZeroCurrent(), (0, 0), 0.0)
    sim.set_path(straight(50.0, n=51))
    tr = sim.advance(200.0)
    assert tr.reached_end and sim.path_done
    assert tr.t_s[-1] < 60.0  # stopped early, ~49 s of flight
    sim.set_path(np.array([sim.position, sim.position + (0.0, 40.0)]))
    assert not sim.path_done and sim.progress_m == 0.0
    tr2 = sim.advance(120.0)
    assert tr2.reached_end and sim.position[1] > 35.0


def test_generic_field_fallback_matches_native_vortex_kernel():
    class Opaque:  # a CurrentField the adapter does not recognise
        def __init__(self, f):
            self.f = f

        def velocity(self, xy, t_s=0.0):
            return self.f.velocity(xy, t_s)

    field = four_vortices()
    a = fly_path(lawnmower(), field, max_time_s=150.0)
    b = fly_path(lawnmower(), Opaque(field), max_time_s=150.0)
    assert np.max(np.hypot(a.x - b.x, a.y - b.y)) < 0.05
    c = fly_path(lawnmower(), SumCurrent((field, UniformCurrent((0.0, 0.0)))), max_time_s=150.0)
    assert np.array_equal(a.xy, c.xy)


def test_vortex_kernel_gradient_and_time_derivative():
    field = four_vortices()
    t0, dt = 37.0, 0.01
    offs = dt * np.arange(11)
    from auvsim.vehicle.current_adapter import CurrentAdapter as _CurrentAdapter

    ad = _CurrentAdapter(field)
    ad.prepare(t0, offs)
    out = np.zeros(8)
    x, y = 55.0, 70.0
    hk.current_at(x, y, 3, 0.0, dt, ad.kind, ad.nodes, ad.uniform, ad.taylor, out)
    t = t0 + 3 * dt
    np.testing.assert_allclose(out[:2], field.velocity(np.array([x, y]), t), atol=1e-12)
    h = 1e-4
    gx = (field.velocity(np.array([x + h, y]), t) - field.velocity(np.array([x - h, y]), t)) / 2 / h
    gy = (field.velocity(np.array([x, y + h]), t) - field.velocity(np.array([x, y - h]), t)) / 2 / h
    gt = field.velocity(np.array([x, y]), t + 1e-3) - field.velocity(np.array([x, y]), t - 1e-3)
    np.testing.assert_allclose(out[[2, 4]], gx, atol=1e-8)
    np.testing.assert_allclose(out[[3, 5]], gy, atol=1e-8)
    np.testing.assert_allclose(out[6:8], gt / 2e-3, atol=1e-8)


def test_nan_current_raises_simulation_diverged():
    class Broken:
        def velocity(self, xy, t_s=0.0):
            t = np.broadcast_to(np.asarray(t_s, float), np.shape(xy)[:-1])
            return np.where((t > 5.0)[..., None], np.nan, np.zeros(np.shape(xy)))

    sim = VehicleSimulator(Broken(), (0, 0), 0.0)
    sim.set_path(straight())
    with pytest.raises(SimulationDiverged, match="diverged"):
        sim.advance(20.0)
