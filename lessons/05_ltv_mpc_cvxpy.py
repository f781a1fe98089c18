# %% [markdown]
# # Lesson 05 — LTV-MPC as a QP with cvxpy (35)–(43)
#
# **What you will learn**
#
# * how the prediction (35), the cost (41) with the switching weights (42) and the
#   constraints (36)–(40) become the quadratic programme (43);
# * why the stability condition (39)–(40) is only a sign bound on the first move, so
#   that (43) is a strictly convex *box* QP with one minimiser;
# * how to write (43) in cvxpy yourself, and how the library's back ends (cvxpy with
#   Parameters, and an exact active-set solver) compare — including what "agree" means.
#
# **Prerequisites:** lesson 04 (the model (34) and the unconstrained gain); quadratic
# forms, gradients, KKT conditions of a bound-constrained problem; basic cvxpy.
#
# **Estimated time:** 60–80 minutes.
#
# Three exercises: the prediction matrices, the weights (42) and the cvxpy problem (43).

# %%
# %matplotlib inline
import time

import cvxpy as cp  # noqa: F401  (for Exercise 3)
import matplotlib.pyplot as plt
import numpy as np

from auvlab.settings.scenario import MPCSettings
from auvlab.teaching import check, hint, progress  # noqa: F401  (hint: use it when stuck)
from auvlab.teaching.diagrams import cascade_diagram
from auvlab.teaching.interactive import Slider, explore
from auvlab.teaching.style import save, use_lesson_style

use_lesson_style()
s = MPCSettings()  # Nc = 3, Np = 6, Q_max = 1, Q_min = 0.02, Q33 = 2, Q44 = 1, R = I
T, u_rd = 0.1, 1.0
print(f"Nc = {s.Nc}, Np = {s.Np}, Q_max = {s.Q_max}, Q_min = {s.Q_min}, "
      f"Q33 = {s.Q33}, Q44 = {s.Q44}, R11 = {s.R11}, R22 = {s.R22}, Delta_L = {s.Delta_L}")

# %% [markdown]
# ## Where this lesson sits
#
# The guidance block of the paper's cascade (Fig. 1, highlighted) solves one small QP
# every $T = 0.1$ s and hands the first move, $(\theta_{ed}, \psi_{ed})$, to the ADSMC
# dynamic controllers.

# %%
fig_cascade = cascade_diagram(highlight="guidance")
_ = save(fig_cascade, "05_cascade")
fig_cascade  # noqa: B018  (shown by the notebook)

# %% [markdown]
# ## 1. Prediction (35)
#
# From $x_{k+1} = A_kx_k + B_ku_k$ (34), with $A_k$, $B_k$ frozen over the horizon,
# $x_{k+2} = A_k^2x_k + A_kB_ku_k + B_ku_{k+1}$, and so on. Stacking $N_p$ predictions
# ($C_k = I$):
#
# $$Y_{k+1,k} = \Psi x_{k} + \Theta U_{k},\qquad
#   Y_{k+1,k} = \begin{bmatrix}x_{k+1}\\ x_{k+2}\\ \vdots\\ x_{k+N_p}\end{bmatrix},\quad
#   U_{k} = \begin{bmatrix}u_{k}\\ u_{k+1}\\ \vdots\\ u_{k+N_c-1}\end{bmatrix},\quad
#   \Psi = \begin{bmatrix}A\\ A^2\\ \vdots\\ A^{N_p}\end{bmatrix},$$
#
# $$\Theta = \begin{bmatrix}
#   B & 0 & \cdots & 0\\
#   AB & B & \cdots & 0\\
#   \vdots & & \ddots & \vdots\\
#   A^{N_c-1}B & A^{N_c-2}B & \cdots & B\\
#   \vdots & \vdots & & \vdots\\
#   A^{N_p-1}B & A^{N_p-2}B & \cdots & A^{N_p-N_c}B\end{bmatrix}.$$
#
# Block $(i, j)$ ($i = 1..N_p$, $j = 0..N_c-1$) is $A^{i-1-j}B$ for $j < \min(i, N_c)$,
# zero otherwise. The last row ends in the single term $A^{N_p-N_c}B$: the paper applies
# **no** move after the control horizon ($u_{k+j} = 0$ for $j \ge N_c$), it does not hold
# the last one.
#
# ### Exercise 1 — build $\Psi$ and $\Theta$
#
# Write `mpc_prediction_matrices(A, B, Np, Nc)` returning `(Psi, Theta)` for any sizes
# of $A$ (nx × nx) and $B$ (nx × nu). The checker simulates random systems step by step.

