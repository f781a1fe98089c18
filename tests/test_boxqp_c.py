"""The C box-QP solver (fmu/boxqp.c) on thousands of random strictly convex
box-constrained QPs, minimise U^T E U + 2 U^T F s.t. lb <= U <= ub.

Independent answers: brute force over every active set (3^n linear systems, numpy) for
n <= 6, an independent numpy KKT check for every case, and cvxpy (CLARABEL) for a sample.
The Python engine's solver (DAQP, a different algorithm: dual active set) and scipy's BVLS
must give the same minimiser to round-off, and the C core's MPC channels the same first
moves as the Python guidance on the whole QP (43).
"""

from __future__ import annotations

import ctypes
import itertools
import math
from pathlib import Path

import numpy as np
import pytest

from auvlab.fmu.build import compile_shared, sources_dir

OK, MAX_ITER, NOT_PD, INFEASIBLE, NON_FINITE, KKT_FAILED, BAD_INPUT = range(7)
DBL = ctypes.POINTER(ctypes.c_double)


@pytest.fixture(scope="module")
def lib(tmp_path_factory: pytest.TempPathFactory) -> ctypes.CDLL:
    src = sources_dir()
    out = tmp_path_factory.mktemp("boxqp") / "libboxqp.so"
    compile_shared([src / "boxqp.c"], out, [src], hide_symbols=False, werror=True,
                   defines=["BOXQP_PUBLIC"])
    so = ctypes.CDLL(str(out))
    so.boxqp_solve.restype = ctypes.c_int
    so.boxqp_solve.argtypes = [ctypes.c_int, DBL, DBL, DBL, DBL, DBL, ctypes.c_int,
                               ctypes.c_double, DBL, ctypes.POINTER(ctypes.c_int), DBL]
    so.boxqp_kkt_residual.restype = ctypes.c_double
    so.boxqp_kkt_residual.argtypes = [ctypes.c_int, DBL, DBL, DBL, DBL, DBL]
    return so


def _ptr(a: np.ndarray | None) -> DBL | None:
    return None if a is None else a.ctypes.data_as(DBL)


def solve_c(lib: ctypes.CDLL, E: np.ndarray, F: np.ndarray, lb: np.ndarray, ub: np.ndarray,
            x0: np.ndarray | None = None) -> tuple[np.ndarray, int, int, float]:
    n = len(F)
    E = np.ascontiguousarray(E, dtype=float)
    F, lb, ub = (np.ascontiguousarray(a, dtype=float) for a in (F, lb, ub))
    x0 = None if x0 is None else np.ascontiguousarray(x0, dtype=float)
    U = np.zeros(n)
    it = ctypes.c_int(0)
    kkt = ctypes.c_double(0.0)
    st = lib.boxqp_solve(n, _ptr(E), _ptr(F), _ptr(lb), _ptr(ub), _ptr(x0), 0, 1e-9,
                         _ptr(U), ctypes.byref(it), ctypes.byref(kkt))
    return U, st, it.value, kkt.value


def random_qp(rng: np.random.Generator, n: int, all_kinds: bool = True,
              ) -> tuple[np.ndarray, ...]:
    """SPD E with condition number up to 1e4, F scaled so that bounds are often active,
    bounds of every kind (``all_kinds``): two-sided, one-sided, free, fixed (lb == ub)."""
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    eig = 10.0 ** rng.uniform(-2, 2, n)
    E = (Q * eig) @ Q.T
    E = 0.5 * (E + E.T)
    F = rng.standard_normal(n) * 10.0 ** rng.uniform(-1, 1.5)
    lb = -rng.uniform(0.0, 2.0, n)
    ub = rng.uniform(0.0, 2.0, n)
    kind = rng.integers(0, 10, n) if all_kinds else np.full(n, 9)
    lb[kind == 0] = -np.inf
    ub[kind == 1] = np.inf
    lb[kind == 2] = rng.uniform(0.1, 1.0, (kind == 2).sum())  # box away from 0
    ub[kind == 2] = lb[kind == 2] + rng.uniform(0.0, 1.0, (kind == 2).sum())
    fixed = kind == 3
    ub[fixed] = lb[fixed]
    return E, F, lb, ub


