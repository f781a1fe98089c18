"""Lesson 04 exercises: the linearised guidance model (32)-(34) and its poles.

Four exercises, each checked against an independent computation:

* ``guidance_model_matrices`` - (A_k, B_k) of (34) from (32) with the k_y, k_z switch at
  pi/12, checked against one forward-Euler step of (32) written out here;
* ``guidance_poles`` - the Jacobian A_c of (32) at an operating point, the poles of that
  continuous-time linearisation and of its exact (zero-order-hold) discretisation,
  checked against a finite-difference Jacobian of (32), its eigenvalues and the map
  z = exp(sT);
* ``mpc_feedback_gain`` - the gain K of the unconstrained MPC (35), (41),
  u_k = -K x_k with K = [I 0 ... 0] E^{-1} Theta^T Qbar Psi, checked against the
  minimiser of the cost (41) evaluated by simulating the model step by step;
* ``closed_loop_time_constants`` - the time constants -T / ln|z_i| of the poles of
  x_{k+1} = (A - B K) x_k, checked against numpy's eigenvalues.
"""

from __future__ import annotations

import math
from types import ModuleType
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import expm

from auvlab.teaching.answers import as_array, as_pair, call, match_sets
from auvlab.teaching.core import Outcome, exercise, right, wrong

__all__ = [
    "euler_step_32",
    "jacobian_32",
    "cost_41_by_simulation",
    "pole_time_constants",
]


def _mpc() -> ModuleType:
    """The library's MPC module, imported when a check needs it (it is not cheap)."""
    from auvlab.model.guidance import mpc

    return mpc


_SWITCH = math.pi / 12  # text below (32)
_NAMES = ("y_e", "z_e", "theta_e", "psi_e")


# --------------------------------------------------------------------------------------
# Independent references (written out here, not taken from auvlab.model.guidance)
# --------------------------------------------------------------------------------------
def _sinc(a: float) -> float:
    return math.sin(a) / a if a else 1.0  # its limit at 0 (only mis-readings ask for it)


def _k_gains(theta_e: float, psi_e: float, *, inverted: bool = False,
             ignored: bool = False, no_cos: bool = False,
             no_cos_inside: bool = False) -> tuple[float, float]:
    """k_y, k_z of (32) with the paper's switch, or one of the typical mis-readings
    (``no_cos_inside``: k_y = 1 instead of cos(theta_e) inside the switch)."""
    def replaced(a: float) -> bool:
        if ignored:
            return False
        return abs(a) > _SWITCH if inverted else abs(a) <= _SWITCH

    drop_cos = no_cos or (no_cos_inside and replaced(psi_e))
    k_y = (1.0 if replaced(psi_e) else _sinc(psi_e)) * (1.0 if drop_cos else math.cos(theta_e))
    k_z = 1.0 if replaced(theta_e) else _sinc(theta_e)
    return k_y, k_z


def euler_step_32(x: NDArray[np.float64], u: NDArray[np.float64], k_y: float, k_z: float,
                  u_rd: float, T: float, T1: float, T2: float) -> NDArray[np.float64]:
    """x + T f(x, u) for the model (32) with k_y, k_z frozen and d_y = d_z = 0."""
    y_e, z_e, th, ps = x
    f = np.array([u_rd * k_y * ps, -u_rd * k_z * th, (u[0] - th) / T1, (u[1] - ps) / T2])
    return np.asarray(x, dtype=float) + T * f