# %%
def mpc_prediction_matrices(A, B, Np, Nc):
    """(Psi, Theta) of (35) with C = I and zero moves after Nc."""
    raise NotImplementedError("your code here")


print(check("mpc_prediction_matrices", mpc_prediction_matrices))

# %% [markdown]
# ## 2. Constraints (36)–(40)
#
# **The box (36)–(37).** Every move is bounded,
#
# $$u_{\min} \le u_{k+t} \le u_{\max},\quad t = 0..N_c-1,\qquad
#   u_{\min} = \begin{bmatrix}-\pi/4\\ -\pi/2\end{bmatrix},\quad
#   u_{\max} = \begin{bmatrix}\pi/4\\ \pi/2\end{bmatrix},$$
#
# written for all of $U$ as $\begin{bmatrix}M_1\\ -M_1\end{bmatrix}U \le
# \begin{bmatrix}N_{\max}\\ N_{\min}\end{bmatrix}$ with $M_1 = I_{N_c}\otimes I_2$,
# $N_{\max} = 1_{N_c}\otimes u_{\max}$, $N_{\min} = -1_{N_c}\otimes u_{\min}$.
#
# **Stability (38)–(40).** With $V_2 = \tfrac12(y_e^2 + z_e^2)$ (38), and assuming the
# attitudes follow their commands ($\theta_e = \theta_{ed}$, $\psi_e = \psi_{ed}$,
# $u_r = u_{rd}$, no disturbance), (24) gives
#
# $$\dot V_2 = y_e u_{rd}\sin\psi_{ed}\cos\theta_{ed} - z_e u_{rd}\sin\theta_{ed}
#   = k_\psi|y_e|u_{rd}\frac{\sin\psi_{ed}}{\psi_{ed}}\cos\theta_{ed}
#   + k_\theta|z_e|u_{rd}\frac{\sin\theta_{ed}}{\theta_{ed}},\tag{39}$$
#
# $$k_\psi = \mathrm{sgn}(y_e)\,\psi_{ed},\qquad k_\theta = -\mathrm{sgn}(z_e)\,\theta_{ed}.$$
#
# Inside the box, $\sin a/a > 0$ and $\cos\theta_{ed} > 0$, so $\dot V_2 \le 0$ whenever
#
# $$k_\theta = M_2U \le 0,\quad k_\psi = M_3U \le 0,\qquad
#   M_2 = -\mathrm{sgn}(z_e)\,C_\theta,\quad M_3 = \mathrm{sgn}(y_e)\,C_\psi,\tag{40}$$
#
# where $C_\theta = [1\ 0_{1\times(N_c-1)}]\otimes[1\ 0]$ and
# $C_\psi = [1\ 0_{1\times(N_c-1)}]\otimes[0\ 1]$ pick the *first* move out of $U$. Each
# row of (40) involves one variable with a known sign factor: it is a **sign bound** on
# $\theta_{ed,0}$ or $\psi_{ed,0}$ (and nothing when the error is exactly 0). Together with
# the box, every constraint of (43) is a bound on one entry of $U$.
#
# ## 3. The cost (41) with the switching weights (42)
#
# $$J_k = Y_{k+1,k}^T\bar Q\,Y_{k+1,k} + U_k^T\bar R\,U_k,\qquad
#   \bar Q = I_{N_p}\otimes Q,\quad \bar R = I_{N_c}\otimes R,\tag{41}$$
#
# $Q = \mathrm{diag}(Q_{11}, Q_{22}, Q_{33}, Q_{44})$, $R = \mathrm{diag}(R_{11}, R_{22})$,
# and the position weights switch with a boundary layer $\Delta_L$:
#
# $$Q_{11} = \begin{cases}Q_{\max}, & |y_e| \ge \Delta_L\\ Q_{\min}, & |y_e| < \Delta_L
#   \end{cases},\qquad
#   Q_{22} = \begin{cases}Q_{\max}, & |z_e| \ge \Delta_L\\ Q_{\min}, & |z_e| < \Delta_L
#   \end{cases}.\tag{42}$$
#
# In still water the paper sets $\Delta_L = 0$ (Sec. 5.2; that is the default printed
# at the top of this lesson): every error is then outside the layer and the weights
# never switch. In waves it sets $\Delta_L = 0.5$ m (Sec. 5.3, `MPCSettings(Delta_L=0.5)`):
# a position error smaller than that is weighted $Q_{\max}/Q_{\min} = 50$ times less, so
# the vehicle cares more about its attitude and stops chasing every wave-induced metre.
#
# ### Exercise 2 — the weights (42)
#
# Write `mpc_weights(y_e, z_e, settings)` returning the 4 × 4 matrix $Q$, reading
# `Delta_L`, `Q_max`, `Q_min`, `Q33`, `Q44` from an `MPCSettings`.

