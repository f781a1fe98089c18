"""QP back ends for the MPC guidance law: the box-constrained QP (43).

With the box (36)-(37) and the stability conditions (40) written as bounds on the first
move (see [`auvlab.model.guidance.mpc.move_bounds()`][auvlab.model.guidance.mpc.move_bounds]),
problem (43) is

    minimise   U^T E U + 2 F^T U     subject to   lo <= U <= hi,

with E symmetric positive definite (E = Theta^T Qbar Theta + Rbar, Rbar > 0). It is
strictly convex, so it has exactly one minimiser, and two exact solvers must agree on it to
round-off. Two back ends are offered:

* [`solve_box_qp()`][auvlab.model.guidance.qp.solve_box_qp] - the maintained DAQP solver
  (a dual active-set method, Arnstrom, Bemporad and Axehill, IEEE TAC 2022), exact: its
  answer solves a linear system on the optimal active set. The KKT residual is checked
  before ``"optimal"`` is reported.
* [`CvxpyBoxQP`][auvlab.model.guidance.qp.CvxpyBoxQP] - the readable reference: a cvxpy
  problem built once with ``cp.Parameter``s (DPP-compliant), re-solved with new data
  every step.

Both return a [`QPResult`][auvlab.model.guidance.qp.QPResult] carrying the solution,
status, iteration count and the wall time of the solve. The C core of the FMU and of
``--engine c`` has its own exact solver (``fmu/boxqp.c``), tested against these.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import daqp
import numpy as np

from auvlab.errors import SolverError

__all__ = ["QPResult", "solve_box_qp", "kkt_residual", "KKT_TOLERANCE", "CvxpyBoxQP"]

#: An answer counts as optimal when its scaled KKT residual
#: ([`kkt_residual()`][auvlab.model.guidance.qp.kkt_residual]) is at most this.
KKT_TOLERANCE = 1e-7

#: DAQP exit flags (its documentation, "parameters"); 1 is the only success for (43).
DAQP_EXIT_FLAGS = {1: "optimal", 2: "soft_optimal", -1: "infeasible", -2: "cycling",
                   -3: "unbounded", -4: "iteration_limit", -5: "nonconvex",
                   -6: "initial_overdetermined"}


@dataclass(frozen=True)
class QPResult:
    """Outcome of one box-QP solve.

    Attributes:
        x: the minimiser U (tuple of floats; NaNs only if the solve failed).
        status: "optimal" when the KKT conditions hold to tolerance; otherwise a short
            reason ("kkt_check_failed", "not_positive_definite", "infeasible_bounds",
            "non_finite_data", or the solver's own status, e.g. "daqp_iteration_limit").
        iterations: the solver's iteration count (DAQP: active-set changes).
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


def kkt_residual(E: Any, F: Any, lo: Any, hi: Any, x: Any) -> float:
    """Scaled KKT residual of ``x`` for min U^T E U + 2 F^T U s.t. lo <= U <= hi.

    With g = E x + F (the multiplier of bound i is |g_i| up to sign), the KKT conditions of
    the box QP are: lo <= x <= hi; g_i = 0 where lo_i < x_i < hi_i; g_i >= 0 where
    x_i = lo_i; g_i <= 0 where x_i = hi_i. The residual is the largest violation of these,
    the stationarity terms divided by max(1, max_i sum_j |E_ij x_j| + |F_i|). A bound
    counts as active within 1e-12 (1 + |x_i|) of x_i; inf if anything is not finite.
    """
    E = np.asarray(E, dtype=float)
    F = np.asarray(F, dtype=float)
    lo = np.asarray(lo, dtype=float)
    hi = np.asarray(hi, dtype=float)
    x = np.asarray(x, dtype=float)
    g = E @ x + F
    # one sum is non-finite if any entry is (n <= 100 here: element loops beat numpy's
    # per-call cost on arrays this small)
    if not math.isfinite(float(g.sum() + E.sum() + x.sum())):
        return math.inf
    scale = max(1.0, max((np.abs(E) @ np.abs(x) + np.abs(F)).tolist(), default=0.0))
    worst = 0.0
    for gi, xi, li, hi_i in zip(g.tolist(), x.tolist(), lo.tolist(), hi.tolist(), strict=True):
        band = 1e-12 * (1.0 + abs(xi))
        worst = max(worst, li - xi, xi - hi_i)  # primal feasibility (absolute)
        at_lo, at_hi = xi - li <= band, hi_i - xi <= band
        if at_lo and at_hi:
            continue  # a fixed variable: any multiplier sign is fine
        dual = -gi if at_lo else (gi if at_hi else abs(gi))
        worst = max(worst, dual / scale)
    return worst if math.isfinite(worst) else math.inf


# --------------------------------------------------------------------------------------
# Exact solver: DAQP
# --------------------------------------------------------------------------------------
def solve_box_qp(E: Any, F: Any, lo: Any, hi: Any, *, x0: Any = None,
                 max_iter: int | None = None) -> QPResult:
    """Exact minimiser of U^T E U + 2 F^T U subject to lo <= U <= hi (E SPD), eq. (43),
    by DAQP; variables at an active bound are exactly at it.

    DAQP minimises 0.5 x^T H x + f^T x with simple bounds blower <= x <= bupper; with
    H = 2 E and f = 2 F that is (43). Bounds lo_i = hi_i fix variable i; +-inf bounds are
    allowed.

    Args:
        E: n x n symmetric positive-definite matrix (sequence of rows or ndarray).
        F: length-n vector.
        lo: length-n lower bounds, lo <= hi.
        hi: length-n upper bounds.
        x0: optional warm start (DAQP starts from the bounds active at x0).
        max_iter: DAQP's iteration limit (its default, 10000, when None).

    Returns:
        QPResult with x as a tuple of floats. Bad numbers give a non-optimal status with
        NaN x rather than an exception (inconsistent sizes raise SolverError).
    """
    t0 = time.perf_counter()
    Ea = np.asarray(E, dtype=float)
    Fa = np.asarray(F, dtype=float).reshape(-1)
    la = np.asarray(lo, dtype=float).reshape(-1)
    ha = np.asarray(hi, dtype=float).reshape(-1)
    n = Fa.size
    if Ea.shape != (n, n) or la.size != n or ha.size != n:
        raise SolverError(f"box QP: inconsistent sizes (E {Ea.shape}, F {n}, lo {la.size}, "
                          f"hi {ha.size})")
    nan = (math.nan,) * n

    def failed(status: str, iterations: int = 0) -> QPResult:
        return QPResult(nan, status, iterations, time.perf_counter() - t0, math.inf)

    if not math.isfinite(float(Ea.sum() + Fa.sum())):  # a non-finite (or vast) entry
        return failed("non_finite_data")
    if not (la <= ha).all():  # also catches NaN bounds
        return failed("infeasible_bounds")
    settings: dict[str, Any] = {}
    if max_iter is not None:
        settings["iter_limit"] = int(max_iter)
    if x0 is not None:
        settings["primal_start"] = np.asarray(x0, dtype=float).reshape(-1)
    H = Ea + Ea.T  # 2 E, symmetrised
    x, _, flag, info = daqp.solve(H, 2.0 * Fa, np.zeros((0, n)), ha, la, **settings)
    iterations = int(info["iterations"])
    if flag != 1:
        reason = DAQP_EXIT_FLAGS.get(int(flag), f"exit_flag_{int(flag)}")
        if reason == "nonconvex":
            return failed("not_positive_definite", iterations)
        return failed(f"daqp_{reason}", iterations)
    # DAQP forms x = -H^{-1} (f + lam) and so leaves an active bound's variable ~1e-13
    # off it; a nonzero multiplier marks the bound (lam > 0: upper, lam < 0: lower), and
    # the variable is set exactly to it (the stability bound theta_ed >= 0 of (40) must
    # hold exactly, not to -1e-13).
    x = np.array(x, dtype=float)  # a copy: DAQP returns a view of its workspace
    lam = np.asarray(info["lam"], dtype=float)[:n]
    x = np.where(lam > 0.0, ha, np.where(lam < 0.0, la, np.minimum(np.maximum(x, la), ha)))
    res = kkt_residual(Ea, Fa, la, ha, x)
    status = "optimal" if res <= KKT_TOLERANCE else "kkt_check_failed"
    return QPResult(tuple(x.tolist()), status, iterations, time.perf_counter() - t0, res)


# --------------------------------------------------------------------------------------
# Reference back end: cvxpy with Parameters (DPP)
# --------------------------------------------------------------------------------------
class CvxpyBoxQP:
    """The box QP (43) as a cvxpy problem built once, solved many times.

    ``quad_form(U, E)`` with a Parameter E is not DPP, so the cost is written with the
    Cholesky factor E = L L^T held in a Parameter ``Lt`` = L^T:

        minimise  sum_squares(Lt @ U) + 2 F @ U   s.t.  lo <= U <= hi

    (U^T E U = ||L^T U||^2). ``Lt``, ``F``, ``lo`` and ``hi`` are Parameters; each
    [`solve()`][auvlab.model.guidance.qp.CvxpyBoxQP.solve] sets their values and re-solves,
    so cvxpy canonicalises only once. Infinite bounds are replaced by +-1e6.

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
        cost = cp.sum_squares(self.Lt @ u) + 2.0 * (self.F @ u)  # type: ignore[attr-defined]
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
            self.problem.solve(solver=self.solver,  # type: ignore[no-untyped-call]
                               **self.solver_options)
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
            out = "optimal" if res <= KKT_TOLERANCE else "kkt_check_failed"  # as DAQP's
        return QPResult(tuple(x.tolist()), out, iters, time.perf_counter() - t0, res)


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
