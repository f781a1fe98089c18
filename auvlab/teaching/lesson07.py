"""Lesson 07 exercises: stability of the cascade (56)-(57) with python-control and cvxpy.

Six exercises:

* ``closed_loop_poles`` -- poles of x_{k+1} = A x_k + B u_k under u_k = -K x_k (the
  unconstrained MPC as a state feedback);
* ``lyapunov_matrix`` -- P > 0 with A^T P + P A + Q = 0 (``control.lyap``), or None when
  no such P exists;
* ``discrete_lyapunov_matrix`` -- P > 0 with A^T P A - P + Q = 0 (``control.dlyap``);
* ``pitch_loop_transfer`` -- the loop transfer L(s) whose root locus in k8 is the pitch
  loop's poles, checked against eigenvalues of a numerical Jacobian over a gain grid;
* ``cascade_margins`` -- gain and phase margins of the cascade broken at theta_ed, checked
  by a direct frequency sweep of the loop transfer;
* ``lyapunov_sdp`` -- a quadratic Lyapunov function of the discrete cascade found by a
  small semidefinite program, checked through eigenvalues.

Helpers the lesson uses: [`pitch_loop_jacobian()`][auvlab.teaching.lesson07.pitch_loop_jacobian],
[`vertical_channel()`][auvlab.teaching.lesson07.vertical_channel],
[`mpc_feedback()`][auvlab.teaching.lesson07.mpc_feedback],
[`loop_response()`][auvlab.teaching.lesson07.loop_response] and
[`sweep_margins()`][auvlab.teaching.lesson07.sweep_margins].
"""

from __future__ import annotations

import math
from dataclasses import replace
from functools import lru_cache
from typing import Any

import control
import numpy as np
from numpy.typing import NDArray

from auvlab.model.control.adsmc import pitch_law
from auvlab.model.guidance.mpc import model_matrices, unconstrained_feedback_gain
from auvlab.model.vehicle import NominalModel
from auvlab.settings.scenario import ControllerGains, MPCSettings, Remus100
from auvlab.teaching.answers import as_array, as_pair, call, match_sets
from auvlab.teaching.core import Outcome, exercise, right, wrong

FloatArray = NDArray[np.float64]


# --------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------
def _vertical_rhs(x: FloatArray, theta_ed: float, model: NominalModel, g: ControllerGains,
                  u_rd: float) -> FloatArray:
    z, th, q, ds, dh = x
    q_dot = (model.F_q(q) * q + model.F_M * model.restoring_moment(th)
             + model.F_M * model.fin_gain_pitch(u_rd) * ds)
    out = pitch_law(th, th, theta_ed, q, q_dot, 0.0, ds, dh, u_rd, 0.0, model, g)
    return np.array([-u_rd * math.sin(th), q, q_dot, out.actuator_rate, out.estimate_rate])


def _vertical_linear(g: ControllerGains, u_rd: float) -> tuple[FloatArray, FloatArray]:
    model = NominalModel.from_vehicle(Remus100(), u_rd)
    h = 1e-6
    x0 = np.zeros(5)
    A = np.column_stack([(_vertical_rhs(x0 + h * e, 0.0, model, g, u_rd)
                          - _vertical_rhs(x0 - h * e, 0.0, model, g, u_rd)) / (2 * h)
                         for e in np.eye(5)])
    B = ((_vertical_rhs(x0, h, model, g, u_rd) - _vertical_rhs(x0, -h, model, g, u_rd))
         / (2 * h)).reshape(5, 1)
    return A, B


def pitch_loop_jacobian(gains: ControllerGains | None = None,
                        u_rd: float = 1.0) -> FloatArray:
    """Jacobian of the pitch loop (48)-(51) on the exact model (18) at theta = theta_ed = 0.

    State (theta, q, delta_s, d_hat_q) on a level straight path (theta_F = q_F = 0,
    theta_e = theta), surge held at u_rd, controller
    [`pitch_law()`][auvlab.model.control.adsmc.pitch_law] with the measured pitch
    acceleration. Central differences of the library code.
    """
    A, _ = _vertical_linear(gains or ControllerGains(), u_rd)
    return A[1:, 1:].copy()


def vertical_channel(gains: ControllerGains | None = None, u_rd: float = 1.0,
                     T: float = 0.1) -> tuple[control.StateSpace, control.StateSpace]:
    """The vertical channel linearised on a level path: continuous and ZOH-discretised.

    State (z_e, theta, q, delta_s, d_hat_q) with z_e' = -u_rd sin(theta) and the pitch
    loop (48)-(51) on (18); input theta_ed (held over T by the guidance); outputs
    (z_e, theta_e). Returns (G_c, G_d) with G_d = c2d(G_c, T, "zoh").
    """
    A, B = _vertical_linear(gains or ControllerGains(), u_rd)
    C = np.array([[1.0, 0, 0, 0, 0], [0, 1.0, 0, 0, 0]])
    G_c = control.ss(A, B, C, np.zeros((2, 1)), inputs=["theta_ed"],
                     outputs=["z_e", "theta_e"])
    return G_c, control.c2d(G_c, T, method="zoh")


