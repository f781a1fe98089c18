# %% [markdown]
# # Lesson 07 — Cascade stability checks with python-control (56)–(57)
#
# **What you will learn**
#
# * the unconstrained MPC as a plain state feedback $u_k = -Kx_k$ and its closed-loop
#   poles;
# * a Lyapunov matrix for that loop from `control.dlyap` (and the transpose trap);
# * the poles of the linearised sliding loops;
# * the cascade: the MPC closed around the *real* (linearised) pitch loop instead of
#   the first-order lag (31) it was designed on — interconnection, poles and margins;
# * what "uniformly ultimately bounded" (UUB) looks like in numbers, in waves.
#
# Three exercises: closed-loop poles, a Lyapunov matrix, and a gain that meets a pole
# target.

# %%
import math
import os
import tempfile
from pathlib import Path

import control
import matplotlib.pyplot as plt
import numpy as np

from auvlab.controllers.adsmc import pitch_law
from auvlab.exercises import (
    check_feedback_poles,
    check_lyapunov_matrix,
    check_pole_placement_gain,
    pitch_loop_jacobian,
    surge_loop_jacobian,
)
from auvlab.experiments import paper_scenario
from auvlab.guidance.mpc import model_matrices, unconstrained_feedback_gain
from auvlab.params import ControllerGains, MPCSettings, Remus100
from auvlab.simulation import simulate
from auvlab.vehicle.remus100 import NominalModel
from auvlab.vehicle.waves import WaveField

OUT = Path(os.environ.get("AUVLAB_LESSON_OUTPUT", Path(tempfile.gettempdir()) / "auvlab_lessons"))
OUT.mkdir(parents=True, exist_ok=True)
T, u_rd = 0.1, 1.0
mpc = MPCSettings()

# %% [markdown]
# ## 1. The unconstrained MPC is a state feedback
#
# Without active constraints the minimiser of (43) is $U^* = -E^{-1}F$ with
# $F = \Theta^T\bar Q\Psi x$: linear in $x$. Keeping the first move gives
# $u_k = -Kx_k$, $K = [I_2\ 0\ \cdots]\,E^{-1}\Theta^T\bar Q\Psi$.

# %%
A, B = model_matrices(0.0, 0.0, u_rd, T, mpc.T1, mpc.T2)
K = unconstrained_feedback_gain(mpc, u_rd, T)
print("K =\n", np.round(K, 4))

# %% [markdown]
# ### Exercise 1 — closed-loop poles
#
# What are the poles of $x_{k+1} = Ax_k + Bu_k$ under $u_k = -Kx_k$?

# %%
my_poles = np.linalg.eigvals(A + B @ K)  # TODO: check the sign convention
print(check_feedback_poles(A, B, K, my_poles))

# %%
closed = control.ss(A - B @ K, B, np.eye(4), 0, dt=T)
print("|poles| =", np.round(np.abs(control.poles(closed)), 4))

# %% [markdown]
# All four poles lie inside the unit circle, but two are close to it (about 0.99): with
# $N_p T = 0.6$ s of horizon the MPC is a gentle controller, the position errors decay
# with time constants of ten seconds or more.
#
# ## 2. A Lyapunov matrix
#
# A stable discrete loop $x_{k+1} = A_{cl}x_k$ has, for every $Q > 0$, a unique $P > 0$
# with $A_{cl}^TPA_{cl} - P + Q = 0$; then $V(x) = x^TPx$ decreases by $x^TQx$ per step.
#
# ### Exercise 2 — find $P$
#
# Careful: `control.dlyap(A, Q)` solves $AXA^T - X + Q = 0$.

# %%
A_cl = A - B @ K
Q_lyap = np.eye(4)
my_P = control.dlyap(A_cl, Q_lyap)  # TODO: this solves the transposed equation
print(check_lyapunov_matrix(A_cl, Q_lyap, my_P))

# %% [markdown]
# ### Exercise 3 — a gain for a pole target
#
# Suppose you want the discrete poles at $0.95, 0.9, 0.85, 0.8$ (faster than the MPC).
# Find a $K$ with $\mathrm{eig}(A - BK)$ at those values (hint: `control.place`).

# %%
target = [0.95, 0.9, 0.85, 0.8]
my_K = np.zeros((2, 4))  # TODO
print(check_pole_placement_gain(A, B, my_K, target))

