"""Lesson 04's exercises: the worked solution is RIGHT, typical wrong answers each get
their own diagnosis and hint."""

import math

import control
import numpy as np
import pytest
from exercise_helpers import expected_mistakes, solution

from auvlab.model.guidance.mpc import prediction_matrices
from auvlab.teaching import check, exercises


# -- guidance_model_matrices ----------------------------------------------------------
def _ab(kind):
    good = solution("guidance_model_matrices")

    def f(th, ps, u, T, T1, T2):
        A, B = good(th, ps, u, T, T1, T2)
        A, B = A.copy(), B.copy()
        if kind == "z_row_sign":
            A[1, 2] = -A[1, 2]
        elif kind == "missing_T":
            A = np.eye(4) + (A - np.eye(4)) / T
            B = B / T
        elif kind == "switch_inverted":
            k_y = math.cos(th) * (math.sin(ps) / ps if abs(ps) <= math.pi / 12 and ps else 1.0)
            k_z = math.sin(th) / th if abs(th) <= math.pi / 12 and th else 1.0
            A[0, 3], A[1, 2] = T * u * k_y, -T * u * k_z
        elif kind == "lag_sign":
            A[2, 2], A[3, 3] = 1 + T / T1, 1 + T / T2
        elif kind == "transpose":
            A = A.T
        elif kind == "k_y_without_cos":
            A[0, 3] /= math.cos(th)
        return A, B
    return f


def test_model_matrices_solution_and_mistakes():
    assert check("guidance_model_matrices", solution("guidance_model_matrices"))
    kinds = ("z_row_sign", "missing_T", "switch_inverted", "lag_sign", "transpose",
             "k_y_without_cos")
    expected_mistakes("guidance_model_matrices", {k: _ab(k) for k in kinds})


def test_model_matrices_common_mistakes():
    assert check("guidance_model_matrices", None).mistake == "not_callable"
    assert check("guidance_model_matrices", lambda *a: np.eye(4)).mistake == "pair"

    def skeleton(*a):
        raise NotImplementedError("your code here")
    assert check("guidance_model_matrices", skeleton).mistake == "not_written"


# -- guidance_poles -------------------------------------------------------------------
def _poles(kind):
    good = solution("guidance_poles")

    def f(th, ps, u, T, T1, T2):
        pc, pd = good(th, ps, u, T, T1, T2)
        if kind == "euler_poles":
            return pc, 1 + pc * T
        if kind == "swapped":
            return pd, pc
        if kind == "missing_T":
            return pc, np.exp(pc)
        if kind == "time_constant":
            return np.array([0, 0, -T1, -T2]), pd
        if kind == "pole_count":
            return pc[np.abs(pc) > 1e-9], pd
        if kind == "pole_sign":
            return -pc, pd
    return f


def test_poles_solution_and_mistakes():
    assert check("guidance_poles", solution("guidance_poles"))
    kinds = ("euler_poles", "swapped", "missing_T", "time_constant", "pole_count",
             "pole_sign")
    expected_mistakes("guidance_poles", {k: _poles(k) for k in kinds})


# -- mpc_feedback_gain ----------------------------------------------------------------
def _gain(kind):
    def f(A, B, Q, R, Np, Nc):
        nu = B.shape[1]
        Psi, Theta = prediction_matrices(A, B, Np, Nc, hold_last_move=kind == "held_moves")
        Qb, Rb = np.kron(np.eye(Np), Q), np.kron(np.eye(Nc), R)
        E = Theta.T @ Qb @ Theta + (0 if kind == "no_R" else Rb)
        G = Theta.T @ Qb @ Psi
        full = np.linalg.solve(E, G)
        return {"feedback_sign": -full[:nu], "all_moves": full, "transpose": full[:nu].T,
                "factor_two": 0.5 * full[:nu], "no_R": full[:nu], "held_moves": full[:nu],
                "last_move": full[-nu:], "no_inverse": G[:nu]}[kind]
    return f


