"""Lesson 01 exercises: the tangent system (8) and the segment coefficients (4).

* ``spline_tangents(xi)`` -- the knot slopes D_k of the natural cubic spline, eqs. (6)-(8),
  checked against ``scipy.interpolate.CubicSpline(bc_type="natural")`` on integer knots
  (an independent implementation) for waypoint sets of several sizes.
* ``segment_coefficients(xi, D)`` -- a_k, b_k, c_k, d_k of eq. (4), checked segment by
  segment against the four conditions (2) (value and slope at both ends), i.e. a 4 x 4
  Hermite system solved by numpy, not the library's formula.
"""

from __future__ import annotations

from typing import Any, cast

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import CubicSpline

from auvlab.model.path import solve_tangents, spline_coefficients
from auvlab.teaching.answers import as_array, call
from auvlab.teaching.core import Outcome, exercise, right, wrong

FloatArray = NDArray[np.float64]

#: Waypoint coordinates the checkers try (one axis; sizes N_s + 1 = 3, 4, 6, 9).
_CASES: tuple[FloatArray, ...] = (
    np.array([0.0, 15.0, 33.0]),
    np.array([-10.0, -30.0, -43.0, -65.0]),
    np.array([0.0, 15.0, 33.0, 55.0, 73.0, 100.0]),
    np.array([5.0, 2.0, 7.5, 7.0, -1.0, 3.0, 12.0, 4.0, 9.0]),
)


def _tangent_system(xi: FloatArray, end_diag: float = 2.0, rhs: str = "paper",
                    factor: float = 3.0) -> FloatArray:
    """Solve a (possibly mis-built) version of system (8); used to diagnose mistakes."""
    n = xi.size - 1
    M = np.zeros((n + 1, n + 1))
    b = np.zeros(n + 1)
    M[0, 0], M[0, 1] = end_diag, 1.0
    M[n, n - 1], M[n, n] = 1.0, end_diag
    b[0] = factor * (xi[1] - xi[0])
    b[n] = factor * (xi[n] - xi[n - 1])
    for k in range(1, n):
        M[k, k - 1 : k + 2] = (1.0, 4.0, 1.0)
        b[k] = factor * ((xi[k + 1] - xi[k - 1]) if rhs == "paper" else (xi[k + 1] - xi[k]))
    # float64 in, float64 out; numpy's stubs only promise some floating type.
    return cast(FloatArray, np.linalg.solve(M, b))


def _scipy_slopes(xi: FloatArray) -> FloatArray:
    """D_k from scipy's natural spline on the knots 0, 1, ..., N_s (independent reference)."""
    slopes: FloatArray = CubicSpline(np.arange(xi.size), xi, bc_type="natural")(
        np.arange(xi.size), 1)
    return slopes


def _close(a: FloatArray, b: FloatArray) -> bool:
    return a.shape == b.shape and bool(np.allclose(a, b, rtol=1e-7, atol=1e-8))


