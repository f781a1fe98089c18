# %% [markdown]
# # Lesson 04 — The linearised guidance model (32)–(34) and its poles
#
# **What you will learn**
#
# * how the error kinematics (24) and the first-order attitude lags (31) give the
#   guidance model (32), and its forward-Euler discretisation (34) with the $k_y, k_z$
#   switch at $\pi/12$;
# * how to build the model as a python-control system and read its poles, in
#   continuous time and sampled, and how $z = e^{sT}$ links the two;
# * why the unconstrained MPC is a state feedback $u_k = -Kx_k$, how to derive $K$
#   yourself from (35) and (41), and what the closed-loop poles say: the time constants
#   with which the position errors die out.
#
# **Prerequisites:** lesson 03 (the vehicle model); linear algebra (eigenvalues,
# Kronecker product); discrete-time systems ($x_{k+1} = Ax_k + Bu_k$, poles in the
# $z$-plane). Lesson 05 builds the QP on top of this lesson.
#
# **Estimated time:** 60–75 minutes.
#
# Four exercises. Each asks you to write a function; `check(name, function)` tries it on
# cases you have not seen and, if it is not right yet, says which idea is missing.
# `hint(name, level)` gives more help, level by level.

# %%
# %matplotlib inline
import math

import control
import matplotlib.pyplot as plt
import numpy as np

from auvlab.model.guidance.mpc import coupling_gains
from auvlab.settings.scenario import MPCSettings
from auvlab.teaching import check, hint, progress  # noqa: F401  (hint: use it when stuck)
from auvlab.teaching.diagrams import cascade_diagram
from auvlab.teaching.style import save, use_lesson_style

use_lesson_style()
mpc = MPCSettings()  # the paper's T1 = T2 = 1 s, Nc = 3, Np = 6 (Sec. 5.2)
T, u_rd = 0.1, 1.0   # guidance sample time (s) and desired surge speed (m/s)

# %% [markdown]
# ## Where this lesson sits
#
# The paper's cascade (Fig. 1): the path and the virtual target give the errors; the
# **guidance law** (highlighted) turns them into desired approach angles
# $\theta_{ed}, \psi_{ed}$; the ADSMC dynamic controllers make the vehicle follow them.
# The MPC guidance law needs a *model* of everything downstream of it. That model is
# this lesson.

# %%
fig_cascade = cascade_diagram(highlight="guidance")
_ = save(fig_cascade, "04_cascade")
fig_cascade  # noqa: B018  (shown by the notebook)

# %% [markdown]
# ## 1. From the error model to (32)
#
# The cross-track and vertical errors obey (24) (without the disturbance terms written
# out):
#
# $$\dot y_e = u_r\sin\psi_e\cos\theta_e + d_y,\qquad \dot z_e = -u_r\sin\theta_e + d_z .$$
#
# The dynamic controllers are modelled as first-order lags of the commanded approach
# angles (31):
#
# $$\dot\theta_e = \frac{1}{T_1}(\theta_{ed}-\theta_e),\qquad
#   \dot\psi_e = \frac{1}{T_2}(\psi_{ed}-\psi_e).$$
#
# Writing $\sin\psi_e\cos\theta_e = k_y\psi_e$ and $\sin\theta_e = k_z\theta_e$ gives (32),
#
# $$\begin{bmatrix}\dot y_e\\ \dot z_e\\ \dot\theta_e\\ \dot\psi_e\end{bmatrix} =
#   \begin{bmatrix} u_r k_y \psi_e + d_y\\ -u_r k_z\theta_e + d_z\\
#   (\theta_{ed}-\theta_e)/T_1\\ (\psi_{ed}-\psi_e)/T_2\end{bmatrix},\qquad
#   x = \begin{bmatrix}y_e & z_e & \theta_e & \psi_e\end{bmatrix}^T,\quad
#   u = \begin{bmatrix}\theta_{ed} & \psi_{ed}\end{bmatrix}^T,$$
#
# with
#
# $$k_y = \frac{\sin\psi_e}{\psi_e}\cos\theta_e,\qquad k_z = \frac{\sin\theta_e}{\theta_e},$$
#
# where the paper sets $k_y = \cos\theta_e$ when $|\psi_e| \le \pi/12$ and $k_z = 1$ when
# $|\theta_e| \le \pi/12$ (text under (32)). Depth is positive down, so $z_e > 0$ means
# the vehicle is *below* the path.
#
# ## 2. How $k_y$, $k_z$ vary with the angles

