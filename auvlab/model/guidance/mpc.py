"""LTV-MPC guidance law, Sec. 4.2 of the paper, eqs. (31)-(43).

The dynamic controllers are modelled as first-order lags of the desired approach angles
(31); with the error kinematics (24) this gives the error model (32), discretised with
sample time T into the linear time-varying model (34),

    x_{k+1} = A_k x_k + B_k u_k,   x = [y_e, z_e, theta_e, psi_e],  u = [theta_ed, psi_ed],

whose A_k depends on the current (theta_e, psi_e) through k_y and k_z. Stacking Np
predictions gives Y = Psi x + Theta U (35); the cost (41) with the boundary-layer weights
(42) becomes the QP (43) in U = [u_k, ..., u_{k+Nc-1}] (2 Nc values, ordered
theta_ed_0, psi_ed_0, theta_ed_1, psi_ed_1, ...).

Constraints: the box (36)-(37) bounds every move, and the stability conditions (40) only
fix the sign of the *first* move's theta_ed and psi_ed. Both are therefore bounds on U
([`move_bounds()`][auvlab.model.guidance.mpc.move_bounds]) and (43) is a strictly convex
box-constrained QP.

The QP is built once per step with numpy as the lesson derives it
([`model_matrices()`][auvlab.model.guidance.mpc.model_matrices],
[`prediction_matrices()`][auvlab.model.guidance.mpc.prediction_matrices],
[`weight_matrices()`][auvlab.model.guidance.mpc.weight_matrices],
[`qp_matrices()`][auvlab.model.guidance.mpc.qp_matrices],
[`move_bounds()`][auvlab.model.guidance.mpc.move_bounds], collected by
[`build_qp()`][auvlab.model.guidance.mpc.build_qp]) and solved by one of two exact back ends:

* ``backend="daqp"`` (default): the maintained DAQP dual active-set solver
  ([`auvlab.model.guidance.qp.solve_box_qp()`][auvlab.model.guidance.qp.solve_box_qp]);
* ``backend="cvxpy"``: the readable reference
  ([`auvlab.model.guidance.qp.CvxpyBoxQP`][auvlab.model.guidance.qp.CvxpyBoxQP]).

Both solve the whole (43) in U. Because A_k couples z_e only to theta_e and y_e only to
psi_e, and Q, R are diagonal, E has no theta/psi cross terms: (43) is two independent
Nc-variable QPs side by side, which is how the C core (``fmu/closed_loop.c``, the fast
path behind ``--engine c`` and the FMU) builds and solves it. The minimiser is the same.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from auvlab.errors import ParameterError, SolverError
from auvlab.model.control.sliding import sign
from auvlab.model.guidance.command import GuidanceCommand
from auvlab.model.guidance.qp import CvxpyBoxQP, QPResult, solve_box_qp
from auvlab.settings.scenario import MPCSettings

__all__ = [
    "KINEMATIC_SWITCH",
    "coupling_gains",
    "model_matrices",
    "prediction_matrices",
    "weight_matrices",
    "stacked_weights",
    "qp_matrices",
    "move_bounds",
    "QPData",
    "build_qp",
    "unconstrained_solution",
    "unconstrained_feedback_gain",
    "MPCGuidance",
]

logger = logging.getLogger("auvlab.model.guidance.mpc")

#: |angle| at or below which sin(a)/a is replaced (paper, text below (32)).
KINEMATIC_SWITCH = math.pi / 12


# --------------------------------------------------------------------------------------
# Model (32)-(34)
# --------------------------------------------------------------------------------------
def coupling_gains(theta_e: float, psi_e: float) -> tuple[float, float]:
    """(k_y, k_z) of (32): k_y = sin(psi_e)/psi_e cos(theta_e), k_z = sin(theta_e)/theta_e.

    As the paper sets below (32), k_y = cos(theta_e) when |psi_e| <= pi/12 and k_z = 1
    when |theta_e| <= pi/12 (this also removes the 0/0 at zero; note the small jump of
    1 - sinc(pi/12) = 1.1 % at the switch, which is the paper's choice).
    """
    k_y = math.cos(theta_e)
    if abs(psi_e) > KINEMATIC_SWITCH:
        k_y *= math.sin(psi_e) / psi_e
    k_z = 1.0 if abs(theta_e) <= KINEMATIC_SWITCH else math.sin(theta_e) / theta_e
    return k_y, k_z


def model_matrices(theta_e: float, psi_e: float, u_rd: float, T: float, T1: float,
                   T2: float) -> tuple[np.ndarray, np.ndarray]:
    """(A_k, B_k) of the discretised error model (34) at the current (theta_e, psi_e).

    A_k = [[1, 0, 0, T u_rd k_y], [0, 1, -T u_rd k_z, 0], [0, 0, 1 - T/T1, 0],
    [0, 0, 0, 1 - T/T2]], B_k = [[0, 0], [0, 0], [T/T1, 0], [0, T/T2]] (forward Euler of
    (32) with the disturbances d_y, d_z dropped); C_k = I_4.
    """
    k_y, k_z = coupling_gains(theta_e, psi_e)
    A = np.eye(4)
    A[0, 3] = T * u_rd * k_y
    A[1, 2] = -T * u_rd * k_z
    A[2, 2] = 1.0 - T / T1
    A[3, 3] = 1.0 - T / T2
    B = np.zeros((4, 2))
    B[2, 0] = T / T1
    B[3, 1] = T / T2
    return A, B


def prediction_matrices(A: np.ndarray, B: np.ndarray, Np: int, Nc: int,
                        hold_last_move: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """(Psi, Theta) of the prediction Y = Psi x_k + Theta U (35), with C_k = I.

    Psi stacks A, A^2, ..., A^Np. Block (i, j) of Theta (prediction step i = 1..Np, move
    j = 0..Nc-1) is A^{i-1-j} B for j < min(i, Nc) and zero otherwise: the paper's moves
    after the control horizon are zero (its last block row ends in A^{Np-Nc} B).

    With ``hold_last_move=True`` the last move u_{k+Nc-1} is instead held until the end of
    the prediction horizon, so block (i, Nc-1) becomes sum_{m=Nc-1}^{i-1} A^{i-1-m} B.
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    if not (1 <= Nc <= Np):
        raise ParameterError("Nc", Nc, f"an integer in [1, Np = {Np}]")
    nx, nu = B.shape
    powers = [np.eye(nx)]
    for _ in range(Np):
        powers.append(A @ powers[-1])
    Psi = np.vstack(powers[1:])
    Theta = np.zeros((Np * nx, Nc * nu))
    for i in range(1, Np + 1):
        rows = slice((i - 1) * nx, i * nx)
        for j in range(min(i, Nc)):
            Theta[rows, j * nu:(j + 1) * nu] = powers[i - 1 - j] @ B
        if hold_last_move and i > Nc:
            j = Nc - 1
            block = sum(powers[i - 1 - m] @ B for m in range(j, i))
            Theta[rows, j * nu:(j + 1) * nu] = block
    return Psi, Theta


# --------------------------------------------------------------------------------------
# Cost (41)-(42) and constraints (36)-(40)
# --------------------------------------------------------------------------------------
def weight_matrices(settings: MPCSettings, y_e: float, z_e: float,
                    ) -> tuple[np.ndarray, np.ndarray]:
    """(Q, R) of (41) with the boundary-layer weights (42).

    Q11 = Q_max if |y_e| >= Delta_L else Q_min; Q22 likewise with z_e;
    Q = diag(Q11, Q22, Q33, Q44), R = diag(R11, R22).
    """
    s = settings
    q11 = s.Q_max if abs(y_e) >= s.Delta_L else s.Q_min
    q22 = s.Q_max if abs(z_e) >= s.Delta_L else s.Q_min
    return np.diag([q11, q22, s.Q33, s.Q44]), np.diag([s.R11, s.R22])


def stacked_weights(Q: np.ndarray, R: np.ndarray, Np: int, Nc: int,
                    ) -> tuple[np.ndarray, np.ndarray]:
    """(Qbar, Rbar) = (I_Np kron Q, I_Nc kron R) of (41)."""
    return np.kron(np.eye(Np), Q), np.kron(np.eye(Nc), R)


def qp_matrices(Psi: np.ndarray, Theta: np.ndarray, Qbar: np.ndarray, Rbar: np.ndarray,
                x: Sequence[float] | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(E, F) of (43): E = Theta^T Qbar Theta + Rbar, F = Theta^T Qbar Psi x.

    J = (Psi x)^T Qbar Psi x + U^T E U + 2 U^T F, and the first term does not depend on U.
    """
    TQ = Theta.T @ Qbar
    E = TQ @ Theta + Rbar
    E = 0.5 * (E + E.T)
    F = TQ @ (Psi @ np.asarray(x, dtype=float))
    return E, F


def move_bounds(settings: MPCSettings, y_e: float, z_e: float,
                ) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) on U from the box (36)-(37) and the stability conditions (40).

    Every move: -theta_ed_max <= theta_ed <= theta_ed_max, -psi_ed_max <= psi_ed <=
    psi_ed_max. Conditions (40) concern only the first move u_k (C_theta, C_psi pick it
    out): k_theta = -sgn(z_e) theta_ed <= 0 and k_psi = sgn(y_e) psi_ed <= 0, i.e.

        z_e > 0: theta_ed >= 0    z_e < 0: theta_ed <= 0
        y_e > 0: psi_ed  <= 0     y_e < 0: psi_ed  >= 0

    and no constraint when the error is exactly 0 (sgn(0) = 0). Zero always stays in the
    box, so the QP is always feasible.
    """
    s = settings
    lo = np.tile([-s.theta_ed_max, -s.psi_ed_max], s.Nc)
    hi = np.tile([s.theta_ed_max, s.psi_ed_max], s.Nc)
    if s.stability_constraints:
        st, sp = sign(z_e), sign(y_e)
        if st > 0:
            lo[0] = 0.0
        elif st < 0:
            hi[0] = 0.0
        if sp > 0:
            hi[1] = 0.0
        elif sp < 0:
            lo[1] = 0.0
    return lo, hi


@dataclass(frozen=True)
class QPData:
    """The QP (43) of one step: minimise U^T E U + 2 F^T U, lo <= U <= hi."""

    E: np.ndarray
    F: np.ndarray
    lo: np.ndarray
    hi: np.ndarray


def build_qp(settings: MPCSettings, u_rd: float, T: float, y_e: float, z_e: float,
             theta_e: float, psi_e: float) -> QPData:
    """Reference construction of (43) from (34), (35), (41), (42), (36)-(40) with numpy."""
    s = settings
    A, B = model_matrices(theta_e, psi_e, u_rd, T, s.T1, s.T2)
    Psi, Theta = prediction_matrices(A, B, s.Np, s.Nc, s.hold_last_move)
    Q, R = weight_matrices(s, y_e, z_e)
    Qbar, Rbar = stacked_weights(Q, R, s.Np, s.Nc)
    E, F = qp_matrices(Psi, Theta, Qbar, Rbar, [y_e, z_e, theta_e, psi_e])
    lo, hi = move_bounds(s, y_e, z_e)
    return QPData(E, F, lo, hi)


# --------------------------------------------------------------------------------------
# Analysis helpers
# --------------------------------------------------------------------------------------
def unconstrained_solution(E: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Minimiser of U^T E U + 2 U^T F without constraints: U* = -E^{-1} F."""
    return -np.linalg.solve(np.asarray(E, dtype=float), np.asarray(F, dtype=float))


def unconstrained_feedback_gain(settings: MPCSettings, u_rd: float, T: float,
                                theta_e: float = 0.0, psi_e: float = 0.0,
                                y_e: float = math.inf, z_e: float = math.inf) -> np.ndarray:
    """State-feedback gain K (2 x 4) of the unconstrained MPC: u_k = -K x_k.

    Linearises (34) at (theta_e, psi_e), forms E and Theta^T Qbar Psi, and keeps the first
    move of U* = -E^{-1} Theta^T Qbar Psi x:  K = [I_2 0 ... 0] E^{-1} Theta^T Qbar Psi.
    ``y_e``, ``z_e`` only pick the weights (42) (default: outside the boundary layer,
    Q11 = Q22 = Q_max). With (A, B) = model_matrices(theta_e, psi_e, ...), A - B K is the
    closed loop of the receding-horizon law whose poles a lesson can inspect.
    """
    s = settings
    A, B = model_matrices(theta_e, psi_e, u_rd, T, s.T1, s.T2)
    Psi, Theta = prediction_matrices(A, B, s.Np, s.Nc, s.hold_last_move)
    Q, R = weight_matrices(s, y_e, z_e)
    Qbar, Rbar = stacked_weights(Q, R, s.Np, s.Nc)
    E = Theta.T @ Qbar @ Theta + Rbar
    G = Theta.T @ Qbar @ Psi
    return np.linalg.solve(E, G)[:2, :]


# --------------------------------------------------------------------------------------
# The guidance object
# --------------------------------------------------------------------------------------
class MPCGuidance:
    """Receding-horizon LTV-MPC guidance (31)-(43), sampled every T.

    Each [`command()`][auvlab.model.guidance.mpc.MPCGuidance.command] rebuilds A_k at the measured
    (theta_e, psi_e), the weights (42)
    and bounds (36)-(40) at (y_e, z_e), solves (43) and returns the first move
    (theta_ed, psi_ed) of U.

    Failure handling: if the QP solver raises, returns a non-optimal status or a
    non-finite answer (or the state itself is not finite), a warning is logged on
    ``auvlab.model.guidance.mpc``, the previous command is held (zero before the first
    success), the status is "failed" and `failures` is incremented. A NaN is never
    returned.

    Attributes:
        failures: number of failed steps since construction or
            [`reset()`][auvlab.model.guidance.mpc.MPCGuidance.reset].
        history: the GuidanceCommand of every step (solve time, status, iterations) when
            constructed with ``keep_history=True``; empty otherwise (the simulator records
            the same numbers in its Trajectory, and long sweeps need not grow a list).
        last_solution: the full U of the last successful step (None before one).
        last_qp: the QPResult of the last step (a 1-tuple; empty before one).
    """

    def __init__(self, settings: MPCSettings, u_rd: float, T: float, *,
                 keep_history: bool = False) -> None:
        self.keep_history = keep_history
        if not isinstance(settings, MPCSettings):
            raise ParameterError("settings", settings, "an MPCSettings instance")
        for name, value in (("u_rd", u_rd), ("T", T)):
            ok = isinstance(value, int | float) and not isinstance(value, bool)
            if not ok or not math.isfinite(value) or value <= 0.0:
                raise ParameterError(name, value, "a finite number > 0")
        self.settings = settings
        self.u_rd = float(u_rd)
        self.T = float(T)
        self.backend = settings.backend
        self._cvx: CvxpyBoxQP | None = None
        if self.backend == "cvxpy":
            self._cvx = CvxpyBoxQP(2 * settings.Nc)
        self.reset()

    def reset(self) -> None:
        """Forget the held command, the failure count and the history."""
        self.failures = 0
        self.history: list[GuidanceCommand] = []
        self.last_solution: tuple[float, ...] | None = None
        self.last_qp: tuple[QPResult, ...] = ()
        self._held = (0.0, 0.0)

    # -- solving -------------------------------------------------------------------------
    def _solve_daqp(self, y_e: float, z_e: float, theta_e: float, psi_e: float,
                    ) -> tuple[tuple[float, ...], str, int]:
        qp = build_qp(self.settings, self.u_rd, self.T, y_e, z_e, theta_e, psi_e)
        r = solve_box_qp(qp.E, qp.F, qp.lo, qp.hi)
        self.last_qp = (r,)
        return r.x, r.status, r.iterations

    def _solve_cvxpy(self, y_e: float, z_e: float, theta_e: float, psi_e: float,
                     ) -> tuple[tuple[float, ...], str, int]:
        assert self._cvx is not None
        qp = build_qp(self.settings, self.u_rd, self.T, y_e, z_e, theta_e, psi_e)
        r = self._cvx.solve(qp.E, qp.F, qp.lo, qp.hi)
        self.last_qp = (r,)
        return r.x, r.status, r.iterations

    def solve(self, y_e: float, z_e: float, theta_e: float, psi_e: float,
              ) -> tuple[tuple[float, ...], str, int]:
        """Build and solve (43) once with the configured back end: (U, status, iters).
        Raises whatever the back end raises;
        [`command()`][auvlab.model.guidance.mpc.MPCGuidance.command]
        is the safe wrapper."""
        if not all(math.isfinite(v) for v in (y_e, z_e, theta_e, psi_e)):
            raise SolverError(f"non-finite MPC state {(y_e, z_e, theta_e, psi_e)}")
        if self.backend == "daqp":
            return self._solve_daqp(y_e, z_e, theta_e, psi_e)
        return self._solve_cvxpy(y_e, z_e, theta_e, psi_e)

    def command(self, y_e: float, z_e: float, theta_e: float, psi_e: float,
                ) -> GuidanceCommand:
        """One guidance sample: the first move (theta_ed, psi_ed) of the solution of (43)."""
        t0 = time.perf_counter()
        iterations = 0
        reason = ""
        try:
            U, status, iterations = self.solve(y_e, z_e, theta_e, psi_e)
            ok = status == "optimal" and all(math.isfinite(v) for v in U)
            if not ok:
                reason = f"status {status!r}" if status != "optimal" else "non-finite answer"
        except Exception as exc:  # any solver trouble is handled the same way
            ok = False
            reason = f"{type(exc).__name__}: {exc}"
        elapsed = time.perf_counter() - t0
        if ok:
            theta_ed, psi_ed = float(U[0]), float(U[1])
            self._held = (theta_ed, psi_ed)
            self.last_solution = tuple(float(v) for v in U)
            status = "optimal"
        else:
            self.failures += 1
            theta_ed, psi_ed = self._held
            status = "failed"
            logger.warning("MPC step failed (%s) at state y_e=%g z_e=%g theta_e=%g psi_e=%g; "
                           "holding the previous command (%g, %g); %d failure(s) so far",
                           reason, y_e, z_e, theta_e, psi_e, theta_ed, psi_ed, self.failures)
        k_theta, k_psi = GuidanceCommand.stability_values(y_e, z_e, theta_ed, psi_ed)
        cmd = GuidanceCommand(theta_ed, psi_ed, k_theta, k_psi, solve_time=elapsed,
                              status=status, iterations=int(iterations))
        if self.keep_history:
            self.history.append(cmd)
        return cmd