def _ab_variant(theta_e: float, psi_e: float, u_rd: float, T: float, T1: float, T2: float,
                kind: str) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(A, B) from Euler steps of (32): the right one ("right") or a typical mistake."""
    k_y, k_z = _k_gains(theta_e, psi_e, inverted=kind == "switch_inverted",
                        ignored=kind == "switch_ignored", no_cos=kind == "k_y_without_cos",
                        no_cos_inside=kind == "k_y_without_cos_inside")
    A = np.zeros((4, 4))
    B = np.zeros((4, 2))
    for j in range(4):  # columns of A and B are the responses to unit vectors
        A[:, j] = euler_step_32(np.eye(4)[j], np.zeros(2), k_y, k_z, u_rd, T, T1, T2)
    for j in range(2):
        B[:, j] = euler_step_32(np.zeros(4), np.eye(2)[j], k_y, k_z, u_rd, T, T1, T2)
    if kind == "z_row_sign":
        A[1, 2] = -A[1, 2]
    elif kind == "missing_T":
        A = np.eye(4) + (A - np.eye(4)) / T
        B = B / T
    elif kind == "lag_sign":
        A[2, 2] = 1.0 + T / T1
        A[3, 3] = 1.0 + T / T2
    elif kind == "continuous":
        A = (A - np.eye(4)) / T
        B = B / T
    elif kind == "transpose":
        A = A.T
    elif kind == "no_identity":
        A = A - np.eye(4)
    elif kind == "B_missing_T":
        B = B / T
    elif kind == "swapped_inputs":
        B = B[:, ::-1].copy()
    return A, B


def jacobian_32(theta0: float, psi0: float, u_r: float, T1: float, T2: float,
                h: float = 1e-6) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Central-difference Jacobians (df/dx, df/du) of the nonlinear (32),
    f = [u_r sin(psi_e) cos(theta_e), -u_r sin(theta_e), (theta_ed - theta_e)/T1,
    (psi_ed - psi_e)/T2], at x = [0, 0, theta0, psi0], u = [theta0, psi0] (lags at rest)."""
    def f(x: NDArray[np.float64], u: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.array([u_r * math.sin(x[3]) * math.cos(x[2]), -u_r * math.sin(x[2]),
                         (u[0] - x[2]) / T1, (u[1] - x[3]) / T2])

    x0 = np.array([0.0, 0.0, theta0, psi0])
    u0 = np.array([theta0, psi0])
    Ac = np.zeros((4, 4))
    Bc = np.zeros((4, 2))
    for j in range(4):
        e = np.eye(4)[j] * h
        Ac[:, j] = (f(x0 + e, u0) - f(x0 - e, u0)) / (2 * h)
    for j in range(2):
        e = np.eye(2)[j] * h
        Bc[:, j] = (f(x0, u0 + e) - f(x0, u0 - e)) / (2 * h)
    return Ac, Bc


def _simulated_cost(A: NDArray[np.float64], B: NDArray[np.float64], Q: NDArray[np.float64],
                    R: NDArray[np.float64], Np: int, Nc: int, x0: NDArray[np.float64],
                    U: NDArray[np.float64]) -> float:
    nu = B.shape[1]
    x = np.asarray(x0, dtype=float)
    J = 0.0
    for i in range(Np):
        u = U[i * nu:(i + 1) * nu] if i < Nc else np.zeros(nu)  # zero moves after Nc (35)
        if i < Nc:
            J += float(u @ R @ u)
        x = A @ x + B @ u
        J += float(x @ Q @ x)
    return J


def cost_41_by_simulation(A: NDArray[np.float64], B: NDArray[np.float64],
                          Q: NDArray[np.float64], R: NDArray[np.float64], Np: int, Nc: int,
                          ) -> NDArray[np.float64]:
    """K of the unconstrained MPC from the cost (41) evaluated by stepping the model.

    J(x, U) = sum_{i=1}^{Np} x_i^T Q x_i + sum_{j<Nc} u_j^T R u_j is quadratic,
    J = U^T H U + 2 U^T G x + c(x); H and G are read off exactly from J at unit vectors
    (no Psi or Theta is built), and the first move of U* = -H^{-1} G x is -K x.
    """
    nx, nu = B.shape
    n = Nc * nu
    zero_x, zero_u = np.zeros(nx), np.zeros(n)
    J0 = _simulated_cost(A, B, Q, R, Np, Nc, zero_x, zero_u)
    H = np.zeros((n, n))
    Ju = [_simulated_cost(A, B, Q, R, Np, Nc, zero_x, np.eye(n)[i]) for i in range(n)]
    for i in range(n):
        for j in range(n):
            Jij = _simulated_cost(A, B, Q, R, Np, Nc, zero_x, np.eye(n)[i] + np.eye(n)[j])
            H[i, j] = 0.5 * (Jij - Ju[i] - Ju[j] + J0)
    G = np.zeros((n, nx))
    for i in range(n):
        for k in range(nx):
            Jb = _simulated_cost(A, B, Q, R, Np, Nc, np.eye(nx)[k], np.eye(n)[i])
            Jx = _simulated_cost(A, B, Q, R, Np, Nc, np.eye(nx)[k], zero_u)
            G[i, k] = 0.5 * (Jb - Jx - Ju[i] + J0)
    return np.linalg.solve(H, G)[:nu, :]


def _gain_variant(A: NDArray[np.float64], B: NDArray[np.float64], Q: NDArray[np.float64],
                  R: NDArray[np.float64], Np: int, Nc: int, kind: str) -> NDArray[np.float64]:
    """Typical wrong gains, built from Psi and Theta written out here."""
    nx, nu = B.shape
    P = [np.linalg.matrix_power(A, m) for m in range(Np + 1)]
    Psi = np.vstack(P[1:])
    Theta = np.zeros((Np * nx, Nc * nu))
    for i in range(1, Np + 1):
        for j in range(min(i, Nc)):
            Theta[(i - 1) * nx:i * nx, j * nu:(j + 1) * nu] = P[i - 1 - j] @ B
        if kind == "held_moves" and i > Nc:
            Theta[(i - 1) * nx:i * nx, (Nc - 1) * nu:] = sum(P[i - 1 - m] @ B
                                                            for m in range(Nc - 1, i))
    Qbar, Rbar = np.kron(np.eye(Np), Q), np.kron(np.eye(Nc), R)
    E = Theta.T @ Qbar @ Theta + (0.0 if kind == "no_R" else Rbar)
    G = Theta.T @ Qbar @ Psi
    full = G if kind == "no_inverse" else np.linalg.solve(E, G)
    if kind == "last_move":
        return full[-nu:, :]
    return full[:nu, :]


# --------------------------------------------------------------------------------------
# Exercise 1: A_k, B_k of (34)
# --------------------------------------------------------------------------------------
#: (theta_e, psi_e, u_rd or u_r, T, T1, T2): an operating point and the model's constants.
_Case = tuple[float, float, float, float, float, float]

_AB_CASES: tuple[_Case, ...] = (
    (0.5, 0.9, 1.0, 0.05, 2.0, 1.0),      # both angles beyond pi/12
    (0.1, -0.2, 1.2, 0.1, 1.5, 0.8),      # both inside the switch
    (-0.4, -1.2, 0.8, 0.2, 1.0, 3.0),     # beyond, negative
    (0.2, 0.6, 1.0, 0.1, 1.0, 1.0),       # theta inside, psi beyond
    (0.7, -0.1, 1.5, 0.1, 0.7, 1.3),      # theta beyond, psi inside
)
_AB_ZERO_CASE: _Case = (0.0, 0.0, 1.0, 0.1, 1.0, 1.0)
#: the typical wrong (A, B), each named by _ab_variant; a few share their mistake's key
_AB_MISTAKES = ("z_row_sign", "missing_T", "switch_inverted", "switch_ignored",
                "k_y_without_cos", "k_y_without_cos_inside", "lag_sign", "continuous",
                "transpose", "no_identity", "B_missing_T", "swapped_inputs")
_AB_KEYS = {"k_y_without_cos_inside": "k_y_without_cos"}


@exercise(
    "guidance_model_matrices", lesson=4,
    title="A_k and B_k of the discretised guidance model (34)",
    library=lambda: (_mpc().model_matrices, _mpc().coupling_gains, euler_step_32,
                     _ab_variant, _k_gains),
    writes="A_k and B_k of (34)",
    hints=(
        "Forward Euler: x_{k+1} = x_k + T f(x_k, u_k). Write f of (32) with k_y, k_z frozen, "
        "then read A_k and B_k off as the coefficients of x_k and u_k.",
        "Column j of A_k is the Euler step taken from the unit vector e_j with u = 0; "
        "column j of B_k is the step from x = 0 with u = e_j.",
        "Compute k_y and k_z first, as the text under (32) says (replace sin(a)/a by 1 "
        "when |a| <= pi/12), then fill the identity plus T times the couplings and lags.",
    ),
    mistakes={
        "z_row_sign": (
            "Look at the z_e row of (32): pitching nose-up (theta_e > 0) makes the vehicle "
            "climb, and z_e is positive *down*.",
            "Which sign does sin(theta_e) carry in dz_e/dt = ... of (24)? Carry it into A_k.",
        ),
        "missing_T": (
            "A discrete model advances the state by one sample: every rate of (32) must be "
            "multiplied by the sample time before it is added to x_k.",
            "Check the units: an entry of A_k is dimensionless only if rates (1/s) are "
            "multiplied by T (s). That holds for the couplings, the lags and B_k.",
        ),
        "switch_inverted": (
            "The paper replaces sin(a)/a by its limit where the angle is *small*, to avoid "
            "0/0; far from zero it keeps the exact ratio.",
            "Re-read the sentence under (32): 'k_y = cos(theta_e) when |psi_e| <= pi/12'. "
            "Which branch is used at psi_e = 0.9 rad?",
        ),
        "switch_ignored": (
            "At small angles the paper does not use sin(a)/a: it switches to its limit "
            "below pi/12 (text under (32)). The two differ slightly near 15 deg.",
            "Add the test |psi_e| <= pi/12 (and |theta_e| <= pi/12 for k_z) with the "
            "replacement values given under (32).",
        ),
        "k_y_without_cos": (
            "k_y carries the pitch too: the cross-track rate is u_r sin(psi_e) cos(theta_e), "
            "so a pitched vehicle closes the cross-track gap more slowly.",
            "k_y = (sin(psi_e)/psi_e) cos(theta_e), and cos(theta_e) alone when the heading "
            "error is small.",
        ),
        "lag_sign": (
            "The lag (31) pulls theta_e *towards* theta_ed: theta_e decays when the "
            "command is zero, so its own coefficient in the Euler step is below 1.",
            "Write theta_e + T (theta_ed - theta_e)/T1 and collect the theta_e terms.",
        ),
        "continuous": (
            "That is the continuous-time matrix of (32): the rates. (34) is the discrete "
            "map that gives x_{k+1} itself.",
            "x_{k+1} = x_k + T f: the identity has to be there, and the rates are scaled by T.",
        ),
        "transpose": (
            "Row i of A_k says how x_{k+1}[i] is made from the current state; the "
            "coupling that feeds psi_e into y_e lives in row y_e.",
            "A[0, 3] is the effect of psi_e on the next y_e; you filled A[3, 0].",
        ),
        "no_identity": (
            "Forward Euler *advances* the state, x_{k+1} = x_k + T f(x_k, u_k): the x_k "
            "term itself belongs in A_k. Without it every state forgets its own value "
            "at each sample.",
            "Write y_e,k+1 = y_e,k + T (...) and read off the coefficient of y_e,k; do the "
            "same for the other three rows.",
        ),
        "B_missing_T": (
            "The commands enter through the same Euler step as the states: the rate "
            "(theta_ed - theta_e)/T1 is multiplied by the sample time before it is added, "
            "so B_k carries T too.",
            "Write theta_e,k+1 = theta_e,k + T (theta_ed,k - theta_e,k)/T1 and read off the "
            "coefficient of theta_ed,k; A_k already has its T.",
        ),
        "swapped_inputs": (
            "u = [theta_ed, psi_ed]: column 0 of B_k is the effect of the pitch command, "
            "column 1 that of the heading command. Each command drives its own angle.",
            "In which row of (32) does theta_ed appear? Its coefficient goes in that row, "
            "column 0.",
        ),
        "off": (
            "Compare your A_k x + B_k u with x + T f(x, u) row by row, starting with the "
            "state row named in the message (where the difference is largest).",
            "Print your A and B at the operating point shown and check each non-zero entry "
            "against (32): one coupling per position row, one lag per angle row.",
        ),
    },
)
def _check_model_matrices(answer: Any) -> Outcome:
    rng = np.random.default_rng(34)
    suspects = set(_AB_MISTAKES)  # a mistake is named only if it explains *every* case
    first_bad: str | None = None
    for case in (*_AB_CASES, _AB_ZERO_CASE):
        th, ps, u_rd, T, T1, T2 = case
        out, bad = call(answer, "guidance_model_matrices", *case)
        if bad:
            return bad
        pair, bad = as_pair(out, "(A, B)")
        if bad:
            return bad
        assert pair is not None
        A, bad = as_array(pair[0], "A", (4, 4))
        if bad:
            return bad
        B, bad = as_array(pair[1], "B", (4, 2))
        if bad:
            return bad
        assert A is not None and B is not None

        def same(kind: str, A: NDArray[Any] = A, B: NDArray[Any] = B,
                 case: _Case = case) -> bool:
            Av, Bv = _ab_variant(*case, kind)
            return bool(np.allclose(A, Av, rtol=1e-9, atol=1e-12)
                        and np.allclose(B, Bv, rtol=1e-9, atol=1e-12))

        suspects = {kind for kind in suspects if same(kind)}
        if same("right") or first_bad is not None:
            continue
        where = (f"at theta_e = {th}, psi_e = {ps} (u_rd = {u_rd}, T = {T}, T1 = {T1}, "
                 f"T2 = {T2})")
        A_ok, B_ok = _ab_variant(*case, "right")
        x, u = rng.normal(size=4), rng.normal(size=2)
        err = np.abs((A @ x + B @ u) - (A_ok @ x + B_ok @ u))
        row = int(np.argmax(err))
        first_bad = (f"{where} the next {_NAMES[row]} predicted by your (A, B) is off by "
                     f"{err[row]:.3g} for a random state and input (the largest difference "
                     "of the four rows): they do not give one Euler step of (32).")
    if first_bad is None:
        return right(f"A_k and B_k reproduce one Euler step of (32) at {len(_AB_CASES) + 1} "
                     "operating points, inside and beyond the pi/12 switch.")
    kind = next((k for k in _AB_MISTAKES if k in suspects), "off")
    return wrong(first_bad, _AB_KEYS.get(kind, kind))


# --------------------------------------------------------------------------------------
# Exercise 2: the Jacobian of (32) and its continuous and exact discrete poles
# --------------------------------------------------------------------------------------
#: both angles away from zero (so every coupling of A_c is there) and T1 T2 != 1 (so that
#: {-T1, -T2} differs from {-1/T1, -1/T2}); the third has psi inside the pi/12 switch
_POLE_CASES: tuple[_Case, ...] = (
    (0.3, 0.8, 1.0, 0.1, 2.0, 0.8),
    (-0.2, 0.4, 1.2, 0.25, 1.5, 1.0),
    (0.5, -0.1, 0.8, 0.5, 0.4, 3.0),
)


def _jacobian_variant(case: _Case, kind: str) -> NDArray[np.float64]:
    """A typical wrong A_c of (32) at the operating point of ``case``, built from the
    finite-difference Jacobian (or, for the secant gains, from Exercise 1's model)."""
    th, ps, u_r, T, T1, T2 = case
    Ac, _ = jacobian_32(th, ps, u_r, T1, T2)
    Ac = Ac.copy()
    if kind in ("secant", "secant_no_switch"):  # k_y, k_z of (32): (A_k - I)/T of (34)
        A, _ = _ab_variant(th, ps, u_r, T, T1, T2,
                           "switch_ignored" if kind == "secant_no_switch" else "right")
        return np.asarray((A - np.eye(4)) / T)
    if kind == "cross_term":
        Ac[0, 2] = 0.0
    elif kind == "no_coupling":
        Ac[:2, :] = 0.0
    elif kind == "z_row_sign":
        Ac[1, 2] = -Ac[1, 2]
    elif kind == "transpose":
        Ac = Ac.T
    elif kind == "euler_matrix":
        Ac = np.eye(4) + T * Ac
    elif kind == "zoh_matrix":
        Ac = np.asarray(expm(Ac * T))
    elif kind == "time_constant":
        Ac[2, 2], Ac[3, 3] = -T1, -T2
    elif kind == "pole_sign":
        Ac[2, 2], Ac[3, 3] = -Ac[2, 2], -Ac[3, 3]
    return Ac


_JACOBIAN_MISTAKES = ("secant", "secant_no_switch", "cross_term", "no_coupling",
                      "z_row_sign", "transpose", "euler_matrix", "zoh_matrix",
                      "time_constant", "pole_sign")
_JACOBIAN_KEYS = {"secant_no_switch": "secant", "zoh_matrix": "discrete_matrix",
                  "euler_matrix": "discrete_matrix"}
_JACOBIAN_SAYS = {
    "secant": "the position rows of your A_c hold the gains u_r k_y, u_r k_z of (32)",
    "cross_term": "your A_c has no entry for the effect of theta_e on dy_e/dt",
    "no_coupling": "the position rows of your A_c are zero",
    "z_row_sign": "the z_e row of your A_c has the wrong sign",
    "transpose": "your A_c holds the couplings in the angle rows",
    "discrete_matrix": "your A_c is a sampled (discrete-time) matrix",
    "time_constant": "the lag entries of your A_c are off",
    "pole_sign": "the lag entries of your A_c have the wrong sign",
}


def _tustin(s: NDArray[Any], T: float) -> NDArray[Any]:
    """The bilinear (Tustin) image of continuous poles s."""
    return np.asarray((1.0 + s * T / 2) / (1.0 - s * T / 2))


@exercise(
    "guidance_poles", lesson=4,
    title="the Jacobian of the guidance model (32) and its poles, continuous and exact "
          "discrete",
    library=lambda: (jacobian_32,),
    writes="the linearisation of (32)",
    hints=(
        "Linearise (32) at the operating point: the Jacobian A_c = df/dx (and B_c = "
        "df/du), with the commands equal to the angles so that the lags are at rest. "
        "Build control.ss from them and ask for its poles.",
        "For the discrete model, sample the continuous one exactly with a zero-order "
        "hold (control.c2d with method 'zoh'); that is not the same as (34).",
        "Return a triple: (A_c, poles of the continuous system, poles of its zoh "
        "sampling).",
    ),
    mistakes={
        "secant": (
            "(32) writes sin(psi_e) cos(theta_e) as k_y psi_e: a secant through the origin, "
            "right in value but not in slope. A linearisation at an operating point takes "
            "the slope there, the partial derivatives of f.",
            "Differentiate u_r sin(psi_e) cos(theta_e) with respect to psi_e and to "
            "theta_e, and -u_r sin(theta_e) with respect to theta_e; evaluate them at "
            "(theta_0, psi_0).",
        ),
        "cross_term": (
            "The cross-track rate u_r sin(psi_e) cos(theta_e) depends on *both* angles: "
            "where neither is zero it has a partial derivative in theta_e too.",
            "Fill row y_e, column theta_e of df/dx with the derivative of the y_e rate "
            "with respect to theta_e, at the operating point.",
        ),
        "no_coupling": (
            "The angles drive the positions: dy_e/dt depends on psi_e and theta_e, "
            "dz_e/dt on theta_e. Only the positions' own columns of df/dx are zero, not "
            "their rows.",
            "Differentiate the y_e and z_e rows of f with respect to theta_e and psi_e at "
            "the operating point.",
        ),
        "z_row_sign": (
            "dz_e/dt = -u_r sin(theta_e): nose up (theta_e > 0) makes the vehicle climb, "
            "and z_e is positive down. The minus stays in the derivative.",
            "Differentiate -u_r sin(theta_e) with respect to theta_e and keep its sign.",
        ),
        "transpose": (
            "Row i of df/dx holds the partial derivatives of the rate of state i; the "
            "effect of psi_e on dy_e/dt belongs in row y_e, column psi_e.",
            "A_c[i, j] = d f_i / d x_j: the row is the rate, the column the state it is "
            "differentiated by.",
        ),
        "discrete_matrix": (
            "A_c is the continuous-time Jacobian df/dx, the rates per unit state: the A "
            "you pass to control.ss without a sample time. You returned a sampled matrix.",
            "Return the Jacobian itself, before any discretisation.",
        ),
        "euler_poles": (
            "Your discrete poles are those of the forward-Euler model (34), which maps a "
            "continuous pole s to 1 + sT. The exact sampling of a mode e^{st} is e^{sT}.",
            "Sample the continuous system with a zero-order hold instead of Euler.",
        ),
        "not_zoh": (
            "control.c2d has several methods; all but the zero-order hold approximate. "
            "Tustin's bilinear map keeps the stability region but moves the poles away "
            "from the exact image e^{sT} of the sampled mode e^{st}.",
            "Use method='zoh', which samples a piecewise-constant input exactly.",
        ),
        "swapped": (
            "Continuous poles live in the s-plane (stable: Re s < 0); discrete ones in the "
            "z-plane (stable: |z| < 1). Your pair looks the wrong way round.",
            "Return (A_c, continuous, discrete) in that order.",
        ),
        "time_constant": (
            "A first-order lag with time constant T1 has its pole at -1/T1, not -T1: "
            "the mode is e^{-t/T1}.",
            "Read the theta_e row of (31): dtheta_e/dt = -theta_e/T1 + ...",
        ),
        "pole_sign": (
            "A lag that pulls an angle towards its command is stable: its continuous pole "
            "is negative.",
            "Check the sign of the theta_e and psi_e diagonal entries of df/dx.",
        ),
        "missing_T": (
            "A continuous pole s becomes e^{sT} when the system is sampled every T "
            "seconds; your discrete poles look like e^{s} (one-second samples).",
            "Pass the sample time T of the exercise to the discretisation.",
        ),
        "pole_count": (
            "The linearised model has four states (y_e, z_e, theta_e, psi_e), so four "
            "poles: the positions count too, even where they only integrate an angle.",
            "Keep every state in the state-space model; repeated poles appear as often "
            "as they repeat.",
        ),
        "jacobian_off": (
            "Build df/dx entry by entry: row i holds the partial derivatives of the rate "
            "of state i, column j those with respect to state j, all evaluated at the "
            "operating point in the message.",
            "Compare each column j with a central difference (f(x0 + h e_j) - "
            "f(x0 - h e_j)) / 2h of f, taken at the operating point with the lags at rest.",
        ),
        "off": (
            "Your A_c is right, so the poles follow from it: the continuous ones are its "
            "eigenvalues, the discrete ones those of its zero-order-hold sampling.",
            "control.poles(control.ss(A_c, B_c, C, D)) and control.poles of the result of "
            "control.c2d(..., T, method='zoh'), with the T of the exercise.",
        ),
    },
)
def _check_poles(answer: Any) -> Outcome:
    for case in _POLE_CASES:
        th, ps, u_r, T, T1, T2 = case
        out, bad = call(answer, "guidance_poles", *case)
        if bad:
            return bad
        triple, bad = as_pair(out, "(A_c, continuous poles, discrete poles)", 3)
        if bad:
            return bad
        assert triple is not None
        A_got, bad = as_array(triple[0], "A_c", (4, 4))
        if bad:
            return bad
        pc, bad = as_array(triple[1], "the continuous poles", complex_ok=True)
        if bad:
            return bad
        pd, bad = as_array(triple[2], "the discrete poles", complex_ok=True)
        if bad:
            return bad
        assert A_got is not None and pc is not None and pd is not None
        pc, pd = pc.ravel(), pd.ravel()
        where = f"at theta_e = {th}, psi_e = {ps} (u_r = {u_r}, T = {T}, T1 = {T1}, T2 = {T2})"
        Ac, _ = jacobian_32(th, ps, u_r, T1, T2)
        # loose enough for a forward-difference Jacobian (h = 1e-5: errors ~3e-7), far
        # tighter than the gap to any named mistake (>= 3e-3)
        if not np.allclose(A_got, Ac, rtol=1e-4, atol=1e-6):
            for kind in _JACOBIAN_MISTAKES:
                if np.allclose(A_got, _jacobian_variant(case, kind), rtol=1e-4, atol=1e-6):
                    key = _JACOBIAN_KEYS.get(kind, kind)
                    return wrong(f"{where} {_JACOBIAN_SAYS[key]}.", key)
            err = np.abs(A_got - Ac)
            i, j = np.unravel_index(int(np.argmax(err)), err.shape)
            return wrong(f"{where} your A_c is not df/dx of (32): entry [{i}, {j}] (the "
                         f"rate of {_NAMES[i]} per unit {_NAMES[j]}) is the most off.",
                         "jacobian_off")
        if pc.size != 4 or pd.size != 4:
            return wrong(f"{where} you gave {pc.size} continuous and {pd.size} discrete "
                         "poles.", "pole_count")
        s = np.linalg.eigvals(Ac)
        z = np.exp(s * T)
        c_ok = match_sets(pc, s) < 1e-6
        d_ok = match_sets(pd, z) < 1e-6
        if c_ok and d_ok:
            continue
        if match_sets(pc, z) < 1e-6 and match_sets(pd, s) < 1e-6:
            return wrong(f"{where} the poles are (discrete, continuous).", "swapped")
        if c_ok:
            for key, variant, says in (
                    ("euler_poles", 1.0 + s * T, "the forward-Euler map"),
                    ("missing_T", np.exp(s), "sampled with the wrong period"),
                    ("not_zoh", _tustin(s, T), "not the exact sampling")):
                if match_sets(pd, variant) < 1e-6:
                    return wrong(f"{where} your A_c and continuous poles are right; the "
                                 f"discrete ones are {says}.", key)
            return wrong(f"{where} your A_c and continuous poles are right; the discrete "
                         "ones are not e^{sT} of them.", "off")
        if match_sets(pc, np.array([0.0, 0.0, -T1, -T2])) < 1e-6:
            return wrong(f"{where} your A_c is right but the lag poles are off.",
                         "time_constant")
        if match_sets(pc, -s) < 1e-6:
            return wrong(f"{where} your A_c is right but the lag poles have the wrong "
                         "sign.", "pole_sign")
        return wrong(f"{where} your A_c is right but your continuous poles are not its "
                     "eigenvalues.", "off")
    return right(
        "A_c matches a finite-difference Jacobian of (32) at three operating points, the "
        "continuous poles are its eigenvalues and the discrete ones e^{sT}. Look back: "
        "the operating point changed A_c but not one pole. It enters A_c only above the "
        "diagonal (how strongly an angle drives a position), so it changes the coupling, "
        "not the modes. And two poles sit at s = 0 (z = 1): left alone, the position "
        "errors never decay. Open loop this model cannot follow a path; the guidance law "
        "has to close the loop.")


# --------------------------------------------------------------------------------------
# Exercise 3: the unconstrained MPC gain
# --------------------------------------------------------------------------------------
_GainCase = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64],
                  NDArray[np.float64], int, int]


