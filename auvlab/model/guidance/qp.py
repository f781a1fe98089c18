"""QP back ends for the MPC guidance law: the box-constrained QP (43).

With the box (36)-(37) and the stability conditions (40) written as bounds on the first
move (see [`auvlab.model.guidance.mpc.move_bounds()`][auvlab.model.guidance.mpc.move_bounds]),
problem (43) is

    minimise   U^T E U + 2 F^T U     subject to   lo <= U <= hi,

with E symmetric positive definite (E = Theta^T Qbar Theta + Rbar, Rbar > 0). It is
strictly convex, so it has exactly one minimiser, and two exact solvers must agree on it to
round-off. Two back ends are offered:

* [`solve_box_qp()`][auvlab.model.guidance.qp.solve_box_qp] - a primal active-set method written
  with
plain loops over Python
  floats (no numpy), so that it ports line by line to C. It terminates exactly at the KKT
  point (the last iterate is the solution of a linear system on the final active set) and
  checks the KKT residual before it reports ``"optimal"``.
* [`CvxpyBoxQP`][auvlab.model.guidance.qp.CvxpyBoxQP] - the readable reference: a cvxpy problem
  built once
with
  ``cp.Parameter``s (DPP-compliant), re-solved with new data every step.

Both return a [`QPResult`][auvlab.model.guidance.qp.QPResult] carrying the solution, status,
iteration
count and the
wall time of the solve.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from auvlab.errors import SolverError

__all__ = ["QPResult", "solve_box_qp", "active_set_box_qp", "kkt_residual", "CvxpyBoxQP"]

# Variable states in the working set of the active-set method.
FREE = 0
AT_LOWER = -1
AT_UPPER = 1


@dataclass(frozen=True)
class QPResult:
    """Outcome of one box-QP solve.

    Attributes:
        x: the minimiser U (tuple of floats; NaNs only if the solve failed).
        status: "optimal" when the KKT conditions hold to tolerance; otherwise a short
            reason ("max_iter", "kkt_check_failed", "not_positive_definite",
            "infeasible_bounds", "non_finite_data", or the solver's own status).
        iterations: active-set iterations (one per linear solve on a working set) for the
            fast solver; the solver's iteration count for cvxpy.
        solve_time: wall time of the solve in seconds.
        kkt_residual: scaled KKT residual of ``x``
            (see [`kkt_residual()`][auvlab.model.guidance.qp.kkt_residual]).
    """

    x: tuple[float, ...]
    status: str
    iterations: int
    solve_time: float
    kkt_residual: float = math.nan

    @property
    def optimal(self) -> bool:
        return self.status == "optimal"


# --------------------------------------------------------------------------------------
# Small dense linear algebra on lists of floats (mirrors the C port)
# --------------------------------------------------------------------------------------
def _cholesky_solve_sub(E: Sequence[Sequence[float]], idx: list[int],
                        rhs: list[float]) -> list[float] | None:
    """Solve E[idx, idx] z = rhs by Cholesky (E[idx, idx] = L L^T); None if not SPD."""
    m = len(idx)
    L = [[0.0] * m for _ in range(m)]
    for r in range(m):
        Er = E[idx[r]]
        Lr = L[r]
        for c in range(r + 1):
            Lc = L[c]
            s = Er[idx[c]]
            for k in range(c):
                s -= Lr[k] * Lc[k]
            if r == c:
                if not s > 0.0:  # also catches NaN
                    return None
                Lr[r] = math.sqrt(s)
            else:
                Lr[c] = s / Lc[c]
    # forward substitution L w = rhs
    w = [0.0] * m
    for r in range(m):
        s = rhs[r]
        Lr = L[r]
        for k in range(r):
            s -= Lr[k] * w[k]
        w[r] = s / Lr[r]
    # back substitution L^T z = w
    z = [0.0] * m
    for r in range(m - 1, -1, -1):
        s = w[r]
        for k in range(r + 1, m):
            s -= L[k][r] * z[k]
        z[r] = s / L[r][r]
    return z


def _gradient_and_scale(E: Sequence[Sequence[float]], F: Sequence[float],
                        x: Sequence[float]) -> tuple[list[float], float]:
    """g = E x + F (half the gradient of U^T E U + 2 F^T U) and the scale
    max(1, max_i sum_j |E_ij x_j| + |F_i|) that makes tolerances relative."""
    n = len(x)
    g = [0.0] * n
    scale = 1.0
    for i in range(n):
        Ei = E[i]
        s = F[i]
        t = abs(s)
        for j in range(n):
            v = Ei[j] * x[j]
            s += v
            t += abs(v)
        g[i] = s
        if t > scale:
            scale = t
    return g, scale


def kkt_residual(E: Any, F: Any, lo: Any, hi: Any, x: Any) -> float:
    """Scaled KKT residual of ``x`` for min U^T E U + 2 F^T U s.t. lo <= U <= hi.

    With g = E x + F (the multiplier of bound i is |g_i| up to sign), the KKT conditions of
    the box QP are: lo <= x <= hi; g_i = 0 where lo_i < x_i < hi_i; g_i >= 0 where
    x_i = lo_i; g_i <= 0 where x_i = hi_i. The residual is the largest violation of these,
    the stationarity terms divided by max(1, max_i sum_j |E_ij x_j| + |F_i|). A bound
    counts as active within 1e-12 (1 + |x_i|) of x_i.
    """
    Ef = np.asarray(E, dtype=float).tolist()
    Ff = np.asarray(F, dtype=float).tolist()
    lof = np.asarray(lo, dtype=float).tolist()
    hif = np.asarray(hi, dtype=float).tolist()
    xf = np.asarray(x, dtype=float).tolist()
    return _kkt_residual(Ef, Ff, lof, hif, xf)


def _kkt_residual(E: Sequence[Sequence[float]], F: Sequence[float], lo: Sequence[float],
                  hi: Sequence[float], x: Sequence[float]) -> float:
    g, scale = _gradient_and_scale(E, F, x)
    return _kkt_from_gradient(g, scale, lo, hi, x)


def _kkt_from_gradient(g: Sequence[float], scale: float, lo: Sequence[float],
                       hi: Sequence[float], x: Sequence[float]) -> float:
    """The KKT residual of [`kkt_residual()`][auvlab.model.guidance.qp.kkt_residual] given g = E x
    + F and
    its scale."""
    worst = 0.0
    for i in range(len(x)):
        xi = x[i]
        band = 1e-12 * (1.0 + abs(xi))
        v = max(lo[i] - xi, xi - hi[i])  # primal feasibility (absolute)
        if v > worst:
            worst = v
        at_lo = xi - lo[i] <= band
        at_hi = hi[i] - xi <= band
        if at_lo and at_hi:
            v = 0.0  # fixed variable: any multiplier sign is fine
        elif at_lo:
            v = -g[i]
        elif at_hi:
            v = g[i]
        else:
            v = abs(g[i])
        v /= scale
        if v > worst:
            worst = v
    if not math.isfinite(worst):
        return math.inf
    return worst


# --------------------------------------------------------------------------------------
# Fast exact solver: primal active set
# --------------------------------------------------------------------------------------
def solve_box_qp(E: Any, F: Any, lo: Any, hi: Any, *, x0: Any = None,
                 max_iter: int | None = None, tol: float = 1e-9) -> QPResult:
    """Exact minimiser of U^T E U + 2 F^T U subject to lo <= U <= hi (E SPD), eq. (43).

    Converts the data to lists of floats, runs
    [`active_set_box_qp()`][auvlab.model.guidance.qp.active_set_box_qp] and times it.
    See there for the algorithm.

    Args:
        E: n x n symmetric positive-definite matrix (sequence of rows or ndarray).
        F: length-n vector.
        lo: length-n lower bounds, lo <= hi (lo_i = hi_i fixes variable i; -inf allowed).
        hi: length-n upper bounds (+inf allowed).
        x0: optional start (any point; it is clipped to the box).
        max_iter: iteration limit, default 10 n + 20.
        tol: relative tolerance of the multiplier test; the final KKT check allows 100 tol.

    Returns:
        QPResult with x as a tuple of floats. Bad numbers give a non-optimal status with
        NaN x rather than an exception (inconsistent sizes raise SolverError).
    """
    t0 = time.perf_counter()
    Ef = np.asarray(E, dtype=float).tolist()
    Ff = np.asarray(F, dtype=float).tolist()
    lof = np.asarray(lo, dtype=float).tolist()
    hif = np.asarray(hi, dtype=float).tolist()
    x0f = None if x0 is None else np.asarray(x0, dtype=float).tolist()
    x, status, iterations, res = active_set_box_qp(Ef, Ff, lof, hif, x0f, max_iter, tol)
    return QPResult(tuple(x), status, iterations, time.perf_counter() - t0, res)


def active_set_box_qp(E: list[list[float]], F: list[float], lo: list[float],
                      hi: list[float], x0: list[float] | None = None,
                      max_iter: int | None = None,
                      tol: float = 1e-9) -> tuple[list[float], str, int, float]:
    """Primal active-set solver of the box QP (43) on plain lists of floats.

    minimise U^T E U + 2 F^T U  s.t.  lo <= U <= hi,  E symmetric positive definite.
    Returns (x, status, iterations, kkt_residual); status "optimal" means the KKT check
    passed. This is the routine the C port mirrors: loops over floats only.

    Algorithm (Nocedal & Wright, Numerical Optimization, Alg. 16.3, specialised to
    bounds). Each variable is FREE, AT_LOWER or AT_UPPER (the working set).

    1. Start from x = clip(x0) if given, else from the unconstrained minimiser -E^{-1} F
       clipped to the box; the clipped variables start in the working set. (If nothing
       is clipped, that is the answer.)
    2. Solve the equality-constrained problem on the working set: with the fixed
       variables at their bounds, E_FF z = -(F_F + E_FB x_B) for the free ones
       (Cholesky of E_FF).
    3. If z is inside the box, set x_F = z and go to 4. Otherwise move along p = z - x_F
       by the largest step alpha in [0, 1) that keeps the box, fix the variable that
       blocks (exactly at its bound) and go to 2.
    4. At the working-set minimiser the multipliers are lambda_i = g_i for variables at
       their lower bound and -g_i at their upper bound, g = E x + F. If all are
       >= -tol * scale, stop: x is the KKT point. Otherwise free the variable with the
       most negative multiplier and go to 2.

    The objective strictly decreases between working sets, so none repeats and the
    method ends after finitely many steps (one to three for the MPC's 3-variable
    channels). The final x solves a linear system on the optimal active set, so it is
    exact to round-off; the KKT residual is checked before "optimal" is reported.
    One iteration = one linear solve.
    """
    n = len(F)
    if len(E) != n or len(lo) != n or len(hi) != n or any(len(r) != n for r in E):
        raise SolverError(f"box QP: inconsistent sizes (E {len(E)}, F {n}, lo {len(lo)}, "
                          f"hi {len(hi)})")
    nan = [math.nan] * n
    total = 0.0  # a single non-finite entry makes this sum non-finite
    for i in range(n):
        total += F[i]
        for v in E[i]:
            total += v
    if not math.isfinite(total):
        return nan, "non_finite_data", 0, math.inf
    for i in range(n):
        if not lo[i] <= hi[i]:  # also catches NaN bounds
            return nan, "infeasible_bounds", 0, math.inf
    if max_iter is None:
        max_iter = 10 * n + 20

    # 1. starting point and working set
    iterations = 0
    if x0 is None:
        x0 = _cholesky_solve_sub(E, list(range(n)), [-f for f in F])
        iterations = 1
        if x0 is None:
            return nan, "not_positive_definite", iterations, math.inf
    x = [0.0] * n
    state = [FREE] * n
    clipped = False
    for i in range(n):
        v = x0[i]
        if v <= lo[i]:
            x[i], state[i], clipped = lo[i], AT_LOWER, True
        elif v >= hi[i]:
            x[i], state[i], clipped = hi[i], AT_UPPER, True
        else:
            x[i] = v
    if iterations == 1 and not clipped:
        res = _kkt_residual(E, F, lo, hi, x)
        return x, ("optimal" if res <= 100.0 * tol else "kkt_check_failed"), iterations, res

    while iterations < max_iter:
        iterations += 1
        # 2. minimiser on the working set
        free = [i for i in range(n) if state[i] == FREE]
        if free:
            rhs = []
            for i in free:
                s = -F[i]
                Ei = E[i]
                for j in range(n):
                    if state[j] != FREE:
                        s -= Ei[j] * x[j]
                rhs.append(s)
            z = _cholesky_solve_sub(E, free, rhs)
            if z is None:
                return nan, "not_positive_definite", iterations, math.inf
            # 3. step towards z, stopping at the first bound met
            alpha = 1.0
            block, side = -1, FREE
            for k, i in enumerate(free):
                p = z[k] - x[i]
                if p < 0.0 and lo[i] - x[i] > alpha * p:
                    alpha, block, side = (lo[i] - x[i]) / p, i, AT_LOWER
                elif p > 0.0 and hi[i] - x[i] < alpha * p:
                    alpha, block, side = (hi[i] - x[i]) / p, i, AT_UPPER
            if block >= 0:
                for k, i in enumerate(free):
                    x[i] += alpha * (z[k] - x[i])
                x[block] = lo[block] if side == AT_LOWER else hi[block]
                state[block] = side
                continue
            for k, i in enumerate(free):
                x[i] = z[k]
        # 4. multipliers of the working set
        g, scale = _gradient_and_scale(E, F, x)
        worst, release = -tol * scale, -1
        for i in range(n):
            if state[i] == FREE or lo[i] == hi[i]:
                continue
            lam = g[i] if state[i] == AT_LOWER else -g[i]
            if lam < worst:
                worst, release = lam, i
        if release < 0:
            res = _kkt_from_gradient(g, scale, lo, hi, x)
            status = "optimal" if res <= 100.0 * tol else "kkt_check_failed"
            return x, status, iterations, res
        state[release] = FREE
    return x, "max_iter", iterations, _kkt_residual(E, F, lo, hi, x)


# --------------------------------------------------------------------------------------
# Reference back end: cvxpy with Parameters (DPP)
# --------------------------------------------------------------------------------------
class CvxpyBoxQP:
    """The box QP (43) as a cvxpy problem built once, solved many times.

    ``quad_form(U, E)`` with a Parameter E is not DPP, so the cost is written with the
    Cholesky factor E = L L^T held in a Parameter ``Lt`` = L^T:

        minimise  sum_squares(Lt @ U) + 2 F @ U   s.t.  lo <= U <= hi

    (U^T E U = ||L^T U||^2). ``Lt``, ``F``, ``lo`` and ``hi`` are Parameters; each
    [`solve()`][auvlab.model.guidance.qp.CvxpyBoxQP.solve] sets their values and re-solves, so cvxpy
    canonicalises only once.
    Infinite bounds are replaced by +-1e6.

    Args:
        n: number of decision variables (2 Nc for the MPC).
        solver: a cvxpy QP/conic solver name; CLARABEL (interior point) by default.
        solver_options: passed to ``Problem.solve``; the defaults tighten CLARABEL's
            tolerances to 1e-12 so the answer matches the exact solver to ~1e-9.
    """

    def __init__(self, n: int, solver: str = "CLARABEL",
                 solver_options: dict[str, Any] | None = None) -> None:
        import cvxpy as cp

        self.n = int(n)
        self.solver = solver
        if solver_options is None:
            solver_options = {}
            if solver == "CLARABEL":
                solver_options = dict(tol_gap_abs=1e-12, tol_gap_rel=1e-12, tol_feas=1e-12,
                                      tol_ktratio=1e-10, max_iter=200)
            elif solver == "OSQP":
                solver_options = dict(eps_abs=1e-10, eps_rel=1e-10, polish=True,
                                      max_iter=100000)
        self.solver_options = solver_options
        self.U = cp.Variable(self.n, name="U")
        self.Lt = cp.Parameter((self.n, self.n), name="Lt")
        self.F = cp.Parameter(self.n, name="F")
        self.lo = cp.Parameter(self.n, name="lo")
        self.hi = cp.Parameter(self.n, name="hi")
        u = self.U
        cost = cp.sum_squares(self.Lt @ u) + 2.0 * (self.F @ u)
        self.problem = cp.Problem(cp.Minimize(cost), [u >= self.lo, u <= self.hi])
        if not self.problem.is_dpp():  # pragma: no cover - guards a cvxpy change
            raise SolverError("the cvxpy MPC problem is not DPP")

    def solve(self, E: Any, F: Any, lo: Any, hi: Any) -> QPResult:
        """Set the Parameters from (E, F, lo, hi) and solve; never raises for solver
        trouble (the status says so instead)."""
        t0 = time.perf_counter()
        E = np.asarray(E, dtype=float)
        try:
            L = np.linalg.cholesky(0.5 * (E + E.T))
        except np.linalg.LinAlgError:
            return QPResult((math.nan,) * self.n, "not_positive_definite", 0,
                            time.perf_counter() - t0)
        self.Lt.value = L.T
        self.F.value = np.asarray(F, dtype=float)
        self.lo.value = np.maximum(np.asarray(lo, dtype=float), -1e6)
        self.hi.value = np.minimum(np.asarray(hi, dtype=float), 1e6)
        try:
            self.problem.solve(solver=self.solver, **self.solver_options)
        except Exception as exc:  # cvxpy.SolverError and friends
            return QPResult((math.nan,) * self.n, f"solver_error: {exc}", 0,
                            time.perf_counter() - t0)
        status = self.problem.status
        x = self.U.value
        stats = self.problem.solver_stats
        iters = int(stats.num_iters) if stats is not None and stats.num_iters else 0
        if x is None:
            return QPResult((math.nan,) * self.n, str(status), iters, time.perf_counter() - t0)
        x = np.asarray(x, dtype=float)
        # interior-point answers sit a hair inside/outside the box: clip to it, then
        # polish on the active set they identify (a crossover to the vertex)
        lo_v, hi_v = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
        x = np.minimum(np.maximum(x, lo_v), hi_v)
        x = polish_on_active_set(E, np.asarray(F, dtype=float), lo_v, hi_v, x)
        res = kkt_residual(E, F, lo, hi, x)
        if status != "optimal":
            out = str(status)
        else:
            out = "optimal" if res <= CVXPY_KKT_TOLERANCE else "kkt_check_failed"
        return QPResult(tuple(x.tolist()), out, iters, time.perf_counter() - t0, res)


# The cvxpy answer counts as optimal when its polished KKT residual is below this (the
# fast solver accepts 100 tol = 1e-7 with its default tol).
CVXPY_KKT_TOLERANCE = 1e-7


def polish_on_active_set(E: np.ndarray, F: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                         x: np.ndarray, band: float = 1e-6) -> np.ndarray:
    """Snap an approximate minimiser of U^T E U + 2 F^T U on lo <= U <= hi to the vertex
    of its active set (a crossover step, as interior-point codes do).

    Bounds within ``band`` of x are taken as active, made exact, and the free variables
    re-solved from E_FF x_F = -(F_F + E_FB x_B); an active bound whose multiplier has the
    wrong sign (g = E x + F < 0 at a lower bound, > 0 at an upper one) is released and the
    solve repeated. The polished point is kept only if it is feasible and its KKT residual
    is no worse than that of x (else x is returned).
    """
    fixed = hi - lo <= band * (1.0 + np.abs(lo))  # lo_i = hi_i: never released
    at_lo = (x - lo <= band * (1.0 + np.abs(lo))) | fixed
    at_hi = (hi - x <= band * (1.0 + np.abs(hi))) & ~at_lo
    best = x
    for _ in range(x.size + 1):
        bound = at_lo | at_hi
        free = ~bound
        xp = np.where(at_lo, lo, np.where(at_hi, hi, x))
        if free.any():
            try:
                rhs = -(F[free] + E[np.ix_(free, bound)] @ xp[bound])
                xp[free] = np.linalg.solve(E[np.ix_(free, free)], rhs)
            except np.linalg.LinAlgError:
                break
        if np.any(xp < lo) or np.any(xp > hi):
            break
        g = E @ xp + F
        wrong = (np.where(at_lo, np.maximum(-g, 0.0), 0.0)
                 + np.where(at_hi, np.maximum(g, 0.0), 0.0))
        wrong[fixed] = 0.0
        if not np.any(wrong > 0.0):
            best = xp
            break
        i = int(np.argmax(wrong))  # release the worst wrong-signed bound
        at_lo[i] = at_hi[i] = False
    return best if kkt_residual(E, F, lo, hi, best) <= kkt_residual(E, F, lo, hi, x) else x
