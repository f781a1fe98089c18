"""Lesson 05 exercises: the prediction (35), the switching weights (42) and the QP (43).

* ``mpc_prediction_matrices`` - (Psi, Theta) of (35) with zero moves after Nc, checked by
  simulating the model step by step;
* ``mpc_weights`` - Q of (41) with the boundary-layer switch (42), checked against the
  rule written out here;
* ``mpc_first_move`` - the learner's cvxpy problem (43) with the bounds (36)-(37) and the
  stability condition (40); its first move is compared with the exact minimiser of the
  strictly convex box QP, found here by enumerating active sets and testing the KKT
  conditions (no solver of the library is used), on states where constraints are
  active and where they are not.
"""

from __future__ import annotations

import itertools
import math
from types import ModuleType
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import minimize

from auvlab.settings.scenario import MPCSettings
from auvlab.teaching.answers import as_array, as_pair, call
from auvlab.teaching.core import Outcome, exercise, right, wrong

__all__ = ["exact_box_qp", "reference_qp"]


def _mpc() -> ModuleType:
    """The library's MPC module, imported when a check needs it (it is not cheap)."""
    from auvlab.model.guidance import mpc

    return mpc


def _qp() -> ModuleType:
    """The library's QP backends, imported when a check needs them."""
    from auvlab.model.guidance import qp

    return qp


Array = NDArray[np.float64]


# --------------------------------------------------------------------------------------
# Independent references
# --------------------------------------------------------------------------------------
def _simulate(A: Array, B: Array, x0: Array, U: Array, Np: int, Nc: int,
              hold: bool = False) -> Array:
    """Stacked states x_1..x_Np of x_{i+1} = A x_i + B u_i (u_i = 0 after Nc, or held)."""
    nu = B.shape[1]
    x = np.asarray(x0, dtype=float)
    out = []
    for i in range(Np):
        j = i if i < Nc else (Nc - 1 if hold else -1)
        u = U[j * nu:(j + 1) * nu] if j >= 0 else np.zeros(nu)
        x = A @ x + B @ u
        out.append(x)
    return np.concatenate(out)


def _prediction_by_simulation(A: Array, B: Array, Np: int, Nc: int,
                              hold: bool = False) -> tuple[Array, Array]:
    nx, nu = B.shape
    Psi = np.column_stack([_simulate(A, B, np.eye(nx)[k], np.zeros(Nc * nu), Np, Nc, hold)
                           for k in range(nx)])
    Theta = np.column_stack([_simulate(A, B, np.zeros(nx), np.eye(Nc * nu)[j], Np, Nc, hold)
                             for j in range(Nc * nu)])
    return Psi, Theta


def _model(theta_e: float, psi_e: float, u_rd: float, T: float, T1: float, T2: float,
           ) -> tuple[Array, Array]:
    """(A_k, B_k) of (34) with the k_y, k_z switch of (32)."""
    k_y = math.cos(theta_e) * (math.sin(psi_e) / psi_e if abs(psi_e) > math.pi / 12 else 1.0)
    k_z = math.sin(theta_e) / theta_e if abs(theta_e) > math.pi / 12 else 1.0
    A = np.array([[1.0, 0.0, 0.0, T * u_rd * k_y], [0.0, 1.0, -T * u_rd * k_z, 0.0],
                  [0.0, 0.0, 1.0 - T / T1, 0.0], [0.0, 0.0, 0.0, 1.0 - T / T2]])
    B = np.array([[0.0, 0.0], [0.0, 0.0], [T / T1, 0.0], [0.0, T / T2]])
    return A, B


def _weights(s: MPCSettings, y_e: float, z_e: float, kind: str = "right") -> Array:
    """Q of (41)-(42), or a typical mistake."""
    def q(err: float) -> float:
        outside = abs(err) >= s.Delta_L
        if kind == "layer_inverted":
            outside = not outside
        elif kind == "boundary_strict":
            outside = abs(err) > s.Delta_L
        elif kind == "signed_error":
            outside = err >= s.Delta_L
        elif kind == "unswitched":
            outside = True
        return s.Q_max if outside else s.Q_min

    q11, q22 = (q(z_e), q(y_e)) if kind == "axes_swapped" else (q(y_e), q(z_e))
    return np.diag([q11, q22, s.Q33, s.Q44])


