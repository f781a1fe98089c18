"""Checkers for the lesson exercises.

Each ``check_<name>(answer, ...)`` takes a student's answer (an array, or a function the
student wrote), verifies it against an *independent* computation and returns a
[`CheckResult`][auvlab.exercises.checks.CheckResult]. A checker never raises on a bad answer and
never prints: a wrong
shape, a NaN, a function that raises or returns nonsense all give ``passed=False`` with a
message and a hint. Any correct answer is accepted: poles in any order, a Lyapunov matrix
checked through its equation rather than compared with one particular solver's output.

The reference solutions live in [`auvlab.exercises.solutions`][auvlab.exercises.solutions].
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linear_sum_assignment

from auvlab.controllers.adsmc import pitch_law, surge_law
from auvlab.params import ControllerGains, Remus100
from auvlab.vehicle.remus100 import NominalModel

__all__ = [
    "CheckResult",
    "check_model_matrices",
    "check_poles",
    "check_prediction_matrices",
    "check_qp_solution",
    "check_switching_gain",
    "check_surge_loop_poles",
    "check_feedback_poles",
    "check_lyapunov_matrix",
    "check_pole_placement_gain",
    "surge_loop_jacobian",
    "pitch_loop_jacobian",
]


@dataclass(frozen=True)
class CheckResult:
    """Outcome of one exercise check.

    Attributes:
        passed: True when the answer is right.
        message: what was checked and, when wrong, a hint.
    """

    passed: bool
    message: str

    def __bool__(self) -> bool:
        return self.passed

    def __repr__(self) -> str:
        mark = "RIGHT" if self.passed else "NOT YET"
        return f"[{mark}] {self.message}"

    __str__ = __repr__


def _ok(message: str) -> CheckResult:
    return CheckResult(True, message)


def _wrong(message: str, hint: str = "") -> CheckResult:
    return CheckResult(False, message + (f" Hint: {hint}" if hint else ""))


def _as_array(value: Any, name: str, shape: tuple[int, ...] | None = None,
              complex_ok: bool = False) -> tuple[NDArray[Any] | None, CheckResult | None]:
    """(array, None) for a well-formed numeric answer, else (None, failure)."""
    if value is None:
        return None, _wrong(f"{name} is None.", "return a numpy array, not None.")
    try:
        arr = np.asarray(value, dtype=complex if complex_ok else float)
    except (TypeError, ValueError):
        return None, _wrong(f"{name} is not numeric ({type(value).__name__}).",
                            "return a numpy array of numbers.")
    if shape is not None and arr.shape != shape:
        return None, _wrong(f"{name} has shape {arr.shape}, expected {shape}.",
                            "check the number of rows and columns.")
    if not np.all(np.isfinite(arr)):
        return None, _wrong(f"{name} contains NaN or inf.", "every entry must be finite.")
    if not complex_ok and np.iscomplexobj(arr):
        return None, _wrong(f"{name} is complex.", "a real array is expected here.")
    return arr, None


def _call(func: Any, name: str, *args: Any) -> tuple[Any, CheckResult | None]:
    if not callable(func):
        return None, _wrong(f"{name} is not a function.", "pass the function itself.")
    try:
        return func(*args), None
    except Exception as exc:  # the student's code may fail in any way
        shown = ", ".join(repr(a) if isinstance(a, int | float) else type(a).__name__
                          for a in args)
        return None, _wrong(f"{name}({shown}) raised {type(exc).__name__}: {exc}.",
                            "run it on its own in a cell and read the traceback.")


def _match_sets(got: NDArray[Any], want: NDArray[Any], tol: float) -> float:
    """Largest relative distance after the best one-to-one pairing of two number sets."""
    cost = np.abs(got[:, None] - want[None, :]) / (1.0 + np.abs(want[None, :]))
    rows, cols = linear_sum_assignment(cost)
    return float(cost[rows, cols].max()) if len(rows) else 0.0


# --------------------------------------------------------------------------------------
# Lesson 04: the linearised guidance model (32)-(34)
# --------------------------------------------------------------------------------------
def check_model_matrices(func: Callable[..., Any]) -> CheckResult:
    """Check ``func(theta_e, psi_e, u_rd, T, T1, T2) -> (A_k, B_k)`` of eq. (34).

    Independent check: one forward-Euler step of the error model (32), with k_y, k_z
    frozen at the given angles, must equal A_k x + B_k u for random x and u, at angles
    inside and outside the pi/12 switch.
    """
    rng = np.random.default_rng(34)
    cases = [(0.0, 0.0, 1.0, 0.1, 1.0, 1.0), (0.1, -0.2, 1.2, 0.1, 1.5, 0.8),
             (0.5, 0.9, 1.0, 0.05, 2.0, 1.0), (-0.4, -1.2, 0.8, 0.2, 1.0, 3.0)]
    for th, ps, u_rd, T, T1, T2 in cases:
        out, fail = _call(func, "your function", th, ps, u_rd, T, T1, T2)
        if fail is not None:
            return fail
        if not isinstance(out, tuple | list) or len(out) != 2:
            return _wrong("the function must return a pair (A, B).", "return A, B")
        A, fail = _as_array(out[0], "A", (4, 4))
        if fail is not None:
            return fail
        B, fail = _as_array(out[1], "B", (4, 2))
        if fail is not None:
            return fail
        for _ in range(3):
            x = rng.normal(size=4)
            u = rng.normal(size=2)
            # freeze k_y, k_z at the linearisation angles: rescale the Euler step
            k_y = math.cos(th) * (1.0 if abs(ps) <= math.pi / 12 else math.sin(ps) / ps)
            k_z = 1.0 if abs(th) <= math.pi / 12 else math.sin(th) / th
            want = x + T * np.array([u_rd * k_y * x[3], -u_rd * k_z * x[2],
                                     (u[0] - x[2]) / T1, (u[1] - x[3]) / T2])
            got = A @ x + B @ u
            if not np.allclose(got, want, rtol=1e-9, atol=1e-12):
                row = int(np.argmax(np.abs(got - want)))
                names = ("y_e", "z_e", "theta_e", "psi_e")
                return _wrong(
                    f"at theta_e={th}, psi_e={ps} the predicted {names[row]} is off "
                    f"({got[row]:.6g} instead of {want[row]:.6g}).",
                    "A_k = I + T * (Jacobian of (32)); k_y = cos(theta_e) sin(psi_e)/psi_e "
                    "unless |psi_e| <= pi/12, k_z = sin(theta_e)/theta_e unless "
                    "|theta_e| <= pi/12; mind the minus sign on the z_e row.")
    return _ok("A_k and B_k reproduce one Euler step of (32) at four operating points.")


def check_poles(A: Any, poles: Any) -> CheckResult:
    """Check that ``poles`` are the eigenvalues of the square matrix ``A`` (any order)."""
    Aa, fail = _as_array(A, "A")
    if fail is not None:
        return fail
    if Aa.ndim != 2 or Aa.shape[0] != Aa.shape[1]:
        return _wrong(f"A must be square, got shape {Aa.shape}.")
    p, fail = _as_array(poles, "poles", complex_ok=True)
    if fail is not None:
        return fail
    p = p.ravel()
    n = Aa.shape[0]
    if p.size != n:
        return _wrong(f"{p.size} poles given, a {n}x{n} matrix has {n}.",
                      "count repeated eigenvalues as often as they repeat.")
    want = np.linalg.eigvals(Aa)
    err = _match_sets(p, want, 1e-6)
    if err > 1e-6:
        return _wrong(f"the poles do not match the eigenvalues of A (worst relative "
                      f"distance {err:.2g}).",
                      "the poles of x_{k+1} = A x_k are the eigenvalues of A: "
                      "np.linalg.eigvals(A) or control.poles(sys).")
    return _ok(f"all {n} poles match the eigenvalues of A.")


# --------------------------------------------------------------------------------------
# Lesson 05: prediction matrices (35) and the QP (43)
# --------------------------------------------------------------------------------------
def check_prediction_matrices(func: Callable[..., Any]) -> CheckResult:
    """Check ``func(A, B, Np, Nc) -> (Psi, Theta)`` of eq. (35) (moves after Nc are zero).

    Independent check: simulate x_{i+1} = A x_i + B u_i step by step with random x_0 and
    U (zero moves after the control horizon) and compare the stacked states with
    Psi x_0 + Theta U.
    """
    rng = np.random.default_rng(35)
    for nx, nu, Np, Nc in ((4, 2, 6, 3), (2, 1, 5, 5), (3, 2, 4, 1)):
        A = rng.normal(scale=0.6, size=(nx, nx))
        B = rng.normal(size=(nx, nu))
        out, fail = _call(func, "your function", A, B, Np, Nc)
        if fail is not None:
            return fail
        if not isinstance(out, tuple | list) or len(out) != 2:
            return _wrong("the function must return a pair (Psi, Theta).",
                          "return Psi, Theta")
        Psi, fail = _as_array(out[0], "Psi", (Np * nx, nx))
        if fail is not None:
            return fail
        Theta, fail = _as_array(out[1], "Theta", (Np * nx, Nc * nu))
        if fail is not None:
            return fail
        for _ in range(3):
            x = rng.normal(size=nx)
            U = rng.normal(size=Nc * nu)
            states = []
            for i in range(Np):
                u = U[i * nu:(i + 1) * nu] if i < Nc else np.zeros(nu)
                x_next = A @ (states[-1] if states else x) + B @ u
                states.append(x_next)
            want = np.concatenate(states)
            if not np.allclose(Psi @ x, want - Theta @ U, rtol=1e-8, atol=1e-10) or \
                    not np.allclose(Psi @ x + Theta @ U, want, rtol=1e-8, atol=1e-10):
                free_ok = np.allclose(Psi @ x, np.concatenate(
                    [np.linalg.matrix_power(A, i) @ x for i in range(1, Np + 1)]))
                hint = ("Psi is right; block (i, j) of Theta is A^(i-1-j) B for j < "
                        "min(i, Nc) and zero otherwise (moves after Nc are zero, not held)."
                        if free_ok else "Psi stacks A, A^2, ..., A^Np (starting at A, "
                        "not the identity).")
                return _wrong(f"Psi x + Theta U differs from the simulated states "
                              f"(nx={nx}, nu={nu}, Np={Np}, Nc={Nc}).", hint)
    return _ok("Psi x + Theta U matches step-by-step simulation for three system sizes.")


def check_qp_solution(E: Any, F: Any, lo: Any, hi: Any, U: Any,
                      tol: float = 1e-6) -> CheckResult:
    """Check that ``U`` minimises U^T E U + 2 F^T U subject to lo <= U <= hi (eq. 43).

    Independent check: the KKT conditions of a box QP. The gradient g = 2 (E U + F) must
    vanish on free components, be >= 0 where U sits at its lower bound and <= 0 at its
    upper bound; U must lie in the box.
    """
    Ea, fail = _as_array(E, "E")
    if fail is not None:
        return fail
    n = Ea.shape[0]
    Fa, fail = _as_array(F, "F", (n,))
    if fail is not None:
        return fail
    la, fail = _as_array(lo, "lo", (n,))
    if fail is not None:
        return fail
    ha, fail = _as_array(hi, "hi", (n,))
    if fail is not None:
        return fail
    x, fail = _as_array(U, "U")
    if fail is not None:
        return fail
    x = x.ravel()
    if x.size != n:
        return _wrong(f"U has {x.size} entries, the QP has {n} variables.")
    scale = 1.0 + float(np.max(np.abs(Fa))) + float(np.max(np.abs(Ea)))
    if np.any(x < la - tol) or np.any(x > ha + tol):
        return _wrong("U leaves the box lo <= U <= hi.",
                      "every move must respect (36) and the sign conditions (40).")
    g = 2.0 * (Ea @ x + Fa)
    at_lo = x <= la + tol
    at_hi = x >= ha - tol
    free = ~(at_lo | at_hi)
    bad = (free & (np.abs(g) > tol * scale)) | (at_lo & ~at_hi & (g < -tol * scale)) \
        | (at_hi & ~at_lo & (g > tol * scale))
    if np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        return _wrong(f"U is feasible but not optimal: the cost still decreases along "
                      f"component {i} (gradient {g[i]:.3g}).",
                      "clipping the unconstrained minimiser -E^-1 F to the box is not the "
                      "box-QP solution in general; solve the QP (cvxpy, or "
                      "auvlab.guidance.qp.solve_box_qp).")
    return _ok("U satisfies the KKT conditions of the box QP (43).")


# --------------------------------------------------------------------------------------
# Lesson 06: the ADSMC loops
# --------------------------------------------------------------------------------------
def check_switching_gain(func: Callable[..., Any]) -> CheckResult:
    """Check ``func(s, k2, k3) -> eps`` = k2 (1 - exp(-k3 |s|)) of (29), (46), (51), (55)."""
    for s, k2, k3 in ((0.0, 0.2, 30.0), (0.01, 0.2, 30.0), (-0.01, 0.2, 30.0),
                      (1.0, 0.2, 30.0), (-0.3, 1.5, 2.0), (5.0, 0.7, 0.1)):
        out, fail = _call(func, "your function", s, k2, k3)
        if fail is not None:
            return fail
        val, fail = _as_array(out, "eps", ())
        if fail is not None:
            return fail
        want = k2 * (1.0 - math.exp(-k3 * abs(s)))
        if not math.isclose(float(val), want, rel_tol=1e-9, abs_tol=1e-12):
            hint = ("eps must be even in s: use |s|." if s < 0 and
                    math.isclose(float(val), k2 * (1.0 - math.exp(-k3 * s)), rel_tol=1e-6)
                    else "eps = k2 (1 - exp(-k3 |s|)): 0 on the surface, k2 far from it.")
            return _wrong(f"eps({s}, {k2}, {k3}) = {float(val):.6g}, expected {want:.6g}.",
                          hint)
    return _ok("eps(s) = k2 (1 - exp(-k3 |s|)) at six points, both signs of s.")


def _jacobian(f: Callable[[NDArray[Any]], NDArray[Any]], x0: NDArray[Any],
              h: float = 1e-6) -> NDArray[Any]:
    n = x0.size
    J = np.empty((n, n))
    for i in range(n):
        e = np.zeros(n)
        e[i] = h
        J[:, i] = (f(x0 + e) - f(x0 - e)) / (2.0 * h)
    return J


def surge_loop_jacobian(gains: ControllerGains | None = None, u_rd: float = 1.0,
                        vehicle: Remus100 | None = None) -> NDArray[np.float64]:
    """Jacobian of the surge loop (44)-(46) on the exact model (18) at trim.

    State (u_r, X_tau, d_hat_u); the plant is u_r' = F_u u_r + F_X X_tau (d_u = 0), the
    controller the library's [`surge_law()`][auvlab.controllers.adsmc.surge_law] with the
    acceleration measured. Taken by central differences of the library code itself, so
    it is independent of any derivation by hand.
    """
    g = gains or ControllerGains()
    model = NominalModel.from_vehicle(vehicle or Remus100(), u_rd)

    def f(x: NDArray[Any]) -> NDArray[Any]:
        u, X, dh = x
        u_dot = model.F_u(u) * u + model.F_X * X
        out = surge_law(u, u_dot, X, dh, u_rd, model, g)
        return np.array([u_dot, out.actuator_rate, out.estimate_rate])

    return _jacobian(f, np.array([u_rd, model.trim_thrust(u_rd), 0.0]))


def pitch_loop_jacobian(gains: ControllerGains | None = None, u_rd: float = 1.0,
                        vehicle: Remus100 | None = None) -> NDArray[np.float64]:
    """Jacobian of the pitch loop (48)-(51) on the exact model at theta = theta_ed = 0.

    State (theta, q, delta_s, d_hat_q) on a level straight path (theta_F = q_F = 0,
    theta_e = theta), surge held at u_rd; controller
    [`pitch_law()`][auvlab.controllers.adsmc.pitch_law] with the measured pitch acceleration.
    """
    g = gains or ControllerGains()
    model = NominalModel.from_vehicle(vehicle or Remus100(), u_rd)

    def f(x: NDArray[Any]) -> NDArray[Any]:
        th, q, ds, dh = x
        q_dot = (model.F_q(q) * q + model.F_M * model.restoring_moment(th)
                 + model.F_M * model.fin_gain_pitch(u_rd) * ds)
        out = pitch_law(th, th, 0.0, q, q_dot, 0.0, ds, dh, u_rd, 0.0, model, g)
        return np.array([q, q_dot, out.actuator_rate, out.estimate_rate])

    return _jacobian(f, np.zeros(4))


def check_surge_loop_poles(poles: Any, gains: ControllerGains | None = None,
                           tol: float = 1e-4) -> CheckResult:
    """Check the three poles of the linearised surge loop (u~, s1, d~_u) at trim.

    Independent check: the eigenvalues of
    [`surge_loop_jacobian()`][auvlab.exercises.checks.surge_loop_jacobian], a numerical
    linearisation of the library's surge law on the nominal model.
    """
    g = gains or ControllerGains()
    p, fail = _as_array(poles, "poles", complex_ok=True)
    if fail is not None:
        return fail
    p = p.ravel()
    if p.size != 3:
        return _wrong(f"{p.size} poles given, the loop has 3 states (u~, s1, d~_u).")
    want = np.linalg.eigvals(surge_loop_jacobian(g))
    err = _match_sets(p, want, tol)
    if err > tol:
        return _wrong(f"the poles do not match the linearised loop (worst relative "
                      f"distance {err:.2g}).",
                      "write u~' from the definition of s1 (44); differentiate s1 and "
                      "insert the law (46) - most terms cancel, d_u - d_hat_u = d~ stays; "
                      "near s = 0, eps sgn(s) is about k2 k3 s; and d~' = -d_hat_u'.")
    return _ok("the three poles match a numerical linearisation of surge_law on (18).")


# --------------------------------------------------------------------------------------
# Lesson 07: cascade stability
# --------------------------------------------------------------------------------------
def check_feedback_poles(A: Any, B: Any, K: Any, poles: Any) -> CheckResult:
    """Check the poles of the state feedback u = -K x on x_{k+1} = A x_k + B u_k."""
    Aa, fail = _as_array(A, "A")
    if fail is not None:
        return fail
    n = Aa.shape[0]
    Ba, fail = _as_array(B, "B")
    if fail is not None:
        return fail
    Ka, fail = _as_array(K, "K", (Ba.shape[1], n))
    if fail is not None:
        return fail
    p, fail = _as_array(poles, "poles", complex_ok=True)
    if fail is not None:
        return fail
    p = p.ravel()
    if p.size != n:
        return _wrong(f"{p.size} poles given, the closed loop has {n}.")
    want = np.linalg.eigvals(Aa - Ba @ Ka)
    if _match_sets(p, want, 1e-6) > 1e-6:
        plus = np.linalg.eigvals(Aa + Ba @ Ka)
        hint = ("these are the poles of A + B K: u = -K x gives A - B K."
                if _match_sets(p, plus, 1e-6) <= 1e-6 else
                "the closed loop x_{k+1} = (A - B K) x_k; take its eigenvalues.")
        return _wrong("the poles are not those of the closed loop.", hint)
    return _ok(f"the {n} closed-loop poles match eig(A - B K).")


def check_lyapunov_matrix(A: Any, Q: Any, P: Any, tol: float = 1e-8) -> CheckResult:
    """Check P solves the discrete Lyapunov equation A^T P A - P + Q = 0 with P > 0.

    Independent check: the residual of the equation and the eigenvalues of P (no solver
    is compared with).
    """
    Aa, fail = _as_array(A, "A")
    if fail is not None:
        return fail
    n = Aa.shape[0]
    Qa, fail = _as_array(Q, "Q", (n, n))
    if fail is not None:
        return fail
    Pa, fail = _as_array(P, "P", (n, n))
    if fail is not None:
        return fail
    scale = 1.0 + float(np.max(np.abs(Qa))) + float(np.max(np.abs(Pa)))
    res = Aa.T @ Pa @ Aa - Pa + Qa
    if float(np.max(np.abs(res))) > tol * scale:
        other = Aa @ Pa @ Aa.T - Pa + Qa
        hint = ("P solves A P A^T - P + Q = 0, the transposed equation: control.dlyap(A, Q) "
                "solves that one, so pass A.T." if float(np.max(np.abs(other))) <= tol * scale
                else "solve A^T P A - P + Q = 0, e.g. control.dlyap(A.T, Q) or "
                "scipy.linalg.solve_discrete_lyapunov(A.T, Q).")
        return _wrong(f"A^T P A - P + Q is not zero (largest entry "
                      f"{float(np.max(np.abs(res))):.3g}).", hint)
    if float(np.max(np.abs(Pa - Pa.T))) > tol * scale:
        return _wrong("P is not symmetric.", "a Lyapunov matrix is symmetric.")
    eig = np.linalg.eigvalsh(0.5 * (Pa + Pa.T))
    if eig.min() <= 0.0:
        return _wrong(f"P solves the equation but is not positive definite (smallest "
                      f"eigenvalue {eig.min():.3g}).",
                      "with Q > 0, P > 0 exists only if every eigenvalue of A is inside "
                      "the unit circle: is the loop stable?")
    return _ok(f"A^T P A - P + Q = 0 holds and P > 0 (eigenvalues {eig.min():.3g} to "
               f"{eig.max():.3g}): V(x) = x^T P x decreases along the loop.")


def check_pole_placement_gain(A: Any, B: Any, K: Any, target: Any,
                              tol: float = 1e-6) -> CheckResult:
    """Check that u = -K x moves the poles of (A, B) to ``target`` (any order)."""
    Aa, fail = _as_array(A, "A")
    if fail is not None:
        return fail
    n = Aa.shape[0]
    Ba, fail = _as_array(B, "B")
    if fail is not None:
        return fail
    tg, fail = _as_array(target, "target", complex_ok=True)
    if fail is not None:
        return fail
    Ka, fail = _as_array(K, "K", (Ba.shape[1], n))
    if fail is not None:
        return fail
    got = np.linalg.eigvals(Aa - Ba @ Ka)
    err = _match_sets(got, tg.ravel(), tol)
    if err > tol:
        plus = np.linalg.eigvals(Aa + Ba @ Ka)
        hint = ("the sign is flipped: with u = -K x the loop is A - B K."
                if _match_sets(plus, tg.ravel(), tol) <= tol else
                "control.place(A, B, target) returns K with eig(A - B K) = target.")
        return _wrong(f"eig(A - B K) = {np.round(got, 4)} misses the target "
                      f"{np.round(tg.ravel(), 4)}.", hint)
    return _ok("eig(A - B K) hits every target pole.")
