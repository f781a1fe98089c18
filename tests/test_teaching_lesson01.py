"""Lesson 01 checkers: the worked solution is RIGHT, typical wrong answers each get their
own diagnosis and hint."""

import numpy as np
from exercise_helpers import mistake_keys
from scipy.interpolate import CubicSpline

from auvlab.teaching import check
from auvlab.teaching.core import get_exercise


def _system(xi, end=2.0, inner="paper", factor=3.0, sign=1.0):
    xi = np.asarray(xi, float)
    n = xi.size - 1
    M = np.zeros((n + 1, n + 1))
    b = np.zeros(n + 1)
    M[0, :2] = end, 1.0
    M[n, n - 1:] = 1.0, end
    b[0], b[n] = factor * (xi[1] - xi[0]), factor * (xi[n] - xi[n - 1])
    for k in range(1, n):
        M[k, k - 1:k + 2] = 1.0, 4.0, 1.0
        b[k] = factor * (xi[k + 1] - (xi[k - 1] if inner == "paper" else xi[k]))
    return sign * np.linalg.solve(M, b)


def test_tangents_right_and_wrong():
    assert check("spline_tangents", _system)
    keys = mistake_keys("spline_tangents", {
        "ends 4/1": lambda xi: _system(xi, end=4.0),
        "rhs neighbours": lambda xi: _system(xi, inner="neighbours"),
        "no factor 3": lambda xi: _system(xi, factor=1.0),
        "sign": lambda xi: _system(xi, sign=-1.0),
        "inner only": lambda xi: _system(xi)[1:-1],
        "raises": lambda xi: 1 / 0,
    })
    assert keys == {"ends 4/1": "not_natural", "rhs neighbours": "rhs_neighbours",
                    "no factor 3": "missing_factor", "sign": "sign", "inner only": "size",
                    "raises": "raised"}


def _coef(xi, D, order=(0, 1, 2, 3), b_next=False, d_sign=-2.0, slope_bug=False):
    xi, D = np.asarray(xi, float), np.asarray(D, float)
    s = np.diff(xi)
    a, b = xi[:-1], (D[1:] if b_next else D[:-1])
    c = 3 * s - 2 * D[:-1] - D[1:]
    d = d_sign * s + D[:-1] + D[1:]
    if slope_bug:  # reaches the next waypoint, wrong end slope
        c = 2 * s - D[:-1] - D[1:]
        d = -s + D[1:]
    return np.column_stack([a, b, c, d])[:, list(order)]


def test_coefficients_right_and_wrong():
    xi = np.array([0.0, 2.0, 1.0, 4.0])
    D = CubicSpline(np.arange(4), xi, bc_type="natural")(np.arange(4), 1)
    assert check("segment_coefficients", _coef)
    assert np.allclose(_coef(xi, D)[:, 0] + _coef(xi, D)[:, 1:].sum(1), xi[1:])
    keys = mistake_keys("segment_coefficients", {
        "reversed": lambda xi, D: _coef(xi, D, order=(3, 2, 1, 0)),
        "b = D_k+1": lambda xi, D: _coef(xi, D, b_next=True),
        "d sign": lambda xi, D: _coef(xi, D, d_sign=2.0),
        "end slope": lambda xi, D: _coef(xi, D, slope_bug=True),
        "shape": lambda xi, D: _coef(xi, D).T,
    })
    assert keys == {"reversed": "column_order", "b = D_k+1": "start", "d sign": "endpoint",
                    "end slope": "end_slope", "shape": "shape"}


def test_library_answers_are_recognised():
    """The package's own functions (and scipy's spline, the checker's reference) are not
    accepted as the learner's answer, however they are wrapped."""
    import functools

    import auvlab.model.path as spline
    from auvlab.model.path import solve_tangents, spline_coefficients

    def via_module(xi):
        return spline.solve_tangents(xi)

    def helper(xi):
        return CubicSpline(np.arange(xi.size), xi, bc_type="natural")(np.arange(xi.size), 1)

    def via_helper(xi):
        return helper(xi)

    for answer in (solve_tangents, functools.partial(solve_tangents), via_module,
                   via_helper, lambda xi: solve_tangents(xi)):
        r = check("spline_tangents", answer)
        assert not r.passed and r.mistake == "library", str(r)
        assert "library" in r.hint
    r = check("segment_coefficients", lambda xi, D: spline_coefficients(xi))
    assert r.mistake == "library"
    r = check("segment_coefficients",
              lambda xi, D: CubicSpline(np.arange(xi.size), xi, bc_type="natural").c[::-1].T)
    assert r.mistake == "library"
    # a hand-written answer with a helper of its own is not flagged
    assert check("spline_tangents", lambda xi: _system(xi))


def test_tangent_hints_do_not_state_the_system():
    tiers = get_exercise("spline_tangents").hints
    assert not any("3 (xi[k+1] - xi[k-1])" in t for t in tiers)


def _zero_end_slopes(xi):
    """Rows (6) inside, but the clamped ends D_0 = D_N = 0 instead of the natural (7)."""
    xi = np.asarray(xi, float)
    n = xi.size - 1
    M = np.zeros((n + 1, n + 1))
    b = np.zeros(n + 1)
    M[0, 0] = M[n, n] = 1.0
    for k in range(1, n):
        M[k, k - 1:k + 2] = 1.0, 4.0, 1.0
        b[k] = 3 * (xi[k + 1] - xi[k - 1])
    return np.linalg.solve(M, b)


def test_tangent_mistakes_are_read_from_the_residuals():
    """Wrong end rows of any kind, and any common factor, are named (not only the
    variants the checker enumerates)."""
    for end in (1.0, 3.0):  # inner rows (6) hold, the end rows do not
        r = check("spline_tangents", lambda xi, end=end: _system(xi, end=end))
        assert r.mistake == "not_natural", str(r)
        assert "not the end rows" in r.message
    clamped = check("spline_tangents", _zero_end_slopes)  # D_0 = D_N = 0: also not (7)
    assert clamped.mistake == "not_natural", str(clamped)
    r = check("spline_tangents", lambda xi: _system(xi, factor=2.0))
    assert r.mistake == "missing_factor", str(r)
    assert "multiplied by 2" in r.message and "3" not in r.message.split("]")[-1]
    r = check("spline_tangents", lambda xi: _system(xi, factor=6.0))
    assert r.mistake == "missing_factor" and "multiplied by 6" in r.message
    # both ends wrong *and* a wrong factor: no single mistake, the general hint
    assert check("spline_tangents", lambda xi: _system(xi, end=1.0, factor=2.0)).mistake \
        == "other"


def test_endpoint_mistake_names_the_condition_not_the_sign():
    def c_sign(xi, D):  # c_k with the wrong sign: the value at omega = 1 is off
        C = _coef(xi, D)
        C[:, 2] *= -1.0
        return C

    r = check("segment_coefficients", c_sign)
    assert r.mistake == "endpoint", str(r)
    assert "value condition at omega = 1 fails" in r.message
    assert "slope condition b + 2 c + 3 d = D_{k+1} fails too" in r.message
    tiers = get_exercise("segment_coefficients").mistakes["endpoint"]
    assert not any("negative" in t or "positive" in t for t in tiers)
