"""Tests of planner.optimal: Zermelo closed forms and the level-set minimum-time reference.

Worked values from ``docs/architecture.md`` ("The minimum-time reference"): uniform current c = (0.5, -0.3),
F = 1, (50, 50) -> (450, 400): T = 525.948 s; linear shear u = 0.0015 y: T = 431.739 s.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.spatial import cKDTree

from planner.currents.fields import GriddedCurrent, MovingVortexField, UniformCurrent, ZeroCurrent
from planner.optimal import (
    minimum_time_level_set,
    tangent_arc_tangent_length,
    zermelo_linear_shear,
    zermelo_uniform_heading,
    zermelo_uniform_time,
)

START = (50.0, 50.0)
GOAL = (450.0, 400.0)
BOX = ((0.0, 0.0), (500.0, 500.0))
SHEAR = 0.0015


def shear_field(s: float = SHEAR) -> GriddedCurrent:
    """u = s y, v = 0 on the 500 m box; bilinear interpolation of a linear field is exact."""
    return GriddedCurrent(
        np.array([0.0, 500.0]),
        np.array([0.0, 500.0]),
        np.array([0.0]),
        np.array([[0.0, 0.0], [s * 500.0, s * 500.0]]),
        np.zeros((2, 2)),
    )


# ------------------------------------------------------------------------ closed forms
def test_uniform_worked_value():
    assert zermelo_uniform_time(START, GOAL, (0.5, -0.3), 1.0) == pytest.approx(525.948, abs=1e-3)


def test_uniform_heading_reaches_goal():
    c = np.array([0.5, -0.3])
    t = zermelo_uniform_time(START, GOAL, c, 1.0)
    th = zermelo_uniform_heading(START, GOAL, c, 1.0)
    end = np.asarray(START) + t * (c + np.array([np.cos(th), np.sin(th)]))
    np.testing.assert_allclose(end, GOAL, atol=1e-9)


def test_uniform_special_cases():
    d = np.hypot(400.0, 350.0)
    assert zermelo_uniform_time(START, GOAL, (0.0, 0.0), 2.0) == pytest.approx(d / 2.0, rel=1e-12)
    # A head-on current of 0.5 m/s at F = 1: ground speed 0.5.
    u = -np.array([400.0, 350.0]) / d * 0.5
    assert zermelo_uniform_time(START, GOAL, u, 1.0) == pytest.approx(d / 0.5, rel=1e-12)
    # A current faster than the vehicle: a goal downstream is reachable, upstream is not.
    assert zermelo_uniform_time((0, 0), (100, 0), (2.0, 0.0), 1.0) == pytest.approx(100 / 3.0)
    assert zermelo_uniform_time((0, 0), (-100, 0), (2.0, 0.0), 1.0) == np.inf
    assert zermelo_uniform_time(START, START, (0.3, 0.0), 1.0) == 0.0
    with pytest.raises(ValueError, match="speed"):
        zermelo_uniform_time(START, GOAL, (0, 0), 0.0)


def test_shear_worked_value_and_ode():
    t, th0, thf, path = zermelo_linear_shear(START, GOAL, SHEAR, 1.0)
    assert t == pytest.approx(431.739, abs=1e-3)

    # Independent check: integrate the kinematics with Zermelo's law tan θ = tan θ0 - s t.
    def rhs(tt, z):
        th = np.arctan(np.tan(th0) - SHEAR * tt)
        return [np.cos(th) + SHEAR * z[1], np.sin(th)]

    times = np.linspace(0.0, t, path.shape[0])
    sol = solve_ivp(rhs, (0.0, t), START, t_eval=times, rtol=1e-11, atol=1e-9)
    np.testing.assert_allclose(sol.y[:, -1], GOAL, atol=1e-4)
    np.testing.assert_allclose(sol.y.T, path, atol=1e-4)
    assert np.tan(thf) == pytest.approx(np.tan(th0) - SHEAR * t, rel=1e-9)


def test_shear_mirror_and_small_shear_limit():
    # Mirroring x about x = 250 flips the sign of u = s y: same time, westward branch.
    t_w, th0, _, path = zermelo_linear_shear((450.0, 50.0), (50.0, 400.0), -SHEAR, 1.0)
    assert t_w == pytest.approx(431.739, abs=1e-3)
    assert np.cos(th0) < 0
    np.testing.assert_allclose(path[-1], (50.0, 400.0))
    # A vanishing shear tends to the straight line in still water.
    t_small = zermelo_linear_shear(START, GOAL, 1e-7, 1.0).time_s
    assert t_small == pytest.approx(np.hypot(400.0, 350.0), abs=0.05)


def test_tangent_arc_tangent_hand_value():
    # (-10, 0) -> (10, 0) around the disk R = 5 at the origin: two tangents of sqrt(75)
    # and an arc of π - 2·acos(1/2) = π/3.
    expected = 2 * np.sqrt(75.0) + 5.0 * np.pi / 3.0
    assert tangent_arc_tangent_length((-10, 0), (10, 0), (0, 0), 5.0) == pytest.approx(expected)
    assert tangent_arc_tangent_length((-10, 0), (10, 0), (0, 8), 5.0) == pytest.approx(20.0)


# ------------------------------------------------------------------------ import hygiene
def test_import_does_not_load_jax():
    code = "import sys, planner.optimal; print('jax' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_missing_oracle_extra_message(monkeypatch):
    monkeypatch.setitem(sys.modules, "hj_reachability", None)  # import -> ImportError
    with pytest.raises(ImportError, match=r'pip install -e "\.\[oracle\]"'):
        minimum_time_level_set(ZeroCurrent(), START, GOAL, 1.0, BOX, t_max_s=10.0)


def test_bad_arguments():
    with pytest.raises(ValueError, match="bounds"):
        minimum_time_level_set(ZeroCurrent(), START, GOAL, 1.0, ((0, 500), (0, 0)), t_max_s=9)
    with pytest.raises(ValueError, match="outside"):
        minimum_time_level_set(ZeroCurrent(), START, (600, 0), 1.0, BOX, t_max_s=9)
    with pytest.raises(ValueError, match="low"):
        minimum_time_level_set(ZeroCurrent(), START, GOAL, 1.0, BOX, t_max_s=9, accuracy="low")


# ------------------------------------------------------------------------ JAX twins
def test_jnp_current_twins_match_numpy():
    jnp = pytest.importorskip("jax.numpy")
    import jax

    from planner.optimal.jax_currents import jnp_current

    rng = np.random.default_rng(3)
    times = np.array([0.0, 10.0, 25.0])
    states = np.empty((3, 4, 6))
    states[..., 0:2] = rng.uniform(50, 450, (3, 4, 2))
    states[..., 2:4] = rng.uniform(-0.1, 0.1, (3, 4, 2))
    states[..., 4] = rng.uniform(-300, 300, (3, 4))
    states[..., 5] = rng.uniform(40, 80, (3, 4))
    fields = [
        MovingVortexField(times, states),
        MovingVortexField.constant_velocity(states[0]),
        shear_field(),
        UniformCurrent((0.2, -0.1)),
    ]
    pts = rng.uniform(0, 500, (50, 2))
    pts[0] = states[0, 0, :2]  # a vortex centre (the regularised 0/0)
    x_m = np.linspace(0, 500, 11)
    for f in fields:
        vel = jnp_current(jnp, f, x_m, x_m, times)
        for t in (-5.0, 0.0, 7.3, 25.0, 40.0):
            got = np.asarray(jax.vmap(lambda p, t=t, vel=vel: vel(p, jnp.float32(t)))(pts))
            np.testing.assert_allclose(got, f.velocity(pts, t), rtol=2e-4, atol=2e-6)


# ------------------------------------------------------------------------ level set
def _dist_to_polyline(points: np.ndarray, path: np.ndarray, n: int = 4000) -> np.ndarray:
    s = np.linspace(0, 1, n)
    k = np.linspace(0, 1, path.shape[0])
    dense = np.stack([np.interp(s, k, path[:, i]) for i in (0, 1)], -1)
    return cKDTree(dense).query(points)[0]


@pytest.mark.slow
def test_level_set_uniform_current():
    pytest.importorskip("hj_reachability")
    c = (0.5, -0.3)
    res = minimum_time_level_set(UniformCurrent(c), START, GOAL, 1.0, BOX, t_max_s=700, grid_n=151)
    closed = zermelo_uniform_time(START, GOAL, c, 1.0)
    assert res.reached
    assert abs(res.time_s / closed - 1) < 0.01  # measured +0.05 %
    # The optimal path is the straight line (within about two grid cells).
    dev = _dist_to_polyline(res.path, np.array([START, GOAL]))
    assert dev.max() < 2 * (500 / 150)
    assert res.path_times_s[-1] == pytest.approx(res.time_s, rel=1e-9)


@pytest.mark.slow
def test_level_set_linear_shear():
    pytest.importorskip("hj_reachability")
    res = minimum_time_level_set(shear_field(), START, GOAL, 1.0, BOX, t_max_s=700, grid_n=151)
    closed = zermelo_linear_shear(START, GOAL, SHEAR, 1.0)
    assert abs(res.time_s / closed.time_s - 1) < 0.01  # measured +0.02 %
    assert _dist_to_polyline(res.path, closed.path).max() < 2.0  # measured 0.6 m


@pytest.mark.slow
@pytest.mark.parametrize("as_land", [True, False])
def test_level_set_disk_on_the_line(as_land):
    pytest.importorskip("hj_reachability")
    centre, radius = np.array([250.0, 225.0]), 60.0
    kwargs = (
        {"static_land": lambda xy: np.hypot(*(xy - centre).transpose(2, 0, 1)) > radius}
        if as_land
        else {"moving_disks": lambda t: (centre[None], np.array([radius]))}
    )
    res = minimum_time_level_set(
        ZeroCurrent(), START, GOAL, 1.0, BOX, t_max_s=700, grid_n=151, **kwargs
    )
    closed = tangent_arc_tangent_length(START, GOAL, centre, radius) / 1.0
    assert abs(res.time_s / closed - 1) < 0.01  # measured +0.4 / +0.5 %
    clearance = np.hypot(*(res.path - centre).T).min()
    assert radius - 1.0 < clearance < radius + 6.0


@pytest.mark.slow
def test_level_set_disk_that_moves_away():
    """A disk on the line at departure that leaves before the vehicle gets there."""
    pytest.importorskip("hj_reachability")
    c0, radius = np.array([250.0, 225.0]), 60.0
    res = minimum_time_level_set(
        ZeroCurrent(), START, GOAL, 1.0, BOX, t_max_s=700, grid_n=101,
        moving_disks=lambda t: ((c0 + np.array([3.0, -3.0]) * t)[None], np.array([radius])),
    )  # fmt: skip
    assert abs(res.time_s / np.hypot(400.0, 350.0) - 1) < 0.01
