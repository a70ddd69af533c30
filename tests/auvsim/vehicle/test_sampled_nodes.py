"""The compiled vortex-state interpolation equals MovingVortexField.states_at to the bit."""

import numpy as np

from auvsim.vehicle import hydro_kernels as hk
from planner.currents.fields import MovingVortexField


def test_sampled_nodes_is_states_at_bit_for_bit():
    rng = np.random.default_rng(5)
    times = np.cumsum(rng.uniform(0.5, 7.0, 40)) - 20.0
    states = rng.normal(size=(40, 3, 6))
    states[..., 5] = np.abs(states[..., 5]) + 1.0
    field = MovingVortexField(times, states)
    offsets = 0.01 * np.arange(11)
    out = np.empty((11, 3, 6))
    # Inside the span, across sample boundaries, exactly on samples, before and after it.
    for t0 in [*rng.uniform(times[0], times[-1], 50), *times[:5], times[-1], -60.0, 500.0]:
        hk.sampled_nodes(field.times_s, field.states, float(t0), offsets, out)
        np.testing.assert_array_equal(out, field.states_at(t0 + offsets))


def test_sampled_nodes_by_hand():
    """Half-way between two samples, then 10 s past the end: CV drift of the centre."""
    times = np.array([0.0, 10.0])
    states = np.zeros((2, 1, 6))
    states[0, 0] = [0.0, 0.0, 1.0, 0.0, 2.0, 1.0]
    states[1, 0] = [10.0, 4.0, 1.0, 2.0, 4.0, 1.0]
    out = np.empty((2, 1, 6))
    hk.sampled_nodes(times, states, 5.0, np.array([0.0, 15.0]), out)
    np.testing.assert_allclose(out[0, 0], [5.0, 2.0, 1.0, 1.0, 3.0, 1.0])
    # t = 20 s: the last sample, moved on by (vx, vy) * 10 s = (10, 20) m.
    np.testing.assert_allclose(out[1, 0], [20.0, 24.0, 1.0, 2.0, 4.0, 1.0])