def reference_qp(x: Array, s: MPCSettings, u_rd: float, T: float, *,
                 weights: str = "right", bounds: str = "right",
                 ) -> tuple[Array, Array, Array, Array]:
    """(E, F, lo, hi) of (43) at state x = [y_e, z_e, theta_e, psi_e], built from a
    step-by-step simulation of (34) (no Psi/Theta formula), the weights (42), the box
    (36)-(37) and the sign bounds (40) on the first move. ``weights`` and ``bounds``
    select a typical mistake instead (used to diagnose answers)."""
    y_e, z_e, th, ps = (float(v) for v in x)
    A, B = _model(th, ps, u_rd, T, s.T1, s.T2)
    Psi, Theta = _prediction_by_simulation(A, B, s.Np, s.Nc)
    Qbar = np.kron(np.eye(s.Np), _weights(s, y_e, z_e, weights))
    Rbar = np.kron(np.eye(s.Nc), np.diag([s.R11, s.R22]))
    E = Theta.T @ Qbar @ Theta + Rbar
    E = 0.5 * (E + E.T)
    F = Theta.T @ Qbar @ Psi @ np.asarray(x, dtype=float)
    t_max, p_max = s.theta_ed_max, s.psi_ed_max
    if bounds == "box_swapped":
        t_max, p_max = p_max, t_max
    lo = np.tile([-t_max, -p_max], s.Nc)
    hi = np.tile([t_max, p_max], s.Nc)
    sz, sy = float(np.sign(z_e)), float(np.sign(y_e))
    if bounds in ("sign_flipped", "theta_sign_flipped"):
        sz = -sz
    if bounds in ("sign_flipped", "psi_sign_flipped"):
        sy = -sy
    moves = range(s.Nc) if bounds == "sign_all_moves" else (0,)
    if bounds != "no_stability":
        for j in moves:
            # k_theta = -sgn(z_e) theta_ed <= 0 ; k_psi = sgn(y_e) psi_ed <= 0   (40)
            if sz > 0:
                lo[2 * j] = 0.0
            elif sz < 0:
                hi[2 * j] = 0.0
            if sy > 0:
                hi[2 * j + 1] = 0.0
            elif sy < 0:
                lo[2 * j + 1] = 0.0
    return E, F, lo, hi


def exact_box_qp(E: Array, F: Array, lo: Array, hi: Array) -> Array:
    """The minimiser of U^T E U + 2 F^T U on lo <= U <= hi (E positive definite).

    scipy's L-BFGS-B (tight tolerances) identifies the active bounds; the free variables
    are then solved exactly from E_FF U_F = -(F_F + E_FB U_B) and the KKT conditions are
    tested. Should that test fail, every assignment free / at lower / at upper bound is
    enumerated instead (the KKT point is unique: the problem is strictly convex).
    """
    tol = 1e-10 * (1.0 + float(np.abs(E).max()) + float(np.abs(F).max()))

    def kkt_point(p: NDArray[np.int_]) -> Array | None:
        U = np.where(p < 0, lo, np.where(p > 0, hi, 0.0)).astype(float)
        free = p == 0
        if free.any():
            rhs = -(F[free] + E[np.ix_(free, ~free)] @ U[~free])
            U[free] = np.linalg.solve(E[np.ix_(free, free)], rhs)
            if np.any(U[free] < lo[free] - tol) or np.any(U[free] > hi[free] + tol):
                return None
        g = E @ U + F  # half the gradient: >= 0 at a lower bound, <= 0 at an upper one
        if np.any(g[p < 0] < -tol) or np.any(g[p > 0] > tol):
            return None
        return U

    res = minimize(lambda u: float(u @ E @ u + 2.0 * F @ u), np.clip(np.zeros(F.size), lo, hi),
                   jac=lambda u: 2.0 * (E @ u + F), method="L-BFGS-B",
                   bounds=list(zip(lo, hi, strict=True)),
                   options={"ftol": 1e-15, "gtol": 1e-12, "maxiter": 1000})
    u = res.x
    band = 1e-7 * (1.0 + np.abs(u))
    guess = np.where(u - lo <= band, -1, np.where(hi - u <= band, 1, 0))
    U = kkt_point(guess)
    if U is not None:
        return U
    for pattern in itertools.product((0, -1, 1), repeat=F.size):  # pragma: no cover
        U = kkt_point(np.array(pattern))
        if U is not None:
            return U
    raise RuntimeError("no KKT point found")  # pragma: no cover - E is positive definite