# %%
angles = np.linspace(-math.pi / 2, math.pi / 2, 401)
fig, ax = plt.subplots(figsize=(8, 4))
ax.plot(np.degrees(angles), [coupling_gains(0.0, a)[0] for a in angles],
        label=r"$k_y(\theta_e = 0, \psi_e)$")
ax.plot(np.degrees(angles), [coupling_gains(0.3, a)[0] for a in angles], ":",
        label=r"$k_y(\theta_e = 0.3\ \mathrm{rad}, \psi_e)$")
ax.plot(np.degrees(angles), [coupling_gains(a, 0.0)[1] for a in angles], "--",
        label=r"$k_z(\theta_e)$")
ax.axvspan(-15, 15, color="0.9", label=r"$|\mathrm{angle}| \leq \pi/12$: replaced")
ax.set(xlabel=r"angle $\psi_e$ or $\theta_e$ (deg)", ylabel="gain $k_y$, $k_z$ (-)",
       title="the time-varying gains of (32)")
ax.legend(loc="lower center")
_ = save(fig, "04_gains")

# %% [markdown]
# At large heading errors the vehicle closes the cross-track gap more slowly per
# radian of $\psi_e$ ($k_y$ falls to $2/\pi \approx 0.64$ at 90°). The small step at
# ±15° is the paper's switch: $\sin(\pi/12)/(\pi/12) = 0.989$, a jump of 1.1 %.
#
# ## 3. Discretisation (34)
#
# Forward Euler with sample time $T$, $x_{k+1} = x_k + T\,\dot x_k$, with $k_y, k_z$ frozen
# at the current angles and the disturbances dropped, gives the linear time-varying
# model (34):
#
# $$x_{k+1} = A_k x_k + B_k u_k,\qquad y_k = C_k x_k,\qquad C_k = I_4 .$$
#
# ### Exercise 1 — write $A_k$ and $B_k$
#
# Write `guidance_model_matrices(theta_e, psi_e, u_rd, T, T1, T2)` returning the pair
# `(A, B)` of (34) as numpy arrays of shapes (4, 4) and (4, 2), at the operating point
# $(\theta_e, \psi_e)$, with the $\pi/12$ switch of $k_y$ and $k_z$. The checker compares one
# step of your model with one Euler step of (32) at several operating points, inside and
# beyond the switch.

# %%
def guidance_model_matrices(theta_e, psi_e, u_rd, T, T1, T2):
    """(A_k, B_k) of (34) at the operating point (theta_e, psi_e)."""
    raise NotImplementedError("your code here")


print(check("guidance_model_matrices", guidance_model_matrices))

# %% [markdown]
# ## 4. Poles of the linearised model, continuous and sampled
#
# (34) is one way of getting a discrete model. A second is to *linearise* (32) properly
# at an operating point — the Jacobians
#
# $$A_c = \left.\frac{\partial f}{\partial x}\right|_{x_0, u_0},\qquad
#   B_c = \left.\frac{\partial f}{\partial u}\right|_{x_0, u_0},\qquad
#   f(x, u) = \begin{bmatrix} u_r\sin\psi_e\cos\theta_e\\ -u_r\sin\theta_e\\
#   (\theta_{ed}-\theta_e)/T_1\\ (\psi_{ed}-\psi_e)/T_2\end{bmatrix},$$
#
# taken at $x_0 = [0, 0, \theta_0, \psi_0]$ with $u_0 = [\theta_0, \psi_0]$, so that the
# lags are at rest — and then to sample it *exactly*: with the input held constant over
# each sample (zero-order hold), $A_d = e^{A_cT}$, and every continuous pole $s$ becomes
# a discrete pole
#
# $$z = e^{sT}.$$
#
# Forward Euler instead maps $s$ to $z = 1 + sT$, the first two terms of the series of
# $e^{sT}$: close when $|s|T \ll 1$.
#
# ### Exercise 2 — the Jacobian and its poles with python-control
#
# Write `guidance_poles(theta_e, psi_e, u_r, T, T1, T2)` returning the triple
# `(A_c, continuous_poles, discrete_poles)`: the Jacobian $A_c$ of (32) at
# $(\theta_0, \psi_0) = $ `(theta_e, psi_e)` (a (4, 4) numpy array), the poles of that
# continuous linearisation and the poles of its exact zero-order-hold sampling with
# period `T`. Build the systems with `control.ss(A, B, C, D)`, sample with
# `control.c2d`, and read the poles with `control.poles`. The checker compares $A_c$ with
# a finite-difference Jacobian of (32), and the poles with its eigenvalues and with
# $e^{sT}$, at operating points and time constants other than the lesson's.

