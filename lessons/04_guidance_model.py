# %% [markdown]
# # Lesson 04 — The linearised guidance model (32)–(35)
#
# **What you will learn**
#
# * how the error kinematics (24) and the first-order attitude lags (31) give the
#   guidance model (32), and its forward-Euler discretisation (34);
# * how to write $(A_k, B_k)$ as a discrete python-control state-space system with
#   `dt = T`, and read its poles and controllability;
# * how $k_y$ and $k_z$ — and hence $A_k$ — vary with the attitude errors: the "LTV"
#   of LTV-MPC.
#
# There are two exercises; `auvlab.exercises` checks your answers.

# %%
import math
import os
import tempfile
from pathlib import Path

import control
import matplotlib.pyplot as plt
import numpy as np

from auvlab.exercises import check_model_matrices, check_poles
from auvlab.guidance.mpc import coupling_gains, model_matrices
from auvlab.params import MPCSettings

OUT = Path(os.environ.get("AUVLAB_LESSON_OUTPUT", Path(tempfile.gettempdir()) / "auvlab_lessons"))
OUT.mkdir(parents=True, exist_ok=True)

mpc = MPCSettings()  # the paper's T1 = T2 = 1 s, Nc = 3, Np = 6
T, u_rd = 0.1, 1.0

# %% [markdown]
# ## 1. From the error model to (32)
#
# The cross-track and vertical errors obey (24): $\dot y_e = u_r\sin\psi_e\cos\theta_e +
# d_y$ and $\dot z_e = -u_r\sin\theta_e + d_z$. The dynamic controllers are modelled as
# first-order lags of the commanded approach angles (31),
# $\dot\theta_e = (\theta_{ed}-\theta_e)/T_1$, $\dot\psi_e = (\psi_{ed}-\psi_e)/T_2$.
# Writing $\sin\psi_e\cos\theta_e = k_y\psi_e$ and $\sin\theta_e = k_z\theta_e$ gives (32),
#
# $$\dot x = \begin{bmatrix} u_r k_y \psi_e + d_y\\ -u_r k_z\theta_e + d_z\\
#   (\theta_{ed}-\theta_e)/T_1\\ (\psi_{ed}-\psi_e)/T_2\end{bmatrix},\qquad
#   x = [y_e, z_e, \theta_e, \psi_e]^T,\ u = [\theta_{ed}, \psi_{ed}]^T,$$
#
# with $k_y = \cos\theta_e\,\sin\psi_e/\psi_e$ and $k_z = \sin\theta_e/\theta_e$, replaced by
# $\cos\theta_e$ and $1$ when the angle is below $\pi/12$ (text under (32)).
#
# ## 2. How $k_y$, $k_z$ vary with the angles

# %%
angles = np.linspace(-math.pi / 2, math.pi / 2, 401)
k_y_curve = [coupling_gains(0.0, a)[0] for a in angles]
k_z_curve = [coupling_gains(a, 0.0)[1] for a in angles]
k_y_tilted = [coupling_gains(0.3, a)[0] for a in angles]
fig, ax = plt.subplots(figsize=(7, 3.8))
ax.plot(np.degrees(angles), k_y_curve, label=r"$k_y(\theta_e=0, \psi_e)$")
ax.plot(np.degrees(angles), k_y_tilted, ":", label=r"$k_y(\theta_e=0.3, \psi_e)$")
ax.plot(np.degrees(angles), k_z_curve, "--", label=r"$k_z(\theta_e)$")
ax.axvspan(-15, 15, color="0.9", label=r"$|\cdot| \leq \pi/12$: held")
ax.set(xlabel="angle (deg)", ylabel="gain", title="the LTV gains of (32)")
ax.legend()
fig.tight_layout()
fig.savefig(OUT / "04_gains.png", dpi=80)
print("k_y, k_z at (theta_e, psi_e) = (0.5, 1.0):", coupling_gains(0.5, 1.0))