def brute_force(E: np.ndarray, F: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> np.ndarray:
    """The minimiser by trying every active set: free / at lb / at ub for each variable."""
    n = len(F)
    choices = []
    for i in range(n):
        c = [0]
        if np.isfinite(lb[i]):
            c.append(-1)
        if np.isfinite(ub[i]) and ub[i] != lb[i]:
            c.append(1)
        if lb[i] == ub[i]:
            c = [-1]
        choices.append(c)
    pats = np.array(list(itertools.product(*choices)), dtype=int)
    m = len(pats)
    M = np.broadcast_to(E, (m, n, n)).copy()
    rhs = np.broadcast_to(-F, (m, n)).copy()
    eye = np.eye(n)
    for i in range(n):
        for side, bound in ((-1, lb[i]), (1, ub[i])):
            rows = pats[:, i] == side
            M[rows, i, :] = eye[i]
            rhs[rows, i] = bound
    X = np.linalg.solve(M, rhs[..., None])[..., 0]
    G = X @ E.T + F
    scale = max(1.0, float(np.max(np.abs(E) @ np.abs(X).max(axis=0) + np.abs(F))))
    tol = 1e-9 * scale
    feas = np.all((lb - 1e-12 <= X) & (ub + 1e-12 >= X), axis=1)
    sign_ok = np.all(np.where(pats == -1, -tol <= G, True) & np.where(pats == 1, tol >= G, True)
                     | (lb == ub), axis=1)
    ok = feas & sign_ok
    assert ok.any(), "no KKT point among the active sets"
    cost = np.einsum("ij,jk,ik->i", X, E, X) + 2.0 * X @ F
    cand = np.where(ok)[0]
    return X[cand[np.argmin(cost[cand])]]


def kkt_violation(E: np.ndarray, F: np.ndarray, lb: np.ndarray, ub: np.ndarray,
                  x: np.ndarray) -> float:
    """Independent numpy KKT check (scaled like the solvers')."""
    g = E @ x + F
    scale = max(1.0, float(np.max(np.abs(E) @ np.abs(x) + np.abs(F))))
    band = 1e-12 * (1.0 + np.abs(x))
    at_lo = x - lb <= band
    at_hi = ub - x <= band
    v = np.where(at_lo & at_hi, 0.0, np.where(at_lo, -g, np.where(at_hi, g, np.abs(g))))
    feas = np.maximum(lb - x, x - ub)
    return float(max(np.max(np.maximum(v, 0.0)) / scale, np.max(np.maximum(feas, 0.0))))


def test_thousands_of_small_qps_match_brute_force(lib: ctypes.CDLL) -> None:
    rng = np.random.default_rng(20240601)
    n_active = n_all_active = n_none = 0
    worst = 0.0
    cases = 3000
    for _ in range(cases):
        n = int(rng.integers(1, 7))
        E, F, lb, ub = random_qp(rng, n)
        U, st, it, kkt = solve_c(lib, E, F, lb, ub)
        assert st == OK, (st, E, F, lb, ub)
        ref = brute_force(E, F, lb, ub)
        worst = max(worst, float(np.max(np.abs(U - ref))))
        assert np.all(lb <= U) and np.all(ub >= U)
        assert kkt_violation(E, F, lb, ub, U) < 1e-10
        assert kkt == pytest.approx(lib.boxqp_kkt_residual(n, _ptr(np.ascontiguousarray(E)),
                                    _ptr(F), _ptr(lb), _ptr(ub), _ptr(U)))
        active = np.sum((lb == U) | (ub == U))
        n_active += active > 0
        n_all_active += active == n
        n_none += active == 0
        assert 1 <= it <= 10 * n + 20
    assert worst < 1e-8, worst
    # the test exercises the active-set logic, not just the unconstrained solve
    assert n_active > 0.6 * cases and n_none > 0.1 * cases and n_all_active > 0.1 * cases


def test_larger_qps_pass_the_kkt_check_and_match_daqp_and_bvls(lib: ctypes.CDLL) -> None:
    from scipy.optimize import lsq_linear

    from auvlab.model.guidance.qp import solve_box_qp

    rng = np.random.default_rng(7)
    for k in range(1000):
        n = int(rng.integers(6, 13))
        E, F, lb, ub = random_qp(rng, n)
        U, st, it, kkt = solve_c(lib, E, F, lb, ub)
        assert st == OK
        assert kkt_violation(E, F, lb, ub, U) < 1e-10
        d = solve_box_qp(E, F, lb, ub)
        assert d.status == "optimal"
        scale = 1.0 + float(np.max(np.abs(U)))
        assert np.max(np.abs(U - np.array(d.x))) < 1e-9 * scale
        # both exact: the same active set, bounds hit exactly
        assert np.array_equal(lb == U, np.array(d.x) == lb)
        assert np.array_equal(ub == U, np.array(d.x) == ub)
        if k % 10 == 0 and np.all(lb < ub):  # BVLS wants lb < ub
            L = np.linalg.cholesky(E)  # U'EU + 2F'U = ||L'U + L^-1 F||^2 + const
            ref = lsq_linear(L.T, -np.linalg.solve(L, F), bounds=(lb, ub), method="bvls",
                             tol=1e-14, lsmr_tol=None)
            assert np.max(np.abs(U - ref.x)) < 1e-8 * scale


def test_matches_cvxpy_clarabel(lib: ctypes.CDLL) -> None:
    cp = pytest.importorskip("cvxpy")
    rng = np.random.default_rng(3)
    for _ in range(100):
        n = int(rng.integers(2, 13))
        E, F, lb, ub = random_qp(rng, n, all_kinds=False)
        U, st, _, _ = solve_c(lib, E, F, lb, ub)
        x = cp.Variable(n)
        L = np.linalg.cholesky(E)
        prob = cp.Problem(cp.Minimize(cp.sum_squares(L.T @ x) + 2 * F @ x), [x >= lb, x <= ub])
        prob.solve(solver="CLARABEL", tol_gap_abs=1e-10, tol_gap_rel=1e-10, tol_feas=1e-10)
        # the interior point answer is accurate to its tolerance, not to round-off
        assert np.max(np.abs(U - x.value)) < 1e-6 * (1 + np.max(np.abs(U)))
        cost_c = U @ E @ U + 2 * F @ U
        cost_x = np.clip(x.value, lb, ub) @ E @ np.clip(x.value, lb, ub) + 2 * F @ np.clip(
            x.value, lb, ub)
        assert cost_c <= cost_x + 1e-9 * (1 + abs(cost_x))


def test_boxqp_c_on_the_channel_blocks_gives_the_whole_qp_minimiser(lib: ctypes.CDLL) -> None:
    """The C core solves (43) as two Nc-variable channel QPs (theta moves at even, psi
    moves at odd places of U): boxqp.c on the channel blocks of the numpy-built QP,
    side by side, gives the DAQP minimiser of the whole QP, so the decoupling is exact.
    (The C core's own construction of the channels is covered by the trajectory
    comparisons of tests/test_engine.py.)"""
    from auvlab.model.guidance.mpc import build_qp
    from auvlab.model.guidance.qp import solve_box_qp
    from auvlab.settings.scenario import MPCSettings

    rng = np.random.default_rng(11)
    s = MPCSettings(Delta_L=0.5)
    for _ in range(500):
        y_e, z_e = rng.normal(0, 5, 2)
        theta_e, psi_e = rng.normal(0, 0.5, 2)
        qp = build_qp(s, 1.0, 0.1, y_e, z_e, theta_e, psi_e)
        whole = solve_box_qp(qp.E, qp.F, qp.lo, qp.hi)
        assert whole.status == "optimal"
        for ch in (slice(0, None, 2), slice(1, None, 2)):
            E = np.ascontiguousarray(qp.E[ch, ch])
            U, st, _, _ = solve_c(lib, E, qp.F[ch].copy(), qp.lo[ch].copy(), qp.hi[ch].copy())
            assert st == OK
            np.testing.assert_allclose(U, np.array(whole.x)[ch], rtol=0, atol=1e-12)


def test_warm_start_reaches_the_same_minimiser(lib: ctypes.CDLL) -> None:
    rng = np.random.default_rng(5)
    for _ in range(300):
        n = int(rng.integers(1, 9))
        E, F, lb, ub = random_qp(rng, n)
        cold, st, _, _ = solve_c(lib, E, F, lb, ub)
        warm, st2, _, _ = solve_c(lib, E, F, lb, ub, x0=rng.normal(0, 3, n))
        assert st == st2 == OK
        np.testing.assert_allclose(warm, cold, rtol=0, atol=1e-9)


def test_bad_data_gives_a_status_not_a_crash(lib: ctypes.CDLL) -> None:
    E = np.eye(3)
    F = np.ones(3)
    lb, ub = -np.ones(3), np.ones(3)
    _, st, _, _ = solve_c(lib, -E, F, lb, ub)
    assert st == NOT_PD
    _, st, _, _ = solve_c(lib, E, F, ub, lb)
    assert st == INFEASIBLE
    U, st, _, _ = solve_c(lib, E, np.array([1.0, math.nan, 0.0]), lb, ub)
    assert st == NON_FINITE and np.all(np.isnan(U))
    _, st, _, _ = solve_c(lib, E, F, np.array([0.0, math.nan, 0.0]), ub)
    assert st == INFEASIBLE
    big = np.eye(17)
    U = np.zeros(17)
    assert lib.boxqp_solve(17, _ptr(big), _ptr(np.ones(17)), _ptr(-np.ones(17)),
                           _ptr(np.ones(17)), None, 0, 0.0, _ptr(U), None, None) == BAD_INPUT
    # all variables fixed: the answer is the bounds, whatever E is
    U, st, _, _ = solve_c(lib, E, F, np.full(3, 0.5), np.full(3, 0.5))
    assert st == OK and np.all(U == 0.5)


def test_sources_compile_cleanly(tmp_path: Path) -> None:
    src = sources_dir()
    compile_shared([src / "boxqp.c"], tmp_path / "x.so", [src], hide_symbols=False,
                   werror=True, defines=["_FORTIFY_SOURCE=2"])
