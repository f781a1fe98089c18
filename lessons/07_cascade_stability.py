# %% [markdown]
# # Lesson 07 — Stability of the cascade (56)–(57) with python-control and cvxpy
#
# **What you will learn**
#
# * the paper's cascade argument (56)–(57) and what "uniformly ultimately bounded" (UUB)
#   means, in numbers;
# * the unconstrained MPC as a state feedback $u_k = -Kx_k$: its poles when each move
#   arrives one period late, and a pole-zero map;
# * Lyapunov matrices of continuous and discrete loops with python-control, minding each
#   solver's own convention;
# * a root locus of the linearised pitch loop in the ADSMC gain $k_8$;
# * Bode and Nyquist plots of the cascade broken at $\theta_{ed}$, with gain and phase
#   margins;
# * a quadratic Lyapunov function of the linearised cascade found by a small
#   semidefinite program in cvxpy.
#
# **Prerequisites**: lessons 04 (the guidance model (32)–(34)), 05 (the MPC (35)–(43))
# and 06 (the ADSMC loops); eigenvalues, Laplace/z transforms, Lyapunov's theorem.
#
# **Estimated time**: 90 minutes (six exercises).
#
# Exercises: `closed_loop_poles`, `lyapunov_matrix`, `discrete_lyapunov_matrix`,
# `pitch_loop_transfer`, `cascade_margins`, `lyapunov_sdp`.

# %%
# %matplotlib inline
import math
from dataclasses import replace

import control
import matplotlib.pyplot as plt
import numpy as np

from auvlab.model.loop import simulate
from auvlab.model.waves import WaveField
from auvlab.settings.scenario import ControllerGains, MPCSettings
from auvlab.studies.experiments import paper_scenario
from auvlab.teaching import check, hint, progress  # noqa: F401  (hint: use it when stuck)
from auvlab.teaching.diagrams import cascade_diagram
from auvlab.teaching.lesson07 import (
    cascade_closed_loop,
    loop_response,
    los_error_dynamics,
    mpc_feedback,
    pitch_loop_jacobian,
    vertical_channel,
)
from auvlab.teaching.style import save, use_lesson_style

use_lesson_style()
T, u_rd = 0.1, 1.0
gains = ControllerGains()
mpc = MPCSettings()

# %% [markdown]
# ## 1. The cascade and its stability argument
#
# The kinematic controller (guidance) and the dynamic controller (ADSMC) are designed
# separately; the cascade argument of Sec. 4.4 joins them.

# %%
diagram = cascade_diagram(highlight=("guidance", "adsmc"))
save(diagram, "07_cascade")
diagram  # noqa: B018  (a notebook shows the figure)

# %% [markdown]
# With the target speed law (29) the position errors $P_{e1} = [x_e, y_e, z_e]^T$ obey
#
# $$\dot P_{e1} = \begin{bmatrix} -k_1x_e - \varepsilon_1\,\mathrm{sgn}(x_e) + \tilde d_x\\
#   (u_{rd} + \tilde u_r)\sin(\psi_{ed} + \tilde\psi_e)\cos(\theta_{ed} + \tilde\theta_e)
#   + d_y\\ -(u_{rd} + \tilde u_r)\sin(\theta_{ed} + \tilde\theta_e) + d_z\end{bmatrix}
#   \qquad (56)$$
#
# where $\tilde u_r, \tilde\theta_e, \tilde\psi_e$ are the errors of the inner (ADSMC)
# loops and $\tilde d_x$ that of the observer (26). Expanding the sines and cosines,
#
# $$\dot P_{e1} = A_e + B_e d_{e1} + d_{e2}, \qquad
#   A_e = \begin{bmatrix}-k_1x_e - \varepsilon_1\,\mathrm{sgn}(x_e)\\
#   u_{rd}\sin\psi_{ed}\cos\theta_{ed}\\ -u_{rd}\sin\theta_{ed}\end{bmatrix},\quad
#   d_{e1} = \begin{bmatrix}\tilde d_x\\ \tilde u_r\\ \tilde\theta_e\\ \tilde\psi_e
#   \end{bmatrix},\quad d_{e2} = \begin{bmatrix}0\\ d_y\\ d_z\end{bmatrix} \qquad (57)$$
#
# with $B_e = \begin{bmatrix}1&0&0&0\\0&B_{22}&B_{23}&B_{24}\\0&B_{32}&B_{33}&0
# \end{bmatrix}$ bounded (its entries are sines, cosines and
# $(\cos x - 1)/x$, $\sin x/x$ of the angle errors times $u_{rd}$). The argument:
# $\dot P_{e1} = A_e$ alone is stable (the guidance law makes it so), $d_{e1} \to 0$
# (each ADSMC loop has $\dot V \le 0$, lesson 06), and $B_e$, $d_{e2}$ are bounded, so
# $P_{e1}$ is **uniformly ultimately bounded**: there are a bound $b$ and, for every
# starting error, a time $T_0$ after which $\|P_{e1}(t)\| \le b$ for all $t \ge T_0$,
# with $b$ independent of the starting time. In still water ($d_{e2} = 0$) the errors go to
# zero; in waves they only enter a band and stay in it (section 7).
#
# The rest of the lesson checks the linearised version of this argument with numbers.
#
# ## 2. The unconstrained MPC is a state feedback
#
# Without active constraints the minimiser of (43) is $U^* = -E^{-1}F$ with
# $F = \Theta^T\bar Q\Psi x$, linear in $x$; its first move is $u_k = -Kx_k$, with
# $x = [y_e, z_e, \theta_e, \psi_e]^T$, $u = [\theta_{ed}, \psi_{ed}]^T$ and the model (34)
# $x_{k+1} = Ax_k + Bu_k$ at zero angles.

