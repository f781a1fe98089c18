"""Lesson 01 exercises: the tangent system (8) and the segment coefficients (4).

* ``spline_tangents(xi)`` -- the knot slopes D_k of the natural cubic spline, eqs. (6)-(8),
  checked against ``scipy.interpolate.CubicSpline(bc_type="natural")`` on integer knots
  (an independent implementation) for waypoint sets of several sizes.
* ``segment_coefficients(xi, D)`` -- a_k, b_k, c_k, d_k of eq. (4), checked segment by
  segment against the four conditions (2) (value and slope at both ends), i.e. a 4 x 4
  Hermite system solved by numpy, not the library's formula.
"""

from __future__ import annotations

from collections.abc import Callable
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
            "The end rows of (8) are not copies of the inner rows: their diagonal entry "
            "comes from 2 c_0 = 0, which gives a different number than the 4 of (6).",
        ),
        "rhs_neighbours": (
            "The inner right-hand side is wrong: equation (6) couples the slope at knot k to "
            "the waypoints on *both* sides of it.",
            "Substitute c_k, d_k of (4) into the continuity of the second derivative (5): the "
            "differences xi_{k+1} - xi_k and xi_k - xi_{k-1} both appear -- add them.",
            "Row k of the right-hand side spans two segments: from waypoint k - 1 to k + 1.",
        ),
        "missing_factor": (
            "Your slopes are the right shape but scaled: a constant factor of the "
            "right-hand side of (6)-(7) is missing.",
            "Compare your D with the expected one: the ratio is the same at every knot. "
            "Which number multiplies every difference of waypoints in (8)?",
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
    variants: dict[str, Callable[[FloatArray], FloatArray]] = {
        "not_natural": lambda xi: _tangent_system(xi, end_diag=4.0),
        "rhs_neighbours": lambda xi: _tangent_system(xi, rhs="neighbours"),
        "missing_factor": lambda xi: _tangent_system(xi, factor=1.0),
        "sign": lambda xi: -_scipy_slopes(xi),
    }
    suspects = set(variants)
    failed: FloatArray | None = None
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
        if not _close(D, _scipy_slopes(xi)) and failed is None:
            failed = xi
        suspects &= {k for k, f in variants.items() if _close(D, f(xi))}
    if failed is None:
        return right(f"D_k matches scipy's natural cubic spline for {len(_CASES)} waypoint "
                     f"sets of {', '.join(str(x.size) for x in _CASES)} points.")
    key = sorted(suspects)[0] if suspects else "other"
    return wrong(f"for xi = {np.round(failed, 2).tolist()} your slopes differ from those of "
                 f"the natural cubic spline.", key)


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
            "Check one segment by hand: evaluate your cubic at omega = 1 and compare with "
            "xi[k+1].",
            "Subtract the two conditions at omega = 1 of (3) to eliminate one unknown; the "
            "coefficient of (xi_{k+1} - xi_k) in d_k is negative.",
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
        if not _close(C.sum(axis=1), xi[1:]):
            return wrong(f"{where} a + b + c + d = {np.round(C.sum(axis=1), 3).tolist()}, "
                         f"the next waypoints are {xi[1:].tolist()}.", "endpoint")
        return wrong(f"{where} the slope at omega = 1 is off.", "end_slope")
    return right(f"(a, b, c, d) satisfy the conditions (2) on every segment of "
                 f"{len(_CASES)} splines.")
