"""Every exercise checker accepts the reference solution and rejects wrong and malformed
answers (wrong shape, NaN, a function that raises), without raising itself."""

import math

import numpy as np
import pytest

from auvlab import exercises as ex
from auvlab.exercises import solutions as sol
from auvlab.guidance.mpc import build_qp, model_matrices, unconstrained_feedback_gain
from auvlab.params import MPCSettings

A, B = model_matrices(0.0, 0.0, 1.0, 0.1, 1.0, 1.0)
K = unconstrained_feedback_gain(MPCSettings(), 1.0, 0.1)
A_CL = A - B @ K
TARGET = [0.95, 0.9, 0.85, 0.8]
# a box QP whose clipped unconstrained minimiser is not optimal
E_QP = np.array([[1.0, 0.9], [0.9, 1.0]])
F_QP = np.array([-2.0, 0.0])
LO, HI = -np.ones(2), np.ones(2)


def _raises(*_args):
    raise RuntimeError("student bug")


CASES = {
    "model_matrices": (
        lambda a: ex.check_model_matrices(a), sol.model_matrices,
        [lambda *a: (np.eye(4), np.zeros((4, 2))),  # wrong
         lambda *a: (np.eye(3), np.zeros((3, 2))),  # wrong shape
         lambda *a: (np.full((4, 4), np.nan), np.zeros((4, 2))),  # NaN
         _raises, "not a function"]),
    "poles": (
        lambda a: ex.check_poles(A, a), sol.poles(A),
        [np.zeros(4), np.ones(3), [np.nan] * 4, "abc", None]),
    "prediction_matrices": (
        lambda a: ex.check_prediction_matrices(a), sol.prediction_matrices,
        [lambda A_, B_, Np, Nc: (np.vstack([np.linalg.matrix_power(A_, i)
                                            for i in range(Np)]),
                                 np.zeros((Np * A_.shape[0], Nc * B_.shape[1]))),
         lambda *a: (np.zeros(3), np.zeros(3)), lambda *a: None, _raises]),
    "qp_solution": (
        lambda a: ex.check_qp_solution(E_QP, F_QP, LO, HI, a),
        sol.qp_solution(E_QP, F_QP, LO, HI),
        [np.clip(-np.linalg.solve(E_QP, F_QP), LO, HI), np.array([2.0, 0.0]),
         np.zeros(3), [np.nan, 0.0]]),
    "switching_gain": (
        lambda a: ex.check_switching_gain(a), sol.switching_gain,
        [lambda s, k2, k3: k2 * (1 - math.exp(-k3 * s)), lambda s, k2, k3: k2,
         lambda s, k2, k3: float("nan"), lambda s, k2, k3: [1.0, 2.0], _raises]),
    "surge_loop_poles": (
        lambda a: ex.check_surge_loop_poles(a), sol.surge_loop_poles(),
        [np.array([-2.0, -0.1, -0.3]), np.ones(2), [np.nan, 0, 0]]),
    "feedback_poles": (
        lambda a: ex.check_feedback_poles(A, B, K, a), sol.feedback_poles(A, B, K),
        [np.linalg.eigvals(A + B @ K), np.linalg.eigvals(A), np.zeros(2), [np.inf] * 4]),
    "lyapunov_matrix": (
        lambda a: ex.check_lyapunov_matrix(A_CL, np.eye(4), a),
        sol.lyapunov_matrix(A_CL, np.eye(4)),
        [np.asarray(__import__("control").dlyap(A_CL, np.eye(4))), np.eye(4),
         -sol.lyapunov_matrix(A_CL, np.eye(4)), np.eye(3), np.full((4, 4), np.nan)]),
    "pole_placement_gain": (
        lambda a: ex.check_pole_placement_gain(A, B, a, TARGET),
        sol.pole_placement_gain(A, B, TARGET),
        [np.zeros((2, 4)), -sol.pole_placement_gain(A, B, TARGET), np.zeros((4, 2)),
         np.full((2, 4), np.nan)]),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_checker_accepts_the_solution(name):
    check, solution, _ = CASES[name]
    result = check(solution)
    assert isinstance(result, ex.CheckResult)
    assert result.passed, result.message
    assert repr(result).startswith("[RIGHT]")


@pytest.mark.parametrize("name", sorted(CASES))
def test_checker_rejects_wrong_and_malformed_answers_with_a_message(name):
    check, _, wrong = CASES[name]
    for answer in wrong:
        result = check(answer)
        assert not result.passed, (name, answer)
        assert not result
        assert repr(result).startswith("[NOT YET]") and len(result.message) > 10


def test_poles_are_accepted_in_any_order_and_as_complex():
    p = sol.poles(A)[::-1]
    assert ex.check_poles(A, p).passed
    assert ex.check_poles(A, list(p.real)).passed
    rot = np.array([[0.0, -1.0], [1.0, 0.0]]) * 0.5
    assert ex.check_poles(rot, [-0.5j, 0.5j]).passed


def test_any_correct_lyapunov_matrix_is_accepted():
    import scipy.linalg

    P = scipy.linalg.solve_discrete_lyapunov(A_CL.T, 2 * np.eye(4))
    assert ex.check_lyapunov_matrix(A_CL, 2 * np.eye(4), P).passed


def test_hints_name_the_usual_mistakes():
    import control

    msg = ex.check_lyapunov_matrix(A_CL, np.eye(4), control.dlyap(A_CL, np.eye(4))).message
    assert "A.T" in msg
    assert "A - B K" in ex.check_feedback_poles(A, B, K, np.linalg.eigvals(A + B @ K)).message
    assert "|s|" in ex.check_switching_gain(
        lambda s, k2, k3: k2 * (1 - math.exp(-k3 * s))).message


def test_reference_solutions_match_the_library():
    from auvlab.guidance.mpc import prediction_matrices

    for th, ps in ((0.0, 0.0), (0.4, -1.0)):
        a_lib, b_lib = model_matrices(th, ps, 1.0, 0.1, 1.0, 1.0)
        a_sol, b_sol = sol.model_matrices(th, ps, 1.0, 0.1, 1.0, 1.0)
        assert np.allclose(a_lib, a_sol) and np.allclose(b_lib, b_sol)
    for lib, mine in zip(prediction_matrices(A, B, 6, 3), sol.prediction_matrices(A, B, 6, 3),
                         strict=True):
        assert np.allclose(lib, mine)
    qp = build_qp(MPCSettings(), 1.0, 0.1, 1.0, -1.0, 0.2, -0.6)
    assert ex.check_qp_solution(qp.E, qp.F, qp.lo, qp.hi,
                                sol.qp_solution(qp.E, qp.F, qp.lo, qp.hi)).passed
    # the hand-derived surge matrix has the poles of the numerical Jacobian
    assert ex.check_surge_loop_poles(np.linalg.eigvals(sol.surge_loop_matrix())).passed
