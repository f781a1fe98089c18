"""Lesson 05's exercises: the worked solution is RIGHT, typical wrong answers each get
their own diagnosis and hint."""

import cvxpy as cp
import numpy as np
import pytest
from exercise_helpers import expected_mistakes, solution

from auvlab.model.guidance.mpc import model_matrices, prediction_matrices
from auvlab.teaching import check, exercises


# -- mpc_prediction_matrices ----------------------------------------------------------
def _own_prediction(A, B, Np, Nc, hold=False):
    """(Psi, Theta) written out here (the library's prediction_matrices is the answer
    the checker refuses as 'library')."""
    nx, nu = B.shape
    P = [np.linalg.matrix_power(A, m) for m in range(Np + 1)]
    Psi = np.vstack(P[1:])
    Theta = np.zeros((Np * nx, Nc * nu))
    for i in range(1, Np + 1):
        for j in range(min(i, Nc)):
            Theta[(i - 1) * nx:i * nx, j * nu:(j + 1) * nu] = P[i - 1 - j] @ B
        if hold and i > Nc:
            Theta[(i - 1) * nx:i * nx, (Nc - 1) * nu:] = sum(P[i - 1 - m] @ B
                                                            for m in range(Nc - 1, i))
    return Psi, Theta


def _pred(kind):
    def f(A, B, Np, Nc):
        nx, nu = B.shape
        Psi, Theta = _own_prediction(A, B, Np, Nc, hold=kind == "held_moves")
        if kind == "psi_from_identity":
            Psi = np.vstack([np.eye(nx), Psi[:-nx]])
        if kind == "power_off_by_one":
            Theta = np.vstack([A @ Theta[i * nx:(i + 1) * nx] for i in range(Np)])
        if kind == "swapped_pair":
            return Theta, Psi
        return Psi, Theta
    return f


def test_prediction_solution_and_mistakes():
    assert check("mpc_prediction_matrices", solution("mpc_prediction_matrices"))
    expected_mistakes("mpc_prediction_matrices", {k: _pred(k) for k in (
        "psi_from_identity", "held_moves", "power_off_by_one", "swapped_pair")})


def test_prediction_skeleton_is_diagnosed():
    def skeleton(A, B, Np, Nc):
        raise NotImplementedError("your code here")
    assert check("mpc_prediction_matrices", skeleton).mistake == "not_written"


# -- mpc_weights ----------------------------------------------------------------------
def _weights(kind):
    def f(y_e, z_e, s):
        a, b = (z_e, y_e) if kind == "axes_swapped" else (y_e, z_e)

        def q(e):
            if kind == "layer_inverted":
                return s.Q_min if abs(e) >= s.Delta_L else s.Q_max
            if kind == "boundary_strict":
                return s.Q_max if abs(e) > s.Delta_L else s.Q_min
            if kind == "signed_error":
                return s.Q_max if e >= s.Delta_L else s.Q_min
            return s.Q_max if abs(e) >= s.Delta_L else s.Q_min
        return np.diag([q(a), q(b), s.Q33, s.Q44])
    return f


def test_weights_solution_and_mistakes():
    assert check("mpc_weights", solution("mpc_weights"))
    expected_mistakes("mpc_weights", {k: _weights(k) for k in (
        "layer_inverted", "axes_swapped", "boundary_strict", "signed_error")})


# -- mpc_first_move -------------------------------------------------------------------
def _move(kind):
    def f(x, s, u_rd, T):
        y_e, z_e, th, ps = x
        A, B = model_matrices(th, ps, u_rd, T, s.T1, s.T2)
        Psi, Theta = prediction_matrices(A, B, s.Np, s.Nc)
        dl = 0.0 if kind == "weights_unswitched" else s.Delta_L
        q11 = s.Q_max if abs(y_e) >= dl else s.Q_min
        q22 = s.Q_max if abs(z_e) >= dl else s.Q_min
        Qb = np.kron(np.eye(s.Np), np.diag([q11, q22, s.Q33, s.Q44]))
        Rb = np.kron(np.eye(s.Nc), np.diag([s.R11, s.R22]))
        E = Theta.T @ Qb @ Theta + Rb
        F = Theta.T @ Qb @ Psi @ x
        t_max, p_max = (np.pi / 2, np.pi / 4) if kind == "box_swapped" else (np.pi / 4, np.pi / 2)
        u_max = np.tile([t_max, p_max], s.Nc)
        if kind == "clipped":
            return np.clip(-np.linalg.solve(E, F), -u_max, u_max)[:2]
        U = cp.Variable(2 * s.Nc)
        sz, sy = np.sign(z_e), np.sign(y_e)
        if kind == "stability_sign":
            sz, sy = -sz, -sy
        cons = [U <= u_max, U >= -u_max]  # noqa: SIM300
        idx = range(s.Nc) if kind == "sign_all_moves" else (0,)
        if kind != "no_stability":
            for j in idx:
                cons += [-sz * U[2 * j] <= 0, sy * U[2 * j + 1] <= 0]
        lin = {"factor_two": F, "linear_sign": -2 * F}.get(kind, 2 * F)
        cp.Problem(cp.Minimize(cp.quad_form(U, E) + lin @ U), cons).solve(solver=cp.CLARABEL)
        if kind == "whole_U":
            return U.value
        if kind == "move_order":
            return U.value[[1, 0]]
        if kind == "last_move":
            return U.value[-2:]
        return U.value[:2]
    return f


