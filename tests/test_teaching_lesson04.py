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
        elif kind == "no_identity":       # A = T A_c: x_{k+1} = T f, the x_k term lost
            A = A - np.eye(4)
        elif kind == "B_missing_T":       # B[2, 0] = 1/T1, B[3, 1] = 1/T2
            B = B / T
        elif kind == "swapped_inputs":    # theta_ed in column 1, psi_ed in column 0
            B = B[:, ::-1]
        return A, B
    return f


def test_model_matrices_solution_and_mistakes():
    assert check("guidance_model_matrices", solution("guidance_model_matrices"))
    kinds = ("z_row_sign", "missing_T", "switch_inverted", "lag_sign", "transpose",
             "k_y_without_cos", "no_identity", "B_missing_T", "swapped_inputs")
    expected_mistakes("guidance_model_matrices", {k: _ab(k) for k in kinds})


def test_model_matrices_k_y_without_cos_inside_the_switch():
    """k_y = 1 where |psi_e| <= pi/12 (the sinc replaced, and cos(theta_e) with it)."""
    def f(th, ps, u, T, T1, T2):
        k_y = 1.0 if abs(ps) <= math.pi / 12 else math.sin(ps) / ps * math.cos(th)
        k_z = 1.0 if abs(th) <= math.pi / 12 else math.sin(th) / th
        return _euler_ab(k_y, k_z, u, T, T1, T2)
    r = check("guidance_model_matrices", f)
    assert r.mistake == "k_y_without_cos", str(r)


def test_model_matrices_off_hint_does_not_claim_the_other_rows_are_right():
    hints = " ".join(exercises()["guidance_model_matrices"].mistakes["off"])
    assert "the others are right" not in hints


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
        Ac, pc, pd = good(th, ps, u, T, T1, T2)
        if kind == "euler_poles":
            return Ac, pc, 1 + pc * T
        if kind == "swapped":
            return Ac, pd, pc
        if kind == "missing_T":
            return Ac, pc, np.exp(pc)
        if kind == "time_constant":
            return Ac, np.array([0, 0, -T1, -T2]), pd
        if kind == "pole_count":
            return Ac, pc[np.abs(pc) > 1e-9], pd
        if kind == "pole_sign":
            return Ac, -pc, pd
        if kind == "not_zoh":
            sys_c = control.ss(Ac, np.zeros((4, 2)), np.eye(4), np.zeros((4, 2)))
            return Ac, pc, control.poles(control.c2d(sys_c, T, method="tustin"))
    return f


def test_poles_solution_and_mistakes():
    assert check("guidance_poles", solution("guidance_poles"))
    kinds = ("euler_poles", "swapped", "missing_T", "time_constant", "pole_count",
             "pole_sign", "not_zoh")
    expected_mistakes("guidance_poles", {k: _poles(k) for k in kinds})


def _lin(th, ps, u, T1, T2):
    """The Jacobian of (32), written out here: the slopes at the operating point."""
    return np.array([
        [0.0, 0.0, -u * math.sin(ps) * math.sin(th), u * math.cos(ps) * math.cos(th)],
        [0.0, 0.0, -u * math.cos(th), 0.0],
        [0.0, 0.0, -1.0 / T1, 0.0],
        [0.0, 0.0, 0.0, -1.0 / T2]])


def _wrong_jacobian(kind):
    """A wrong A_c with the poles that belong to it (what control.ss would give)."""
    def f(th, ps, u, T, T1, T2):
        Ac = _lin(th, ps, u, T1, T2)
        if kind == "secant":              # the gains k_y, k_z of (32), no cross term
            k_y = math.cos(th) * (1.0 if abs(ps) <= math.pi / 12 else math.sin(ps) / ps)
            k_z = 1.0 if abs(th) <= math.pi / 12 else math.sin(th) / th
            Ac[0, 2], Ac[0, 3], Ac[1, 2] = 0.0, u * k_y, -u * k_z
        elif kind == "cross_term":
            Ac[0, 2] = 0.0
        elif kind == "no_coupling":       # a diagonal A: the right poles, no coupling
            Ac = np.diag(np.diag(Ac))
        elif kind == "z_row_sign":
            Ac[1, 2] = u * math.cos(th)
        elif kind == "transpose":
            Ac = Ac.T
        elif kind == "discrete_matrix":   # the sampled matrix of c2d instead of A_c
            sys_c = control.ss(Ac, np.zeros((4, 1)), np.eye(4), np.zeros((4, 1)))
            Ac = control.c2d(sys_c, T, method="zoh").A
        elif kind == "time_constant":
            Ac[2, 2], Ac[3, 3] = -T1, -T2
        elif kind == "pole_sign":
            Ac[2, 2], Ac[3, 3] = 1.0 / T1, 1.0 / T2
        elif kind == "jacobian_off":      # a factor 2 on the heading coupling
            Ac[0, 3] *= 2.0
        s = np.linalg.eigvals(Ac)
        return Ac, s, np.exp(s * T)
    return f


def test_poles_wrong_jacobians_are_named():
    kinds = ("secant", "cross_term", "no_coupling", "z_row_sign", "transpose",
             "discrete_matrix", "time_constant", "pole_sign", "jacobian_off")
    expected_mistakes("guidance_poles", {k: _wrong_jacobian(k) for k in kinds})