# %% [markdown]
# ## 3. The linearised sliding loops
#
# Each ADSMC loop, linearised on the exact model (18) at its operating point, is a
# linear system; `auvlab.exercises` has numerical Jacobians of the library's laws.

# %%
print("surge loop (u_r, X_tau, d_hat_u):      ", np.round(np.linalg.eigvals(
    surge_loop_jacobian()), 4))
print("pitch loop (theta, q, delta_s, d_hat_q):", np.round(np.linalg.eigvals(
    pitch_loop_jacobian()), 4))

# %% [markdown]
# All poles are in the left half plane. The pitch loop has a lightly damped pair near
# $-0.29 \pm 1.0j$ and a very slow adaptive pole: its response to $\theta_{ed}$ is
# **not** the first-order lag $1/(T_1s + 1)$ the MPC assumes in (31).
#
# ## 4. The cascade: MPC around the real pitch loop
#
# The vertical channel: state $[z_e, \theta, q, \delta_s, \hat d_q]$ on a level path
# ($\theta_e = \theta$), input $\theta_{ed}$, with $\dot z_e = -u_{rd}\sin\theta$.
# Linearise it, discretise with a zero-order hold (the command *is* held over $T$),
# and close it with the MPC's vertical row of $K$.

# %%
gains = ControllerGains()
model = NominalModel.from_vehicle(Remus100(), u_rd)


def vertical_rhs(x, theta_ed):
    z, th, q, ds, dh = x
    q_dot = (model.F_q(q) * q + model.F_M * model.restoring_moment(th)
             + model.F_M * model.fin_gain_pitch(u_rd) * ds)
    out = pitch_law(th, th, theta_ed, q, q_dot, 0.0, ds, dh, u_rd, 0.0, model, gains)
    return np.array([-u_rd * math.sin(th), q, q_dot, out.actuator_rate, out.estimate_rate])


h = 1e-6
x0 = np.zeros(5)
A_v = np.column_stack([(vertical_rhs(x0 + h * e, 0.0) - vertical_rhs(x0 - h * e, 0.0)) / (2 * h)
                       for e in np.eye(5)])
B_v = ((vertical_rhs(x0, h) - vertical_rhs(x0, -h)) / (2 * h)).reshape(5, 1)
C_v = np.array([[1.0, 0, 0, 0, 0], [0, 1.0, 0, 0, 0]])  # outputs z_e, theta_e
inner = control.ss(A_v, B_v, C_v, np.zeros((2, 1)), inputs=["theta_ed"],
                   outputs=["z_e", "theta_e"], states=["z_e", "theta", "q", "delta_s", "d_hat_q"])
inner_d = control.c2d(inner, T, method="zoh")
K_v = K[0:1, [1, 2]]  # theta_ed = -K_v [z_e, theta_e]
cascade = control.feedback(inner_d, K_v)  # negative feedback through the MPC gain
print("cascade |poles|:", np.round(np.sort(np.abs(control.poles(cascade))), 5))

# %% [markdown]
# The same loop with `control.interconnect`, naming the signals (useful when loops get
# bigger); a summing junction adds an external input, an extra pitch command:

# %%
plant_block = control.ss(inner_d.A, inner_d.B, inner_d.C, inner_d.D, dt=T,
                         inputs=["theta_ed"], outputs=["z_e", "theta_e"], name="pitch_loop")
adder = control.summing_junction(inputs=["theta_mpc", "theta_extra"], output="theta_ed",
                                 dt=T, name="sum")
mpc_block = control.ss([], [], [], -K_v, dt=T, inputs=["z_e", "theta_e"],
                       outputs=["theta_mpc"], name="mpc")
closed_ic = control.interconnect([plant_block, mpc_block, adder], inplist=["theta_extra"],
                                 outlist=["z_e"], inputs=["theta_extra"], outputs=["z_e"])
print("same poles:", np.allclose(np.sort(np.abs(control.poles(closed_ic))),
                                 np.sort(np.abs(control.poles(cascade)))))

# %% [markdown]
# Break the loop at the command $\theta_{ed}$: the loop transfer is
# $L(z) = K_v G(z)$. Its gain and phase margins say how much extra inner-loop gain or
# lag the cascade tolerates:

# %%
L = control.ss(inner_d.A, inner_d.B, K_v @ inner_d.C, 0, dt=T)
gm, pm, wcg, wcp = control.stability_margins(L, method="frd")[:4]
print(f"gain margin {gm:.2f} ({20 * math.log10(gm):.1f} dB) at {wcg:.2f} rad/s, "
      f"phase margin {pm:.1f} deg at {wcp:.2f} rad/s")