# %%
def guidance_poles(theta_e, psi_e, u_r, T, T1, T2):
    """(A_c, poles of the linearised (32), poles of its zero-order-hold sampling)."""
    raise NotImplementedError("your code here")


print(check("guidance_poles", guidance_poles))

# %% [markdown]
# Once your answer is RIGHT, call your function at two operating points of your own and
# compare: what changed in $A_c$, and what in the poles? The checker's RIGHT message
# says what to make of it.
#
# ## 5. The unconstrained MPC is a state feedback
#
# Stacking $N_p$ predictions of (34) from the current state gives (35) (lesson 05 builds
# it in detail):
#
# $$Y_{k+1,k} = \Psi x_k + \Theta U_k,\qquad
#   \Psi = \begin{bmatrix}A\\ A^2\\ \vdots\\ A^{N_p}\end{bmatrix},\qquad
#   U_k = \begin{bmatrix}u_{k}\\ u_{k+1}\\ \vdots\\ u_{k+N_c-1}\end{bmatrix},$$
#
# where block $(i, j)$ of $\Theta$ ($i = 1..N_p$, $j = 0..N_c-1$) is $A^{i-1-j}B$ for
# $j < \min(i, N_c)$ and zero otherwise: moves after the control horizon are zero. The
# cost (41) is
#
# $$J_k = Y_{k+1,k}^T\bar Q\,Y_{k+1,k} + U_k^T\bar R\,U_k,\qquad
#   \bar Q = I_{N_p}\otimes Q,\quad \bar R = I_{N_c}\otimes R .$$
#
# Inserting (35) into (41) gives
# $J_k = (\Psi x_k)^T\bar Q\,\Psi x_k + U_k^TEU_k + 2U_k^TF$ with
#
# $$E = \Theta^T\bar Q\,\Theta + \bar R,\qquad F = \Theta^T\bar Q\,\Psi x_k .$$
#
# Without the constraints (36)–(40), $J_k$ is a strictly convex quadratic in $U_k$ (as
# long as $\bar R \succ 0$), so its minimiser $U_k^*$ is where the gradient vanishes —
# and since $F$ is linear in $x_k$, so is $U_k^*$. The receding horizon applies only
# the first move of $U_k^*$. So the unconstrained MPC is a linear state feedback,
#
# $$u_k = -Kx_k,$$
#
# with a constant matrix $K$ that depends on $A$, $B$, $Q$, $R$, $N_p$ and $N_c$.
#
# ### Exercise 3 — derive $K$
#
# Derive $K$: set the gradient of $J_k$ with respect to $U_k$ to zero, solve for $U_k^*$,
# and pick out the rows that make $u_k$. Then write `mpc_feedback_gain(A, B, Q, R, Np,
# Nc)` returning $K$ (shape `(nu, nx)`) for a general model $(A, B)$ and weights $Q$,
# $R$. You may use
# `auvlab.model.guidance.mpc.prediction_matrices(A, B, Np, Nc)` for $(\Psi, \Theta)$. The checker
# compares your $K$ with the minimiser of (41) computed by stepping the model, without
# $\Psi$ or $\Theta$, on the guidance model and on a 2-state system.

# %%
def mpc_feedback_gain(A, B, Q, R, Np, Nc):
    """K of the unconstrained MPC, u_k = -K x_k, from (35) and (41)."""
    raise NotImplementedError("your code here")


print(check("mpc_feedback_gain", mpc_feedback_gain))