def _gain_cases() -> list[_GainCase]:
    """(A, B, Q, R, Np, Nc) cases: the guidance model and a small generic system."""
    cases: list[_GainCase] = []
    for th, ps, T, Np, Nc, q in ((0.0, 0.0, 0.1, 6, 3, (1.0, 1.0, 2.0, 1.0)),
                                 (0.4, 0.8, 0.2, 10, 4, (1.0, 0.02, 2.0, 1.0)),
                                 (0.1, -0.5, 0.1, 5, 1, (0.5, 1.0, 1.0, 3.0))):
        A, B = _ab_variant(th, ps, 1.0, T, 1.0, 1.0, "right")
        cases.append((A, B, np.diag(q), np.diag([1.0, 0.5]), Np, Nc))
    A2 = np.array([[1.0, 0.2], [-0.1, 0.95]])
    B2 = np.array([[0.05], [0.3]])
    cases.append((A2, B2, np.diag([2.0, 0.3]), np.array([[0.7]]), 4, 2))
    return cases


_GAIN_MISTAKES = ("no_R", "held_moves", "no_inverse", "last_move")


@exercise(
    "mpc_feedback_gain", lesson=4,
    title="the state-feedback gain of the unconstrained MPC, from (35) and (41)",
    library=lambda: (_mpc().unconstrained_feedback_gain, _mpc().unconstrained_solution,
                     cost_41_by_simulation, _gain_variant),
    writes="the gain K",
    hints=(
        "Without constraints the minimiser of U^T E U + 2 U^T F is U* = -E^{-1} F, and "
        "F = Theta^T Qbar Psi x is linear in x. Only the first move is applied.",
        "Write U* as a matrix times x_k. u_k is the first block of U* (nu entries), so "
        "-K is the first nu rows of that matrix.",
        "Recipe: (Psi, Theta) from prediction_matrices(A, B, Np, Nc); Qbar and Rbar with "
        "np.kron; E as in the lesson; the matrix that multiplies x_k in F; "
        "np.linalg.solve(E, that matrix) instead of an explicit inverse; keep the first "
        "nu rows, with the sign that makes u_k = -K x_k.",
    ),
    mistakes={
        "feedback_sign": (
            "The lesson writes the law as u_k = -K x_k. Your matrix is the gain of "
            "u_k = +K x_k.",
            "Where does the minus of U* = -E^{-1} F go when you write the first move as -K x_k?",
        ),
        "all_moves": (
            "The receding-horizon law applies only the first move u_k of U* and solves again "
            "at the next sample.",
            "Keep only the first nu rows of your matrix: they map x_k to u_k.",
        ),
        "transpose": (
            "K maps a state (nx values) to an input (nu values): it has nu rows and nx "
            "columns.",
            "Check the shapes of E^{-1} (Nc nu square) and Theta^T Qbar Psi (Nc nu x nx).",
        ),
        "factor_two": (
            "Set the gradient of U^T E U + 2 U^T F to zero: 2 E U + 2 F = 0. The twos "
            "cancel.",
            "U* = -E^{-1} F exactly, no factor 1/2 or 2.",
        ),
        "no_R": (
            "The cost (41) also penalises the moves, U^T Rbar U: without it the controller "
            "is far too aggressive.",
            "Collect every term of (41) that is quadratic in U: both belong in E.",
        ),
        "held_moves": (
            "In the paper's prediction (35) the moves after the control horizon are zero, "
            "not held at the last value.",
            "Block (i, j) of Theta is A^{i-1-j} B for j < min(i, Nc) and zero otherwise.",
        ),
        "no_inverse": (
            "Theta^T Qbar Psi x is the linear term F; the minimiser is E^{-1} times it, "
            "not F itself.",
            "Set the gradient in U to zero and solve that linear system for U, instead of "
            "stopping at F.",
        ),
        "last_move": (
            "U is ordered [u_k, u_{k+1}, ..., u_{k+Nc-1}]: the move applied now is the "
            "*first* block.",
            "Take rows 0 .. nu-1.",
        ),
        "off": (
            "Write the cost (41) with the prediction (35) inserted and differentiate it in U; "
            "compare your E and F with the paper's text under (42).",
            "Check Psi (A, A^2, ..., A^Np), Theta (zero blocks after Nc), Qbar = I_Np kron Q, "
            "Rbar = I_Nc kron R, then the minimiser U* and which of its rows is u_k.",
        ),
    },
)
def _check_gain(answer: Any) -> Outcome:
    for A, B, Q, R, Np, Nc in _gain_cases():
        nx, nu = B.shape
        out, bad = call(answer, "mpc_feedback_gain", A, B, Q, R, Np, Nc)
        if bad:
            return bad
        where = f"for nx = {nx}, nu = {nu}, Np = {Np}, Nc = {Nc}"
        raw = np.asarray(out, dtype=float) if _numeric(out) else None
        if raw is not None and raw.shape == (Nc * nu, nx) and Nc > 1:
            return wrong(f"{where} K has shape {raw.shape}: one row per move.", "all_moves")
        if raw is not None and raw.shape == (nx, nu) and nx != nu:
            return wrong(f"{where} K has shape {raw.shape}, expected {(nu, nx)}.", "transpose")
        K, bad = as_array(out, "K", (nu, nx))
        if bad:
            return bad
        assert K is not None
        want = cost_41_by_simulation(A, B, Q, R, Np, Nc)
        scale = 1e-7 * (1.0 + np.abs(want).max())
        if np.allclose(K, want, atol=scale, rtol=1e-6):
            continue
        if np.allclose(-K, want, atol=scale, rtol=1e-6):
            return wrong(f"{where} your K has the opposite sign.", "feedback_sign")
        if np.allclose(2 * K, want, atol=scale, rtol=1e-6) or \
                np.allclose(K, 2 * want, atol=scale, rtol=1e-6):
            return wrong(f"{where} your K is off by a factor of two.", "factor_two")
        for kind in _GAIN_MISTAKES:
            if kind == "held_moves" and Np == Nc:
                continue
            if np.allclose(K, _gain_variant(A, B, Q, R, Np, Nc, kind), atol=scale, rtol=1e-6):
                return wrong(f"{where} your K does not minimise the cost (41).", kind)
        return wrong(f"{where} your K differs from the minimiser of (41) (largest "
                     f"difference {np.abs(K - want).max():.3g}).", "off")
    return right("K matches the minimiser of the cost (41), evaluated by simulating the "
                 "model, on the guidance model at three operating points and on a "
                 "2-state system.")


