"""plan_path / plan_many: reproducibility, consistency, and the paper's Sec. 5.1 result."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from auvlab.errors import ParameterError
from auvlab.planning.planner import plan_many, plan_path, plan_statistics
from auvlab.settings.planner import PlannerSettings

_HILLS = list(zip([20, 50, 80, 10, 40, 70, 30, 60, 90, 20, 50, 80],
                  [-80, -80, -80, -60, -60, -60, -40, -40, -40, -20, -20, -20],
                  [11, 4, 11, 8, 14, 4, 4, 11, 8, 11, 8, 11],
                  [0.01, 0.05, 0.01, 0.05, 0.02, 0.05, 0.05, 0.01, 0.05, 0.01, 0.05, 0.01],
                  strict=True))


def depth_by_hand(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    return 10.0 - sum(h * np.exp(-k * ((x - xo) ** 2 + (y - yo) ** 2))
                      for xo, yo, h, k in _HILLS)


def independent_check(waypoints: np.ndarray, d_omega: float, c_max: float):
    """(L, N1, N2, min clearance) of the natural spline by scipy and (58) by hand."""
    n = waypoints.shape[0]
    cs = CubicSpline(np.arange(n), waypoints, bc_type="natural", axis=0)
    sigma = np.linspace(0.0, n - 1, round((n - 1) / d_omega) + 1)
    p, d1, d2 = cs(sigma), cs(sigma, 1), cs(sigma, 2)
    kappa = np.linalg.norm(np.cross(d1, d2), axis=1) / np.linalg.norm(d1, axis=1) ** 3
    water = depth_by_hand(p[:, 0], p[:, 1]) - p[:, 2]
    length = float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))
    return length, int(np.sum(water < 0)), int(np.sum(kappa > c_max)), float(water.min())


@pytest.fixture(scope="module")
def short_settings():
    return PlannerSettings(generations=40)


def test_same_seed_same_plan_different_seeds_differ(short_settings):
    a = plan_path(short_settings, 11)
    b = plan_path(short_settings, 11)
    c = plan_path(short_settings, 12)
    np.testing.assert_array_equal(a.waypoints, b.waypoints)
    np.testing.assert_array_equal(a.history, b.history)
    assert a.fitness == b.fitness
    assert not np.array_equal(a.waypoints, c.waypoints)
    for pso in (short_settings.with_changes(method="pso"),):
        np.testing.assert_array_equal(plan_path(pso, 3).waypoints, plan_path(pso, 3).waypoints)


def test_result_is_consistent_with_an_independent_evaluation(short_settings):
    r = plan_path(short_settings, 2)
    assert r.waypoints.shape == (6, 3)
    np.testing.assert_allclose(r.waypoints[0], short_settings.start)
    np.testing.assert_allclose(r.waypoints[-1], short_settings.end)
    np.testing.assert_allclose(r.waypoints[:, 2], 5.0)  # horizontal plane at 5 m
    length, n1, n2, _ = independent_check(r.waypoints, 0.02, 0.1)
    assert r.length == pytest.approx(length, rel=1e-10)
    assert (r.n1, r.n2) == (n1, n2)
    assert r.fitness == pytest.approx(length * (1 + n1 + n2), rel=1e-10)
    assert r.history.shape == (40,) and r.history[-1] == pytest.approx(r.fitness)
    assert np.all(np.diff(r.history) <= 0) and r.initial_fitness >= r.history[0]
    # the dense re-check, independently at d_omega / 20
    _, dn1, dn2, clr = independent_check(r.waypoints, 0.001, 0.1)
    assert r.dense.d_omega == pytest.approx(0.001)
    assert (r.dense.n1, r.dense.n2) == (dn1, dn2)
    assert r.dense.min_clearance == pytest.approx(clr, abs=1e-9)
    assert r.method == "ipso" and r.seed == 2


def test_progress_is_reported_every_generation(short_settings):
    seen = []
    plan_path(short_settings, 0, progress=lambda g, f: seen.append((g, f)))
    assert [g for g, _ in seen] == list(range(1, 41))
    assert all(b[1] <= a[1] for a, b in zip(seen, seen[1:], strict=False))


def test_bad_seed_and_settings():
    with pytest.raises(ParameterError) as exc:
        plan_path(PlannerSettings(), -1)
    assert exc.value.field == "seed"
    with pytest.raises(ParameterError) as exc:
        plan_path({"method": "ipso"}, 0)  # type: ignore[arg-type]
    assert exc.value.field == "settings"
    with pytest.raises(ParameterError) as exc:
        plan_many(PlannerSettings(), [])
    assert exc.value.field == "seeds"


def test_vertical_and_3d_planes():
    flat_start, flat_end = (0.0, -50.0, 5.0), (100.0, -50.0, 5.0)
    v = plan_path(PlannerSettings(plane="vertical", start=flat_start, end=flat_end,
                                  generations=60), 0)
    np.testing.assert_allclose(v.waypoints[:, 1], -50.0)  # stays in the plane eta = -50
    _, n1, n2, _ = independent_check(v.waypoints, 0.02, 0.1)
    assert (v.n1, v.n2) == (n1, n2) == (0, 0)
    t = plan_path(PlannerSettings(plane="3d", generations=60), 0)
    assert t.waypoints.shape == (6, 3)
    _, n1, n2, _ = independent_check(t.waypoints, 0.02, 0.1)
    assert (t.n1, t.n2) == (n1, n2) == (0, 0)
    assert np.ptp(t.waypoints[:, 2]) > 0.0  # depth was optimised


def test_statistics():
    batch = plan_many(PlannerSettings(generations=15, method="pso"), [0, 1, 2, 3])
    f = [r.fitness for r in batch.results]
    s = batch.statistics
    assert s.runs == 4
    assert s.mean == pytest.approx(sum(f) / 4)
    assert s.median == pytest.approx(sorted(f)[1] / 2 + sorted(f)[2] / 2)
    assert (s.min, s.max) == (min(f), max(f))
    assert s.feasible_share == sum(r.n1 == 0 and r.n2 == 0 for r in batch.results) / 4
    assert s.dense_feasible_share == sum(r.dense.feasible for r in batch.results) / 4
    assert any(batch.best is r for r in batch.results)
    assert plan_statistics(batch.results) == s
    assert [r.seed for r in batch.results] == [0, 1, 2, 3]


def test_paper_case_ipso_over_20_seeds_is_feasible_with_mean_at_most_137():
    """Sec. 5.1 with the paper's parameters and the documented best initialisation
    ("lateral", the default). The shortest feasible spline is near 136.0 (straight line
    134.5); the paper reports means of 151.2 (PSO) and 141.4 (IPSO)."""
    ipso = plan_many(PlannerSettings(), range(20))
    assert all(r.n1 == 0 and r.n2 == 0 for r in ipso.results)
    assert ipso.statistics.mean <= 137.0
    assert ipso.statistics.min > 135.9  # nothing shorter than the shortest feasible path
    for r in ipso.results:  # independent re-check of every path
        length, n1, n2, _ = independent_check(r.waypoints, 0.02, 0.1)
        assert (n1, n2) == (0, 0) and r.fitness == pytest.approx(length, rel=1e-10)
        assert r.dense.min_clearance > -0.05  # at worst grazes a hill by centimetres
    # traditional PSO with the same start, beside it: feasible, but worse on average
    pso = plan_many(PlannerSettings(method="pso"), range(20))
    assert pso.statistics.feasible_share == 1.0
    assert pso.statistics.mean > ipso.statistics.mean
    assert math.isfinite(pso.statistics.max)
