"""Box-QP back ends (auvlab.model.guidance.qp: DAQP and the cvxpy reference) against
independent solvers (scipy BVLS, brute-force enumeration of active sets) and the KKT
conditions checked by hand."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy.optimize import lsq_linear

from auvlab.errors import SolverError
from auvlab.model.guidance.qp import CvxpyBoxQP, kkt_residual, solve_box_qp


def random_box_qp(rng: np.random.Generator, n: int, *, cond: float = 1e3, fixed_share=0.1):
    """SPD E with a chosen spread of eigenvalues, F large enough to push onto bounds."""
    Qm, _ = np.linalg.qr(rng.normal(size=(n, n)))
    eig = np.geomspace(1.0, cond, n) if n > 1 else np.array([2.0])
    E = Qm @ np.diag(eig) @ Qm.T
    E = 0.5 * (E + E.T)
    F = rng.normal(size=n) * rng.uniform(0.5, 5.0) * np.sqrt(cond)
    lo = -rng.uniform(0.0, 2.0, n)
    hi = rng.uniform(0.0, 2.0, n)
    fixed = rng.random(n) < fixed_share
    hi[fixed] = lo[fixed]  # a few fixed variables (lo = hi)
    return E, F, lo, hi


def kkt_by_hand(E, F, lo, hi, x, tol=1e-8):
    """Independent check of the box-QP KKT conditions of min x'Ex + 2F'x."""
    g = E @ x + F
    scale = max(1.0, np.abs(E @ x).max(), np.abs(F).max())
    assert np.all(x >= lo - 1e-12) and np.all(x <= hi + 1e-12)
    for i in range(len(x)):
        at_lo = abs(x[i] - lo[i]) <= 1e-12
        at_hi = abs(x[i] - hi[i]) <= 1e-12
        if at_lo and at_hi:
            continue
        if at_lo:
            assert g[i] >= -tol * scale
        elif at_hi:
            assert g[i] <= tol * scale
        else:
            assert abs(g[i]) <= tol * scale


def brute_force(E, F, lo, hi):
    """Enumerate all 3^n active sets; the unique KKT point is the minimiser."""
    n = len(F)
    best = None
    for pattern in itertools.product((-1, 0, 1), repeat=n):
        x = np.zeros(n)
        free = [i for i in range(n) if pattern[i] == 0]
        for i in range(n):
            if pattern[i] < 0:
                x[i] = lo[i]
            elif pattern[i] > 0:
                x[i] = hi[i]
        if free:
            fixed = [i for i in range(n) if pattern[i] != 0]
            rhs = -F[free] - E[np.ix_(free, fixed)] @ x[fixed]
            x[free] = np.linalg.solve(E[np.ix_(free, free)], rhs)
        if np.any(x < lo - 1e-12) or np.any(x > hi + 1e-12):
            continue
        cost = x @ E @ x + 2 * F @ x
        if best is None or cost < best[0] - 1e-14:
            best = (cost, x)
    return best[1]


def test_matches_bvls_on_random_qps_of_many_sizes():
    rng = np.random.default_rng(11)
    n_active = 0
    for trial in range(300):
        n = int(rng.integers(1, 16))
        E, F, lo, hi = random_box_qp(rng, n, cond=10.0 ** rng.uniform(0, 4), fixed_share=0.0)
        r = solve_box_qp(E, F, lo, hi)
        assert r.status == "optimal", (trial, r)
        x = np.array(r.x)
        # min x'Ex + 2F'x = ||L'x + L^{-1}F||^2 + const, E = L L'
        L = np.linalg.cholesky(E)
        ref = lsq_linear(L.T, -np.linalg.solve(L, F), bounds=(lo, hi),
                         method="bvls", tol=1e-14, lsmr_tol=None)
        cost = x @ E @ x + 2 * F @ x
        ref_cost = ref.x @ E @ ref.x + 2 * F @ ref.x
        assert cost <= ref_cost + 1e-9 * max(1.0, abs(ref_cost))
        assert np.max(np.abs(x - ref.x)) < 1e-6
        kkt_by_hand(E, F, lo, hi, x)
        n_active += int(np.any((x == lo) | (x == hi)))
    assert n_active > 200  # most cases exercise the active set


def test_matches_brute_force_enumeration_exactly():
    rng = np.random.default_rng(5)
    for _ in range(150):
        n = int(rng.integers(1, 6))
        E, F, lo, hi = random_box_qp(rng, n, cond=100.0)
        x = np.array(solve_box_qp(E, F, lo, hi).x)
        assert np.max(np.abs(x - brute_force(E, F, lo, hi))) < 1e-10


def test_interior_minimiser_and_infinite_bounds():
    E = np.array([[4.0, 1.0], [1.0, 3.0]])
    F = np.array([1.0, 2.0])
    expected = -np.linalg.solve(E, F)  # (-1/11, -7/11), well inside
    for lo, hi in [([-1, -1], [1, 1]), ([-math.inf] * 2, [math.inf] * 2)]:
        r = solve_box_qp(E, F, lo, hi)
        assert r.status == "optimal"
        assert np.allclose(r.x, expected, atol=1e-15)


def test_hand_solved_active_case():
    # min (x1^2 + x2^2) + 2 (-3 x1 + 0.5 x2) on [-1,1]^2 -> x1 = 1 (upper), x2 = -0.5
    r = solve_box_qp(np.eye(2), [-3.0, 0.5], [-1, -1], [1, 1])
    assert r.x[0] == 1.0 and r.x[1] == pytest.approx(-0.5, abs=1e-15)  # bound exact
    # coupled: E = [[2,1],[1,2]], F = [-4, 0], box [0, 1]^2: x1 = 1 at upper,
    # then 2 x2 + 1 = 0 -> x2 = -0.5 < 0 -> x2 = 0 at lower; check multipliers by hand:
    # g = E x + F = [2 - 4, 1] = [-2, 1]: -2 <= 0 at upper, 1 >= 0 at lower -> optimal.
    r = solve_box_qp([[2.0, 1.0], [1.0, 2.0]], [-4.0, 0.0], [0, 0], [1, 1])
    assert r.x == (1.0, 0.0) and r.status == "optimal"


def test_warm_start_gives_the_same_answer():
    rng = np.random.default_rng(2)
    for _ in range(50):
        E, F, lo, hi = random_box_qp(rng, 6)
        a = solve_box_qp(E, F, lo, hi)
        b = solve_box_qp(E, F, lo, hi, x0=rng.normal(size=6) * 3)
        assert b.status == "optimal"
        assert np.max(np.abs(np.subtract(a.x, b.x))) < 1e-10


def test_bad_data_gives_status_not_nan_answer():
    r = solve_box_qp([[1.0, 2.0], [2.0, 1.0]], [1.0, 1.0], [-1, -1], [1, 1])
    assert r.status == "not_positive_definite" and not r.optimal
    r = solve_box_qp([[1.0, 0.0], [0.0, math.nan]], [1.0, 1.0], [-1, -1], [1, 1])
    assert r.status == "non_finite_data"
    r = solve_box_qp(np.eye(2), [1.0, 1.0], [1, -1], [0, 1])
    assert r.status == "infeasible_bounds"
    with pytest.raises(SolverError):
        solve_box_qp(np.eye(2), [1.0], [0], [1])

def test_iteration_limit_is_a_status_not_an_answer():
    rng = np.random.default_rng(4)
    E, F, lo, hi = random_box_qp(rng, 6, cond=100.0, fixed_share=0.0)
    assert solve_box_qp(E, F, lo, hi).optimal
    r = solve_box_qp(E, F, lo, hi, max_iter=1)
    assert r.status == "daqp_iteration_limit" and not r.optimal
    assert all(math.isnan(v) for v in r.x)


def test_kkt_residual_flags_a_wrong_point():
    E, F, lo, hi = np.eye(2), np.array([-3.0, 0.5]), np.array([-1.0, -1]), np.array([1.0, 1])
    assert kkt_residual(E, F, lo, hi, [1.0, -0.5]) < 1e-15
    # g = E x + F = [-2, 0.5]: x2 free with g2 = 0.5; scale = max(1, 1 + 3, 0.5) = 4
    assert kkt_residual(E, F, lo, hi, [1.0, 0.0]) == pytest.approx(0.5 / 4.0)
    assert kkt_residual(E, F, lo, hi, [1.5, -0.5]) >= 0.5  # outside the box


def test_cvxpy_backend_agrees_on_random_qps():
    rng = np.random.default_rng(8)
    solver = CvxpyBoxQP(5)
    assert solver.problem.is_dpp()
    for _ in range(60):
        E, F, lo, hi = random_box_qp(rng, 5, cond=50.0)
        a = solve_box_qp(E, F, lo, hi)
        b = solver.solve(E, F, lo, hi)
        assert b.status == "optimal" and b.iterations > 0 and b.solve_time > 0
        assert np.max(np.abs(np.subtract(a.x, b.x))) < 1e-7


def test_cvxpy_backend_reports_bad_data():
    solver = CvxpyBoxQP(2)
    r = solver.solve([[1.0, 2.0], [2.0, 1.0]], [0.0, 0.0], [-1, -1], [1, 1])
    assert r.status == "not_positive_definite" and all(math.isnan(v) for v in r.x)
