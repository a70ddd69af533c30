"""Tests of planner.currents.fields against the closed forms of the Lamb-Oseen vortex (Eq. 10-11).

Reference formula, written out here independently of the module:
``v(p) = Γ / (2π r²) · (1 - exp(-r²/δ²)) · (-(y - y0), x - x0)``, r = |p - p0|.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq, minimize_scalar

from planner.currents.fields import (
    CurrentField,
    GriddedCurrent,
    MovingVortexField,
    SumCurrent,
    UniformCurrent,
    ZeroCurrent,
    lamb_oseen_velocity,
    max_speed_on_grid,
)


def reference_velocity(xy, centre, gamma, delta):
    """The textbook formula, point by point in plain Python floats."""
    dx, dy = xy[0] - centre[0], xy[1] - centre[1]
    r2 = dx * dx + dy * dy
    k = gamma / (2.0 * np.pi * r2) * (1.0 - np.exp(-r2 / delta**2))
    return np.array([-k * dy, k * dx])


def speed_at(r, gamma=1.0, delta=1.0):
    v = lamb_oseen_velocity(np.array([r, 0.0]), np.zeros(2), gamma, delta)
    return float(np.hypot(*v))


# --------------------------------------------------------------------------------------
# Single vortex
# --------------------------------------------------------------------------------------


def test_velocity_is_tangential():
    rng = np.random.default_rng(1)
    centre = np.array([12.0, -7.0])
    xy = centre + rng.normal(0.0, 30.0, size=(1000, 2))
    v = lamb_oseen_velocity(xy, centre, 3.0, 15.0)
    radial = ((xy - centre) * v).sum(-1)
    scale = np.linalg.norm(xy - centre, axis=-1) * np.linalg.norm(v, axis=-1)
    assert np.max(np.abs(radial) / scale) < 1e-13
    # Positive Γ turns counter-clockwise: (r × v)_z > 0.
    cross = (xy - centre)[:, 0] * v[:, 1] - (xy - centre)[:, 1] * v[:, 0]
    assert np.all(cross > 0)


def test_speed_peak_location_and_value():
    gamma, delta = 2.0, 7.0
    # Peak found numerically from the module's velocity...
    res = minimize_scalar(
        lambda r: -speed_at(r, gamma, delta),
        bounds=(0.1 * delta, 5 * delta),
        method="bounded",
        options={"xatol": 1e-10},
    )
    r_peak, v_peak = res.x, -res.fun
    assert r_peak / delta == pytest.approx(1.1209, abs=1e-4)
    assert v_peak / (gamma / delta) == pytest.approx(0.1016, abs=5e-5)
    # ... and from the stationarity condition of (1 - e^{-s})/√s, s = r²/δ²: e^s = 1 + 2s.
    s = brentq(lambda s: np.exp(s) - 1.0 - 2.0 * s, 0.5, 3.0)
    assert r_peak / delta == pytest.approx(np.sqrt(s), rel=1e-7)
    assert v_peak == pytest.approx(gamma / (2 * np.pi * delta) * (1 - np.exp(-s)) / np.sqrt(s))


def test_finite_and_continuous_at_centre():
    gamma, delta = 5.0, 10.0
    centre = np.array([3.0, 4.0])
    assert np.array_equal(lamb_oseen_velocity(centre, centre, gamma, delta), [0.0, 0.0])
    # Solid-body rotation of the core: |v| ≈ Γ r / (2π δ²) for r << δ.
    omega = gamma / (2 * np.pi * delta**2)
    for r in (1e-12, 1e-8, 1e-6, 1e-4):
        v = lamb_oseen_velocity(centre + [r, 0.0], centre, gamma, delta)
        assert np.all(np.isfinite(v))
        assert np.hypot(*v) == pytest.approx(omega * r, rel=1e-6)
    # Either side of the small-argument switch (s = 1e-8) agree with the series.
    r_sw = delta * 1e-4
    for r in (r_sw * (1 - 1e-9), r_sw * (1 + 1e-9)):
        v = lamb_oseen_velocity(centre + [0.0, r], centre, gamma, delta)
        s = (r / delta) ** 2
        assert np.hypot(*v) == pytest.approx(omega * r * (1 - s / 2), rel=1e-12)


def test_far_field_decays_as_point_vortex():
    gamma, delta = 4.0, 12.0
    for r in (20 * delta, 50 * delta):
        got = speed_at(r, gamma, delta)
        assert abs(got / (gamma / (2 * np.pi * r)) - 1.0) < 1e-6


def test_superposition_is_linear():
    rng = np.random.default_rng(2)
    xy = rng.uniform(-100, 100, size=(50, 2))
    c1, c2 = np.array([10.0, 0.0]), np.array([-20.0, 30.0])
    v1 = lamb_oseen_velocity(xy, c1, 2.0, 10.0)
    v2 = lamb_oseen_velocity(xy, c2, -3.0, 25.0)
    both = MovingVortexField.constant_velocity(
        np.array([[*c1, 0.0, 0.0, 2.0, 10.0], [*c2, 0.0, 0.0, -3.0, 25.0]])
    )
    np.testing.assert_allclose(both.velocity(xy, 0.0), v1 + v2, rtol=1e-14, atol=1e-16)
    np.testing.assert_allclose(lamb_oseen_velocity(xy, c1, 6.0, 10.0), 3.0 * v1, rtol=1e-14)
    # Equal and opposite vortices at the same place cancel.
    pair = MovingVortexField.constant_velocity(
        np.array([[*c1, 0.0, 0.0, 2.0, 10.0], [*c1, 0.0, 0.0, -2.0, 10.0]])
    )
    np.testing.assert_allclose(pair.velocity(xy), 0.0, atol=1e-17)
    s = SumCurrent((UniformCurrent((0.1, -0.2)), both))
    np.testing.assert_allclose(s.velocity(xy, 0.0), v1 + v2 + [0.1, -0.2], rtol=1e-14)


finite = dict(allow_nan=False, allow_infinity=False)


@settings(max_examples=200, deadline=None)
@given(
    x=st.floats(-500, 500, **finite),
    y=st.floats(-500, 500, **finite),
    cx=st.floats(-500, 500, **finite),
    cy=st.floats(-500, 500, **finite),
    gamma=st.floats(-20, 20, **finite),
    delta=st.floats(0.5, 100, **finite),
)
def test_matches_formula_at_random_points(x, y, cx, cy, gamma, delta):
    xy, centre = np.array([x, y]), np.array([cx, cy])
    r = np.hypot(x - cx, y - cy)
    got = lamb_oseen_velocity(xy, centre, gamma, delta)
    if r < 1e-3 * delta:  # the plain formula loses digits to cancellation here
        np.testing.assert_allclose(
            got, gamma / (2 * np.pi * delta**2) * np.array([cy - y, x - cx]), rtol=1e-5, atol=1e-12
        )
    else:
        np.testing.assert_allclose(
            got, reference_velocity(xy, centre, gamma, delta), rtol=1e-9, atol=1e-15
        )


# --------------------------------------------------------------------------------------
# Moving vortices (Eq. 11)
# --------------------------------------------------------------------------------------

STATES = np.array(
    [
        [100.0, 150.0, 0.1, 0.0, 3.0, 20.0],
        [300.0, 200.0, -0.05, 0.08, -2.5, 30.0],
        [250.0, 400.0, 0.0, -0.1, 4.0, 25.0],
        [400.0, 100.0, 0.07, 0.07, -3.5, 15.0],
    ]
)


def test_centres_move_at_constant_velocity():
    f = MovingVortexField.constant_velocity(STATES, t0_s=10.0)
    t = 260.0
    moved = f.states_at(t)
    np.testing.assert_allclose(moved[:, :2], STATES[:, :2] + STATES[:, 2:4] * (t - 10.0))
    np.testing.assert_array_equal(moved[:, 2:], STATES[:, 2:])
    xy = np.array([[210.0, 230.0], [5.0, 5.0]])
    want = sum(lamb_oseen_velocity(xy, moved[j, :2], moved[j, 4], moved[j, 5]) for j in range(4))
    np.testing.assert_allclose(f.velocity(xy, t), want, rtol=1e-14)


def test_interpolation_between_samples_and_drift_outside():
    s0 = STATES
    s1 = STATES.copy()
    s1[:, 0] += 30.0  # centres 30 m east after 100 s (chord velocity 0.3 m/s)
    s1[:, 4] *= 2.0  # strength doubles
    s1[:, 5] += 10.0
    f = MovingVortexField(np.array([0.0, 100.0]), np.stack([s0, s1]))
    np.testing.assert_allclose(f.states_at(25.0), 0.75 * s0 + 0.25 * s1)
    np.testing.assert_allclose(f.states_at(0.0), s0)
    np.testing.assert_allclose(f.states_at(100.0), s1)
    # After the last sample: own velocity, held strength and radius.
    after = f.states_at(150.0)
    np.testing.assert_allclose(after[:, :2], s1[:, :2] + s1[:, 2:4] * 50.0)
    np.testing.assert_allclose(after[:, 4:], s1[:, 4:])
    before = f.states_at(-40.0)
    np.testing.assert_allclose(before[:, :2], s0[:, :2] - s0[:, 2:4] * 40.0)


def test_vectorised_time_agrees_with_loop_sampled_field():
    s1 = STATES.copy()
    s1[:, :2] += 20.0
    f = MovingVortexField(np.array([0.0, 50.0, 120.0]), np.stack([STATES, s1, STATES]))
    rng = np.random.default_rng(3)
    xy = rng.uniform(0, 500, size=(40, 2))
    t = rng.uniform(-30, 200, size=40)
    loop = np.stack([f.velocity(xy[k], float(t[k])) for k in range(40)])
    np.testing.assert_allclose(f.velocity(xy, t), loop, rtol=1e-13, atol=1e-16)
    # One point at many times: (T,) times against a (2,) point broadcast to (T, 2).
    many = f.velocity(xy[0], t)
    np.testing.assert_allclose(many, [f.velocity(xy[0], float(tk)) for tk in t], rtol=1e-13)


def test_vectorised_time_agrees_with_loop_constant_velocity_field():
    f = MovingVortexField.constant_velocity(STATES)
    rng = np.random.default_rng(4)
    xy = rng.uniform(0, 500, size=(20, 2))
    t = rng.uniform(0, 300, size=20)
    loop = np.stack([f.velocity(xy[k], float(t[k])) for k in range(20)])
    np.testing.assert_allclose(f.velocity(xy, t), loop, rtol=1e-13)


def test_moving_field_rejects_bad_input():
    with pytest.raises(ValueError, match="delta must be > 0"):
        MovingVortexField.constant_velocity(np.array([[0, 0, 0, 0, 1.0, 0.0]]))
    with pytest.raises(ValueError, match="strictly increasing"):
        MovingVortexField(np.array([0.0, 0.0]), np.stack([STATES, STATES]))
    with pytest.raises(ValueError, match=r"\(T, V, 6\)"):
        MovingVortexField(np.array([0.0]), STATES[:, :5])


# --------------------------------------------------------------------------------------
# Other fields
# --------------------------------------------------------------------------------------


def test_uniform_and_zero_current():
    xy = np.zeros((3, 4, 2))
    u = UniformCurrent((0.3, -0.1)).velocity(xy, 5.0)
    assert u.shape == (3, 4, 2)
    np.testing.assert_array_equal(u[..., 0], 0.3)
    np.testing.assert_array_equal(u[..., 1], -0.1)
    u[0, 0, 0] = 9.0  # the result is a fresh array, not a view of the settings
    assert UniformCurrent((0.3, -0.1)).velocity(xy)[0, 0, 0] == 0.3
    assert UniformCurrent((0.3, -0.1)).velocity(np.zeros(2), np.zeros(7)).shape == (7, 2)
    np.testing.assert_array_equal(ZeroCurrent().velocity(xy), 0.0)


def test_gridded_current_reproduces_linear_field_exactly():
    x = np.linspace(0, 100, 11)
    y = np.linspace(-50, 50, 6)
    t = np.array([0.0, 60.0, 120.0])
    gt, gy, gx = np.meshgrid(t, y, x, indexing="ij")
    u = 0.1 + 0.002 * gx - 0.003 * gy + 0.0005 * gt
    v = -0.2 + 0.001 * gx + 0.004 * gy - 0.001 * gt
    g = GriddedCurrent(x, y, t, u, v)
    rng = np.random.default_rng(5)
    pts = np.column_stack((rng.uniform(0, 100, 200), rng.uniform(-50, 50, 200)))
    tt = rng.uniform(0, 120, 200)
    want_u = 0.1 + 0.002 * pts[:, 0] - 0.003 * pts[:, 1] + 0.0005 * tt
    want_v = -0.2 + 0.001 * pts[:, 0] + 0.004 * pts[:, 1] - 0.001 * tt
    np.testing.assert_allclose(g.velocity(pts, tt), np.column_stack((want_u, want_v)), atol=1e-14)
    # Outside the grid the edge value is held (not extrapolated).
    edge = g.velocity(np.array([100.0, 0.0]), 120.0)
    np.testing.assert_allclose(g.velocity(np.array([250.0, 0.0]), 500.0), edge)


def test_gridded_current_approximates_vortex_field():
    f = MovingVortexField.constant_velocity(STATES)
    rng = np.random.default_rng(6)
    pts = rng.uniform(0, 500, size=(5000, 2))
    truth = f.velocity(pts, 0.0)
    peak = max_speed_on_grid(f, (0, 0), (500, 500), n=501)
    errs = {}
    for h in (2.0, 1.0):
        axis = np.arange(0.0, 500.0 + h / 2, h)
        g = GriddedCurrent.sample(f, axis, axis, np.array([0.0]))
        errs[h] = np.abs(g.velocity(pts, 0.0) - truth).max()
    # Bilinear interpolation error ~ h²/8 |v''|, |v''| ~ Γ/(2π δ³) (δ ≥ 15 m here):
    # about 1e-4 m/s at h = 2 m, i.e. 0.5 % of the peak speed (measured 0.52 %).
    assert errs[2.0] < 1e-2 * peak
    # Second-order convergence: halving h divides the error by about 4.
    assert 3.0 < errs[2.0] / errs[1.0] < 5.0


def test_max_speed_on_grid_finds_vortex_peak():
    f = MovingVortexField.constant_velocity(np.array([[50.0, 50.0, 0, 0, 3.0, 10.0]]))
    # Grid spacing 0.05 m around a peak at r = 11.209 m: the grid max is within 1e-5.
    got = max_speed_on_grid(f, (30.0, 30.0), (70.0, 70.0), n=801)
    assert got == pytest.approx(0.101567 * 3.0 / 10.0, rel=1e-4)


LEADING_SHAPES = [(), (1,), (7,), (3, 4), (2, 3, 5)]


@pytest.mark.parametrize("lead", LEADING_SHAPES)
def test_shapes(lead):
    rng = np.random.default_rng(7)
    xy = rng.uniform(0, 500, size=lead + (2,))
    s1 = STATES.copy()
    s1[:, :2] += 10.0
    fields: list[CurrentField] = [
        ZeroCurrent(),
        UniformCurrent((0.1, 0.2)),
        MovingVortexField.constant_velocity(STATES),
        MovingVortexField(np.array([0.0, 100.0]), np.stack([STATES, s1])),
        GriddedCurrent.sample(UniformCurrent((0.1, 0.2)), np.arange(3.0), np.arange(3.0), [0.0]),
        SumCurrent((UniformCurrent((0.1, 0.2)), ZeroCurrent())),
    ]
    for f in fields:
        assert isinstance(f, CurrentField)
        v = f.velocity(xy, 30.0)
        assert v.shape == lead + (2,), type(f).__name__
        assert np.all(np.isfinite(v))
    # An array of times of the leading shape.
    t = rng.uniform(0, 100, size=lead)
    for f in fields:
        assert f.velocity(xy, t).shape == lead + (2,), type(f).__name__
