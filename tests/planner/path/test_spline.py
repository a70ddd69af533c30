"""Tests of planner.path.spline: Eq. 12 coding, clamped B-spline, arc-length samples, curvature."""

import numpy as np
import pytest
from scipy.interpolate import BSpline

from planner.path.spline import (
    basis_matrices,
    chromosome_to_control_points,
    clamped_knots,
    control_points_to_chromosome,
    sample_paths,
    straight_line_control_points,
)

A, B = np.array([50.0, 50.0]), np.array([450.0, 400.0])


def test_chromosome_layout_is_eq12():
    c = np.array([1.0, 2.0, 3.0, 10.0, 20.0, 30.0])
    pts = chromosome_to_control_points(c)
    np.testing.assert_array_equal(pts, [[1, 10], [2, 20], [3, 30]])
    np.testing.assert_array_equal(control_points_to_chromosome(pts), c)
    with pytest.raises(ValueError, match="even number"):
        chromosome_to_control_points(np.zeros(5))


def test_basis_matches_scipy_and_partitions_unity():
    knots = clamped_knots(7, 3)
    np.testing.assert_allclose(knots, [0, 0, 0, 0, 0.25, 0.5, 0.75, 1, 1, 1, 1])
    b0, b1, _ = basis_matrices(7, 3, 33)
    np.testing.assert_allclose(b0.sum(axis=1), 1.0, atol=1e-14)
    np.testing.assert_allclose(b1.sum(axis=1), 0.0, atol=1e-12)
    u = np.linspace(0, 1, 33)
    ref = BSpline.design_matrix(u, knots, 3).toarray()
    np.testing.assert_allclose(b0, ref, atol=1e-14)


def test_clamped_ends_and_straight_line():
    rng = np.random.default_rng(0)
    sp = sample_paths(A, B, rng.uniform(0, 500, (20, 5, 2)), n_samples=41)
    np.testing.assert_array_equal(sp.points[:, 0], np.broadcast_to(A, (20, 2)))
    np.testing.assert_array_equal(sp.points[:, -1], np.broadcast_to(B, (20, 2)))
    line = sample_paths(A, B, straight_line_control_points(A, B, 5), n_samples=11)
    np.testing.assert_allclose(line.length_m, [np.hypot(400, 350)], rtol=1e-12)
    np.testing.assert_allclose(line.points[0], A + np.linspace(0, 1, 11)[:, None] * (B - A))
    assert line.max_curvature[0] < 1e-12 and line.excess_turn_rad[0] == 0.0


def test_arc_length_spacing_is_uniform():
    rng = np.random.default_rng(1)
    cp = straight_line_control_points(A, B, 5) + rng.normal(0, 40, (10, 5, 2))
    sp = sample_paths(A, B, cp, n_samples=51, oversampling=8)
    d = np.linalg.norm(np.diff(sp.points, axis=1), axis=-1)
    # Chords of equal arc length are equal to within the chord/arc difference, which is
    # below 2 % for turns no tighter than 15 m at this ~11 m spacing (cusps excluded).
    smooth = sp.min_radius_m >= 15.0
    assert smooth.sum() >= 5
    err = np.abs(d / d.mean(axis=1, keepdims=True) - 1)[smooth]
    assert err.max() < 0.02 and np.median(err) < 0.002


def test_curvature_of_a_quadratic_bezier():
    # r = 1 and degree 2: the Bezier B(u) = (1-u)² P0 + 2u(1-u) P1 + u² P2 with P0 = (R, 0),
    # P1 = (R, R), P2 = (0, R): r' = 2R(-u, 1-u), r'' = 2R(-1, -1), κ(u) = 4R²/|r'|³, peak at
    # u = 1/2 where |r'| = R sqrt(2): κ = sqrt(2)/R.
    R = 30.0
    sp = sample_paths((R, 0.0), (0.0, R), np.array([[R, R]]), degree=2, r_min_m=R)
    np.testing.assert_allclose(sp.max_curvature, [np.sqrt(2) / R], rtol=1e-9)
    assert sp.excess_turn_rad[0] > 0  # tighter than R somewhere
    loose = sample_paths((R, 0.0), (0.0, R), np.array([[R, R]]), degree=2, r_min_m=R / 1.5)
    assert loose.excess_turn_rad[0] == 0.0  # min radius R/sqrt(2) > R/1.5


def test_tight_turn_is_flagged():
    # Control point far beyond the goal forces a hairpin near it.
    sp = sample_paths(A, B, np.array([[450.0, 480.0], [460.0, 380.0]]), r_min_m=15.0)
    assert sp.min_radius_m[0] < 15.0 and sp.excess_turn_rad[0] > 0


def test_compiled_and_numpy_agree():
    rng = np.random.default_rng(2)
    cp = rng.uniform(0, 500, (30, 5, 2))
    a = sample_paths(A, B, cp, backend="compiled")
    b = sample_paths(A, B, cp, backend="numpy")
    np.testing.assert_allclose(a.points, b.points, atol=1e-9)
    np.testing.assert_allclose(a.max_curvature, b.max_curvature, rtol=1e-12)
    np.testing.assert_allclose(a.excess_turn_rad, b.excess_turn_rad, rtol=1e-12, atol=1e-12)
