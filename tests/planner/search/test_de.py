"""Tests of planner.search.de: the paper's DE (Eq. 13-15) and warm start (Eq. 34)."""

import numpy as np
import pytest
from scipy.optimize import rosen

from planner.search.de import DESettings, differential_evolution, warm_start_population


def sphere(x):
    return np.sum(x * x, axis=1)


def test_table1_defaults():
    s = DESettings.paper()
    assert (s.population, s.iterations, s.scale_f, s.crossover, s.control_points) == (
        50, 100, 0.5, 0.6, 5,
    )  # fmt: skip
    assert s.n_reused == 15  # floor(0.3 * 50)


def test_converges_on_sphere():
    lo, hi = -5 * np.ones(10), 5 * np.ones(10)
    r = differential_evolution(
        sphere, lo, hi, DESettings(iterations=1000), np.random.default_rng(0)
    )
    assert r.best_cost < 1e-10
    assert np.all(np.abs(r.best_x) < 1e-5)
    assert r.n_evaluations == 50 * 1001 and r.history.shape == (1001,)
    assert np.all(np.diff(r.history) <= 0)  # greedy selection never loses the best


def test_converges_on_rosenbrock_10d():
    lo, hi = -5 * np.ones(10), 5 * np.ones(10)
    s = DESettings(iterations=4000, crossover=0.9)
    r = differential_evolution(lambda x: rosen(x.T), lo, hi, s, np.random.default_rng(1))
    assert r.best_cost < 1e-4
    np.testing.assert_allclose(r.best_x, np.ones(10), atol=1e-2)


def test_same_seed_same_result_and_bounds_respected():
    lo, hi = np.array([0.0, -1.0, 2.0]), np.array([1.0, 1.0, 3.0])

    def shifted(x):  # optimum outside the box: the search presses against the bounds
        return np.sum((x - np.array([5.0, -5.0, 0.0])) ** 2, axis=1)

    seen = []

    def watched(x):
        seen.append(x.copy())
        return shifted(x)

    s = DESettings(population=20, iterations=50)
    a = differential_evolution(watched, lo, hi, s, np.random.default_rng(42))
    b = differential_evolution(shifted, lo, hi, s, np.random.default_rng(42))
    np.testing.assert_array_equal(a.population, b.population)
    assert a.best_cost == b.best_cost
    allx = np.concatenate(seen)
    assert np.all(allx >= lo) and np.all(allx <= hi)
    np.testing.assert_allclose(a.best_x, [1.0, -1.0, 2.0], atol=1e-3)


def test_rand1_strategy_also_converges():
    lo, hi = -5 * np.ones(5), 5 * np.ones(5)
    s = DESettings(iterations=300, strategy="rand1")
    r = differential_evolution(sphere, lo, hi, s, np.random.default_rng(3))
    assert r.best_cost < 1e-6


def test_warm_start_keeps_exactly_the_best_floor_lambda_n():
    rng = np.random.default_rng(5)
    lo, hi = np.zeros(4), np.ones(4)
    prev = rng.uniform(0, 1, (50, 4))
    costs = rng.permutation(50).astype(float)
    costs[3] = np.nan  # ranks last
    for lam, keep in ((0.3, 15), (0.29, 14), (0.5, 25), (0.0, 0)):
        s = DESettings(reuse_rate=lam)
        init = warm_start_population(prev, costs, s, lo, hi, np.random.default_rng(1))
        assert init.shape == (50, 4)
        best = np.argsort(np.nan_to_num(costs, nan=np.inf))[:keep]
        np.testing.assert_array_equal(init[:keep], prev[best])
        # The rest are new (none of the previous individuals reappears).
        rest = init[keep:]
        assert not np.any(np.all(rest[:, None, :] == prev[None, :, :], axis=-1))
        assert np.all((rest >= 0) & (rest <= 1))


def test_bad_settings():
    with pytest.raises(ValueError, match="population"):
        DESettings(population=2)
    with pytest.raises(ValueError, match="crossover"):
        DESettings(crossover=1.5)
    with pytest.raises(ValueError, match="reuse_rate"):
        DESettings(reuse_rate=1.0)
    with pytest.raises(ValueError, match="strategy"):
        DESettings(strategy="best2")
    with pytest.raises(ValueError, match="lower < upper"):
        differential_evolution(sphere, [1.0], [0.0], DESettings(), np.random.default_rng(0))


def test_paper_defaults_name_no_addition():
    s = DESettings.paper()
    assert (s.donor_gene, s.bounds, s.exclude_parent) == (False, "clip", False)
    with pytest.raises(ValueError, match="clip"):
        DESettings(bounds="wrap")


def test_eq14_without_the_donor_gene_keeps_parents_at_k_zero():
    # K = 0: Eq. 14 takes no gene from the donor, so no trial differs from its parent and the
    # population never moves; the always-donor gene (an addition) moves it.
    lo, hi = -5 * np.ones(4), 5 * np.ones(4)
    init = np.random.default_rng(7).uniform(lo, hi, size=(10, 4))
    plain = DESettings(population=10, iterations=20, crossover=0.0)
    r = differential_evolution(sphere, lo, hi, plain, np.random.default_rng(0), init)
    np.testing.assert_array_equal(r.population, init)
    moved = DESettings(population=10, iterations=20, crossover=0.0, donor_gene=True)
    r = differential_evolution(sphere, lo, hi, moved, np.random.default_rng(0), init)
    assert r.best_cost < sphere(init).min()


def test_clip_puts_genes_on_the_bound_and_bounce_keeps_them_inside():
    # Optimum far outside the box: clipped trials land exactly on the bound, bounced ones
    # only approach it (a uniform point between the parent and the bound).
    lo, hi = np.zeros(3), np.ones(3)

    def outside(x):
        return np.sum((x - 10.0) ** 2, axis=1)

    rng = np.random.default_rng
    clip = differential_evolution(outside, lo, hi, DESettings(population=20, iterations=30), rng(1))
    assert np.all(clip.best_x == 1.0)
    s = DESettings(population=20, iterations=30, bounds="bounce")
    bounce = differential_evolution(outside, lo, hi, s, rng(1))
    assert np.all(bounce.best_x < 1.0) and np.all(bounce.best_x > 0.99)


def test_eq13_pairs_are_distinct_and_include_the_parent_unless_excluded():
    # The paper draws p != q from the whole population: P(p = i) = 1/n. Excluded: never.
    from planner.search.de import difference_pairs

    n, draws = 10, 4000
    rng = np.random.default_rng(3)
    rows = np.arange(n)
    hits = 0
    for _ in range(draws):
        p, q, _, _ = difference_pairs(n, rng, exclude_parent=False)
        assert np.all(p != q)
        hits += int(np.sum(p == rows))
    share = hits / (n * draws)
    assert abs(share - 1 / n) < 4 * np.sqrt((1 / n) * (1 - 1 / n) / (n * draws))
    for _ in range(200):
        p, q, _, _ = difference_pairs(n, rng, exclude_parent=True)
        assert np.all(p != q) and np.all(p != rows) and np.all(q != rows)