# %% [markdown]
# ## 6. Closed-loop poles and a pole-zero map
#
# From here on the lesson uses the library's model and gain
# (`auvlab.model.guidance.mpc.model_matrices` and `unconstrained_feedback_gain`), so it runs
# whatever your answers.
# With $u_k = -Kx_k$ and a disturbance $d = [d_y, d_z]$ entering the position rows of
# (32) (Euler: $T d$), the loop is
#
# $$x_{k+1} = (A - BK)\,x_k + B_d\,d_k,\qquad B_d = T\begin{bmatrix}1 & 0\\ 0 & 1\\
#   0 & 0\\ 0 & 0\end{bmatrix}.$$
#
# $A$, $B$, $K$ split into two independent channels: the lateral pair $(y_e, \psi_e)$
# driven by $\psi_{ed}$ and the vertical pair $(z_e, \theta_e)$ driven by $\theta_{ed}$. The
# pole-zero map below shows each channel from its disturbance to its position error,
# with the unit circle (the stability boundary in the $z$-plane).

# %%
from auvlab.model.guidance.mpc import model_matrices, unconstrained_feedback_gain  # noqa: E402

A0, B0 = model_matrices(0.0, 0.0, u_rd, T, mpc.T1, mpc.T2)
K0 = unconstrained_feedback_gain(mpc, u_rd, T)
Acl = A0 - B0 @ K0
lateral = control.ss(Acl[np.ix_([0, 3], [0, 3])], [[T], [0.0]], [[1.0, 0.0]], 0.0, dt=T,
                     name="lateral: d_y -> y_e")
vertical = control.ss(Acl[np.ix_([1, 2], [1, 2])], [[T], [0.0]], [[1.0, 0.0]], 0.0, dt=T,
                      name="vertical: d_z -> z_e")
print("closed-loop poles, lateral :", np.round(control.poles(lateral).real, 4))
print("closed-loop poles, vertical:", np.round(control.poles(vertical).real, 4))
print("zeros, lateral / vertical  :", np.round(control.zeros(lateral).real, 4),
      np.round(control.zeros(vertical).real, 4))

fig, (ax_full, ax_zoom) = plt.subplots(1, 2, figsize=(10, 4.6))
circle = np.exp(1j * np.linspace(0, 2 * np.pi, 400))
for ax in (ax_full, ax_zoom):
    ax.plot(circle.real, circle.imag, color="0.4", lw=1.0, label="unit circle")
    for sys, colour in ((lateral, "C0"), (vertical, "C3")):
        p, zz = control.poles(sys), control.zeros(sys)
        ax.plot(p.real, p.imag, "x", color=colour, ms=10, mew=2, label=f"poles, {sys.name}")
        ax.plot(zz.real, zz.imag, "o", color=colour, mfc="none", ms=9, mew=1.5,
                label=f"zeros, {sys.name}")
    ax.set(xlabel=r"Re $z$ (-)", ylabel=r"Im $z$ (-)")
ax_full.set(xlim=(-1.15, 1.15), ylim=(-1.15, 1.15), aspect="equal",
            title="pole-zero map, unconstrained MPC loop")
ax_zoom.set(xlim=(0.82, 1.01), ylim=(-0.05, 0.05), title="zoom near z = 1")
ax_zoom.legend(loc="lower left", fontsize=8.5)
fig.tight_layout()
_ = save(fig, "04_pzmap")

# %% [markdown]
# All four closed-loop poles are real and inside the unit circle, so the loop is stable,
# but two of them sit very close to $z = 1$: those are the slow modes of the *position
# errors*. The two between $0.84$ and $0.88$ are the faster attitude modes. Each
# channel's zero (it appears because the disturbance enters the position row directly)
# lies just left of that channel's fast pole and nearly cancels it, so from the
# disturbance the position error sees mainly the slow mode.
#
# A real pole $z$ gives a mode $z^k$ in the state. Written as a function of time
# $t = kT$, a decaying mode is $e^{-t/\tau}$, which defines the pole's **time
# constant** $\tau$ (in seconds) — work out how $\tau$ follows from $z$ and $T$.
#
# ### Exercise 4 — time constants of the closed loop
#
# Write `closed_loop_time_constants(A, B, K, T)` returning one time constant (in seconds)
# per pole of $x_{k+1} = (A - BK)x_k$ (any order). Build the loop as
# `control.ss(..., dt=T)` and take its poles; for a complex pair use its modulus. The
# checker tries the guidance loop at other operating points and sample times and a loop
# with complex poles.

