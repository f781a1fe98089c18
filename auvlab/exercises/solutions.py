"""Reference solutions of the lesson exercises (kept out of the lesson text).

Each function is one correct answer; the checkers in
[`auvlab.exercises.checks`][auvlab.exercises.checks]
accept it and any other correct answer.
"""

from __future__ import annotations

import math

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray

from auvlab.guidance.qp import solve_box_qp
from auvlab.params import ControllerGains

FloatArray = NDArray[np.float64]


def model_matrices(theta_e: float, psi_e: float, u_rd: float, T: float, T1: float,
                   T2: float) -> tuple[FloatArray, FloatArray]:
    """(A_k, B_k) of eq. (34): forward Euler of (32) with k_y, k_z at the current angles."""
    k_y = math.cos(theta_e) * (1.0 if abs(psi_e) <= math.pi / 12 else math.sin(psi_e) / psi_e)
    k_z = 1.0 if abs(theta_e) <= math.pi / 12 else math.sin(theta_e) / theta_e
    A = np.array([[1.0, 0.0, 0.0, T * u_rd * k_y],
                  [0.0, 1.0, -T * u_rd * k_z, 0.0],
                  [0.0, 0.0, 1.0 - T / T1, 0.0],
                  [0.0, 0.0, 0.0, 1.0 - T / T2]])
    B = np.array([[0.0, 0.0], [0.0, 0.0], [T / T1, 0.0], [0.0, T / T2]])
    return A, B


def poles(A: ArrayLike) -> NDArray[np.complex128]:
    """Poles of x_{k+1} = A x_k: the eigenvalues of A."""
    return np.linalg.eigvals(np.asarray(A, dtype=float)).astype(complex)


def prediction_matrices(A: ArrayLike, B: ArrayLike, Np: int, Nc: int,
                        ) -> tuple[FloatArray, FloatArray]:
    """(Psi, Theta) of eq. (35) with C = I and zero moves after the control horizon."""
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    nx, nu = B.shape
    Psi = np.vstack([np.linalg.matrix_power(A, i) for i in range(1, Np + 1)])
    Theta = np.zeros((Np * nx, Nc * nu))
    for i in range(1, Np + 1):
        for j in range(min(i, Nc)):
            Theta[(i - 1) * nx:i * nx, j * nu:(j + 1) * nu] = \
                np.linalg.matrix_power(A, i - 1 - j) @ B
    return Psi, Theta


def qp_solution(E: ArrayLike, F: ArrayLike, lo: ArrayLike, hi: ArrayLike) -> FloatArray:
    """Minimiser of U^T E U + 2 F^T U over lo <= U <= hi (the library's exact solver)."""
    return np.asarray(solve_box_qp(E, F, lo, hi).x, dtype=float)


def switching_gain(s: float, k2: float, k3: float) -> float:
    """eps = k2 (1 - exp(-k3 |s|))."""
    return k2 * (1.0 - math.exp(-k3 * abs(s)))


def surge_loop_matrix(gains: ControllerGains | None = None) -> FloatArray:
    """The linearised surge loop in (u~, s1, d~_u), derived by hand from (44)-(46)."""
    g = gains or ControllerGains()
    return np.array([[-g.c1, 1.0, 0.0],
                     [-1.0, -(g.k5 + g.k2 * g.k3), g.c1],
                     [0.0, -g.k4 * g.c1, 0.0]])


def surge_loop_poles(gains: ControllerGains | None = None) -> NDArray[np.complex128]:
    """Poles of [`surge_loop_matrix()`][auvlab.exercises.solutions.surge_loop_matrix]; they equal
    the eigenvalues of
    [`auvlab.exercises.checks.surge_loop_jacobian()`][auvlab.exercises.checks.surge_loop_jacobian],
    the numerical linearisation."""
    return np.linalg.eigvals(surge_loop_matrix(gains)).astype(complex)


def feedback_poles(A: ArrayLike, B: ArrayLike, K: ArrayLike) -> NDArray[np.complex128]:
    """Poles of x_{k+1} = (A - B K) x_k."""
    A, B, K = (np.asarray(m, dtype=float) for m in (A, B, K))
    return np.linalg.eigvals(A - B @ K).astype(complex)


def lyapunov_matrix(A: ArrayLike, Q: ArrayLike) -> FloatArray:
    """P with A^T P A - P + Q = 0 (python-control's dlyap solves A X A^T - X + Q = 0)."""
    A = np.asarray(A, dtype=float)
    return np.asarray(control.dlyap(A.T, np.asarray(Q, dtype=float)), dtype=float)


def pole_placement_gain(A: ArrayLike, B: ArrayLike, target: ArrayLike) -> FloatArray:
    """K with eig(A - B K) = target."""
    return np.asarray(control.place(np.asarray(A, dtype=float), np.asarray(B, dtype=float),
                                    np.asarray(target)), dtype=float)
