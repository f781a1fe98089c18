"""PSO (9) and IPSO (10)-(11) rules against hand-worked cases, and the optimiser loops."""

from __future__ import annotations

import numpy as np
import pytest

from auvlab.planning.pso import (
    crossover,
    roulette_pick,
    roulette_probabilities,
    run_ipso,
    run_pso,
    velocity_update,
)


def test_roulette_probabilities_hand_case():
    # f = 1, 2, 3, 4: S = 10, P_i = (1 - f_i / 10) / 3
    P = roulette_probabilities([1.0, 2.0, 3.0, 4.0])
    np.testing.assert_allclose(P, [0.9 / 3, 0.8 / 3, 0.7 / 3, 0.6 / 3], rtol=1e-14)
    assert P.sum() == pytest.approx(1.0, abs=1e-14)
    np.testing.assert_allclose(roulette_probabilities([5.0, 5.0]), [0.5, 0.5])
    # a dominant (bad) particle gets almost nothing, the others share the rest equally
    P = roulette_probabilities([1.0, 1.0, 98.0])
    np.testing.assert_allclose(P, [0.495, 0.495, 0.01], rtol=1e-12)


@pytest.mark.parametrize("n", [2, 5, 10, 37])
def test_roulette_probabilities_sum_to_one(n):
    f = np.random.default_rng(n).uniform(100.0, 5000.0, size=n)
    P = roulette_probabilities(f)
    assert P.sum() == pytest.approx(1.0, abs=1e-12)
    assert np.all(P >= 0.0)
    assert np.all(np.diff(P[np.argsort(f)]) <= 1e-15)  # better fitness, higher chance


def test_roulette_pick_inverse_cdf():
    P = [0.3, 0.2, 0.1, 0.4]  # cdf 0.3, 0.5, 0.6, 1.0
    u = [0.0, 0.29, 0.3, 0.49, 0.5, 0.59, 0.6, 0.999999]
    np.testing.assert_array_equal(roulette_pick(P, u), [0, 0, 1, 1, 2, 2, 3, 3])


def test_roulette_draw_frequencies():
    P = roulette_probabilities([1.0, 2.0, 3.0, 4.0])
    u = np.random.default_rng(0).random(200_000)
    counts = np.bincount(roulette_pick(P, u), minlength=4) / u.size
    np.testing.assert_allclose(counts, P, atol=0.004)


def test_crossover_hand_case():
    x = np.array([[0.0, 10.0], [4.0, 2.0], [1.0, 1.0], [3.0, 5.0], [7.0, 7.0]])
    out = crossover(x, [0.25, 1.0])
    # pair (0, 1), r3 = 0.25: 0.25 x0 + 0.75 x1 and 0.25 x1 + 0.75 x0
    np.testing.assert_allclose(out[0], [3.0, 4.0])
    np.testing.assert_allclose(out[1], [1.0, 8.0])
    np.testing.assert_allclose(out[2:4], x[2:4])  # r3 = 1 keeps the pair
    np.testing.assert_allclose(out[4], x[4])  # odd last row untouched
    np.testing.assert_allclose(x[0], [0.0, 10.0])  # input not modified
    # r3 = 0.5 gives both children the pair's midpoint; pair sums are preserved
    out = crossover(x[:4], [0.5, 0.3])
    np.testing.assert_allclose(out[0], [2.0, 6.0])
    np.testing.assert_allclose(out[1], [2.0, 6.0])
    np.testing.assert_allclose(out[2] + out[3], x[2] + x[3])


def test_velocity_update_hand_case():
    # v = 0.5 * 0.5 + 2 * 0.5 * (2 - 1) + 2 * 0.25 * (4 - 1) = 0.25 + 1 + 1.5 = 2.75
    x, v = velocity_update([[1.0]], [[0.5]], [[2.0]], [4.0], 0.5, 2.0, 2.0, 0.5, 0.25, 10.0)
    assert v[0, 0] == pytest.approx(2.75) and x[0, 0] == pytest.approx(3.75)
    x, v = velocity_update([[1.0]], [[0.5]], [[2.0]], [4.0], 0.5, 2.0, 2.0, 0.5, 0.25, 1.0)
    assert v[0, 0] == pytest.approx(1.0) and x[0, 0] == pytest.approx(2.0)  # V_max clamp
    # negative side, two dimensions: v = 0.8 * (-3) + 2 * 1 * (0 - 0) + 2 * 0 * (.) = -2.4
    x, v = velocity_update([[0.0, 5.0]], [[-3.0, 0.0]], [[0.0, 6.0]], [0.0, 5.0],
                           0.8, 2.0, 2.0, [[1.0, 0.5]], [[0.0, 0.0]], 1.0)
    np.testing.assert_allclose(v, [[-1.0, 1.0]])
    np.testing.assert_allclose(x, [[-1.0, 6.0]])


def _sphere(x):
    return 1.0 + np.sum((x - 3.0) ** 2, axis=1)


def _init(n, rng):
    return rng.uniform(-10.0, 10.0, size=(n, 4))


@pytest.mark.parametrize("runner", [run_pso, run_ipso])
def test_optimisers_minimise_a_sphere_and_are_seeded(runner):
    a = runner(_sphere, _init, np.random.default_rng(5), generations=150, v_max=2.0)
    b = runner(_sphere, _init, np.random.default_rng(5), generations=150, v_max=2.0)
    c = runner(_sphere, _init, np.random.default_rng(6), generations=150, v_max=2.0)
    assert a.best_fitness < 1.0 + 1e-2  # from ~60 at the start
    np.testing.assert_allclose(a.best_position, 3.0, atol=0.1)
    np.testing.assert_array_equal(a.best_position, b.best_position)
    np.testing.assert_array_equal(a.history, b.history)
    assert not np.array_equal(a.best_position, c.best_position)
    assert np.all(np.diff(a.history) <= 0.0)  # the global best never gets worse
    assert a.history.shape == (150,)


def test_evaluation_counts():
    ipso = run_ipso(_sphere, _init, np.random.default_rng(0), n_particles=20, generations=7)
    pso = run_pso(_sphere, _init, np.random.default_rng(0), n_particles=20, generations=7)
    assert ipso.evaluations == 20 + 7 * (10 + 10 + 10)  # Steps 3, 5, 6, 8
    assert pso.evaluations == 20 + 7 * 20


@pytest.mark.parametrize(("generations", "stall_limit"), [(25, 10), (40, 3), (9, 10)])
def test_stalled_global_particles_are_reinitialised(generations, stall_limit):
    # A constant objective never improves a personal best, so every global particle
    # stalls: counter 0 at generation 0 and +1 each generation after; at G_L it is
    # restarted (its best reset), improves at once and restarts its count.
    # Restarts per particle: floor((G + 1) / (G_L + 1)).
    n = 12
    out = run_ipso(lambda x: np.full(x.shape[0], 7.0), _init, np.random.default_rng(1),
                   n_particles=n, generations=generations, stall_limit=stall_limit)
    assert out.reinitialisations == (n // 2) * ((generations + 1) // (stall_limit + 1))