# %%
A, B, K = mpc_feedback(u_rd, T, mpc)
print("A =\n", A, "\nB =\n", B, "\nK =\n", np.round(K, 4))

# %% [markdown]
# ### Exercise 1 — closed-loop poles with a one-period computation delay
#
# Lesson 04 closed this loop with the move applied at once. A real-time MPC needs part of
# the period to solve its QP, so it often applies the move computed from $x_k$ only at the
# next sample: $x_{k+1} = Ax_k + Bu_k$ with $u_{k+1} = -Kx_k$. Write
# `closed_loop_poles(A, B, K)` returning the poles of that delayed loop (the loop now
# remembers one move: choose its state). The checker tries it on the MPC loop at another
# operating point (1.5 m/s, $T_1 = T_2 = 1.5$ s) and on random systems of other sizes.

# %%
def closed_loop_poles(A, B, K):
    raise NotImplementedError("your code here")


print(check("closed_loop_poles", closed_loop_poles))

# %% [markdown]
# The pole-zero map of the closed loop, from a pitch command added to the MPC's output
# to the depth error $z_e$ (python-control builds the loop by `control.feedback`):

# %%
plant = control.ss(A, B, np.eye(4), 0, dt=T)
closed_mpc = control.feedback(plant, control.ss([], [], [], K, dt=T))
fig, ax = plt.subplots(figsize=(5.5, 5.5))
control.pole_zero_plot(closed_mpc[1, 0], ax=ax,
                       title=r"MPC loop under $u = -Kx$: added $\theta_{ed}$ to $z_e$")
th = np.linspace(0, 2 * np.pi, 200)
ax.plot(np.cos(th), np.sin(th), "k:", lw=0.8, label="unit circle")
ax.set(xlabel="real part", ylabel="imaginary part", xlim=(-1.1, 1.1), ylim=(-1.1, 1.1))
ax.set_aspect("equal")
ax.legend(loc="lower left")
save(fig, "07_pzmap")

# %% [markdown]
# All four poles lie inside the unit circle, two of them close to it: with
# $N_pT = 0.6$ s of horizon the MPC is gentle, and the position errors decay over tens of
# seconds.
#
# ## 3. Lyapunov matrices
#
# For $\dot x = Ax$ and $V = x^TPx$, $\dot V = x^T(A^TP + PA)x$; for $x_{k+1} = Ax_k$,
# $V(x_{k+1}) - V(x_k) = x^T(A^TPA - P)x$. $A$ is stable exactly when, for a $Q > 0$,
#
# $$A^TP + PA + Q = 0 \quad\text{(continuous)}\qquad\text{or}\qquad
#   A^TPA - P + Q = 0 \quad\text{(discrete)}$$
#
# has a solution $P > 0$; then $V$ decreases by $x^TQx$ (per second, or per step).
#
# **Continuous**: the error model (32) at zero angles ($k_y = k_z = 1$),
# $\dot y_e = u_{rd}\psi_e$, $\dot z_e = -u_{rd}\theta_e$,
# $\dot\theta_e = (\theta_{ed} - \theta_e)/T_1$, $\dot\psi_e = (\psi_{ed} - \psi_e)/T_2$,
# closed by the linearised LOS law $\psi_{ed} = -y_e/\Delta$, $\theta_{ed} = z_e/\Delta$
# ($\Delta = 10$ m):