# --------------------------------------------------------------------------------------
# Exercise 1: Psi and Theta of (35)
# --------------------------------------------------------------------------------------
_PRED_CASES = ((4, 2, 6, 3), (2, 1, 5, 5), (3, 2, 7, 2), (2, 1, 6, 1))


def _pred_variant(A: Array, B: Array, Np: int, Nc: int, kind: str) -> tuple[Array, Array]:
    nx, nu = B.shape
    if kind == "held_moves":
        return _prediction_by_simulation(A, B, Np, Nc, hold=True)
    P = [np.linalg.matrix_power(A, m) for m in range(Np + 2)]
    Psi = np.vstack(P[0:Np] if kind == "psi_from_identity" else P[1:Np + 1])
    Theta = np.zeros((Np * nx, Nc * nu))
    for i in range(1, Np + 1):
        for j in range(min(i, Nc)):
            m = i - j if kind == "power_off_by_one" else i - 1 - j
            Theta[(i - 1) * nx:i * nx, j * nu:(j + 1) * nu] = P[m] @ B
    return Psi, Theta


@exercise(
    "mpc_prediction_matrices", lesson=5,
    title="the prediction matrices Psi and Theta of (35)",
    library=lambda: (_mpc().prediction_matrices, _prediction_by_simulation,
                     _pred_variant, _simulate),
    writes="Psi and Theta",
    hints=(
        "Write x_{k+1}, x_{k+2}, x_{k+3} by substituting (34) into itself, as the paper "
        "does above (35); Psi collects the terms in x_k, Theta those in the moves.",
        "Block row i (i = 1..Np) of Psi is A^i. Block (i, j) of Theta is the effect of "
        "move u_{k+j} on x_{k+i}: it has passed through A (i-1-j) times.",
        "Loop over i = 1..Np and j = 0..min(i, Nc)-1, filling rows (i-1) nx .. i nx and "
        "columns j nu .. (j+1) nu; leave every other block zero.",
    ),
    mistakes={
        "psi_from_identity": (
            "Y starts at x_{k+1}, one step ahead: the first block of Psi already carries "
            "one power of A.",
            "Psi = [A; A^2; ...; A^Np], not [I; A; ...].",
        ),
        "held_moves": (
            "After the control horizon the paper's moves are zero, not held: its last row "
            "of Theta ends in A^{Np-Nc} B, a single term.",
            "For i > Nc leave the column block of the last move as A^{i-Nc} B, no sum.",
        ),
        "power_off_by_one": (
            "The move u_{k+j} acts first on x_{k+j+1} through B alone; only later steps "
            "multiply it by A.",
            "Block (i, j) is A^{i-1-j} B, so the diagonal blocks are B itself.",
        ),
        "swapped_pair": (
            "Return (Psi, Theta) in that order: Psi multiplies the state, Theta the moves.",
        ),
        "off": (
            "Compare Psi x + Theta U with a step-by-step simulation for one random x and U "
            "and find the first block row that differs.",
            "Check each block: Psi block i = A^i; Theta block (i, j) = A^{i-1-j} B for "
            "j < min(i, Nc), zero otherwise.",
        ),
    },
)
def _check_prediction(answer: Any) -> Outcome:
    rng = np.random.default_rng(35)
    for nx, nu, Np, Nc in _PRED_CASES:
        A = rng.normal(scale=0.6, size=(nx, nx))
        B = rng.normal(size=(nx, nu))
        out, bad = call(answer, "mpc_prediction_matrices", A, B, Np, Nc)
        if bad:
            return bad
        pair, bad = as_pair(out, "(Psi, Theta)")
        if bad:
            return bad
        assert pair is not None
        shapes = (np.shape(pair[0]), np.shape(pair[1]))
        if shapes == ((Np * nx, Nc * nu), (Np * nx, nx)) and Nc * nu != nx:
            return wrong("the pair is (Theta, Psi).", "swapped_pair")
        Psi, bad = as_array(pair[0], "Psi", (Np * nx, nx))
        if bad:
            return bad
        Theta, bad = as_array(pair[1], "Theta", (Np * nx, Nc * nu))
        if bad:
            return bad
        assert Psi is not None and Theta is not None  # as_array returned no mistake
        want_psi, want_theta = _prediction_by_simulation(A, B, Np, Nc)
        ok = np.allclose(Psi, want_psi, rtol=1e-8, atol=1e-10) and \
            np.allclose(Theta, want_theta, rtol=1e-8, atol=1e-10)
        if ok:
            continue
        where = f"for nx = {nx}, nu = {nu}, Np = {Np}, Nc = {Nc}"
        for kind in ("psi_from_identity", "held_moves", "power_off_by_one"):
            vp, vt = _pred_variant(A, B, Np, Nc, kind)
            same_psi = np.allclose(Psi, vp, rtol=1e-8, atol=1e-10)
            same_theta = np.allclose(Theta, vt, rtol=1e-8, atol=1e-10)
            psi_ok = np.allclose(Psi, want_psi, rtol=1e-8, atol=1e-10)
            theta_ok = np.allclose(Theta, want_theta, rtol=1e-8, atol=1e-10)
            if kind == "psi_from_identity" and same_psi and not psi_ok:
                return wrong(f"{where} Psi x differs from the simulated free response.", kind)
            if kind != "psi_from_identity" and same_theta and not theta_ok:
                return wrong(f"{where} Theta U differs from the simulated forced response.",
                             kind)
        x = rng.normal(size=nx)
        U = rng.normal(size=Nc * nu)
        err = np.abs(Psi @ x + Theta @ U - _simulate(A, B, x, U, Np, Nc))
        first = int(np.argmax(err > 1e-8 * (1 + np.abs(err).max()))) // nx + 1
        return wrong(f"{where} Psi x + Theta U differs from the simulated states from "
                     f"prediction step {first} on.", "off")
    return right("Psi x + Theta U equals the step-by-step simulation for four system "
                 "sizes and horizons, with zero moves after Nc.")