design = control.ss(*model_matrices(0, 0, u_rd, T, mpc.T1, mpc.T2), np.eye(4), 0, dt=T)
t_step = np.arange(0, 15, T)
lag = control.step_response(design[2, 0], t_step)
real = control.step_response(inner_d[1, 0], t_step)
fig, ax = plt.subplots(figsize=(7, 3.5))
ax.plot(lag.time, lag.outputs, label=r"MPC's model (31): $T_1 = 1$ s lag")
ax.plot(real.time, real.outputs, "--", label="linearised ADSMC pitch loop")
ax.set(xlabel="t (s)", ylabel=r"$\theta_e$ for a unit $\theta_{ed}$",
       title="what the MPC assumes vs what the inner loop does")
ax.legend()
fig.tight_layout()
fig.savefig(OUT / "07_inner_loop.png", dpi=80)

# %% [markdown]
# The linearised cascade is stable with comfortable margins, even though the inner
# loop overshoots by about 40 % and rings for ~12 s where the MPC expects a clean 1 s
# lag. This is the
# content of the cascade argument (56)–(57): the kinematic loop is stable on its own and
# the inner-loop errors $d_{e1} = [\tilde d_x, \tilde u_r, \tilde\theta_e, \tilde\psi_e]$
# enter it as a bounded, decaying perturbation. On the coupled plant and far from the
# linearisation point the margins shrink — the theory page describes the pitch limit
# cycle the full nonlinear loop shows with the paper's gains.
#
# ## 5. Uniformly ultimately bounded, in numbers
#
# In waves $d_y, d_z \ne 0$ never vanish, so the errors cannot converge to zero: (57)
# only promises they end up, and stay, inside a bound. For the along-track error the
# paper's own estimate follows from $\dot V_1 \le -2k_{V_1}V_1 + \Delta_{V_1}$ with
# $k_{V_1} = \min(k_1 - \tfrac12, k_{xp} - 1)$, $\Delta_{V_1} = \tfrac12\bar d_x^2$:
# ultimately $V_1 \le \Delta_{V_1}/(2k_{V_1})$, so $|x_e| \le \bar d_x/\sqrt{2k_{V_1}}$.
# Measure it on a short MPC run in the paper's 1 m wave:

# %%
sc = paper_scenario("wave_mpc").with_changes(run={"duration": 90.0})
traj = simulate(sc)
late = traj.t >= 45.0
bound_meas = {n: float(np.max(np.abs(traj[n][late]))) for n in ("x_e", "y_e", "z_e")}
d_bar = WaveField.from_settings(sc.waves).velocity_bound(zeta=float(np.min(traj["zeta"])))
k_V1 = min(gains.k1 - 0.5, gains.k_xp - 1.0)
print(f"wave velocity bound at the run's shallowest depth: {d_bar:.3f} m/s")
print(f"paper's UUB estimate for x_e: {d_bar / math.sqrt(2 * k_V1):.2f} m "
      f"(k_V1 = {k_V1:.2f})")
for n, v in bound_meas.items():
    print(f"measured max |{n}| after 45 s: {v:.3f} m")

fig, ax = plt.subplots(figsize=(8, 3.5))
for n in ("x_e", "y_e", "z_e"):
    ax.plot(traj.t, traj[n], lw=0.9, label=n)
ax.axhspan(-sc.guidance.mpc.Delta_L, sc.guidance.mpc.Delta_L, color="0.9",
           label=r"boundary layer $\Delta_L$")
ax.set(xlabel="t (s)", ylabel="m", ylim=(-2, 2), title="errors in a 1 m wave: bounded, not zero")
ax.legend(ncol=4)
fig.tight_layout()
fig.savefig(OUT / "07_uub.png", dpi=80)

# %% [markdown]
# The measured errors settle into a band of a few tenths of a metre and stay there —
# UUB — well inside the paper's conservative estimate, which only uses the bound of
# the disturbance, not its structure.
#
# ## Summary
#
# * Unconstrained, the MPC is $u = -Kx$; its closed loop is stable (poles inside the
#   unit circle) and has a Lyapunov matrix $P$ from `dlyap` (mind the transpose).
# * The linearised ADSMC loops are stable; the pitch loop is not the clean lag the MPC
#   assumes, yet the cascade around it keeps good gain and phase margins.
# * In waves the errors are uniformly ultimately bounded: they enter a band and stay.
