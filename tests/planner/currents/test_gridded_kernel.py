"""The compiled trilinear loop of GriddedCurrent against its whole-array numpy reference."""

import numpy as np
import pytest

from planner.currents.fields import GriddedCurrent


@pytest.mark.parametrize("nt", [1, 5])
def test_the_compiled_interpolation_is_the_numpy_one_to_the_bit(nt):
    rng = np.random.default_rng(nt)
    x = np.cumsum(rng.uniform(100.0, 900.0, 23))  # uneven nodes
    y = np.cumsum(rng.uniform(100.0, 900.0, 17))
    t = np.cumsum(rng.uniform(10.0, 100.0, nt))
    field = GriddedCurrent(x, y, t, rng.normal(size=(nt, 17, 23)), rng.normal(size=(nt, 17, 23)))
    # points inside and outside the grid (held at the edges), on nodes, and times beyond it
    pts = rng.uniform([x[0] - 500, y[0] - 500], [x[-1] + 500, y[-1] + 500], size=(4000, 2))
    pts[:50] = np.stack(np.meshgrid(x[:10], y[:5]), -1).reshape(-1, 2)
    times = rng.uniform(t[0] - 50.0, t[-1] + 50.0, 4000)
    times[:50] = t[0]
    assert np.array_equal(field.velocity(pts, times), field.velocity_numpy(pts, times))
    one_time = field.velocity(pts.reshape(40, 100, 2), float(t[-1]) * 0.7)
    assert one_time.shape == (40, 100, 2)
    assert np.array_equal(one_time, field.velocity_numpy(pts.reshape(40, 100, 2), t[-1] * 0.7))


def test_the_compiled_interpolation_is_exact_on_a_linear_field():
    """Trilinear interpolation reproduces a field linear in x, y and t (a hand value)."""
    x, y, t = np.array([0.0, 10.0, 30.0]), np.array([0.0, 20.0]), np.array([0.0, 100.0])
    gx, gy = np.meshgrid(x, y)
    u = np.stack([0.01 * gx + 0.02 * gy + 0.001 * tt for tt in t])
    field = GriddedCurrent(x, y, t, u, -u)
    got = field.velocity(np.array([[25.0, 5.0]]), 40.0)
    expected = 0.01 * 25.0 + 0.02 * 5.0 + 0.001 * 40.0
    assert got[0] == pytest.approx([expected, -expected], abs=1e-15)