# %%
A_los = los_error_dynamics(u_rd, mpc.T1, mpc.T2, Delta=10.0)
A_open = los_error_dynamics(u_rd, mpc.T1, mpc.T2, Delta=math.inf)  # no feedback
print("A_los =\n", np.round(A_los, 3))
print("open-loop eigenvalues (no guidance):",
      np.round(np.linalg.eigvals(A_open).real, 4) + 0.0)  # + 0.0: no "-0."

# %% [markdown]
# ### Exercise 2 — the continuous Lyapunov equation
#
# Write `lyapunov_matrix(A, Q)`: the $P > 0$ of the continuous equation
# $A^TP + PA + Q = 0$, or `None` when $A$ is not stable (then no such $P$ exists). Work
# out first how to tell from $A$ that it is stable; python-control is the toolbox, and its
# solvers have their own sign and transpose conventions — read them.

# %%
def lyapunov_matrix(A, Q):
    raise NotImplementedError("your code here")


print(check("lyapunov_matrix", lyapunov_matrix))

# %% [markdown]
# ### Exercise 3 — the discrete Lyapunov equation
#
# The same for the discrete loop: `discrete_lyapunov_matrix(A, Q)` returns the $P > 0$
# of $A^TPA - P + Q = 0$, or `None` when $A$ is not stable in discrete time. The checker
# uses the MPC loop of section 2 (closed and open), the linearised cascade of section 5
# and random loops.

# %%
def discrete_lyapunov_matrix(A, Q):
    raise NotImplementedError("your code here")


print(check("discrete_lyapunov_matrix", discrete_lyapunov_matrix))

# %% [markdown]
# ## 4. Root locus of the pitch loop in $k_8$
#
# Linearised at $\theta = \theta_{ed} = 0$ on the exact model (18), the pitch loop
# (48)–(51) in the state $(\theta, q, \delta_s, \hat d_q)$ is $\dot x = A(k_8)x$. The gain
# $k_8$ enters the law (51) only through $-k_8 s_2/(F_Mk_\delta)$ in $\dot\delta_s$, so
# $A(k_8)$ is affine in $k_8$ and a root locus in $k_8$ is meaningful: the poles are the
# roots of $1 + k_8L(s) = 0$ for a suitable loop transfer $L(s)$.

# %%
print("pitch loop eigenvalues at the paper's k8 = 0.1:",
      np.round(np.linalg.eigvals(pitch_loop_jacobian(gains)), 4))

# %% [markdown]
# ### Exercise 4 — the loop transfer of the locus
#
# Write `pitch_loop_transfer(gains)` returning a SISO python-control system $L$ (free of
# $k_8$) such that the roots of $1 + kL(s)$ are the poles of the pitch loop with
# $k_8 = k$. Use `pitch_loop_jacobian(gains)` (it accepts only $k_8 > 0$; build other
# gains with `dataclasses.replace`). The checker compares the roots with the Jacobian's
# eigenvalues over a grid of $k_8$ from 0.05 to 30, for three gain sets.

# %%
def pitch_loop_transfer(gains):
    raise NotImplementedError("your code here")


print(check("pitch_loop_transfer", pitch_loop_transfer))

# %% [markdown]
# The locus itself, drawn from the eigenvalues of the Jacobian over a fine grid of $k_8$
# (the checker's reference), with the paper's gain marked:

# %%


k_grid = np.logspace(-2, 2, 120)
locus = np.array([np.sort_complex(np.linalg.eigvals(pitch_loop_jacobian(replace(gains, k8=k))))
                  for k in k_grid])
paper_poles = np.linalg.eigvals(pitch_loop_jacobian(gains))
fig, ax = plt.subplots(1, 2, figsize=(11, 4.3))
for j in range(locus.shape[1]):
    ax[0].plot(locus[:, j].real, locus[:, j].imag, ".", ms=2.5, color=f"C{j}")