def mpc_feedback(u_rd: float = 1.0, T: float = 0.1,
                 mpc: MPCSettings | None = None) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(A, B, K): the model (34) at theta_e = psi_e = 0 and the unconstrained MPC gain,
    so that u_k = -K x_k (x = [y_e, z_e, theta_e, psi_e], u = [theta_ed, psi_ed])."""
    s = mpc or MPCSettings()
    A, B = model_matrices(0.0, 0.0, u_rd, T, s.T1, s.T2)
    return np.asarray(A, float), np.asarray(B, float), unconstrained_feedback_gain(s, u_rd, T)


def loop_response(G: control.StateSpace, K_v: Any, omega: FloatArray) -> NDArray[Any]:
    """K_v G(e^{j omega T}) of a discrete G (or K_v G(j omega) of a continuous one),
    evaluated directly as K_v (C (zI - A)^{-1} B + D), one value per frequency."""
    Kv = np.atleast_2d(np.asarray(K_v, float))
    A, B, C, D = (np.asarray(m, float) for m in (G.A, G.B, G.C, G.D))
    n = A.shape[0]
    out = np.empty(len(omega), dtype=complex)
    for i, w in enumerate(omega):
        z = np.exp(1j * w * G.dt) if G.isdtime(strict=True) else 1j * w
        out[i] = (Kv @ (C @ np.linalg.solve(z * np.eye(n) - A, B) + D))[0, 0]
    return out


def sweep_margins(G: control.StateSpace, K_v: Any,
                  n: int = 4000) -> tuple[float, float, float, float]:
    """(gain margin, phase margin in deg, phase crossover, gain crossover in rad/s) of the
    loop K_v G from a log-spaced frequency sweep and linear interpolation; inf where the
    loop has no crossing."""
    gms, pms = _sweep_crossings(G, K_v, n)
    gm, wg = min(gms, key=lambda a: abs(math.log(a[0]))) if gms else (math.inf, math.nan)
    pm, wp = min(pms, key=lambda a: abs(a[0])) if pms else (math.inf, math.nan)
    return gm, pm, wg, wp


def _sweep_crossings(G: control.StateSpace, K_v: Any, n: int = 4000
                     ) -> tuple[list[tuple[float, float]], list[tuple[float, float]]]:
    """([(gain margin, phase crossover)], [(phase margin in deg, gain crossover)]) at every
    crossing of the sweep, in frequency order."""
    top = math.pi / G.dt if G.isdtime(strict=True) else 1e3
    w = np.logspace(-3, math.log10(top * 0.9999), n)
    L = loop_response(G, K_v, w)
    mag, ph = np.abs(L), np.unwrap(np.angle(L))
    gms: list[tuple[float, float]] = []
    pms: list[tuple[float, float]] = []
    # phase crossovers: phase = -180 deg (mod 360)
    k = np.floor((ph + math.pi) / (2 * math.pi))
    for i in np.flatnonzero(np.diff(k) != 0):
        level = 2 * math.pi * max(k[i], k[i + 1]) - math.pi
        f = (level - ph[i]) / (ph[i + 1] - ph[i])
        wc = w[i] + f * (w[i + 1] - w[i])
        gms.append((1.0 / (mag[i] + f * (mag[i + 1] - mag[i])), wc))
    for i in np.flatnonzero(np.diff(np.sign(mag - 1.0)) != 0):
        f = (1.0 - mag[i]) / (mag[i + 1] - mag[i])
        wc = w[i] + f * (w[i + 1] - w[i])
        p = ph[i] + f * (ph[i + 1] - ph[i])
        pms.append((math.degrees((p + math.pi + math.pi) % (2 * math.pi) - math.pi), wc))
    return gms, pms


def cascade_closed_loop(gains: ControllerGains | None = None, u_rd: float = 1.0,
                        T: float = 0.1) -> FloatArray:
    """The discrete linearised cascade: the MPC's vertical row of K closed around the
    ZOH-discretised vertical channel, x_{k+1} = A_cl x_k (5 x 5)."""
    _, G = vertical_channel(gains, u_rd, T)
    _, _, K = mpc_feedback(u_rd, T)
    Kv = K[0:1, [1, 2]]
    return np.asarray(G.A - G.B @ Kv @ G.C, float)


def _random_stable(n: int, seed: int, discrete: bool) -> FloatArray:
    """A non-normal stable matrix (Hurwitz, or Schur when discrete)."""
    rng = np.random.default_rng(seed)
    M = rng.normal(size=(n, n))
    Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    T = np.triu(rng.normal(scale=1.5, size=(n, n)), 1)
    if discrete:
        T += np.diag(rng.uniform(-0.9, 0.9, n))
    else:
        T += np.diag(-rng.uniform(0.3, 2.0, n))
    del M
    A: FloatArray = Q @ T @ Q.T
    return A


def _spd(n: int, seed: int) -> FloatArray:
    rng = np.random.default_rng(seed)
    M = rng.normal(size=(n, n))
    return M @ M.T + n * np.eye(n)


# --------------------------------------------------------------------------------------
# Exercise: closed-loop poles of the state feedback
# --------------------------------------------------------------------------------------
def _delayed_loop(A: FloatArray, B: FloatArray, K: FloatArray, sign: float = -1.0) -> FloatArray:
    """The loop x_{k+1} = A x_k + B u_k, u_{k+1} = sign K x_k in the state (x_k, u_k)."""
    n, m = B.shape
    return np.block([[A, B], [sign * K, np.zeros((m, m))]])


def _with_zeros(p: NDArray[Any], size: int) -> NDArray[Any]:
    return np.concatenate([p, np.zeros(size - p.size)]) if p.size < size else p


@exercise(
    "closed_loop_poles", lesson=7,
    title="poles of the MPC loop when each move is applied one period late",
    hints=("The move u_k computed from x_k reaches the fins only at the next sample: the "
           "loop then remembers one move, so its state is larger than x.",
           "Choose a state that makes the loop a map: (x_k, u_k), where u_k is the move "
           "being applied now and u_{k+1} = -K x_k the one just computed. Write x_{k+1} and "
           "u_{k+1} in terms of it.",
           "Steps: write the two update equations as one block matrix acting on (x_k, "
           "u_k) (sizes n x n, n x m, m x n, m x m); its eigenvalues are the poles; there "
           "are n + m of them."),
    mistakes={
        "no_delay": ("These are the poles of the loop that applies each move at once, "
                     "x_{k+1} = (A - B K) x_k (lesson 04). Here the move computed at k acts "
                     "from k + 1 on.",
                     "The loop has to remember the move being applied: add it to the "
                     "state, (x_k, u_k), and write u_{k+1} from x_k."),
        "sign": ("Your poles are those of the positive-feedback loop u_{k+1} = +K x_k: the "
                 "MPC's move is minus K times the state.",
                 "The block that computes the next move from x_k must carry the minus "
                 "sign of u = -K x; check which block you put it in and its sign."),
        "open_loop": ("These are the poles of A alone (and zeros): the feedback has not "
                      "been closed.",
                      "The next move depends on the state: the block that maps x_k to "
                      "u_{k+1} is not zero."),
        "magnitudes": ("You returned the distances of the poles from the origin (|z|). A "
                       "pole is a complex number; its angle sets the oscillation.",
                       "Return the eigenvalues themselves, not their absolute values."),
        "count": ("With one remembered move the loop has n + m states (n of the plant, m "
                  "moves): n + m poles. (A state (x_k, x_{k-1}) gives 2n, of which n - m "
                  "are zero; that is accepted too.)",
                  "Count the rows of your block matrix: n for x_{k+1}, m for u_{k+1}."),
        "wrong_poles": ("The poles differ from those of the delayed loop. Write x_{k+1} and "
                        "u_{k+1} as one block matrix times (x_k, u_k) and test it: for "
                        "K = 0 its eigenvalues must be those of A plus m zeros.",
                        "Then check a scalar case by hand: A = a, B = b, K = k gives the "
                        "roots of z^2 - a z + b k = 0."),
    },
)
def _check_closed_loop_poles(answer: Any, **_: Any) -> Outcome:
    rng = np.random.default_rng(7)
    A, B, K = mpc_feedback(1.5, 0.1, MPCSettings(T1=1.5, T2=1.5))  # not lesson 04's loop
    cases = [(A, B, K)]
    for n, m in ((3, 1), (5, 2)):
        cases.append((rng.normal(scale=0.7, size=(n, n)), rng.normal(size=(n, m)),
                      rng.normal(scale=0.5, size=(m, n))))
    for A_, B_, K_ in cases:
        out, bad = call(answer, "closed_loop_poles", A_.copy(), B_.copy(), K_.copy())
        if bad:
            return bad
        p, bad = as_array(out, "the poles", complex_ok=True)
        if bad:
            return bad
        assert p is not None
        p = p.ravel()
        n, m = B_.shape
        msg = (f"the poles of the {n}-state, {m}-input case are not those of the loop with "
               f"the move applied one period late.")
        if p.size == n:
            if match_sets(p, np.linalg.eigvals(A_ - B_ @ K_)) <= 1e-8:
                return wrong(msg, "no_delay")
            return wrong(f"{p.size} poles for a loop that also remembers {m} move(s).",
                         "count")
        if p.size not in (n + m, 2 * n):
            return wrong(f"{p.size} poles; the delayed loop has {n + m}.", "count")
        size = p.size

        def eig(M: FloatArray, size: int = size) -> NDArray[Any]:
            return _with_zeros(np.linalg.eigvals(M), size)

        want = eig(_delayed_loop(A_, B_, K_))
        if match_sets(p, want) <= 1e-7:
            continue
        if match_sets(p, eig(_delayed_loop(A_, B_, K_, +1.0))) <= 1e-7:
            return wrong(msg, "sign")
        if match_sets(p, _with_zeros(np.linalg.eigvals(A_), size)) <= 1e-7:
            return wrong(msg, "open_loop")
        if match_sets(p, np.abs(want)) <= 1e-7:
            return wrong(msg, "magnitudes")
        return wrong(msg, "wrong_poles")
    return right("the poles match the eigenvalues of the delayed loop in the state "
                 "(x_k, u_k) for the MPC loop at 1.5 m/s and two random systems "
                 "(3 states / 1 input, 5 states / 2 inputs).")


# --------------------------------------------------------------------------------------
# Exercises: Lyapunov equations, continuous and discrete
# --------------------------------------------------------------------------------------
def _residuals(A: FloatArray, P: FloatArray, Q: FloatArray) -> dict[str, float]:
    return {
        "continuous": float(np.max(np.abs(A.T @ P + P @ A + Q))),
        "continuous_T": float(np.max(np.abs(A @ P + P @ A.T + Q))),
        "continuous_negQ": float(np.max(np.abs(A.T @ P + P @ A - Q))),
        "discrete": float(np.max(np.abs(A.T @ P @ A - P + Q))),
        "discrete_T": float(np.max(np.abs(A @ P @ A.T - P + Q))),
        "discrete_negQ": float(np.max(np.abs(A.T @ P @ A - P - Q))),
    }


def _check_lyapunov(answer: Any, name: str, discrete: bool,
                    cases: list[tuple[FloatArray, FloatArray, bool | None]]) -> Outcome:
    """Run the cases (A, Q, stable); stable is None for a marginally stable A (eigenvalues
    on the boundary), for which None is the only right answer."""
    kind, other = ("discrete", "continuous") if discrete else ("continuous", "discrete")
    for A, Q, stable in cases:
        n = A.shape[0]
        out, bad = call(answer, name, A.copy(), Q.copy())
        if stable is None:
            where = "of modulus 1" if discrete else "with zero real part"
            eigs = np.round(np.linalg.eigvals(A), 3) + 0.0
            if bad and bad.mistake == "raised":
                return wrong(f"for a marginally stable A (eigenvalues {eigs}, some {where}) "
                             f"your function raised instead of returning None: "
                             f"{bad.message}", "marginal_accepted")
            if bad:
                return bad
            if out is not None:
                return wrong(f"for a marginally stable A (eigenvalues {eigs}, some {where}) "
                             f"your function returned a matrix instead of None.",
                             "marginal_accepted")
            continue
        if bad:
            return bad
        if not stable:
            if out is not None:
                return wrong(f"for an unstable A (eigenvalues "
                             f"{np.round(np.linalg.eigvals(A), 3)}) your function returned "
                             f"a matrix instead of None.", "unstable_accepted")
            continue
        if out is None:
            return wrong(f"{name} returned None for a stable {n} x {n} A.", "none_for_stable")
        P, bad = as_array(out, "P", (n, n))
        if bad:
            return bad
        assert P is not None
        scale = 1.0 + float(np.max(np.abs(Q))) + float(np.max(np.abs(P)))
        res = _residuals(A, P, Q)
        tol = 1e-7 * scale
        if res[kind] > tol:
            msg = (f"the {kind} Lyapunov equation is not satisfied for a {n} x {n} case "
                   f"(largest residual entry {res[kind]:.3g}).")
            if res[kind + "_T"] <= tol:
                return wrong(msg, "transposed")
            if res[kind + "_negQ"] <= tol:
                return wrong(msg, "q_sign")
            if res[other] <= tol or res[other + "_T"] <= tol:
                return wrong(msg, f"{other}_form")
            return wrong(msg, "residual")
        if float(np.max(np.abs(P - P.T))) > tol:
            return wrong("P solves the equation but is not symmetric.", "residual")
        eig = np.linalg.eigvalsh(0.5 * (P + P.T))
        if eig.min() <= 0:
            return wrong(f"P is not positive definite (smallest eigenvalue {eig.min():.3g}).",
                         "q_sign")
    return right(f"the {kind} Lyapunov equation holds with P > 0 for every stable case "
                 f"(residual and eigenvalues of P checked), and None is returned for the "
                 f"unstable one and for a marginally stable one.")


_LYAP_MISTAKES_COMMON = {
    "transposed": (
        "Your P solves the equation with A and A^T swapped. Solvers write the equation in "
        "their own convention: read which side of X the solver puts A on.",
        "Compare the solver's documented equation term by term with the one you need; "
        "passing the transpose of A swaps the two sides."),
    "q_sign": (
        "Your P solves the equation with +Q where -Q belongs (or is not positive "
        "definite): then V = x^T P x *grows* along the loop.",
        "With Q > 0 and a stable A, the P you want is positive definite: check "
        "np.linalg.eigvalsh(P) and the sign of Q in the solver's equation."),
    "unstable_accepted": (
        "For an unstable A the equation may still have a solution, but it is not "
        "positive definite: it certifies nothing. Your function must say so (return None).",
        "Test stability first (the eigenvalues of A), or test P > 0 afterwards."),
    "marginal_accepted": (
        "An eigenvalue on the stability boundary (real part 0 for x' = A x, modulus 1 for "
        "x_{k+1} = A x_k) is only marginally stable: its mode never decays, so no V = "
        "x^T P x can decrease by x^T Q x, and the Lyapunov equation is singular there. "
        "Stable means strictly inside the region.",
        "Try your function on the matrices the page prints: A_open (continuous, "
        "eigenvalues 0) and the section-2 A (discrete, eigenvalues 1). Your stability "
        "test lets the boundary through."),
    "none_for_stable": (
        "A stable A always has a Lyapunov matrix for Q > 0; your stability test rejects a "
        "stable A.",
        "Check the stability condition for this kind of system: left half plane for "
        "x' = A x, inside the unit circle for x_{k+1} = A x_k."),
    "residual": (
        "P does not solve the equation. Compute the residual yourself (the left-hand side "
        "with your P) and see how large it is.",
        "Write the equation with your A and Q and hand it to the solver in its own "
        "convention."),
}


@exercise(
    "lyapunov_matrix", lesson=7,
    title="P > 0 with A^T P + P A + Q = 0 (control.lyap), or None if A is not stable",
    hints=("For x' = A x and V = x^T P x, V' = x^T (A^T P + P A) x; asking V' = -x^T Q x "
           "gives a linear equation in P.",
           "control.lyap solves one form of this equation; read its docstring to see which "
           "side A multiplies X on.",
           "Return None when some eigenvalue of A has a real part >= 0; otherwise solve and "
           "return P."),
    mistakes={**_LYAP_MISTAKES_COMMON,
              "discrete_form": ("Your P solves the discrete equation A^T P A - P + Q = 0; "
                                "this exercise is about the continuous loop x' = A x.",
                                "control.lyap is the continuous solver, control.dlyap the "
                                "discrete one.")},
)
def _check_lyapunov_matrix(answer: Any, **_: Any) -> Outcome:
    cases = [(los_error_dynamics(), np.eye(4), True),
             (_random_stable(3, 11, False), _spd(3, 12), True),
             (_random_stable(5, 13, False), _spd(5, 14), True),
             (np.array([[0.4, 1.0], [0.0, -1.0]]), np.eye(2), False),
             # the page's A_open: eigenvalues 0, 0, -1, -1 (exactly: Delta = inf)
             (los_error_dynamics(Delta=math.inf), np.eye(4), None)]
    return _check_lyapunov(answer, "lyapunov_matrix", False, cases)


@exercise(
    "discrete_lyapunov_matrix", lesson=7,
    title="P > 0 with A^T P A - P + Q = 0 (control.dlyap), or None if A is not stable",
    hints=("For x_{k+1} = A x_k and V = x^T P x, V(x_{k+1}) - V(x_k) = x^T (A^T P A - P) x; "
           "ask it to equal -x^T Q x.",
           "control.dlyap solves one form of this equation; read its docstring to see "
           "where A and its transpose go.",
           "Return None when some eigenvalue of A has modulus >= 1; otherwise solve and "
           "return P."),
    mistakes={**_LYAP_MISTAKES_COMMON,
              "continuous_form": ("Your P solves the continuous equation A^T P + P A + Q "
                                  "= 0; this loop is discrete, x_{k+1} = A x_k.",
                                  "control.dlyap is the discrete solver.")},
)
def _check_discrete_lyapunov_matrix(answer: Any, **_: Any) -> Outcome:
    A, B, K = mpc_feedback()
    cases = [(A - B @ K, np.eye(4), True),
             (_random_stable(3, 21, True), _spd(3, 22), True),
             (cascade_closed_loop(), np.eye(5), True),
             (np.array([[1.2, 0.5], [0.0, 0.3]]), np.eye(2), False),
             # the open loop (34) of section 2: eigenvalues 1, 1, 0.9, 0.9 (exactly)
             (A, np.eye(4), None)]
    return _check_lyapunov(answer, "discrete_lyapunov_matrix", True, cases)


def los_error_dynamics(u_rd: float = 1.0, T1: float = 1.0, T2: float = 1.0,
                       Delta: float = 10.0) -> FloatArray:
    """The error model (32) linearised at zero angles (k_y = k_z = 1) in continuous time,
    closed by the linearised LOS law psi_ed = -y_e/Delta, theta_ed = z_e/Delta:
    x = [y_e, z_e, theta_e, psi_e], x' = A x. ``Delta = math.inf`` leaves the loop open
    (no guidance feedback: eigenvalues 0, 0, -1/T1, -1/T2)."""
    return np.array([[0.0, 0.0, 0.0, u_rd],
                     [0.0, 0.0, -u_rd, 0.0],
                     [0.0, 1.0 / (T1 * Delta), -1.0 / T1, 0.0],
                     [-1.0 / (T2 * Delta), 0.0, 0.0, -1.0 / T2]])


# --------------------------------------------------------------------------------------
# Exercise: the loop transfer of the root locus in k8
# --------------------------------------------------------------------------------------
_K_GRID = (0.05, 0.3, 1.0, 3.0, 10.0, 30.0)


def _affine_in_k8(g: ControllerGains) -> tuple[FloatArray, FloatArray]:
    """(A0, dA) with pitch_loop_jacobian(k8 = k) = A0 + k dA (exact: the law is affine in k8)."""
    A1 = pitch_loop_jacobian(replace(g, k8=1.0))
    A2 = pitch_loop_jacobian(replace(g, k8=2.0))
    return 2.0 * A1 - A2, A2 - A1


def _closed_poles(L: Any, k: float) -> NDArray[Any]:
    return np.asarray(control.poles(control.feedback(L, k)))


@exercise(
    "pitch_loop_transfer", lesson=7,
    title="the loop transfer L(s) of the pitch loop whose root locus in k8 gives its poles",
    hints=("A root locus draws the roots of 1 + k L(s) = 0 as k grows from 0. You need an "
           "L(s) that does not contain k8 and whose locus at k = k8 gives the poles of the "
           "pitch loop.",
           "The law (51) is affine in k8: the Jacobian at gain k is A0 + k dA. Compute dA "
           "from two Jacobians and look at its rank.",
           "Steps: factor the rank-one dA into a column times a row (its only non-zero "
           "row, or an SVD), with the minus sign of negative feedback; use A0 as the "
           "system matrix and the column and row as input and output matrices; check "
           "control.poles of your L against the eigenvalues of A0."),
    mistakes={
        "not_lti": ("Return a python-control system (control.ss or control.tf), so that "
                    "control.feedback and control.root_locus can use it.",),
        "positive_feedback": (
            "Your locus is that of 1 - k L(s): the sign of the loop is flipped. "
            "control.feedback and root_locus assume negative feedback.",
            "If A(k) = A0 + k dA and you write dA = -B C, the minus sign belongs to the "
            "feedback, not to B or C."),
        "nominal_included": (
            "The open-loop poles of your L are those of the pitch loop *with* the paper's "
            "k8: the locus then starts from the closed loop and adds k8 twice.",
            "The open loop of a root locus in k8 is the loop with k8 = 0. The law does not "
            "accept k8 = 0, but the Jacobian is affine in k8: extrapolate."),
        "open_loop_poles": (
            "The poles of your L (k -> 0) are not those of the pitch loop with k8 = 0.",
            "Check control.poles(L) against the eigenvalues of A0 = A(k) - k dA."),
        "loop_gain": (
            "Your L starts from the right open-loop poles but the closed-loop poles drift "
            "from the Jacobian's as k grows: the input or output vector of L is scaled or "
            "wrong.",
            "B C must equal -dA exactly (rank one): compare B @ C with the change of the "
            "Jacobian per unit of k8."),
    },
)
def _check_pitch_loop_transfer(answer: Any, **_: Any) -> Outcome:
    paper = ControllerGains()
    for g in (paper, replace(paper, c2=0.8, k6=0.4), replace(paper, k7=0.5, c2=0.5)):
        L, bad = call(answer, "pitch_loop_transfer", g)
        if bad:
            return bad
        if not isinstance(L, control.LTI) or L.ninputs != 1 or L.noutputs != 1:
            return wrong(f"pitch_loop_transfer returned {type(L).__name__}, not a SISO "
                         f"python-control system.", "not_lti")
        A0, dA = _affine_in_k8(g)
        label = f"(c2={g.c2}, k6={g.k6}, k7={g.k7})"
        try:
            got = {k: _closed_poles(L, k) for k in _K_GRID}
            flipped = {k: _closed_poles(L, -k) for k in _K_GRID}
            open_p = np.asarray(control.poles(L))
        except Exception as exc:  # a malformed system
            return wrong(f"control.feedback failed on your system: {exc}", "not_lti")
        want = {k: np.linalg.eigvals(A0 + k * dA) for k in _K_GRID}
        if all(match_sets(got[k], want[k]) <= 1e-5 for k in _K_GRID):
            continue
        msg = f"for gains {label} the roots of 1 + k L(s) are not the pitch loop's poles."
        if all(match_sets(flipped[k], want[k]) <= 1e-5 for k in _K_GRID):
            return wrong(msg, "positive_feedback")
        nominal = np.linalg.eigvals(A0 + g.k8 * dA)
        if match_sets(open_p, nominal) <= 1e-5:
            return wrong(msg, "nominal_included")
        if match_sets(open_p, np.linalg.eigvals(A0)) > 1e-5:
            return wrong(msg, "open_loop_poles")
        return wrong(msg, "loop_gain")
    return right("the roots of 1 + k L(s) equal the eigenvalues of the pitch loop's Jacobian "
                 f"at k8 = {', '.join(f'{k:g}' for k in _K_GRID)}, for three gain sets.")


# --------------------------------------------------------------------------------------
# Exercise: margins of the cascade broken at theta_ed
# --------------------------------------------------------------------------------------
@lru_cache(maxsize=1)
def _margin_cases() -> tuple[tuple[Any, FloatArray], ...]:
    _, _, K = mpc_feedback()
    Kv = K[0:1, [1, 2]]
    _, G = vertical_channel()
    _, G2 = vertical_channel(replace(ControllerGains(), c2=0.6, k6=0.3))
    return ((G, Kv), (G, 1.8 * Kv), (G2, Kv))


@exercise(
    "cascade_margins", lesson=7,
    title="gain and phase margins of the cascade broken at theta_ed",
    hints=("Break the loop at the command theta_ed: follow the signal from theta_ed through "
           "the inner loop G to (z_e, theta_e) and through the MPC row back to theta_ed. "
           "The product of what you pass through, with the convention 1 + L, is the loop "
           "transfer L.",
           "The MPC closes theta_ed = -K_v [z_e, theta_e]; stability_margins assumes "
           "negative feedback of L. G has two outputs, K_v two columns.",
           "Steps: one SISO system from G and K_v (the MPC row weighs both outputs of G "
           "into one signal); its margins from python-control's margin routine or your own "
           "frequency sweep; return the gain margin as a factor and the phase margin in "
           "degrees."),
    mistakes={
        "sign": ("Your margins are those of -L: the minus of the MPC law theta_ed = -K_v y "
                 "is the negative feedback that stability_margins already assumes.",
                 "Do not put the minus sign into L."),
        "decibels": ("The gain margin is a factor here, not decibels.",
                     "Return gm as stability_margins gives it; 20 log10(gm) is only for "
                     "display."),
        "radians": ("Return the phase margin in degrees, as stability_margins gives it.",),
        "one_output": ("Your loop uses only one of the two measured errors; the MPC feeds "
                       "back both z_e and theta_e.",
                       "L must add the two paths: K_v[0] times G's z_e output plus K_v[1] "
                       "times its theta_e output."),
        "swapped": ("Return (gain margin, phase margin), in that order.",),
        "pm_crossing": (
            "Where |L| crosses 0 dB more than once, each crossing has its own phase "
            "margin, and the loop is only as robust as the worst of them: the phase "
            "margin is the smallest over all the crossings (the one nearest -1 on the "
            "Nyquist plot), not the first or the largest.",
            "Mark every 0 dB crossing on the Bode figure and read the phase above -180 "
            "deg at each. stability_margins(..., returnall=True) lists them all in "
            "frequency order; its default answer already makes the choice."),
        "wrong_margins": ("Your margins differ from a frequency sweep of the loop broken at "
                          "theta_ed.",
                          "Draw control.bode_plot(L, margins=True) of your L and compare "
                          "with the figure of the lesson."),
    },
)
def _check_cascade_margins(answer: Any, **_: Any) -> Outcome:
    for i, (G, Kv) in enumerate(_margin_cases()):
        out, bad = call(answer, "cascade_margins", G, Kv.copy())
        if bad:
            return bad
        pair, bad = as_pair(out, "(gain margin, phase margin)")
        if bad:
            return bad
        assert pair is not None
        try:
            gm, pm = float(pair[0]), float(pair[1])
        except (TypeError, ValueError):
            return wrong("the margins are not numbers.", "not_numeric")
        if math.isnan(gm) or math.isnan(pm):
            return wrong("a margin is NaN.", "nan")
        gm_ref, pm_ref = sweep_margins(G, Kv)[:2]

        def close(a: float, b: float, tol: float = 0.01) -> bool:
            if math.isinf(a) or math.isinf(b):
                return a == b
            return abs(a - b) <= tol * (1.0 + abs(b))

        if close(gm, gm_ref) and close(pm, pm_ref):
            continue
        msg = (f"case {i + 1}: (gm, pm) = ({gm:.4g}, {pm:.4g}) differs from a frequency "
               f"sweep of the loop.")
        if close(gm, pm_ref) and close(pm, gm_ref):
            return wrong(msg, "swapped")
        if close(gm, 20 * math.log10(gm_ref)) and close(pm, pm_ref):
            return wrong(msg, "decibels")
        if close(gm, gm_ref) and close(pm, math.radians(pm_ref)):
            return wrong(msg, "radians")
        pm_all = [p for p, _ in _sweep_crossings(G, Kv)[1]]
        if close(gm, gm_ref) and any(close(pm, p) for p in pm_all if not close(p, pm_ref)):
            return wrong(msg + f" |L| crosses 0 dB {len(pm_all)} times; your phase margin "
                         f"is that of a crossing other than the deciding one.",
                         "pm_crossing")
        gm_n, pm_n = sweep_margins(G, -Kv)[:2]
        if close(gm, gm_n) and close(pm, pm_n):
            return wrong(msg, "sign")
        for j in range(2):
            Kj = np.zeros_like(Kv)
            Kj[0, j] = Kv[0, j]
            gm_j, pm_j = sweep_margins(G, Kj)[:2]
            if close(gm, gm_j) and close(pm, pm_j):
                return wrong(msg, "one_output")
        return wrong(msg, "wrong_margins")
    return right("gain and phase margins agree within 1 % with a direct frequency sweep of "
                 "K_v G(e^{jwT}) for three loops (the paper's, a 1.8x MPC gain, other ADSMC "
                 "gains).")


# --------------------------------------------------------------------------------------
# Exercise: a quadratic Lyapunov function by semidefinite programming
# --------------------------------------------------------------------------------------
#: stable both as x' = A x and as x_{k+1} = A x_k (eigenvalues -0.3, -0.5, -0.7)
_HURWITZ_SCHUR = np.array([[-0.3, 0.4, 0.1], [0.0, -0.5, 0.3], [0.0, 0.0, -0.7]])


@exercise(
    "lyapunov_sdp", lesson=7,
    title="find P > 0 with A^T P A - P < 0 as a semidefinite program in cvxpy",
    hints=("The unknown is a symmetric matrix P; the conditions P > 0 and A^T P A - P < 0 "
           "are linear matrix inequalities, which cvxpy writes with >> and <<.",
           "A solver only knows non-strict inequalities. P >> 0 and A^T P A - P << 0 are "
           "both met by P = 0: put a margin into each (for example P >> I).",
           "Steps: a symmetric matrix variable; the two inequalities, each with a margin; "
           "any objective (a feasibility problem); solve; return the value only if the "
           "solver reports success, else None."),
    mistakes={
        "not_symmetric": ("A quadratic form x^T P x only sees the symmetric part of P, and "
                          "the eigenvalue tests need a symmetric matrix.",
                          "Declare the variable symmetric (cvxpy has an option for it)."),
        "trivial": ("P = 0 meets the non-strict inequalities P >= 0 and A^T P A - P <= 0 "
                    "but certifies nothing.",
                    "Ask for strict inequalities with a margin: P >> I (P can be scaled "
                    "freely, so this costs nothing) and A^T P A - P << -eps I."),
        "transposed": ("Your P satisfies the inequality with A and A^T swapped: it is a "
                       "Lyapunov matrix of x_{k+1} = A^T x_k, not of your loop.",
                       "V(x_{k+1}) = x^T A^T P A x: where does the transpose go?"),
        "continuous_form": ("Your P satisfies A^T P + P A < 0, the continuous-time "
                            "condition; this loop is discrete, x_{k+1} = A x_k.",
                            "The discrete condition compares V(A x) with V(x)."),
        "none_for_stable": ("Your program is infeasible for a stable A: some inequality "
                            "points the wrong way.",
                            "V must decrease: A^T P A - P is negative definite, P is "
                            "positive definite."),
        "unstable_accepted": ("For an unstable A no P can exist; a matrix returned anyway "
                              "means the status of the solve was not checked.",
                              "Return P.value only when the problem status is optimal."),
        "not_decreasing": ("P > 0, but V = x^T P x does not decrease along the loop: "
                           "A^T P A - P has a non-negative eigenvalue.",
                           "Put the decrease condition into the constraints with a margin."),
    },
)
def _check_lyapunov_sdp(answer: Any, **_: Any) -> Outcome:
    cases = [(cascade_closed_loop(), True), (_random_stable(3, 31, True), True),
             (_random_stable(4, 32, True), True), (np.array([[1.05, 0.3], [0.0, 0.5]]), False)]
    for A, stable in cases:
        n = A.shape[0]
        out, bad = call(answer, "lyapunov_sdp", A.copy())
        if bad:
            return bad
        if not stable:
            if out is not None:
                return wrong("for an unstable A your function returned a matrix.",
                             "unstable_accepted")
            continue
        if out is None:
            msg = f"lyapunov_sdp returned None for a stable {n} x {n} A."
            probe_p, bad = call(answer, "lyapunov_sdp", _HURWITZ_SCHUR.copy())
            if not bad and probe_p is not None:
                Pp = np.asarray(probe_p, dtype=float)
                H = _HURWITZ_SCHUR
                if Pp.shape == H.shape and np.linalg.eigvalsh(
                        0.5 * (H.T @ Pp + Pp @ H + (H.T @ Pp + Pp @ H).T)).max() < 0:
                    return wrong(msg + " It does return a matrix for a loop that is also "
                                 "stable in continuous time.", "continuous_form")
            return wrong(msg, "none_for_stable")
        P, bad = as_array(out, "P", (n, n))
        if bad:
            return bad
        assert P is not None
        size = float(np.max(np.abs(P)))
        if size < 1e-6:
            return wrong("P is (numerically) zero.", "trivial")
        if float(np.max(np.abs(P - P.T))) > 1e-6 * size:
            return wrong("P is not symmetric.", "not_symmetric")
        Ps = 0.5 * (P + P.T)
        tol = 1e-7 * size
        eig_p = np.linalg.eigvalsh(Ps)
        dec = np.linalg.eigvalsh(A.T @ Ps @ A - Ps).max()
        if eig_p.min() > tol and dec < -tol:
            continue
        if eig_p.min() > tol and np.linalg.eigvalsh(A @ Ps @ A.T - Ps).max() < -tol:
            return wrong("A^T P A - P is not negative definite.", "transposed")
        if eig_p.min() > tol and np.linalg.eigvalsh(A.T @ Ps + Ps @ A).max() < -tol:
            return wrong("A^T P A - P is not negative definite.", "continuous_form")
        if eig_p.min() <= tol and abs(eig_p).max() < 1e-4 * max(size, 1.0) + 1e-6:
            return wrong("P is (numerically) zero.", "trivial")
        if eig_p.min() <= tol:
            return wrong(f"P is not positive definite (smallest eigenvalue "
                         f"{eig_p.min():.3g}).", "trivial")
        return wrong(f"the largest eigenvalue of A^T P A - P is {dec:.3g} >= 0.",
                     "not_decreasing")
    return right("P is symmetric, P > 0 and A^T P A - P < 0 (checked through eigenvalues) "
                 "for the linearised cascade and two random stable loops; None for an "
                 "unstable one.")