def _numeric(value: Any) -> bool:
    try:
        np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return False
    return value is not None


# --------------------------------------------------------------------------------------
# Exercise 4: time constants of the closed loop
# --------------------------------------------------------------------------------------
def _tau_cases() -> list[tuple[NDArray[np.float64], NDArray[np.float64],
                               NDArray[np.float64], float]]:
    from auvlab.model.guidance.mpc import unconstrained_feedback_gain  # data for the cases only
    from auvlab.settings.scenario import MPCSettings

    cases = []
    for th, ps, T in ((0.0, 0.0, 0.1), (0.3, 0.9, 0.2)):
        A, B = _ab_variant(th, ps, 1.0, T, 1.0, 1.0, "right")
        K = unconstrained_feedback_gain(MPCSettings(), 1.0, T, th, ps)
        cases.append((A, B, K, T))
    # an oscillatory loop: complex poles
    cases.append((np.array([[1.0, 0.1], [0.0, 0.9]]), np.array([[0.0], [0.1]]),
                  np.array([[3.0, 2.0]]), 0.1))
    return cases


def pole_time_constants(z: NDArray[np.inexact[Any]], T: float) -> NDArray[np.float64]:
    """Time constants (s) of the discrete poles z of a system sampled every T seconds
    (real or complex, as numpy's eigvals returns them): Exercise 4's reference, which
    the lesson uses after the exercise and the exercise refuses as an answer."""
    modulus: NDArray[np.float64] = np.abs(z)
    with np.errstate(divide="ignore", invalid="ignore"):
        return -T / np.log(modulus)