# --------------------------------------------------------------------------------------
# Exercise 2: the switching weights (42)
# --------------------------------------------------------------------------------------
_W_SETTINGS = MPCSettings(Delta_L=0.5, Q_max=1.0, Q_min=0.02, Q33=2.0, Q44=1.0)
_W_SETTINGS_2 = MPCSettings(Delta_L=1.5, Q_max=3.0, Q_min=0.1, Q33=0.5, Q44=4.0)
_W_CASES = ((_W_SETTINGS, 0.3, 0.8), (_W_SETTINGS, 0.8, 0.3), (_W_SETTINGS, -0.9, -0.2),
            (_W_SETTINGS, 0.5, -0.5), (_W_SETTINGS_2, 2.0, 1.0), (_W_SETTINGS_2, -1.0, -3.0),
            (MPCSettings(), 0.0, 0.2))


@exercise(
    "mpc_weights", lesson=5,
    title="the state weight Q of (41) with the boundary-layer switch (42)",
    library=lambda: (_mpc().weight_matrices, _weights),
    writes="the weights (42)",
    hints=(
        "Q = diag(Q11, Q22, Q33, Q44): the position weights switch with the size of their "
        "own error, the attitude weights Q33, Q44 are fixed.",
        "(42): Q11 = Q_max where |y_e| >= Delta_L and Q_min inside; Q22 likewise with z_e.",
        "Read Delta_L, Q_max, Q_min, Q33, Q44 from the settings; np.diag builds Q.",
    ),
    mistakes={
        "layer_inverted": (
            "Inside the boundary layer the paper *relaxes* the position weights so that the "
            "vehicle rides the waves rather than chasing every metre.",
            "Small error (|y_e| < Delta_L) gets Q_min, large error gets Q_max.",
        ),
        "axes_swapped": (
            "Q11 weighs y_e, the first state; it switches with the cross-track error. Q22 "
            "weighs z_e and switches with the vertical one.",
            "Q11 follows |y_e|, Q22 follows |z_e|.",
        ),
        "boundary_strict": (
            "Look at which side of (42) carries the equality: exactly on the layer edge "
            "the weight is already the large one.",
            "|y_e| >= Delta_L gives Q_max (greater than *or equal*).",
        ),
        "signed_error": (
            "The layer is symmetric about the path: an error of -0.9 m is as far out as "
            "+0.9 m.",
            "Compare |y_e| and |z_e| with Delta_L.",
        ),
        "off": (
            "Check the layout: 4 x 4, diagonal, positions first, then theta_e and psi_e.",
            "Only the two position weights switch with the state, each with its own error; "
            "the angle weights are fixed and come straight from the settings, in the "
            "order of the state [y_e, z_e, theta_e, psi_e].",
        ),
    },
)
def _check_weights(answer: Any) -> Outcome:
    got = []
    for s, y_e, z_e in _W_CASES:
        out, bad = call(answer, "mpc_weights", y_e, z_e, s)
        if bad:
            return bad
        Q, bad = as_array(out, "Q", (4, 4))
        if bad:
            return bad
        assert Q is not None
        got.append(Q)

    def same(kind: str) -> list[bool]:
        return [bool(np.allclose(Q, _weights(s, y, z, kind)))
                for Q, (s, y, z) in zip(got, _W_CASES, strict=True)]

    ok = same("right")
    if all(ok):
        return right("Q follows (42) on both sides of the layer, on its edge, for negative "
                     "errors and for two sets of weights.")
    k = ok.index(False)
    s, y_e, z_e = _W_CASES[k]
    Q = got[k]
    where = f"at y_e = {y_e}, z_e = {z_e} with Delta_L = {s.Delta_L}"
    for kind in ("layer_inverted", "axes_swapped", "boundary_strict", "signed_error"):
        if all(same(kind)):
            return wrong(f"{where} your Q11, Q22 are {Q[0, 0]:g}, {Q[1, 1]:g}.", kind)
    return wrong(f"{where} your Q has diagonal {np.round(np.diag(Q), 4).tolist()}.", "off")