# %% [markdown]
# At large heading errors the vehicle closes the cross-track gap more slowly per
# radian of $\psi_e$ ($k_y$ falls to $2/\pi$ at 90°) — the model knows that turning
# further has diminishing returns. Note the small jump (about 1 %) at the $\pi/12$ switch.
#
# ## 3. Discretisation (34)
#
# Forward Euler with sample time $T$ gives $x_{k+1} = A_k x_k + B_k u_k$ with
#
# $$A_k = \begin{bmatrix} 1 & 0 & 0 & T u_{rd}k_y\\ 0 & 1 & -T u_{rd}k_z & 0\\
#   0 & 0 & 1-T/T_1 & 0\\ 0 & 0 & 0 & 1-T/T_2\end{bmatrix},\quad
#   B_k = \begin{bmatrix} 0 & 0\\ 0 & 0\\ T/T_1 & 0\\ 0 & T/T_2\end{bmatrix},\quad
#   C_k = I_4 .$$
#
# ### Exercise 1 — write $A_k$ and $B_k$
#
# Complete `my_model_matrices`. The checker compares one step of your model with one
# Euler step of (32) at four operating points (inside and outside the $\pi/12$ switch).
# The placeholder below is wrong on purpose; the checker tells you so.

# %%
def my_model_matrices(theta_e, psi_e, u_rd, T, T1, T2):
    """(A_k, B_k) of eq. (34)."""
    A = np.eye(4)  # TODO: fill in the couplings T u_rd k_y, -T u_rd k_z and the lags
    B = np.zeros((4, 2))  # TODO: the inputs enter the angle rows
    return A, B


print(check_model_matrices(my_model_matrices))

# %% [markdown]
# (Stuck? `auvlab.exercises.solutions.model_matrices` is one answer;
# `auvlab.guidance.mpc.model_matrices` is the library's.)
#
# ## 4. The model as a python-control system

# %%
A, B = model_matrices(0.0, 0.0, u_rd, T, mpc.T1, mpc.T2)
sys_d = control.ss(A, B, np.eye(4), np.zeros((4, 2)), dt=T)
print(sys_d)

# %% [markdown]
# ### Exercise 2 — the open-loop poles
#
# What are the poles of $x_{k+1} = A_k x_k$? Replace the placeholder.

# %%
my_poles = np.zeros(4)  # TODO: the eigenvalues of A
print(check_poles(A, my_poles))

# %%
print("control.poles:", control.poles(sys_d))

# %% [markdown]
# Two poles sit at $z = 1$: the position errors are pure integrators of the attitude
# errors — left alone, a heading error makes $y_e$ grow without bound. The other two,
# at $1 - T/T_i = 0.9$, are the attitude lags, $e^{-T/T_i} \approx 0.905$ in exact
# discretisation: forward Euler is close for $T \ll T_i$.

# %%
A_c = np.array([[0, 0, 0, u_rd], [0, 0, -u_rd, 0], [0, 0, -1 / mpc.T1, 0],
                [0, 0, 0, -1 / mpc.T2]])
B_c = np.array([[0, 0], [0, 0], [1 / mpc.T1, 0], [0, 1 / mpc.T2]])
sys_c = control.ss(A_c, B_c, np.eye(4), np.zeros((4, 2)))  # (32) linearised at 0
exact = control.c2d(sys_c, T, method="zoh")
print("zero-order-hold poles:", np.round(control.poles(exact), 5))

# %% [markdown]
# ## 5. Controllability
#
# Both inputs only reach the angle rows of $B_k$, yet the positions are controllable
# through the couplings $T u_{rd} k_y$, $-T u_{rd} k_z$:

# %%
Wc = control.ctrb(A, B)
print("rank of [B, AB, A^2B, A^3B] =", np.linalg.matrix_rank(Wc, tol=1e-8), "of 4")
for th, ps in ((0.0, 0.0), (0.5, 1.2), (math.pi / 2, 0.0)):
    Ak, Bk = model_matrices(th, ps, u_rd, T, mpc.T1, mpc.T2)
    print(f"theta_e={th:.3f}, psi_e={ps:.2f}: k_y, k_z = "
          f"{np.round(coupling_gains(th, ps), 4)}, "
          f"rank {np.linalg.matrix_rank(control.ctrb(Ak, Bk), tol=1e-8)}")

# %% [markdown]
# Controllability is lost only where $k_y = 0$ (here $\theta_e \to \pi/2$: a vertical
# vehicle cannot steer sideways by heading). The bound $|\theta_{ed}| \le \pi/4$ of (36)
# keeps the MPC well away from it.
#
# ## Summary
#
# * The guidance model (32) is the error kinematics plus first-order lags standing in
#   for the inner loops; (34) is its Euler discretisation with $C_k = I$.
# * Open loop it has two integrators ($z = 1$) and two lags ($z = 1 - T/T_i$).
# * It is controllable through the couplings $k_y, k_z$, which change with the
#   attitude errors every step: the model is linear *time-varying*.