# %%
def mpc_weights(y_e, z_e, settings):
    """Q = diag(Q11, Q22, Q33, Q44) of (41)-(42)."""
    raise NotImplementedError("your code here")


print(check("mpc_weights", mpc_weights))

# %% [markdown]
# ## 4. The QP (43)
#
# Insert (35) into (41):
#
# $$J_k = (\Psi x_k + \Theta U)^T\bar Q(\Psi x_k + \Theta U) + U^T\bar RU
#   = (\Psi x_k)^T\bar Q\,\Psi x_k + U^TEU + 2U^TF,$$
#
# $$E = \Theta^T\bar Q\,\Theta + \bar R,\qquad F = \Theta^T\bar Q\,\Psi x_k$$
#
# (the factor 2: the cross term $U^T\Theta^T\bar Q\Psi x_k$ appears twice, once from each
# side). The first term does not depend on $U$, so the MPC solves
#
# $$\min_{U}\ U^TEU + 2U^TF\quad\text{s.t.}\quad
#   \begin{bmatrix}M_1\\ -M_1\\ M_2\\ M_3\end{bmatrix}U \le
#   \begin{bmatrix}N_{\max}\\ N_{\min}\\ 0\\ 0\end{bmatrix}\tag{43}$$
#
# and applies the first move $u_k = (\theta_{ed,0}, \psi_{ed,0})$. $E \succ 0$ (because
# $\bar R \succ 0$) and all constraints are bounds, so (43) is strictly convex with exactly
# one minimiser: two exact solvers must agree on it to round-off.
#
# ### Exercise 3 — write the cvxpy problem (43)
#
# Write `mpc_first_move(x, settings, u_rd, T)` returning the first move
# `np.array([theta_ed, psi_ed])` of (43) at the state `x = [y_e, z_e, theta_e, psi_e]`:
# build $A_k$, $B_k$ at the state's angles (`auvlab.model.guidance.mpc.model_matrices` is
# allowed, and `prediction_matrices` too, or your Exercise 1), $Q$ by (42), $E$ and $F$,
# then a cvxpy `Variable` $U$ of size $2N_c$ ordered
# $[\theta_{ed,0}, \psi_{ed,0}, \theta_{ed,1}, \dots]$, the cost, the box (36)–(37) from
# `settings.theta_ed_max` and `settings.psi_ed_max`, and the condition (40); solve with
# `solver=cp.CLARABEL`.
#
# If you want to make $E$ and $F$ `cp.Parameter`s (so the problem can be built once and
# re-solved), note that `cp.quad_form(U, E_param)` is not DPP: write $U^TEU$ as
# $\|L^TU\|^2$ with the Cholesky factor $E = LL^T$ and make $L^T$ the Parameter.
#
# The checker compares your first move with the exact minimiser on nine states where
# no constraint, the sign bound (40) or the box is active, in still water and with the
# boundary layer, and with other horizons and weights.

# %%
def mpc_first_move(x, settings, u_rd, T):
    """First move (theta_ed, psi_ed) of the QP (43) at x = [y_e, z_e, theta_e, psi_e]."""
    raise NotImplementedError("your code here")


print(check("mpc_first_move", mpc_first_move))

# %% [markdown]
# From here on the lesson uses the library (`build_qp`, `solve_box_qp`, the back end
# `CvxpyBoxQP`), so it runs whatever your answers.
#
# ## 5. What the MPC predicts
#
# A vehicle 1 m to starboard and 1 m above the path, nose 0.2 rad up and already
# turning back towards the path at $\psi_e = -0.6$ rad:

# %%
from auvlab.model.guidance.mpc import (  # noqa: E402
    MPCGuidance,
    build_qp,
    model_matrices,
    prediction_matrices,
)
from auvlab.model.guidance.qp import CvxpyBoxQP, kkt_residual, solve_box_qp  # noqa: E402

x0 = np.array([1.0, -1.0, 0.2, -0.6])  # y_e (m), z_e (m), theta_e (rad), psi_e (rad)
qp = build_qp(s, u_rd, T, *x0)
U_star = np.array(solve_box_qp(qp.E, qp.F, qp.lo, qp.hi).x)
active = np.isclose(U_star, qp.lo) | np.isclose(U_star, qp.hi)
print("E eigenvalues:", np.round(np.linalg.eigvalsh(qp.E), 4))
print("moves at a bound:", [f"{'theta' if i % 2 == 0 else 'psi'}_ed,{i // 2}"
                            for i in np.flatnonzero(active)])

