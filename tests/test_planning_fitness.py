"""Fitness (14): length, obstacle count N1 and curvature count N2, checked independently."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from auvlab.planning.fitness import evaluate_paths, sample_paths
from auvlab.settings.seabed import Seabed

# Sec. 5.1's hills, typed again (independent of auvlab.settings.seabed).
_HILLS = list(zip([20, 50, 80, 10, 40, 70, 30, 60, 90, 20, 50, 80],
                  [-80, -80, -80, -60, -60, -60, -40, -40, -40, -20, -20, -20],
                  [11, 4, 11, 8, 14, 4, 4, 11, 8, 11, 8, 11],
                  [0.01, 0.05, 0.01, 0.05, 0.02, 0.05, 0.05, 0.01, 0.05, 0.01, 0.05, 0.01],
                  strict=True))


def depth_by_hand(x: float, y: float) -> float:
    return 10.0 - sum(h * math.exp(-k * ((x - xo) ** 2 + (y - yo) ** 2))
                      for xo, yo, h, k in _HILLS)


START = np.array([0.0, -10.0, 5.0])
END = np.array([100.0, -100.0, 5.0])
# A hand-made detour threading between the hills at 5 m depth.
DETOUR = np.array([[0.0, -10.0, 5.0], [15.0, -30.0, 5.0], [33.0, -43.0, 5.0],
                   [55.0, -65.0, 5.0], [73.0, -87.0, 5.0], [100.0, -100.0, 5.0]])


def scipy_samples(waypoints, d_omega):
    """Positions, curvature of the natural spline on integer knots, by scipy."""
    n = waypoints.shape[0]
    cs = CubicSpline(np.arange(n), waypoints, bc_type="natural", axis=0)
    sigma = np.linspace(0.0, n - 1, round((n - 1) / d_omega) + 1)
    p, d1, d2 = cs(sigma), cs(sigma, 1), cs(sigma, 2)
    cross = np.cross(d1, d2)
    kappa = np.linalg.norm(cross, axis=1) / np.linalg.norm(d1, axis=1) ** 3
    return p, kappa


def test_straight_line_hits_hills():
    n_s, d_omega = 5, 0.02
    line = START + np.linspace(0, 1, n_s + 1)[:, None] * (END - START)
    s = evaluate_paths(line, Seabed(), d_omega, 0.1)
    # the natural spline through equally spaced collinear points is the line itself,
    # so its samples are start + (i / 250)(end - start); count those inside a hill
    m = round(n_s / d_omega)
    inside = 0
    for i in range(m + 1):
        x, y, z = START + (i / m) * (END - START)
        inside += z > depth_by_hand(x, y)
    assert inside > 10
    assert int(s.n1) == inside
    assert int(s.n2) == 0
    assert float(s.length) == pytest.approx(math.hypot(100.0, 90.0), rel=1e-12)
    assert float(s.fitness) == pytest.approx(math.hypot(100.0, 90.0) * (1 + inside))
    assert float(s.max_curvature) == pytest.approx(0.0, abs=1e-12)
    assert not bool(s.feasible)


def test_detour_is_clear_of_the_seabed():
    s = evaluate_paths(DETOUR, Seabed(), 0.02, 0.1)
    p, kappa = scipy_samples(DETOUR, 0.02)
    water = np.array([depth_by_hand(x, y) - z for x, y, z in p])
    assert water.min() > 0.5  # independent: clear everywhere on the samples
    assert int(s.n1) == 0 and int(s.n2) == 0 and bool(s.feasible)
    length = np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1))
    assert float(s.length) == pytest.approx(length, rel=1e-10)
    assert float(s.fitness) == pytest.approx(length, rel=1e-10)
    assert float(s.max_curvature) == pytest.approx(kappa.max(), rel=1e-8)
    assert float(s.min_clearance) == pytest.approx(water.min(), abs=1e-9)
    # denser sampling of scipy's spline: still clear (no clipping between samples)
    p_dense, _ = scipy_samples(DETOUR, 0.001)
    assert min(depth_by_hand(x, y) - z for x, y, z in p_dense) > 0.5


def test_clearance_margin_counts_samples_too_close():
    p, _ = scipy_samples(DETOUR, 0.02)
    water = np.array([depth_by_hand(x, y) - z for x, y, z in p])
    margin = float(np.quantile(water, 0.1))  # about 10 % of samples closer than this
    expected = int(np.count_nonzero(water < margin))
    s = evaluate_paths(DETOUR, Seabed(), 0.02, 0.1, clearance=margin)
    assert expected > 0
    assert int(s.n1) == expected


def test_curvature_count_n2():
    zigzag = np.array([[0.0, 0.0, 5.0], [10.0, 0.0, 5.0], [10.0, 10.0, 5.0],
                       [20.0, 10.0, 5.0], [20.0, 25.0, 5.0]])
    flat = Seabed(xi_o=(), eta_o=(), H_o=(), k_xi=(), k_eta=())
    _, kappa = scipy_samples(zigzag, 0.01)
    for c_max in (0.1, 0.2, 0.35):
        assert np.min(np.abs(kappa - c_max)) > 1e-6  # no sample on the threshold
        expected = int(np.count_nonzero(kappa > c_max))
        s = evaluate_paths(zigzag, flat, 0.01, c_max)
        assert expected > 0
        assert int(s.n2) == expected
        assert int(s.n1) == 0
        assert float(s.fitness) == pytest.approx(float(s.length) * (1 + expected))


def test_samples_above_the_surface_count_as_obstacle_hits():
    flat = Seabed(xi_o=(), eta_o=(), H_o=(), k_xi=(), k_eta=())
    up = np.array([[0.0, 0.0, 1.0], [10.0, 0.0, -1.0], [20.0, 0.0, 1.0]])
    p, _ = scipy_samples(up, 0.02)
    s = evaluate_paths(up, flat, 0.02, 10.0)
    assert int(s.n1) == int(np.count_nonzero(p[:, 2] < 0.0)) > 0


def test_swarm_is_evaluated_at_once_and_matches_one_by_one():
    rng = np.random.default_rng(4)
    swarm = np.repeat(DETOUR[None], 12, axis=0)
    swarm[:, 1:-1, :2] += rng.normal(scale=6.0, size=(12, 4, 2))
    sb = Seabed()
    s = evaluate_paths(swarm, sb, 0.02, 0.1)
    assert s.fitness.shape == (12,)
    for i in range(12):
        one = evaluate_paths(swarm[i], sb, 0.02, 0.1, reference=True)
        assert float(s.fitness[i]) == pytest.approx(float(one.fitness), rel=1e-12)
        assert int(s.n1[i]) == int(one.n1) and int(s.n2[i]) == int(one.n2)
    planar = evaluate_paths(swarm, sb, 0.02, 0.1, planar=True)
    np.testing.assert_allclose(planar.fitness, s.fitness, rtol=1e-12)
    np.testing.assert_allclose(planar.max_curvature, s.max_curvature, rtol=1e-10)
    batch = evaluate_paths(swarm.reshape(3, 4, 6, 3), sb, 0.02, 0.1)
    np.testing.assert_allclose(batch.fitness.reshape(12), s.fitness)
    pos, kappa = sample_paths(swarm, 0.02)
    assert pos.shape == (12, 251, 3) and kappa.shape == (12, 251)


@pytest.mark.parametrize("plane", ["horizontal", "vertical", "3d"])
def test_swarm_fitness_is_evaluate_paths_fitness_bit_for_bit(plane: str) -> None:
    """The optimiser's objective (contiguous x/y/z samples, no unused statistics) gives
    exactly evaluate_paths(...).fitness, on swarms that hit hills and exceed c_max."""
    from auvlab.planning.fitness import swarm_fitness
    from auvlab.planning.planner import make_encoding
    from auvlab.settings.planner import PlannerSettings

    s = PlannerSettings(plane=plane)
    enc = make_encoding(s)
    rng = np.random.default_rng(5)
    planar = plane == "horizontal"
    for i in range(40):
        x = enc.initial_positions(7 + i % 5, rng, s.init, s.init_spread * (1 + i % 4),
                                  s.init_depth_spread * (1 + i % 3))
        pts = enc.decode(x)
        ref = evaluate_paths(pts, s.seabed, s.d_omega, s.c_max, s.clearance, planar=planar)
        got = swarm_fitness(pts, s.seabed, s.d_omega, s.c_max, s.clearance, planar=planar)
        assert np.array_equal(got.view(np.int64), ref.fitness.view(np.int64))