# %%
def closed_loop_time_constants(A, B, K, T):
    """Time constants (s) of the poles of x_{k+1} = (A - B K) x_k."""
    raise NotImplementedError("your code here")


print(check("closed_loop_time_constants", closed_loop_time_constants))

# %% [markdown]
# ## 7. What the time constants mean on a run
#
# The gain $K$ depends on the operating point through $k_y$ (it is recomputed every
# sample: the "LTV" of LTV-MPC). Below, the *linear* closed loop frozen at three heading
# operating points starts 1 m to starboard; the dashed line marks $1/e$ of the start.
# Read off where each curve crosses it and compare with the time constants of the
# lateral channel printed below (the reference of Exercise 4, `pole_time_constants`).

# %%
from auvlab.teaching.lesson04 import pole_time_constants  # noqa: E402

fig, (ax_y, ax_psi) = plt.subplots(1, 2, figsize=(10, 4))
t = np.arange(0, 40.0 + T / 2, T)
for psi0 in (0.0, 0.6, 1.2):
    A_k, B_k = model_matrices(0.0, psi0, u_rd, T, mpc.T1, mpc.T2)
    K_k = unconstrained_feedback_gain(mpc, u_rd, T, 0.0, psi0)
    z_lateral = np.linalg.eigvals((A_k - B_k @ K_k)[np.ix_([0, 3], [0, 3])])
    print(f"psi0 = {psi0} rad: lateral time constants (s):",
          np.round(np.sort(pole_time_constants(z_lateral, T))[::-1], 2))
    x = np.array([1.0, 0.0, 0.0, 0.0])
    xs = [x]
    for _ in t[1:]:
        x = (A_k - B_k @ K_k) @ x
        xs.append(x)
    xs = np.array(xs)
    label = rf"$k_y$ frozen at $\psi_0$ = {psi0} rad"
    ax_y.plot(t, xs[:, 0], label=label)
    ax_psi.plot(t, np.degrees(xs[:, 3]), label=label)
ax_y.axhline(math.exp(-1), ls="--", color="0.4", label="$1/e$ of the start")
ax_y.set(xlabel="time (s)", ylabel="cross-track error $y_e$ (m)",
         title="linear closed loop from $y_e$ = 1 m")
ax_psi.set(xlabel="time (s)", ylabel=r"heading error $\psi_e$ (deg)",
           title="the heading turns back first")
ax_y.legend()
fig.tight_layout()
_ = save(fig, "04_closed_loop")

# %% [markdown]
# The heading swings to between −3.7° and −4.5° in about 2 s (the fast attitude mode),
# then the cross-track error creeps back over tens of seconds (the slow position mode),
# and more slowly where $k_y$ is smaller. The $1/e$ crossing comes a little later than
# the slow time constant alone would say, because the curve starts flat: the fast mode
# first has to turn the heading. The MPC's prediction horizon,
# $N_pT = 0.6$ s, is much shorter than these time constants: the controller is gentle on
# positions, which lesson 05's constraints and lesson 08's wave comparison come back to.
#
# `progress()` lists the exercises you have solved so far.
#
# ## Summary
#
# * The guidance model (32) is the error kinematics (24) plus first-order lags (31)
#   standing in for the inner loops; (34) is its forward-Euler discretisation with
#   $C_k = I$, and $k_y$, $k_z$ (with the switch at $\pi/12$) change with the attitude
#   errors every step.
# * The linearised model's poles are the eigenvalues of its Jacobian $A_c$ (Exercise 2);
#   exact sampling maps each pole to $z = e^{sT}$, Euler to $1 + sT$. Open loop, the
#   position errors do not decay.
# * The unconstrained MPC is a state feedback $u_k = -Kx_k$, the first move of the
#   minimiser of (41) (Exercise 3); its closed-loop poles lie inside the unit circle, two
#   of them close to $z = 1$.
# * Each pole $z$ has a time constant (Exercise 4): the slow ones are those of the
#   position errors, and they grow where $k_y$ is small.