@exercise(
    "spline_tangents", lesson=1,
    title="Build and solve the tangent system (8) for the knot slopes D_k",
    library=lambda: (solve_tangents, CubicSpline, _scipy_slopes, _tangent_system),
    writes="the tangent system (8) and its solution",
    hints=(
        "One unknown D_k per waypoint, so the matrix is (N_s + 1) x (N_s + 1). The inner "
        "rows come from (6), the first and last from the natural end conditions (7).",
        "Fill a zero matrix row by row: row 0 and row N_s have two non-zeros, every inner "
        "row k has three, at columns k - 1, k, k + 1. Then np.linalg.solve.",
        "Recipe: n = len(xi); M = np.zeros((n, n)), b = np.zeros(n); for k = 1 .. n-2 copy "
        "the three coefficients of (6) into M[k, k-1:k+2] and its right-hand side into "
        "b[k]; fill row 0 and row n-1 from the two equations (7); D = np.linalg.solve(M, b). "
        "Test it on three waypoints (0, 1, 0) by hand.",
    ),
    mistakes={
        "size": (
            "D needs one slope per waypoint -- N_s + 1 values, the end knots included: the "
            "ends have slopes too, fixed by the natural end conditions (7).",
            "With xi of length n, the matrix is n x n and D has n entries.",
        ),
        "not_natural": (
            "Your slopes solve a system whose end rows are not the natural conditions (7). "
            "'Natural' means zero second derivative at the two ends of the path.",
            "Write xi_0''(0) = 2 c_0, express c_0 through the end conditions (3) of segment "
            "0 and set it to 0: which multiple of D_0 appears? Do the same for the last "
            "segment at omega = 1.",
            "The end rows of (8) are not copies of the inner rows, and their entries are "
            "not free: both non-zeros and the right-hand side of row 0 come from "
            "2 c_0 = 0 with c_0 from (4), those of the last row from the second derivative "
            "of the last segment at omega = 1.",
        ),
        "rhs_neighbours": (
            "The inner right-hand side is wrong: equation (6) couples the slope at knot k to "
            "the waypoints on *both* sides of it.",
            "Substitute c_k, d_k of (4) into the continuity of the second derivative (5): the "
            "differences xi_{k+1} - xi_k and xi_k - xi_{k-1} both appear -- add them.",
            "Row k of the right-hand side spans two segments: from waypoint k - 1 to k + 1.",
        ),
        "missing_factor": (
            "Your slopes are the right shape but all scaled by one common factor: the "
            "system is linear, so a wrong constant that multiplies the whole right-hand "
            "side of (6)-(7) scales every D_k alike.",
            "Which number multiplies every difference of waypoints in (8)? It is the same "
            "in the inner rows (6) and in the two end rows (7); compare it with the one "
            "your code uses.",
            "The factor comes from the substitution of (4) into (5): c_k and d_k carry a "
            "multiple of (xi_{k+1} - xi_k), and it survives into every row. Redo the "
            "substitution for one inner row and keep every number.",
        ),
        "sign": (
            "Your slopes have the opposite sign: the path would run backwards through the "
            "waypoints. Check the order of the differences on the right-hand side.",
            "The slope at a knot points from the earlier waypoint to the later one: "
            "later minus earlier.",
        ),
        "other": (
            "The slopes do not match the natural cubic spline. Check one small case by "
            "hand: for three waypoints (0, 1, 0) the system is 3 x 3.",
            "Print your matrix for 4 waypoints and compare it with (8) entry by entry; then "
            "the right-hand side.",
        ),
    },
)
def _check_tangents(answer: Any) -> Outcome:
    failed: tuple[FloatArray, str | None, str] | None = None
    keys: set[str | None] = set()
    for xi in _CASES:
        out, bad = call(answer, "spline_tangents", xi.copy())
        if bad:
            return bad
        D, bad = as_array(out, "D")
        if bad:
            return bad
        assert D is not None
        D = D.reshape(-1) if D.ndim == 2 and 1 in D.shape else D
        if D.shape != xi.shape:
            return wrong(f"for {xi.size} waypoints D has shape {np.shape(out)}, expected "
                         f"({xi.size},).", "size")
        if _close(D, _scipy_slopes(xi)):
            continue
        key, detail = _diagnose_tangents(xi, D)
        keys.add(key)
        if failed is None:
            failed = (xi, key, detail)
    if failed is None:
        return right(f"D_k matches scipy's natural cubic spline for {len(_CASES)} waypoint "
                     f"sets of {', '.join(str(x.size) for x in _CASES)} points.")
    xi, key, detail = failed
    if len(keys) != 1 or key is None:  # no single mistake explains every failed case
        key, detail = "other", ""
    return wrong(f"for xi = {np.round(xi, 2).tolist()} your slopes differ from those of "
                 f"the natural cubic spline{detail}.", key)


def _diagnose_tangents(xi: FloatArray, D: FloatArray) -> tuple[str | None, str]:
    """The mistake behind wrong slopes D for waypoints xi, and what to say about it.

    Read from the slopes themselves, not from a list of wrong systems: a common factor
    of the correct slopes is a wrong constant on the right-hand side (or a sign), slopes
    that satisfy the inner rows (6) but not the end rows are not the natural ends (7).
    Returns (None, "") when no single mistake explains D.
    """
    ref = _scipy_slopes(xi)
    scale = float(D @ ref / (ref @ ref))
    if abs(scale) > 1e-6 and _close(D, scale * ref):  # all zeros is no factor
        if scale < 0.0:
            return "sign", ": they point the opposite way"
        return "missing_factor", (
            f": they are all scaled alike, as the slopes of (8) with every waypoint "
            f"difference on its right-hand side multiplied by {3.0 * scale:.3g} would be")
    tol = 1e-7 * (1.0 + float(np.max(np.abs(xi))))
    inner = D[:-2] + 4.0 * D[1:-1] + D[2:] - 3.0 * (xi[2:] - xi[:-2])
    ends = np.array([2.0 * D[0] + D[1] - 3.0 * (xi[1] - xi[0]),
                     D[-2] + 2.0 * D[-1] - 3.0 * (xi[-1] - xi[-2])])
    if np.all(np.abs(inner) < tol) and not np.all(np.abs(ends) < tol):
        return "not_natural", ": they satisfy every inner row (6) but not the end rows (7)"
    if _close(D, _tangent_system(xi, rhs="neighbours")):
        return "rhs_neighbours", ": the end rows (7) hold, the inner rows (6) do not"
    return None, ""