# --------------------------------------------------------------------------------------
# Exercise 3: the cvxpy problem (43) and its first move
# --------------------------------------------------------------------------------------
_S_PAPER = MPCSettings()
_S_WAVES = MPCSettings(Delta_L=0.5)
_S_LONG = MPCSettings(Nc=2, Np=9, Q33=1.0, R11=0.5)
_S_STIFF = MPCSettings(Q33=5.0, Q44=5.0, R11=0.1, R22=0.1)
#: (settings, x = [y_e, z_e, theta_e, psi_e], u_rd, T, what it exercises)
_MOVE_CASES: tuple[tuple[MPCSettings, tuple[float, ...], float, float, str], ...] = (
    (_S_PAPER, (0.4, 0.3, 0.02, -0.05), 1.0, 0.1, "no constraint active"),
    (_S_PAPER, (1.0, -1.0, 0.2, -0.6), 1.0, 0.1, "the stability condition (40) active"),
    (_S_PAPER, (-2.0, 1.5, -0.5, 0.9), 1.0, 0.1, "(40) active, other signs"),
    (_S_PAPER, (40.0, -30.0, 0.0, 0.0), 1.0, 0.1, "the box (36) active on later moves"),
    (_S_WAVES, (0.3, -0.7, 0.05, 0.1), 1.0, 0.1, "inside the boundary layer (42) in y_e"),
    (_S_WAVES, (-0.8, 0.2, 0.0, 0.3), 1.0, 0.1, "inside the layer in z_e"),
    (_S_LONG, (3.0, 2.0, -0.3, 0.4), 1.5, 0.2, "other horizons, speed and sample time"),
    (_S_STIFF, (-0.36, 8.66, 0.66, 0.07), 1.0, 0.1, "other weights, a later move at the box"),
    (_S_STIFF, (-5.77, -0.06, 0.59, 0.35), 1.0, 0.1, "other weights, later moves of "
     "opposite sign"),
)
_MOVE_VARIANTS = ("factor_two", "sign_flipped", "theta_sign_flipped", "psi_sign_flipped",
                  "box_swapped", "clipped", "clipped_box", "unswitched", "layer_inverted",
                  "no_stability", "sign_all_moves", "move_order", "linear_sign", "last_move")
_MOVE_KEYS = {"theta_sign_flipped": "stability_sign", "psi_sign_flipped": "stability_sign",
              "sign_flipped": "stability_sign", "unswitched": "weights_unswitched",
              "layer_inverted": "weights_unswitched", "clipped_box": "clipped"}