A, B = model_matrices(x0[2], x0[3], u_rd, T, s.T1, s.T2)
Psi, Theta = prediction_matrices(A, B, s.Np, s.Nc)
Y = np.vstack([x0, (Psi @ x0 + Theta @ U_star).reshape(s.Np, 4)])
steps = np.arange(s.Np + 1) * T
fig, (ax_pos, ax_ang) = plt.subplots(1, 2, figsize=(10, 4))
ax_pos.plot(steps, Y[:, 0], "o-", label="$y_e$")
ax_pos.plot(steps, Y[:, 1], "s-", label="$z_e$")
ax_pos.set(xlabel="prediction time (s)", ylabel="position error (m)",
           title="predicted position errors")
moves = np.append(U_star, [0.0, 0.0]).reshape(-1, 2)  # zero after Nc
t_moves = np.arange(s.Nc + 1) * T
ax_ang.plot(steps, Y[:, 2], "o-", color="C2", label=r"$\theta_e$")
ax_ang.plot(steps, Y[:, 3], "s-", color="C3", label=r"$\psi_e$")
ax_ang.step(t_moves, moves[:, 0], "--", where="post", color="C2", label=r"move $\theta_{ed}$")
ax_ang.step(t_moves, moves[:, 1], "--", where="post", color="C3", label=r"move $\psi_{ed}$")
ax_ang.set(xlabel="prediction time (s)", ylabel="angle (rad)",
           title="predicted attitude errors and moves")
for ax in (ax_pos, ax_ang):
    ax.legend(ncol=2)
fig.tight_layout()
_ = save(fig, "05_prediction")

# %% [markdown]
# The pitch moves are negative (nose down, towards the path below: $z_e < 0$ means
# shallower than the path). The sign bound (40) holds the first heading move at exactly
# 0 — the unconstrained optimum would ease the turn with a positive $\psi_{ed,0}$, which
# (40) forbids because it would make $\dot V_2 > 0$; the later heading moves, which (40)
# does not constrain, are positive. Over the $N_pT = 0.6$ s horizon $y_e$ falls by a
# quarter while $z_e$ still grows a little, because the nose is still up: the horizon is
# short compared with the 1 s lags it models.
#
# ## 6. The first move across the boundary layer (slider)
#
# The first heading move as a function of the cross-track error, for a vehicle on the
# path's heading ($\theta_e = \psi_e = 0$, $z_e = 0$). In a notebook, move $\Delta_L$ and
# $N_p$ (with $N_c = \min(3, N_p)$).

# %%
def draw_first_move(Delta_L: float = 0.5, Np: float = 6) -> plt.Figure:
    n_p = int(round(Np))
    settings = MPCSettings(Delta_L=Delta_L, Np=n_p, Nc=min(3, n_p))
    y_grid = np.linspace(-3.0, 3.0, 241)
    psi_ed = [solve_box_qp(*(lambda d: (d.E, d.F, d.lo, d.hi))(
        build_qp(settings, u_rd, T, y, 0.0, 0.0, 0.0))).x[1] for y in y_grid]
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(y_grid, np.degrees(psi_ed), label=rf"$\Delta_L$ = {Delta_L:.1f} m, $N_p$ = {n_p}")
    if Delta_L > 0:
        ax.axvspan(-Delta_L, Delta_L, color="0.9", label=r"inside the layer: $Q_{11} = Q_{\min}$")
    ax.set(xlabel="cross-track error $y_e$ (m)", ylabel=r"first move $\psi_{ed,0}$ (deg)",
           title="MPC heading command vs cross-track error")
    ax.legend()
    return fig


fig = explore(draw_first_move, Slider("Delta_L", 0.5, 0.0, 2.0, 0.1, "Delta_L (m)"),
              Slider("Np", 6, 3, 20, 1, "Np"))
_ = save(fig, "05_first_move")

