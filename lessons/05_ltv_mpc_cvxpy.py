# %% [markdown]
# # Lesson 05 — LTV-MPC as a QP with cvxpy (36)–(43)
#
# **What you will learn**
#
# * how the prediction (35), the cost (41) and the constraints (36)–(40) become the QP
#   (43), $\min_U U^T E U + 2U^T F$ subject to bounds;
# * how to write it in cvxpy once, with `Parameter`s, and re-solve it every step — and
#   how much faster that is than rebuilding the problem;
# * what the stability condition (40) and the boundary layer (42) do to the answer;
# * that the library's fast exact back end gives the same moves.
#
# Two exercises: the prediction matrices, and a QP solution checked by its optimality
# conditions.

# %%
import os
import tempfile
import time
from pathlib import Path

import cvxpy as cp
import matplotlib.pyplot as plt
import numpy as np

from auvlab.exercises import check_prediction_matrices, check_qp_solution
from auvlab.guidance.mpc import (
    MPCGuidance,
    build_qp,
    model_matrices,
    move_bounds,
    prediction_matrices,
    qp_matrices,
    stacked_weights,
    weight_matrices,
)
from auvlab.guidance.qp import solve_box_qp
from auvlab.params import MPCSettings

OUT = Path(os.environ.get("AUVLAB_LESSON_OUTPUT", Path(tempfile.gettempdir()) / "auvlab_lessons"))
OUT.mkdir(parents=True, exist_ok=True)

s = MPCSettings()  # Nc = 3, Np = 6, Q_max = 1, Q_min = 0.02, Q33 = 2, Q44 = 1, R = I
T, u_rd = 0.1, 1.0
print(f"Nc = {s.Nc}, Np = {s.Np}, Q_max = {s.Q_max}, Q_min = {s.Q_min}, "
      f"Q33 = {s.Q33}, Q44 = {s.Q44}, R11 = {s.R11}, R22 = {s.R22}")

# %% [markdown]
# ## 1. Prediction (35)
#
# Stacking $N_p$ steps of (34) from the current state gives
# $Y_{k+1,k} = \Psi x_{k,k} + \Theta U_{k,k}$ with $\Psi = [A; A^2; \dots; A^{N_p}]$ and
# block $(i, j)$ of $\Theta$ equal to $A^{i-1-j}B$ for $j < \min(i, N_c)$, zero
# otherwise: the paper applies **no** move after the control horizon (its last block
# row ends in $A^{N_p-N_c}B$).
#
# ### Exercise 1 — build $\Psi$ and $\Theta$

# %%
def my_prediction_matrices(A, B, Np, Nc):
    """(Psi, Theta) of eq. (35) with C = I."""
    nx, nu = B.shape
    Psi = np.zeros((Np * nx, nx))  # TODO: stack A, A^2, ..., A^Np
    Theta = np.zeros((Np * nx, Nc * nu))  # TODO: the blocks A^(i-1-j) B
    return Psi, Theta


print(check_prediction_matrices(my_prediction_matrices))

# %% [markdown]
# The checker simulates the system step by step and compares. The library's version
# is `auvlab.guidance.mpc.prediction_matrices`.
#
# ## 2. The QP (43) at one state
#
# With $\bar Q = I_{N_p}\otimes Q$, $\bar R = I_{N_c}\otimes R$, the cost (41) becomes
# $U^TEU + 2U^TF + \text{const}$ with $E = \Theta^T\bar Q\Theta + \bar R$ and
# $F = \Theta^T\bar Q\Psi x$. Take a vehicle 1 m to starboard and 1 m above the path,
# nose 0.2 rad up and already turning back towards the path at $\psi_e = -0.6$ rad:

# %%
x = np.array([1.0, -1.0, 0.2, -0.6])  # y_e, z_e, theta_e, psi_e
A, B = model_matrices(x[2], x[3], u_rd, T, s.T1, s.T2)
Psi, Theta = prediction_matrices(A, B, s.Np, s.Nc)
Q, R = weight_matrices(s, x[0], x[1])
Qbar, Rbar = stacked_weights(Q, R, s.Np, s.Nc)
E, F = qp_matrices(Psi, Theta, Qbar, Rbar, x)
lo, hi = move_bounds(s, x[0], x[1])
print("E is", E.shape, ", eigenvalues", np.round(np.linalg.eigvalsh(E), 4))
print("bounds lo =", np.round(lo, 3))
print("       hi =", np.round(hi, 3))

