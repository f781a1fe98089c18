"""Lesson 07 checkers: the worked solutions are RIGHT and typical wrong answers get their
own diagnosed mistake with its own hint."""

import warnings
from dataclasses import replace

import control
import cvxpy as cp
import numpy as np
import pytest
from exercise_helpers import solution

from auvlab.teaching import check
from auvlab.teaching.core import get_exercise
from auvlab.teaching.lesson07 import (
    cascade_closed_loop,
    mpc_feedback,
    pitch_loop_jacobian,
    sweep_margins,
    vertical_channel,
)

NAMES = ["closed_loop_poles", "lyapunov_matrix", "discrete_lyapunov_matrix",
         "pitch_loop_transfer", "cascade_margins", "lyapunov_sdp"]


def _expect(name, wrongs):
    results = [check(name, f) for f in wrongs.values()]
    assert [r.mistake for r in results] == list(wrongs), [str(r) for r in results]
    hints = [get_exercise(name).hints_for(r.mistake)[0] for r in results]
    assert len(set(hints)) == len(hints)


@pytest.mark.parametrize("name", NAMES)
def test_solution_is_right(name):
    assert check(name, solution(name)).passed


def test_closed_loop_poles_mistakes():
    _expect("closed_loop_poles", {
        "no_delay": lambda A, B, K: np.linalg.eigvals(A - B @ K),  # lesson 04's loop
        "sign": lambda A, B, K: np.linalg.eigvals(_delayed(A, B, K, +1)),
        "open_loop": lambda A, B, K: np.linalg.eigvals(_delayed(A, B, 0 * K)),
        "magnitudes": lambda A, B, K: np.abs(np.linalg.eigvals(_delayed(A, B, K))),
        "count": lambda A, B, K: np.linalg.eigvals(K @ B),
        "wrong_poles": lambda A, B, K: np.linalg.eigvals(_delayed(A, 0.5 * B, K)),
        "raised": lambda A, B, K: np.linalg.eigvals(B @ A),
    })


def _delayed(A, B, K, sign=-1):
    m = B.shape[1]
    return np.block([[A, B], [sign * K, np.zeros((m, m))]])


def test_closed_loop_poles_accepts_the_state_with_the_previous_x():
    def f(A, B, K):  # state (x_k, x_{k-1}): 2n poles, n - m of them zero
        n = A.shape[0]
        return np.linalg.eigvals(np.block([[A, -B @ K], [np.eye(n), np.zeros((n, n))]]))
    assert check("closed_loop_poles", f).passed


def _lyap(solver, transpose=True, negq=False, check_stable=None):
    def f(A, Q):
        if check_stable is not None and not check_stable(A):
            return None
        return solver(A.T if transpose else A, -Q if negq else Q)
    return f


def _hurwitz(A):
    return np.linalg.eigvals(A).real.max() < 0


def _schur(A):
    return np.abs(np.linalg.eigvals(A)).max() < 1


def test_lyapunov_matrix_mistakes():
    _expect("lyapunov_matrix", {
        "transposed": _lyap(control.lyap, transpose=False, check_stable=_hurwitz),
        "q_sign": _lyap(control.lyap, negq=True, check_stable=_hurwitz),
        "unstable_accepted": _lyap(control.lyap),
        "discrete_form": _lyap(control.dlyap, check_stable=_schur),
        "none_for_stable": _lyap(control.lyap, check_stable=_schur),
        "shape": lambda A, Q: np.eye(2),
    })


def test_discrete_lyapunov_matrix_mistakes():
    _expect("discrete_lyapunov_matrix", {
        "transposed": _lyap(control.dlyap, transpose=False, check_stable=_schur),
        "q_sign": _lyap(control.dlyap, negq=True, check_stable=_schur),
        "unstable_accepted": _lyap(control.dlyap),
        "continuous_form": _lyap(control.lyap, check_stable=_schur),
        "none_for_stable": _lyap(control.dlyap, check_stable=_hurwitz),
    })


def test_lyapunov_matrices_reject_the_stability_boundary():
    # a non-strict stability test used to pass both exercises: A_open of section 3
    # (eigenvalues 0) and the open-loop A of section 2 (eigenvalues 1) must give None
    def hurwitz_or_boundary(A):
        return np.linalg.eigvals(A).real.max() <= 0

    def schur_or_boundary(A):
        return np.abs(np.linalg.eigvals(A)).max() <= 1

    marginal_c = _lyap(control.lyap, check_stable=hurwitz_or_boundary)
    marginal_d = _lyap(control.dlyap, check_stable=schur_or_boundary)
    with warnings.catch_warnings():  # scipy warns of the singular equation
        warnings.simplefilter("ignore", RuntimeWarning)
        result = check("lyapunov_matrix", marginal_c)  # control.lyap returns ~1e15 entries
    assert result.mistake == "marginal_accepted" and "returned a matrix" in result.message
    result = check("discrete_lyapunov_matrix", marginal_d)  # control.dlyap raises
    assert result.mistake == "marginal_accepted" and "raised" in result.message
    assert "marginally stable" in result.hint