def test_poles_euler_discrete_matrix_is_discrete_matrix():
    def f(th, ps, u, T, T1, T2):
        Ad = np.eye(4) + T * _lin(th, ps, u, T1, T2)
        s = np.linalg.eigvals(_lin(th, ps, u, T1, T2))
        return Ad, s, np.exp(s * T)
    assert check("guidance_poles", f).mistake == "discrete_matrix"


def test_poles_hard_coded_or_diagonal_model_is_not_right():
    """The poles 0, 0, -1/T1, -1/T2 hold at every operating point: an answer that never
    linearises must not pass."""
    def hard_coded(th, ps, u, T, T1, T2):
        s = np.array([0.0, 0.0, -1.0 / T1, -1.0 / T2])
        return np.diag(s), s, np.exp(s * T)
    r = check("guidance_poles", hard_coded)
    assert not r.passed and r.mistake == "no_coupling", str(r)


def test_poles_tustin_with_right_continuous_poles_is_not_time_constant():
    """Right A_c and continuous poles, Tustin sampling: the discrete poles are named, not
    the lags, even where {-T1, -T2} and {-1/T1, -1/T2} could coincide."""
    r = check("guidance_poles", _poles("not_zoh"))
    assert r.mistake == "not_zoh" and "continuous poles are right" in r.message, str(r)


def test_poles_cases_tell_time_constants_from_their_inverses():
    from auvlab.teaching.lesson04 import _POLE_CASES

    for *_, T1, T2 in _POLE_CASES:
        assert not np.allclose(sorted([T1, T2]), sorted([1 / T1, 1 / T2]))


def test_poles_old_pair_return_is_a_pair_mistake():
    def pair(th, ps, u, T, T1, T2):
        _, pc, pd = solution("guidance_poles")(th, ps, u, T, T1, T2)
        return pc, pd
    assert check("guidance_poles", pair).mistake == "pair"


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
    return _euler_ab(k_y, k_z, u, T, T1, T2)


def _euler_ab(k_y, k_z, u, T, T1, T2):
    """(A, B) of one Euler step of (34) for given gains k_y, k_z (the learner's form)."""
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
    from auvlab.teaching.lesson04 import (
        cost_41_by_simulation,
        jacobian_32,
        pole_time_constants,
    )

    assert check("guidance_model_matrices", lib.model_matrices).mistake == "library"

    def via_gains(th, ps, u, T, T1, T2):
        k_y, k_z = lib.coupling_gains(th, ps)
        return _no_switch(0.0, 0.0, u, T, T1, T2)  # (not right anyway)
    assert check("guidance_model_matrices", via_gains).mistake == "library"

    def poles(th, ps, u, T, T1, T2):
        Ac, _ = jacobian_32(th, ps, u, T1, T2)
        s = np.linalg.eigvals(Ac)
        return Ac, s, np.exp(s * T)
    assert check("guidance_poles", poles).mistake == "library"

    def taus(A, B, K, T):
        return pole_time_constants(np.linalg.eigvals(A - B @ K), T)
    assert check("closed_loop_time_constants", taus).mistake == "library"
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


def test_lesson_text_does_not_answer_the_poles_exercise():
    """What the poles do (or do not do) with the operating point is the RIGHT message's,
    not the page's; the page prints the time constants only after Exercise 4."""
    from pathlib import Path

    text = (Path(__file__).parents[1] / "lessons" / "04_guidance_model.py").read_text()
    after_ex2 = text.split('print(check("guidance_poles", guidance_poles))')[1]
    before_ex3 = after_ex2.split("### Exercise 3")[0]
    assert "never decay" not in before_ex3 and "not the modes" not in before_ex3
    before_ex4 = text.split('print(check("closed_loop_time_constants"')[0]
    assert "pole_time_constants" not in before_ex4
    assert "pole_time_constants" in text.split('print(check("closed_loop_time_constants"')[1]


def test_right_message_of_the_poles_says_what_the_operating_point_does():
    r = check("guidance_poles", solution("guidance_poles"))
    assert r.passed and "not the modes" in r.message and "never decay" in r.message


def test_a_forward_difference_jacobian_is_right():
    """The page says the checker compares A_c with a finite-difference Jacobian, so a
    learner's own forward differences (h = 1e-5, errors of a few 1e-7) must pass; the
    named mistakes differ from A_c by at least 3e-3."""
    import math

    import control

    def guidance_poles(theta_e, psi_e, u_r, T, T1, T2):
        def f(x):
            _, _, th, ps = x
            return np.array([u_r * math.sin(ps) * math.cos(th), -u_r * math.sin(th),
                             -th / T1, -ps / T2])

        x0, h = np.array([0.0, 0.0, theta_e, psi_e]), 1e-5
        A = np.column_stack([(f(x0 + h * e) - f(x0)) / h for e in np.eye(4)])
        B = np.array([[0.0, 0.0], [0.0, 0.0], [1.0 / T1, 0.0], [0.0, 1.0 / T2]])
        sys_c = control.ss(A, B, np.eye(4), np.zeros((4, 2)))
        return A, control.poles(sys_c), control.poles(control.c2d(sys_c, T, method="zoh"))

    assert check("guidance_poles", guidance_poles).passed