# %% [markdown]
# The command is linear in $y_e$ (the box is far away at these errors) with a slope set
# by $Q_{11}$: inside the layer it is about 50 times flatter ($Q_{\max}/Q_{\min} = 50$),
# and it jumps at $|y_e| = \Delta_L$ — the price of a switched weight. A longer $N_p$
# sees more of the position error's response and steepens the slope: measured at
# $y_e = 1$ m, $\psi_{ed,0}/y_e$ is $-0.12$ rad/m for $N_p = 6$, $-0.41$ for $N_p = 12$ and
# $-0.85$ for $N_p = 20$.
#
# ## 7. Back ends: how close is "the same answer"?
#
# The library solves (43) two ways: `backend="daqp"` hands it to DAQP, a maintained
# dual active-set solver that ends exactly at the vertex of the active set (`solve_box_qp`);
# `backend="cvxpy"` uses a
# cvxpy problem built once with Parameters (`CvxpyBoxQP`), solved by the interior-point
# solver CLARABEL. An interior-point answer is only *near* the vertex of the active
# set: `CvxpyBoxQP` therefore clips it to the box and **polishes** it — fixes the bounds
# it finds active and solves the free moves exactly (a crossover step), then checks the
# KKT residual. Polished, the two back ends agree to round-off; the raw solver
# difference is what tolerance CLARABEL reached.

# %%
rng = np.random.default_rng(5)
states = np.cumsum(rng.normal(scale=0.05, size=(30, 4)), axis=0) + x0
box = CvxpyBoxQP(2 * s.Nc)
raw_diff = polished_diff = 0.0
t_cvx = t_fast = t_rebuild = 0.0
for st in states:
    d = build_qp(s, u_rd, T, *st)
    t0 = time.perf_counter()
    exact = np.array(solve_box_qp(d.E, d.F, d.lo, d.hi).x)
    t_fast += time.perf_counter() - t0
    t0 = time.perf_counter()
    polished = np.array(box.solve(d.E, d.F, d.lo, d.hi).x)
    t_cvx += time.perf_counter() - t0
    raw = np.asarray(box.U.value)  # CLARABEL's own answer, before clipping and polishing
    raw_diff = max(raw_diff, float(np.abs(raw - exact).max()))
    polished_diff = max(polished_diff, float(np.abs(polished - exact).max()))
    t0 = time.perf_counter()
    CvxpyBoxQP(2 * s.Nc).solve(d.E, d.F, d.lo, d.hi)  # a fresh cvxpy problem every step
    t_rebuild += time.perf_counter() - t0
n = len(states)
print(f"raw CLARABEL vs exact      : {raw_diff:.1e} rad (largest over {n} states)")
print(f"polished cvxpy vs exact    : {polished_diff:.1e} rad")
print(f"KKT residual of raw answer : {kkt_residual(d.E, d.F, d.lo, d.hi, raw):.1e} "
      "(last state)")
print(f"time per step: cvxpy problem built anew {1e3 * t_rebuild / n:.2f} ms, built once "
      f"{1e3 * t_cvx / n:.2f} ms, exact active set (DAQP) {1e3 * t_fast / n:.3f} ms")

g_daqp = MPCGuidance(MPCSettings(), u_rd, T)
g_cvx = MPCGuidance(MPCSettings(backend="cvxpy"), u_rd, T)
diff = max(abs(g_daqp.command(*st).psi_ed - g_cvx.command(*st).psi_ed) for st in states)
print(f"MPCGuidance daqp vs cvxpy back end, psi_ed: {diff:.1e} rad")

# %% [markdown]
# The raw interior-point answers differ from the exact minimiser by the printed amount
# (set by CLARABEL's tightened tolerances, and a bound it finds "active" is met only
# approximately); after polishing, the two back ends are identical or differ at
# round-off, which is why `MPCGuidance`'s two back ends print a difference of (nearly)
# zero. Building the cvxpy problem once with Parameters saves the canonicalisation of
# every step; the exact active-set solver (DAQP) is faster still, and it is the default
# back end. Long runs go faster on the C engine (`--engine c`, the FMU's core), which
# solves the same QP with its own exact solver. The paper reports under 10 ms per step
# in Matlab.
#
# `progress()` lists the exercises you have solved so far.
#
# ## Summary
#
# * (35) stacks the predictions: $\Psi = [A; \dots; A^{N_p}]$, $\Theta$ block-lower-triangular
#   with zero moves after $N_c$.
# * (36)–(37) bound every move by $\pi/4$ (pitch) and $\pi/2$ (heading); (39)–(40) make
#   $\dot V_2 \le 0$ and reduce to a sign bound on the *first* move only.
# * (41) with (42) gives $E = \Theta^T\bar Q\Theta + \bar R$, $F = \Theta^T\bar Q\Psi x$ and
#   the cost $U^TEU + 2U^TF$ of (43): a strictly convex box QP with one minimiser.
# * In cvxpy, (43) is a few lines; with Parameters use $\|L^TU\|^2$ to stay DPP.
# * The cvxpy back end agrees with the exact solver to round-off only after polishing
#   onto the active set; the raw interior-point answer is close, not identical.