ax[0].plot(paper_poles.real, paper_poles.imag, "kx", ms=9, mew=2, label="paper's $k_8$ = 0.1")
ax[0].set(xlabel="real part (1/s)", ylabel="imaginary part (rad/s)",
          title="root locus of the pitch loop, $k_8$ from 0.01 to 100", xlim=(-30, 1))
ax[0].legend()
pair = np.array([row[np.argmax(row.imag)] for row in locus])
fast = locus.real.min(axis=1)
ax[1].semilogx(k_grid, -pair.real / np.abs(pair), label="damping ratio of the complex pair")
ax[1].set(xlabel="$k_8$ (1/s)", ylabel="damping ratio (-)", title="what $k_8$ changes")
ax2 = ax[1].twinx()
ax2.semilogx(k_grid, -fast, "C1--", label="fastest pole, -Re (1/s)")
ax2.set_ylabel("-Re of the fastest pole (1/s)")
ax2.grid(False)
ax[1].legend(loc="center left")
ax2.legend(loc="upper left")
fig.tight_layout()
save(fig, "07_root_locus")
print(f"damping of the pair: {-pair[0].real / abs(pair[0]):.3f} at k8 = 0.01, "
      f"{-pair[-1].real / abs(pair[-1]):.3f} at k8 = 100; fastest pole "
      f"{fast[0]:.1f} -> {fast[-1]:.1f} 1/s")

# %% [markdown]
# The locus says what $k_8$ does: it moves one real pole (the reaching of the surface
# $s_2 = 0$) to the left, roughly as $-(k_8 + k_2k_3)$, and barely touches the lightly
# damped pair near $-0.29 \pm 1.0j$ — whose damping even drops slightly as $k_8$ grows
# (printed above). That pair belongs to the sliding dynamics on $s_2 = 0$, set by $k_6$
# and $c_2$; the slow real pole near the origin is the adaptation. No positive $k_8$
# destabilises the linearised loop, and none damps the pair.
#
# ## 5. The cascade: Bode, Nyquist, margins
#
# The vertical channel: state $(z_e, \theta, q, \delta_s, \hat d_q)$ on a level path
# ($\theta_e = \theta$, $\dot z_e = -u_{rd}\sin\theta$), input $\theta_{ed}$, outputs
# $(z_e, \theta_e)$, linearised and discretised with a zero-order hold (the guidance holds
# its command over $T$): $G(z)$. The MPC closes it with its vertical row,
# $\theta_{ed} = -K_v[z_e, \theta_e]^T$. Broken at $\theta_{ed}$, the loop looks like
# this (frequency response computed point by point):

# %%
G_c, G = vertical_channel(gains, u_rd, T)
K_v = K[0:1, [1, 2]]
print("K_v =", np.round(K_v, 4))
w = np.logspace(-2, math.log10(math.pi / T * 0.999), 800)
Lw = loop_response(G, K_v, w)
fig, ax = plt.subplots(1, 3, figsize=(14, 4.3))
mag_db, phase_deg = 20 * np.log10(np.abs(Lw)), np.degrees(np.unwrap(np.angle(Lw)))
gain_x = w[np.flatnonzero(np.diff(np.sign(mag_db)) != 0)]  # |L| = 0 dB
turns = np.floor((phase_deg + 180.0) / 360.0)
phase_x = w[np.flatnonzero(np.diff(turns) != 0)]  # phase = -180 deg (mod 360)
ax[0].semilogx(w, mag_db, label="|L|")
ax[0].axhline(0, color="k", lw=0.8, label="0 dB")
ax[1].semilogx(w, phase_deg, label="phase of L")
levels = [v for v in range(-180 - 360 * 3, 181, 360)
          if phase_deg.min() - 30 < v < phase_deg.max() + 30]
for i, level in enumerate(levels):
    ax[1].axhline(level, color="k", lw=0.8, label="-180° (mod 360°)" if i == 0 else None)
for a_ in ax[:2]:
    for i, wx in enumerate(gain_x):
        a_.axvline(wx, color="C3", ls=":", lw=1.1, label="|L| = 0 dB crossings" if i == 0 else None)
    for i, wx in enumerate(phase_x):
        a_.axvline(wx, color="C2", ls="--", lw=1.1,
                   label="phase = -180° crossings" if i == 0 else None)