# %% [markdown]
# $U$ is ordered $[\theta_{ed,0}, \psi_{ed,0}, \theta_{ed,1}, \dots]$. The box (36)–(37)
# bounds every move; the stability condition (40) only fixes the *sign of the first
# move*: $k_\theta = -\mathrm{sgn}(z_e)\theta_{ed} \le 0$ and
# $k_\psi = \mathrm{sgn}(y_e)\psi_{ed} \le 0$. With $y_e > 0$ and $z_e < 0$ that is
# $\psi_{ed,0} \le 0$ and $\theta_{ed,0} \le 0$: both bounds of (43) are box bounds, so
# (43) is a strictly convex box QP with one minimiser.
#
# ## 3. cvxpy with Parameters, built once
#
# `quad_form(U, E)` with a Parameter `E` is not DPP (cvxpy could not re-use its
# canonicalisation), so write $U^TEU = \|L^TU\|^2$ with the Cholesky factor
# $E = LL^T$ and make $L^T$ the Parameter.

# %%
n = 2 * s.Nc
Uv = cp.Variable(n, name="U")
Lt, Fp = cp.Parameter((n, n)), cp.Parameter(n)
lop, hip = cp.Parameter(n), cp.Parameter(n)
problem = cp.Problem(cp.Minimize(cp.sum_squares(Lt @ Uv) + 2 * Fp @ Uv),
                     [Uv >= lop, Uv <= hip])
print("DPP:", problem.is_dpp())


def solve_with_parameters(E, F, lo, hi):
    Lt.value = np.linalg.cholesky(E).T
    Fp.value, lop.value, hip.value = F, lo, hi
    problem.solve(solver=cp.CLARABEL)
    return Uv.value


U_star = solve_with_parameters(E, F, lo, hi)
print("U* =", np.round(U_star, 4))
print(f"first move: theta_ed = {U_star[0]:.4f}, psi_ed = {U_star[1]:.4f} rad")

# %% [markdown]
# The prediction (35) under the optimal moves shows what the MPC expects over its
# $N_p T = 0.6$ s horizon: the moves after $N_c = 3$ are zero, so the commanded angles
# fall back towards 0 and the attitudes relax.

# %%
Y = (Psi @ x + Theta @ U_star).reshape(s.Np, 4)
steps = np.arange(s.Np + 1) * T
fig, ax = plt.subplots(figsize=(7, 3.5))
for i, name in enumerate((r"$y_e$", r"$z_e$", r"$\theta_e$", r"$\psi_e$")):
    ax.plot(steps, np.concatenate([[x[i]], Y[:, i]]), "o-", label=name)
ax.step(steps[:s.Nc + 1], np.append(U_star[1::2], 0.0), "k--", where="post",
        label=r"$\psi_{ed}$ moves")
ax.set(xlabel="prediction time (s)", title="prediction (35) under the optimal U")
ax.legend(ncol=3)
fig.tight_layout()
fig.savefig(OUT / "05_prediction.png", dpi=80)

# %% [markdown]
# ### Exercise 2 — a QP answer, checked by optimality
#
# A tempting shortcut is to take the unconstrained minimiser $-E^{-1}F$ and clip it to
# the box. Is that the solution of (43)? The checker tests the KKT conditions
# (gradient zero on free moves, pointing outward on active bounds). Try the clipped
# answer, then replace it by a real QP solution.

# %%
my_U = np.clip(-np.linalg.solve(E, F), lo, hi)  # TODO: solve the QP instead
print(check_qp_solution(E, F, lo, hi, my_U))
print(check_qp_solution(E, F, lo, hi, U_star))

# %% [markdown]
# ## 4. Rebuild every step, or update Parameters?
#
# A receding-horizon controller solves a new QP every $T = 0.1$ s. Along a made-up
# sequence of 30 states, compare building a fresh cvxpy problem each step with
# updating the Parameters of the one built above.

# %%
rng = np.random.default_rng(5)
states = np.cumsum(rng.normal(scale=0.05, size=(30, 4)), axis=0) + x


def qp_at(state):
    d = build_qp(s, u_rd, T, *state)
    return d.E, d.F, d.lo, d.hi


t0 = time.perf_counter()
rebuilt = []
for st in states:
    E_k, F_k, lo_k, hi_k = qp_at(st)
    Uk = cp.Variable(n)
    cp.Problem(cp.Minimize(cp.quad_form(Uk, E_k) + 2 * F_k @ Uk),
               [Uk >= lo_k, Uk <= hi_k]).solve(solver=cp.CLARABEL)
    rebuilt.append(Uk.value)