def test_first_move_solution_right():
    assert check("mpc_first_move", solution("mpc_first_move"))
    assert check("mpc_first_move", _move("right"))


def test_first_move_mistakes_are_distinct():
    expected_mistakes("mpc_first_move", {k: _move(k) for k in (
        "factor_two", "stability_sign", "box_swapped", "clipped", "weights_unswitched",
        "whole_U", "no_stability", "sign_all_moves", "move_order", "linear_sign",
        "last_move")})


def test_first_move_skeleton_and_infeasible():
    def skeleton(x, s, u_rd, T):
        raise NotImplementedError("your code here")
    assert check("mpc_first_move", skeleton).mistake == "not_written"
    assert check("mpc_first_move", lambda x, s, u, T: np.array([3.0, 3.0])).mistake \
        == "infeasible"
    assert check("mpc_first_move", lambda x, s, u, T: np.zeros(2)).mistake == "off"


@pytest.mark.parametrize("name", ["mpc_prediction_matrices", "mpc_weights", "mpc_first_move"])
def test_lesson05_exercises_registered(name):
    assert exercises()[name].lesson == 5


def test_library_answers_are_recognised():
    from auvlab.model.guidance.mpc import build_qp, weight_matrices
    from auvlab.model.guidance.qp import CvxpyBoxQP, solve_box_qp
    from auvlab.teaching.lesson05 import exact_box_qp, reference_qp

    assert check("mpc_prediction_matrices", prediction_matrices).mistake == "library"
    assert check("mpc_weights",
                 lambda y, z, s: weight_matrices(s, y, z)[0]).mistake == "library"

    def via_library(x, s, u_rd, T):
        d = build_qp(s, u_rd, T, *x)
        return np.array(solve_box_qp(d.E, d.F, d.lo, d.hi).x)[:2]

    def via_backend(x, s, u_rd, T):
        d = build_qp(s, u_rd, T, *x)
        return np.array(CvxpyBoxQP(2 * s.Nc).solve(d.E, d.F, d.lo, d.hi).x)[:2]

    def via_checker(x, s, u_rd, T):
        return exact_box_qp(*reference_qp(x, s, u_rd, T))[:2]

    for answer in (via_library, via_backend, via_checker):
        r = check("mpc_first_move", answer)
        assert r.mistake == "library" and "library" in r.hint, str(r)


def test_first_move_message_is_readable():
    r = check("mpc_first_move", lambda x, s, u, T: np.array([1e-7, -2e-7]))
    assert "[0.0, -0.0]" not in r.message and "[1e-07, -2e-07]" in r.message


def test_lesson_does_not_write_out_the_cvxpy_problem():
    from pathlib import Path

    text = (Path(__file__).parents[1] / "lessons" / "05_ltv_mpc_cvxpy.py").read_text()
    after = text.split('print(check("mpc_first_move", mpc_first_move))')[1]
    assert "cp.Problem(" not in text
    assert "cp.quad_form(" not in after and "cp.Variable(" not in after


def test_lesson_states_how_many_states_the_first_move_is_checked_on():
    """The page says on how many states Exercise 3 is checked: as many as the checker
    tries (and reports in its RIGHT message)."""
    import re
    from pathlib import Path

    from auvlab.teaching.lesson05 import _MOVE_CASES

    words = {"five": 5, "six": 6, "seven": 7, "eight": 8, "nine": 9, "ten": 10,
             "eleven": 11, "twelve": 12}
    text = (Path(__file__).parents[1] / "lessons" / "05_ltv_mpc_cvxpy.py").read_text()
    said = re.search(r"exact minimiser on (\w+) states", text.replace("\n# ", " "))
    assert said, "the lesson says on how many states the checker compares"
    assert words.get(said.group(1)) == len(_MOVE_CASES) == 9
    r = check("mpc_first_move", solution("mpc_first_move"))
    assert r.passed and f"{len(_MOVE_CASES)} states" in r.message


def test_first_move_solution_reads_only_settings_the_lesson_names():
    import re
    from pathlib import Path

    from auvlab.teaching.core import solution_code

    text = (Path(__file__).parents[1] / "lessons" / "05_ltv_mpc_cvxpy.py").read_text()
    used = set(re.findall(r"\bs\.([A-Za-z_]\w*)", solution_code("mpc_first_move")))
    assert used >= {"Np", "Nc", "theta_ed_max", "psi_ed_max"}
    assert "stability_constraints" not in used
    for name in used:
        assert re.search(rf"\b{name}\b", text), f"the lesson never names settings.{name}"


def test_weights_hints_stop_at_the_idea():
    """No hint of mpc_weights writes the answer line (np.diag of the four weights)."""
    ex = exercises()["mpc_weights"]
    text = " ".join(ex.hints + tuple(t for ts in ex.mistakes.values() for t in ts))
    assert "np.diag([" not in text and "settings.Q33, settings.Q44" not in text