def _tau_matches(got: NDArray[np.float64], want: NDArray[np.float64]) -> bool:
    if got.size != want.size or not np.all(np.isfinite(want)) or \
            not np.all(np.isfinite(got)):
        return False
    return bool(match_sets(got, want) < 1e-6)


@exercise(
    "closed_loop_time_constants", lesson=4,
    title="time constants of the loop closed by the unconstrained MPC gain",
    library=lambda: (pole_time_constants,),
    writes="the time constants",
    hints=(
        "Close the loop: x_{k+1} = (A - B K) x_k. Each pole z of it is a mode z^k = "
        "e^{k ln z}; written as e^{-t/tau} with t = k T, that defines tau.",
        "Build control.ss(A - B @ K, B, C, D, dt=T) and take its poles; a complex pair "
        "decays with its modulus |z|.",
        "Recipe: poles z_i of the closed loop; set |z_i|^k equal to e^{-k T / tau_i} for "
        "every k; take the natural logarithm of both sides and solve for tau_i (in "
        "seconds), one per pole.",
    ),
    mistakes={
        "samples_not_seconds": (
            "A time constant is a time: your numbers count *samples* (the mode z^k decays "
            "by e after that many steps), and each sample lasts T seconds.",
            "Multiply by the sample time.",
        ),
        "euler_approx": (
            "T / (1 - |z|) is a first-order approximation of the time constant, good only "
            "when |z| is very close to 1. Use the exact relation between z and e^{-T/tau}.",
            "Solve |z| = e^{-T/tau} for tau.",
        ),
        "log_base": (
            "e^{-t/tau} uses the natural exponential, so the logarithm must be natural too.",
            "np.log, not np.log10.",
        ),
        "rate": (
            "You returned decay rates (1/s). The time constant is their reciprocal.",
            "tau = 1 / rate.",
        ),
        "open_loop": (
            "These are the open-loop modes of A alone (the position integrators never "
            "decay). The MPC gain closes the loop.",
            "Use A - B K: u_k = -K x_k substituted into x_{k+1} = A x_k + B u_k.",
        ),
        "feedback_sign": (
            "Your loop is the wrong one: its poles leave the unit circle. The law is "
            "u_k = -K x_k, with a minus sign; look at how it enters x_{k+1} = A x_k + B u_k.",
            "Substitute u_k = -K x_k into x_{k+1} = A x_k + B u_k: the closed-loop matrix "
            "is A - B K, not A + B K.",
        ),
        "off": (
            "Check the closed-loop matrix first (its poles), then the formula turning each "
            "pole into a time constant.",
            "Poles: eigenvalues of A - B K. Time constant: solve |z| = e^{-T/tau} for tau "
            "(natural log, seconds), one per pole.",
        ),
    },
)
def _check_taus(answer: Any) -> Outcome:
    for A, B, K, T in _tau_cases():
        out, bad = call(answer, "closed_loop_time_constants", A, B, K, T)
        if bad:
            return bad
        nx = A.shape[0]
        where = f"for the {nx}-state case with T = {T}"
        try:
            raw = np.asarray(out, dtype=complex).ravel()
        except (TypeError, ValueError):
            raw = None
        z = np.linalg.eigvals(A - B @ K)
        want = pole_time_constants(z, T)
        if raw is not None and raw.size == nx and np.all(np.abs(raw.imag) < 1e-12):
            got = raw.real
            if _tau_matches(got, want):
                continue
            z_ol = np.linalg.eigvals(A)
            tau_ol = pole_time_constants(z_ol, T)
            finite = np.isfinite(tau_ol)
            n_inf = int(np.sum(~finite))
            if n_inf and int(np.sum(~np.isfinite(got))) == n_inf and \
                    match_sets(got[np.isfinite(got)], tau_ol[finite]) < 1e-6:
                return wrong(f"{where} your time constants are those of A.", "open_loop")
            checks = (
                ("samples_not_seconds", want / T),
                ("euler_approx", T / (1.0 - np.abs(z))),
                ("log_base", -T / np.log10(np.abs(z))),
                ("rate", 1.0 / want),
                ("feedback_sign", pole_time_constants(np.linalg.eigvals(A + B @ K), T)),
            )
            for key, variant in checks:
                if _tau_matches(got, variant):
                    return wrong(f"{where} your time constants are off.", key)
        arr, bad = as_array(out, "the time constants")
        if bad:
            if bad.mistake == "nan":
                zp = np.linalg.eigvals(A + B @ K)
                if np.any(np.abs(zp) > 1.0):
                    return wrong(f"{where} some of your time constants are NaN or inf; "
                                 "is the loop you built unstable?", "feedback_sign")
            return bad
        assert arr is not None
        if arr.size != nx:
            return wrong(f"{where} you gave {arr.size} time constants; the loop has {nx} "
                         "poles.", "shape")
        return wrong(f"{where} your time constants do not match those of the poles of "
                     "the closed loop.", "off")
    return right("time constants match the decay of the eigenvalues of A - B K on two "
                 "guidance loops and on an oscillatory loop with complex poles.")