def test_gain_solution_and_mistakes():
    assert check("mpc_feedback_gain", solution("mpc_feedback_gain"))
    kinds = ("feedback_sign", "all_moves", "transpose", "factor_two", "no_R", "held_moves",
             "last_move", "no_inverse")
    expected_mistakes("mpc_feedback_gain", {k: _gain(k) for k in kinds})


# -- closed_loop_time_constants -------------------------------------------------------
def _taus(kind):
    def f(A, B, K, T):
        M = A if kind == "open_loop" else (A + B @ K if kind == "feedback_sign" else A - B @ K)
        z = np.abs(control.poles(control.ss(M, B, np.eye(len(A)), 0 * B, dt=T)))
        with np.errstate(divide="ignore"):
            tau = -T / np.log(z)
            return {"samples_not_seconds": tau / T, "euler_approx": T / (1 - z),
                    "log_base": -T / np.log10(z), "rate": 1 / tau}.get(kind, tau)
    return f


def test_time_constants_solution_and_mistakes():
    assert check("closed_loop_time_constants", solution("closed_loop_time_constants"))
    kinds = ("samples_not_seconds", "euler_approx", "log_base", "rate", "open_loop",
             "feedback_sign")
    expected_mistakes("closed_loop_time_constants", {k: _taus(k) for k in kinds})


@pytest.mark.parametrize("name", ["guidance_model_matrices", "guidance_poles",
                                  "mpc_feedback_gain", "closed_loop_time_constants"])
def test_lesson04_exercises_registered(name):
    assert exercises()[name].lesson == 4


def _no_switch(th, ps, u, T, T1, T2):
    """The most common slip: sin(a)/a everywhere, no pi/12 switch (limit 1 at a = 0)."""
    k_y = math.cos(th) * (math.sin(ps) / ps if ps else 1.0)
    k_z = math.sin(th) / th if th else 1.0
    A = np.eye(4)
    A[0, 3], A[1, 2] = T * u * k_y, -T * u * k_z
    A[2, 2], A[3, 3] = 1 - T / T1, 1 - T / T2
    B = np.zeros((4, 2))
    B[2, 0], B[3, 1] = T / T1, T / T2
    return A, B


def test_model_matrices_without_switch_is_switch_ignored():
    r = check("guidance_model_matrices", _no_switch)
    assert r.mistake == "switch_ignored", str(r)


def test_library_answers_are_recognised():
    from auvlab.model.guidance import mpc as lib
    from auvlab.teaching.lesson04 import cost_41_by_simulation, jacobian_32

    assert check("guidance_model_matrices", lib.model_matrices).mistake == "library"

    def via_gains(th, ps, u, T, T1, T2):
        k_y, k_z = lib.coupling_gains(th, ps)
        return _no_switch(0.0, 0.0, u, T, T1, T2)  # (not right anyway)
    assert check("guidance_model_matrices", via_gains).mistake == "library"

    def poles(th, ps, u, T, T1, T2):
        Ac, _ = jacobian_32(th, ps, u, T1, T2)
        s = np.linalg.eigvals(Ac)
        return s, np.exp(s * T)
    assert check("guidance_poles", poles).mistake == "library"
    assert check("mpc_feedback_gain", cost_41_by_simulation).mistake == "library"
    assert check("mpc_feedback_gain",
                 lambda A, B, Q, R, Np, Nc: lib.unconstrained_solution(A, B)).mistake \
        == "library"


def test_hints_do_not_state_the_answers():
    gain = exercises()["mpc_feedback_gain"]
    taus = exercises()["closed_loop_time_constants"]
    for ex, bad in ((gain, "E^{-1} Theta^T Qbar Psi"), (taus, "-T / ln")):
        text = " ".join(ex.hints + tuple(t for ts in ex.mistakes.values() for t in ts))
        assert bad not in text, ex.name


def test_lesson_text_does_not_print_the_answers():
    from pathlib import Path

    text = (Path(__file__).parents[1] / "lessons" / "04_guidance_model.py").read_text()
    assert "E^{-1}\\,\\Theta^T" not in text and "E^{-1}\\Theta^T" not in text
    assert "-T/\\ln" not in text