def _hermite_coefficients(xi: FloatArray, D: FloatArray) -> FloatArray:
    """(a, b, c, d) of every segment from the four end conditions (2), by a linear solve."""
    H = np.array([[1.0, 0.0, 0.0, 0.0],   # value at omega = 0
                  [1.0, 1.0, 1.0, 1.0],   # value at omega = 1
                  [0.0, 1.0, 0.0, 0.0],   # slope at omega = 0
                  [0.0, 1.0, 2.0, 3.0]])  # slope at omega = 1
    rhs = np.stack([xi[:-1], xi[1:], D[:-1], D[1:]], axis=0)  # (4, N_s)
    return np.linalg.solve(H, rhs).T  # (N_s, 4)


@exercise(
    "segment_coefficients", lesson=1,
    title="The coefficients (4) of every segment from the waypoints and slopes",
    library=lambda: (spline_coefficients, CubicSpline, _hermite_coefficients),
    writes="the coefficients (4) of each segment",
    hints=(
        "Each segment is a cubic in omega on [0, 1] with four coefficients; the four "
        "conditions (2) -- value and slope at omega = 0 and at omega = 1 -- fix them.",
        "Return an array of shape (N_s, 4): row k is (a_k, b_k, c_k, d_k), the constant "
        "coefficient first. Use the differences xi[k+1] - xi[k] for the whole batch.",
        "a_k and b_k are read off at omega = 0; c_k and d_k solve the 2 x 2 system of the "
        "conditions at omega = 1 (eq. 3).",
    ),
    mistakes={
        "column_order": (
            "Your columns are in the reverse order: the lesson's convention is the constant "
            "coefficient a_k first (np.polyval and scipy store the highest power first).",
            "Row k must be (a_k, b_k, c_k, d_k) so that xi_k(omega) = a + b w + c w^2 + d w^3.",
        ),
        "start": (
            "The segment does not start where it should: at omega = 0 the cubic and its "
            "slope are a_k and b_k alone -- which waypoint and which slope belong there?",
            "Segment k starts at waypoint k with slope D_k (not D_{k+1}).",
        ),
        "endpoint": (
            "The segment does not reach the next waypoint: a_k + b_k + c_k + d_k must equal "
            "xi_{k+1} (eq. 3, first line). A sign or a factor in c_k or d_k is off.",
            "Check one segment by hand: evaluate your cubic and its slope at omega = 1 and "
            "compare them with xi[k+1] and D[k+1]; the message says which of the two "
            "conditions your coefficients break.",
            "Write the two conditions at omega = 1 of (3) as a 2 x 2 linear system in c_k "
            "and d_k (a_k = xi_k and b_k = D_k moved to the right-hand side), eliminate one "
            "unknown, and substitute your c_k and d_k back into both equations to see "
            "which one they break.",
        ),
        "end_slope": (
            "The segment reaches the next waypoint but with the wrong slope: "
            "b_k + 2 c_k + 3 d_k must equal D_{k+1} (eq. 3, second line).",
            "Differentiate a + b w + c w^2 + d w^3 and evaluate at w = 1; solve that together "
            "with the value condition for c_k and d_k.",
        ),
    },
)
def _check_coefficients(answer: Any) -> Outcome:
    for xi in _CASES:
        D = _scipy_slopes(xi)
        n_s = xi.size - 1
        out, bad = call(answer, "segment_coefficients", xi.copy(), D.copy())
        if bad:
            return bad
        C, bad = as_array(out, "the coefficients", (n_s, 4))
        if bad:
            return bad
        assert C is not None
        want = _hermite_coefficients(xi, D)
        if _close(C, want):
            continue
        where = f"for {xi.size} waypoints"
        if _close(C[:, ::-1], want):
            return wrong(f"{where} your rows are (d, c, b, a).", "column_order")
        if not (_close(C[:, 0], xi[:-1]) and _close(C[:, 1], D[:-1])):
            return wrong(f"{where} the value or slope at omega = 0 is off.", "start")
        slope_ok = _close(C[:, 1] + 2.0 * C[:, 2] + 3.0 * C[:, 3], D[1:])
        if not _close(C.sum(axis=1), xi[1:]):
            also = ("the slope condition b + 2 c + 3 d = D_{k+1} holds" if slope_ok else
                    "the slope condition b + 2 c + 3 d = D_{k+1} fails too")
            return wrong(f"{where} the value condition at omega = 1 fails: a + b + c + d = "
                         f"{np.round(C.sum(axis=1), 3).tolist()}, the next waypoints are "
                         f"{xi[1:].tolist()}; {also}.", "endpoint")
        return wrong(f"{where} the slope at omega = 1 is off.", "end_slope")
    return right(f"(a, b, c, d) satisfy the conditions (2) on every segment of "
                 f"{len(_CASES)} splines.")