ax[0].set(xlabel="frequency (rad/s)", ylabel="|L| (dB)", title="Bode: magnitude")
ax[1].set(xlabel="frequency (rad/s)", ylabel="phase of L (deg)", title="Bode: phase")
ax[0].legend(fontsize=8, loc="lower left")
ax[1].legend(fontsize=8, loc="lower left")
ax[2].plot(Lw.real, Lw.imag, label=r"$L(e^{j\omega T})$, $\omega > 0$")
ax[2].plot(Lw.real, -Lw.imag, "--", color="C0", alpha=0.5, label=r"$\omega < 0$")
ax[2].plot([-1], [0], "r+", ms=12, mew=2, label="critical point -1")
ax[2].plot(np.cos(th), np.sin(th), "k:", lw=0.8, label="unit circle (|L| = 0 dB)")
ax[2].axhline(0, color="0.5", lw=0.6)
ax[2].set(xlabel="real part", ylabel="imaginary part", title="Nyquist", xlim=(-2, 2),
          ylim=(-2, 2))
ax[2].set_aspect("equal")
ax[2].legend(fontsize=8, loc="lower right")
fig.tight_layout()
save(fig, "07_bode_nyquist")

# %% [markdown]
# ### Exercise 5 — margins of the cascade
#
# Read the gain margin (how far $|L|$ is below 0 dB where the phase crosses $-180^\circ$)
# and the phase margin (how far the phase is above $-180^\circ$ where $|L|$ crosses 0 dB)
# off the figure, at the marked crossings. $|L|$ crosses 0 dB more than once: the phase
# margin of the loop is the **smallest** one over those crossings, and the gain margin
# the one closest to 0 dB over the phase crossings — that is also what python-control's
# margin routine reports. Then write `cascade_margins(G, K_v)` returning
# `(gain margin as a factor, phase margin in degrees)` of the loop broken at
# $\theta_{ed}$ (build its loop transfer first; python-control is the toolbox). The
# checker compares with its own frequency sweep, for this loop and two others.

# %%
def cascade_margins(G, K_v):
    raise NotImplementedError("your code here")


print(check("cascade_margins", cascade_margins))

# %% [markdown]
# What the MPC assumes of the inner loop, the lag (31) $\theta_e = \theta_{ed}/(T_1s + 1)$,
# against what the linearised ADSMC pitch loop does for a unit step of $\theta_{ed}$:

# %%
design = control.ss(A, B, np.eye(4), 0, dt=T)
t_step = np.arange(0, 20, T)
lag = control.step_response(design[2, 0], t_step)
real = control.step_response(G[1, 0], t_step)
fig, ax = plt.subplots(figsize=(8, 3.8))
ax.plot(lag.time, np.squeeze(lag.outputs), label=r"MPC's model (31): lag $T_1 = 1$ s")
ax.plot(real.time, np.squeeze(real.outputs), "--", label="linearised ADSMC pitch loop")
ax.set(xlabel="time (s)", ylabel=r"$\theta_e$ per unit step of $\theta_{ed}$ (-)",
       title="what the MPC assumes vs what the inner loop does")
ax.legend()
save(fig, "07_inner_loop")
y_real = np.squeeze(real.outputs)
print(f"ADSMC pitch loop: peak {y_real.max():.2f} at {real.time[np.argmax(y_real)]:.1f} s, "
      f"value at 20 s {y_real[-1]:.3f}")

# %% [markdown]
# The inner loop overshoots (the printed peak) and rings where the MPC expects a clean
# 1 s lag; the cascade around it is still stable with the margins you computed. On the
# coupled plant and away from the linearisation point the margins are smaller: lesson 10
# analyses the pitch oscillation that the full nonlinear loop shows in still water.
#
# ## 6. A Lyapunov function of the cascade by semidefinite programming
#
# Closing the MPC row around $G$ gives the discrete cascade $x_{k+1} = A_{cl}x_k$
# (5 states). Instead of solving a Lyapunov *equation*, search for any $P$ with
#
# $$P = P^T \succ 0, \qquad A_{cl}^TPA_{cl} - P \prec 0,$$
#
# a feasibility problem in linear matrix inequalities — a small semidefinite program.
# (The same search works where an equation does not: for several matrices at once, or
# with extra structure on $P$.)

# %%
A_cl = cascade_closed_loop(gains, u_rd, T)
print("cascade |eigenvalues|:", np.round(np.sort(np.abs(np.linalg.eigvals(A_cl))), 5))