_MOVE_TOL = 2e-5


def _variant_move(kind: str, x: Array, s: MPCSettings, u_rd: float, T: float) -> Array:
    weights = kind if kind in ("unswitched", "layer_inverted") else "right"
    bounds = kind if kind in ("sign_flipped", "theta_sign_flipped", "psi_sign_flipped",
                              "box_swapped", "no_stability", "sign_all_moves") else "right"
    if kind == "clipped_box":  # clipped to the box (36) only, (40) forgotten
        bounds = "no_stability"
    E, F, lo, hi = reference_qp(x, s, u_rd, T, weights=weights, bounds=bounds)
    if kind == "factor_two":
        F = 0.5 * F
    elif kind == "linear_sign":
        F = -F
    clip = kind in ("clipped", "clipped_box")
    U = np.clip(-np.linalg.solve(E, F), lo, hi) if clip else exact_box_qp(E, F, lo, hi)
    if kind == "last_move":
        return U[-2:]
    return U[[1, 0]] if kind == "move_order" else U[:2]


@exercise(
    "mpc_first_move", lesson=5,
    title="the cvxpy problem (43) with the bounds (36)-(37) and the stability condition (40)",
    library=lambda: (_mpc().build_qp, _mpc().MPCGuidance, _mpc().qp_matrices,
                     _mpc().move_bounds, _mpc().unconstrained_solution,
                     _qp().solve_box_qp, _qp().CvxpyBoxQP, reference_qp,
                     exact_box_qp, _variant_move),
    writes="the QP (43) in cvxpy",
    hints=(
        "Build E and F of (43) at the state, a cvxpy Variable U of size 2 Nc, the cost "
        "U^T E U + 2 F^T U and the constraints; solve and return the first move only.",
        "The box (36)-(37) bounds every move; (40) bounds only the sign of the first "
        "move, through sgn(y_e) and sgn(z_e) as in the lesson -- one inequality per "
        "component of U[0:2].",
        "U is ordered [theta_ed_0, psi_ed_0, theta_ed_1, ...]: U[0::2] are the pitch moves. "
        "cp.quad_form(U, E) works for a fixed E; with a Parameter use cp.sum_squares(Lt @ U) "
        "where E = L L^T. Solve with solver=cp.CLARABEL.",
    ),
    mistakes={
        "whole_U": (
            "The receding-horizon law applies only the first move (theta_ed, psi_ed) and "
            "solves again at the next sample.",
            "Return U.value[:2].",
        ),
        "factor_two": (
            "Your moves are about half what they should be: the linear term of (43) is "
            "2 U^T F, because the cross terms of (Psi x + Theta U)^T Qbar (...) appear twice.",
            "Write the cost as quad + 2 * (F @ U).",
        ),
        "stability_sign": (
            "(40) must make dV2/dt <= 0 in (39): a vehicle to starboard (y_e > 0) must be "
            "steered back, and z_e > 0 means *deeper* than the path.",
            "Take one case at a time: with y_e > 0, which sign of psi_ed makes the term "
            "y_e u_rd sin(psi_ed) cos(theta_ed) of (39) negative? With z_e > 0, which sign "
            "of theta_ed makes -z_e u_rd sin(theta_ed) negative? Compare with your "
            "constraints.",
        ),
        "box_swapped": (
            "The vertical approach angle is the more tightly bounded one in (36): a steep "
            "dive is more dangerous than a sharp turn.",
            "u_min = [-pi/4, -pi/2], u_max = [pi/4, pi/2]: pi/4 on theta_ed, pi/2 on psi_ed.",
        ),
        "clipped": (
            "Clipping the unconstrained minimiser -E^{-1} F to the box is not the QP's "
            "answer: when a later move hits a bound, the optimal first move changes too.",
            "Let cvxpy handle the bounds as constraints of the problem and solve it.",
        ),
        "weights_unswitched": (
            "The weights Q11, Q22 depend on the state through the boundary layer (42); in "
            "the wave settings (Delta_L > 0) a small error is weighted by Q_min.",
            "Build Q from |y_e|, |z_e| and settings.Delta_L each time (lesson exercise "
            "mpc_weights).",
        ),
        "no_stability": (
            "Your moves satisfy the box but not the stability condition (40): the first "
            "move must not steer away from the path.",
            "Add the two sign constraints on U[0] and U[1] (only the first move).",
        ),
        "sign_all_moves": (
            "(40) concerns only the first move u_k (C_theta and C_psi pick it out of U); "
            "later moves are bounded only by the box.",
            "Constrain U[0] and U[1] only.",
        ),
        "move_order": (
            "u = [theta_ed, psi_ed]: the pitch command comes first.",
            "Return (U[0], U[1]) in that order.",
        ),
        "linear_sign": (
            "Your moves push the errors the wrong way where no constraint holds them: the "
            "linear term of your cost has the opposite sign. (43) minimises "
            "U^T E U + 2 U^T F with F = Theta^T Qbar Psi x_k, from expanding (41).",
            "Expand (Psi x + Theta U)^T Qbar (Psi x + Theta U) once more and compare the "
            "sign of the cross term with the sign in your cvxpy objective.",
        ),
        "last_move": (
            "You returned the last pair of U, not the first: U is ordered "
            "[theta_ed_0, psi_ed_0, theta_ed_1, ...] and the receding horizon applies the "
            "move for *now*.",
            "The first two entries of U are the move applied at this sample.",
        ),
        "infeasible": (
            "Your move breaks a constraint: check the box (36) and the signs (40) at the "
            "state named in the message.",
            "Print your U and the bounds; cvxpy's problem.status should be 'optimal'.",
        ),
        "off": (
            "Your move is feasible but not optimal. Check E = Theta^T Qbar Theta + Rbar and "
            "F = Theta^T Qbar Psi x at the state (with A_k built at its theta_e, psi_e).",
            "Re-derive E and F, Qbar = I_Np kron Q, Rbar = I_Nc kron R with the settings "
            "given, and compare your cost with U^T E U + 2 F^T U.",
        ),
    },
)
def _check_first_move(answer: Any) -> Outcome:
    moves: list[Array] = []
    for s, x_case, u_rd, T, what in _MOVE_CASES:
        x = np.array(x_case)
        out, bad = call(answer, "mpc_first_move", x.copy(), s, u_rd, T)
        if bad:
            return bad
        where = f"at x = {list(x_case)} ({what})"
        try:
            size = np.asarray(out, dtype=float).size
        except (TypeError, ValueError):
            size = -1
        if size == 2 * s.Nc and s.Nc > 1:
            return wrong(f"{where} you returned {size} values, the whole U.", "whole_U")
        move, bad = as_array(out, "the first move", None)
        if bad:
            return bad
        assert move is not None
        if move.size != 2:
            return wrong(f"{where} you returned {move.size} values, expected 2 "
                         "(theta_ed, psi_ed).", "shape")
        moves.append(move.ravel())

    def same(kind: str, k: int) -> bool:
        s, x_case, u_rd, T, _ = _MOVE_CASES[k]
        want = _variant_move(kind, np.array(x_case), s, u_rd, T)
        return bool(np.allclose(moves[k], want, atol=_MOVE_TOL, rtol=0))

    bad_cases = [k for k in range(len(_MOVE_CASES)) if not same("right", k)]
    if not bad_cases:
        return right(f"the first move matches the exact minimiser of (43) on "
                     f"{len(_MOVE_CASES)} states, with and without active constraints.")
    k = bad_cases[0]
    s, x_case, u_rd, T, what = _MOVE_CASES[k]
    where = f"at x = {list(x_case)} ({what})"
    got = "[" + ", ".join(f"{v:.4g}" for v in moves[k]) + "] rad"
    for kind in _MOVE_VARIANTS:
        if all(same(kind, j) for j in range(len(_MOVE_CASES))):
            return wrong(f"{where} your first move is {got}.", _MOVE_KEYS.get(kind, kind))
    _, _, lo, hi = reference_qp(np.array(x_case), s, u_rd, T)
    if np.any(moves[k] < lo[:2] - _MOVE_TOL) or np.any(moves[k] > hi[:2] + _MOVE_TOL):
        return wrong(f"{where} your first move {got} is outside "
                     f"[{np.round(lo[:2], 4).tolist()}, {np.round(hi[:2], 4).tolist()}].",
                     "infeasible")
    return wrong(f"{where} your first move {got} is feasible but is not the minimiser "
                 "of (43).", "off")