t_rebuild = (time.perf_counter() - t0) / len(states)

t0 = time.perf_counter()
param = [solve_with_parameters(*qp_at(st)) for st in states]
t_param = (time.perf_counter() - t0) / len(states)

t0 = time.perf_counter()
fast = [np.array(solve_box_qp(*qp_at(st)).x) for st in states]
t_fast = (time.perf_counter() - t0) / len(states)

print(f"rebuild every step : {1e3 * t_rebuild:7.2f} ms per step")
print(f"update Parameters  : {1e3 * t_param:7.2f} ms per step")
print(f"exact box-QP solver: {1e3 * t_fast:7.3f} ms per step (incl. building E, F)")
print("largest difference rebuild/Parameters/exact:",
      f"{np.max(np.abs(np.array(rebuilt) - param)):.1e},",
      f"{np.max(np.abs(np.array(param) - fast)):.1e}")

# %% [markdown]
# The paper reports under 10 ms per step in Matlab; all three are below that here,
# and the Parameter version avoids re-canonicalising the problem.
#
# ## 5. The stability condition (40) at work
#
# Put the vehicle to starboard ($y_e > 0$) but already heading back hard
# ($\psi_e = -0.6$). Unconstrained, the MPC would like to *ease* the turn with a
# positive $\psi_{ed}$ — which makes $\dot V_2 > 0$ in (39) for the idealised model.
# (40) forbids that: $\psi_{ed,0} \le 0$.

# %%
for flag in (False, True):
    s_k = MPCSettings(stability_constraints=flag)
    d = build_qp(s_k, u_rd, T, 1.0, 0.0, 0.0, -0.6)
    Uk = np.array(solve_box_qp(d.E, d.F, d.lo, d.hi).x)
    print(f"stability constraints {flag!s:5s}: psi_ed,0 = {Uk[1]:+.4f}, "
          f"k_psi = sgn(y_e) psi_ed = {np.sign(1.0) * Uk[1]:+.4f}")

# %% [markdown]
# ## 6. The boundary layer (42)
#
# In waves, the paper lowers the position weights $Q_{11}, Q_{22}$ from $Q_{\max}$ to
# $Q_{\min}$ when $|y_e|$ or $|z_e|$ is inside $\Delta_L = 0.5$ m: the vehicle then cares
# more about its attitude and stops chasing every wave-induced metre.

# %%
s_wave = MPCSettings(Delta_L=0.5)
for y in (0.3, 0.6):
    Qk, _ = weight_matrices(s_wave, y, 0.0)
    d = build_qp(s_wave, u_rd, T, y, 0.0, 0.0, 0.0)
    Uk = np.array(solve_box_qp(d.E, d.F, d.lo, d.hi).x)
    print(f"y_e = {y}: Q11 = {Qk[0, 0]:.2f}, commanded psi_ed = {Uk[1]:+.4f} rad")

# %% [markdown]
# Per metre of error, the command inside the layer is about 50 times smaller: a 0.3 m
# error in waves is nearly left alone. (The jump at $\Delta_L$ is the price of a switched weight.)
#
# ## 7. The fast back end as a check
#
# The library's `MPCGuidance` solves (43) with an exact active-set method on the two
# decoupled channels; its `cvxpy` back end uses the Parameter formulation above. On our
# states they agree to solver tolerance:

# %%
g_fast = MPCGuidance(MPCSettings(), u_rd, T)
g_cvx = MPCGuidance(MPCSettings(backend="cvxpy"), u_rd, T)
diff = max(abs(g_fast.command(*st).psi_ed - g_cvx.command(*st).psi_ed) for st in states)
print(f"largest psi_ed difference fast vs cvxpy: {diff:.1e} rad")

# %% [markdown]
# ## Summary
#
# * (35) + (41) give $E = \Theta^T\bar Q\Theta + \bar R$ and $F = \Theta^T\bar Q\Psi x$;
#   (36)–(40) are bounds on $U$, so (43) is a strictly convex box QP.
# * In cvxpy, build the problem once with `Parameter`s (cost as a sum of squares of
#   $L^TU$ to stay DPP) and update values each step.
# * Clipping the unconstrained minimiser is not the QP solution; KKT conditions tell.
# * (40) fixes the sign of the first move; (42) relaxes position weights inside
#   $\Delta_L$. The fast exact solver gives the same answer orders of magnitude faster.