# %% [markdown]
# ### Exercise 6 — `lyapunov_sdp`
#
# Write `lyapunov_sdp(A)` with cvxpy: return a $P$ satisfying both inequalities for the
# discrete loop $x_{k+1} = Ax_k$, or `None` when the problem is infeasible. The checker
# verifies symmetry and the two inequalities through eigenvalues, on $A_{cl}$, on random
# stable loops and on an unstable one.

# %%
def lyapunov_sdp(A):
    raise NotImplementedError("your code here")


print(check("lyapunov_sdp", lyapunov_sdp))

# %% [markdown]
# ## 7. Uniformly ultimately bounded, in numbers
#
# In waves $d_y, d_z \neq 0$ never vanish, so the errors cannot converge to zero; (57)
# only promises that they enter a band and stay in it. For the along-track error the
# paper's estimate follows from $\dot V_1 \le -2k_{V_1}V_1 + \Delta_{V_1}$ with
# $k_{V_1} = \min(k_1 - \tfrac12, k_{xp} - 1)$ and $\Delta_{V_1} = \tfrac12\bar d_x^2$:
# ultimately $V_1 \le \Delta_{V_1}/(2k_{V_1})$, i.e.
# $|x_e| \le \bar d_x/\sqrt{2k_{V_1}}$. Measure it on a 90 s MPC run in the paper's 1 m
# wave:

# %%
sc = paper_scenario("wave_mpc").with_changes(run={"duration": 90.0})
traj = simulate(sc)
late = traj.t >= 45.0
d_bar = WaveField.from_settings(sc.waves).velocity_bound(zeta=float(np.min(traj["zeta"])))
k_V1 = min(gains.k1 - 0.5, gains.k_xp - 1.0)
print(f"wave velocity bound at the run's shallowest depth: {d_bar:.3f} m/s")
print(f"paper's UUB estimate for |x_e|: {d_bar / math.sqrt(2 * k_V1):.2f} m (k_V1 = {k_V1:.2f})")
for n in ("x_e", "y_e", "z_e"):
    print(f"measured max |{n}| over 45-90 s: {np.max(np.abs(traj[n][late])):.3f} m")

fig, ax = plt.subplots(figsize=(9, 3.8))
for n, lab in (("x_e", "along-track $x_e$"), ("y_e", "lateral $y_e$"),
               ("z_e", "vertical $z_e$")):
    ax.plot(traj.t, traj[n], lw=1.0, label=lab)
ax.axhspan(-sc.guidance.mpc.Delta_L, sc.guidance.mpc.Delta_L, color="0.9",
           label=r"boundary layer $\pm\Delta_L$")
ax.axvline(45, color="k", ls=":", lw=0.8)
ax.set(xlabel="time (s)", ylabel="path error (m)", ylim=(-2, 2),
       title="errors in a 1 m wave: bounded, not zero (dotted: start of the measured window)")
ax.legend(ncol=4, loc="lower right")
save(fig, "07_uub")

# %% [markdown]
# Read the printed lines: over 45–90 s the lateral and vertical errors stay within
# about 0.6 m and the along-track error within about a centimetre — bounded, not zero —
# and $|x_e|$ is far inside the paper's estimate, which uses only the bound of the
# disturbance, not its structure.
#
# ## Summary
#
# * The cascade theorem (56)–(57): a stable kinematic loop, inner-loop errors $d_{e1}$
#   that decay and bounded $B_e$, $d_{e2}$ give uniformly ultimately bounded path errors.
# * Unconstrained, the MPC is $u = -Kx$; its closed-loop poles lie inside the unit circle,
#   and a Lyapunov matrix follows from `control.dlyap` (continuous loops: `control.lyap`),
#   each in its solver's own convention.
# * The root locus in $k_8$ shows that the reaching gain speeds one pole and leaves the
#   lightly damped pitch pair where $k_6$, $c_2$ put it.
# * Broken at $\theta_{ed}$, the linearised cascade has finite gain and phase margins,
#   read from Bode and Nyquist plots and from `control.stability_margins`.
# * A semidefinite program finds a quadratic Lyapunov function without solving an
#   equation; strict inequalities need a margin.
# * In waves the errors are UUB: they enter a band and stay. Lesson 10 takes up the
#   still-water pitch oscillation.
# * `progress()` lists what you have solved.