def _rank_one(g, flip=1.0, nominal=False, scale=1.0):
    A1 = pitch_loop_jacobian(replace(g, k8=1.0))
    A2 = pitch_loop_jacobian(replace(g, k8=2.0))
    dA = A2 - A1
    A0 = A1 - dA
    B = np.zeros((4, 1))
    B[2, 0] = 1.0
    C = -flip * scale * dA[2:3, :]
    return control.ss(A0 + (g.k8 * dA if nominal else 0.0), B, C, 0.0)


def test_pitch_loop_transfer_mistakes():
    _expect("pitch_loop_transfer", {
        "positive_feedback": lambda g: _rank_one(g, flip=-1.0),
        "nominal_included": lambda g: _rank_one(g, nominal=True),
        "loop_gain": lambda g: _rank_one(g, scale=-1.0 / 0.738),
        "open_loop_poles": lambda g: control.ss(pitch_loop_jacobian(g) * 1.1,
                                                np.eye(4)[:, 2:3], np.ones((1, 4)), 0.0),
        "not_lti": lambda g: pitch_loop_jacobian(g),
    })


def _margins(sign=1.0, db=False, rad=False, col=None, swap=False, first=False):
    def f(G, K_v):
        K = sign * np.atleast_2d(K_v)
        if col is not None:
            K = K * (np.arange(2) == col)
        L = control.ss(G.A, G.B, K @ G.C, 0, G.dt)
        if first:  # the margins at the first crossings, in frequency order
            gms, pms, *_ = control.stability_margins(L, method="frd", returnall=True)
            gm, pm = gms[0], pms[0]
        else:
            gm, pm, *_ = control.stability_margins(L, method="frd")
        gm = 20 * np.log10(gm) if db else gm
        pm = np.radians(pm) if rad else pm
        return (pm, gm) if swap else (gm, pm)
    return f


def test_cascade_margins_mistakes():
    _expect("cascade_margins", {
        "sign": _margins(sign=-1.0),
        "decibels": _margins(db=True),
        "radians": _margins(rad=True),
        "one_output": _margins(col=1),
        "swapped": _margins(swap=True),
        "pm_crossing": _margins(first=True),
        "pair": lambda G, K_v: control.stability_margins(
            control.ss(G.A, G.B, K_v @ G.C, 0, G.dt)),
    })


def test_cascade_margins_phase_margin_at_the_first_crossing():
    # |L| crosses 0 dB three times on the paper's loop; the first crossing's phase margin
    # is far larger than the smallest one, which is the loop's phase margin
    _, G = vertical_channel()
    _, _, K = mpc_feedback()
    L = control.ss(G.A, G.B, K[0:1, [1, 2]] @ G.C, 0, G.dt)
    pms = control.stability_margins(L, method="frd", returnall=True)[1]
    assert len(pms) == 3 and pms[0] > 100.0 and 40.0 < min(pms) < 60.0
    result = check("cascade_margins", _margins(first=True))
    assert result.mistake == "pm_crossing" and "smallest" in result.hint


def _sdp(symmetric=True, strict=True, transpose=False, continuous=False, side=1.0,
         status=True):
    def f(A):
        n = A.shape[0]
        P = cp.Variable((n, n), symmetric=symmetric)
        M = A @ P @ A.T - P if transpose else (A.T @ P + P @ A if continuous
                                               else A.T @ P @ A - P)
        lo = np.eye(n) if strict else 0 * np.eye(n)
        eps = 1e-3 if strict else 0.0
        cons = [P >> lo, side * M << -eps * np.eye(n)]
        prob = cp.Problem(cp.Minimize(0), cons)
        prob.solve()
        if status and prob.status != cp.OPTIMAL:
            return None
        return P.value if P.value is not None else np.eye(n)
    return f


def test_lyapunov_sdp_mistakes():
    _expect("lyapunov_sdp", {
        "trivial": _sdp(strict=False),
        "transposed": _sdp(transpose=True),
        "continuous_form": _sdp(continuous=True),
        "none_for_stable": _sdp(side=-1.0),
        "unstable_accepted": _sdp(status=False),
        "not_symmetric": lambda A: np.triu(np.ones_like(A)) + np.eye(A.shape[0]),
    })


def test_sweep_agrees_with_python_control():
    _, G = vertical_channel()
    _, _, K = mpc_feedback()
    Kv = K[0:1, [1, 2]]
    gm, pm, wg, wp = sweep_margins(G, Kv)
    ref = control.stability_margins(control.ss(G.A, G.B, Kv @ G.C, 0, G.dt), method="frd")
    assert np.allclose([gm, pm, wg, wp], [ref[0], ref[1], ref[3], ref[4]], rtol=5e-3)
    assert np.abs(np.linalg.eigvals(cascade_closed_loop())).max() < 1
