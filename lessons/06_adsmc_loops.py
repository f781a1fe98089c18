# %% [markdown]
# # Lesson 06 — The ADSMC loops (44)–(55)
#
# **What you will learn**
#
# * the *dynamic* sliding-mode surge law (44)–(46): a sliding surface that contains the
#   acceleration, a law for the **rate** of the thrust, and an adaptive estimate of the
#   disturbance;
# * what the adaptive estimate $\hat d_u$ does against a constant unknown force;
# * how the switching gain $\varepsilon = k_2(1 - e^{-k_3|s|})$ trades robustness for
#   chattering, as $k_3$ grows;
# * the Lyapunov functions $V$ and their derivatives along a closed-loop run on the
#   exact model (18), loop by loop (pitch (48)–(51), yaw (52)–(55)).
#
# Two exercises: the switching gain, and the poles of the linearised surge loop.

# %%
import math
import os
import tempfile
from dataclasses import replace
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from auvlab.controllers.adsmc import surge_law
from auvlab.exercises import check_surge_loop_poles, check_switching_gain, surge_loop_jacobian
from auvlab.params import ControllerGains, Remus100, Scenario
from auvlab.simulation import I_DR, I_DS, ClosedLoop
from auvlab.vehicle.remus100 import NominalModel

OUT = Path(os.environ.get("AUVLAB_LESSON_OUTPUT", Path(tempfile.gettempdir()) / "auvlab_lessons"))
OUT.mkdir(parents=True, exist_ok=True)

gains = ControllerGains()  # the paper's Sec. 5.2 gains
model = NominalModel.from_vehicle(Remus100(), u_rd=1.0)

# %% [markdown]
# ## 1. The surge loop alone
#
# With $\tilde u_r = u_r - u_{rd}$ the sliding variable (44) is
# $s_1 = c_1\tilde u_r + \dot{\tilde u}_r$ — it contains the *measured* acceleration.
# The law (46) gives the thrust **rate**,
#
# $$\dot X_\tau = \frac{1}{F_X}\Big[-c_1(F_u u_r + F_X X_\tau + \hat d_u)
#   - \tfrac{d}{dt}(F_u u_r) - \tilde u_r - k_5 s_1 - \varepsilon_2\,\mathrm{sgn}(s_1)\Big],
#   \qquad \dot{\hat d}_u = k_4 c_1 s_1,$$
#
# and with $V_2 = \tfrac12\tilde u_r^2 + \tfrac{1}{2k_4}\tilde d_u^2 + \tfrac12 s_1^2$ (45) it
# gives $\dot V_2 = -c_1\tilde u_r^2 - k_5 s_1^2 - \varepsilon_2|s_1| \le 0$ when $d_u$ is
# constant. Let us fly it on (18) with an unknown constant $d_u = -0.05\ \mathrm{m/s^2}$
# (a drag 10 % stronger than the model's, say), from $u_r = 0.8$ m/s.

# %%
def surge_run(g, d_u=-0.05, duration=60.0, dt=0.01, u0=0.8, wobble=0.0):
    """(t, u_r, X_tau, d_hat_u, s1, V, X_tau rate) of the surge loop on (18) + d_u(t)."""
    def disturbance(t):
        return d_u + wobble * math.sin(2.0 * t)

    def f(t, x):
        u, X, dh = x
        u_dot = model.F_u(u) * u + model.F_X * X + disturbance(t)
        out = surge_law(u, u_dot, X, dh, 1.0, model, g)
        return np.array([u_dot, out.actuator_rate, out.estimate_rate]), out

    x = np.array([u0, model.trim_thrust(1.0), 0.0])
    rows = []
    for k in range(int(round(duration / dt))):
        t = k * dt
        k1, out = f(t, x)
        rows.append((t, *x, out.s, out.V, out.actuator_rate))
        k2, _ = f(t + dt / 2, x + dt / 2 * k1)
        k3, _ = f(t + dt / 2, x + dt / 2 * k2)
        k4, _ = f(t + dt, x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return np.array(rows).T


t, u, X, dh, s1, V, Xdot = surge_run(gains)
print(f"u_r(60 s) = {u[-1]:.5f} m/s, d_hat_u(60 s) = {dh[-1]:.4f} (true -0.05), "
      f"V: {V[0]:.4f} -> {V[-1]:.2e}")

fig, axes = plt.subplots(1, 4, figsize=(15, 3.3))
axes[0].plot(t, u)
axes[0].set(title=r"$u_r$ (m/s)", xlabel="t (s)")
axes[1].plot(t, s1)
axes[1].set(title=r"sliding variable $s_1$", xlabel="t (s)")
axes[2].plot(t, dh, label=r"$\hat d_u$")
axes[2].axhline(-0.05, color="k", ls=":", label="true $d_u$")
axes[2].set(title="adaptive estimate", xlabel="t (s)")
axes[2].legend()
axes[3].semilogy(t, V)
axes[3].set(title=r"$V_2$ (45)", xlabel="t (s)")
fig.tight_layout()
fig.savefig(OUT / "06_surge.png", dpi=80)

# %% [markdown]
# The surface $s_1$ is reached within seconds; the speed error then decays at the rate
# set by $c_1$; the estimate $\hat d_u$ creeps to the true value more slowly (its gain
# $k_4 c_1 = 0.2$ is small), and $V_2$ never increases.
#
# ### Exercise 1 — the switching gain
#
# Every loop uses $\varepsilon = k_2(1 - e^{-k_3|s|})$: zero on the surface, $k_2$ far
# from it. Write it.

# %%
def my_switching_gain(s, k2, k3):
    return k2 * (1.0 - math.exp(-k3 * s))  # TODO: something is missing for s < 0


print(check_switching_gain(my_switching_gain))

# %% [markdown]
# ## 2. Chattering against $k_3$
#
# As $k_3 \to \infty$, $\varepsilon\,\mathrm{sgn}(s)$ becomes the discontinuous
# $k_2\,\mathrm{sgn}(s)$ of classic sliding mode: robust, but a *digital* controller
# that updates every $T_c$ and holds its output in between then overshoots the surface
# at every sample — chattering. Near $s = 0$ the term acts like a gain $k_2k_3$ on $s$,
# so trouble starts roughly when $k_2k_3T_c$ is of order one. The paper's $k_3 = 30$
# ($k_2k_3 = 6\ \mathrm{s^{-1}}$) is far from it. Here the surge law runs at 20 Hz
# ($T_c = 0.05$ s) with its rates held, against a wobbling disturbance. Since the law
# is *dynamic*, the chattering lands in $\dot X_\tau$; $X_\tau$ itself only zig-zags.

# %%
def digital_surge_run(g, Tc=0.05, duration=30.0, dt=0.005, wobble=0.02, d_u=-0.05):
    """Surge loop with the law sampled every Tc and held; plant stepped every dt."""
    x = np.array([0.8, model.trim_thrust(1.0), 0.0])
    rows = []
    for k in range(int(round(duration / Tc))):
        t0 = k * Tc
        u, X, dh = x
        u_dot = model.F_u(u) * u + model.F_X * X + d_u + wobble * math.sin(2 * t0)
        out = surge_law(u, u_dot, X, dh, 1.0, model, g)
        rows.append((t0, u, X, out.s, out.actuator_rate))
        for j in range(int(round(Tc / dt))):
            u, X, dh = x
            u_dot = model.F_u(u) * u + model.F_X * X + d_u + wobble * math.sin(2 * (t0 + j * dt))
            x = np.array([u + dt * u_dot, X + dt * out.actuator_rate, dh + dt * out.estimate_rate])
    return np.array(rows).T


print("   k3  | k2 k3 Tc | sign flips of s1 (t > 5 s) | mean |change of X_tau'| per sample")
chatter = {}
for k3 in (3.0, 30.0, 300.0, 1000.0):
    res = digital_surge_run(replace(gains, k3=k3))
    chatter[k3] = res
    late = res[0] > 5.0
    flips = int(np.sum(np.diff(np.sign(res[3][late])) != 0))
    print(f" {k3:6.0f} | {gains.k2 * k3 * 0.05:8.2f} | {flips:26d} | "
          f"{np.mean(np.abs(np.diff(res[4][late]))):.3f} N/s")

fig, ax = plt.subplots(figsize=(8, 3.3))
for k3, res in chatter.items():
    ax.step(res[0], res[4], where="post", lw=0.8, label=f"$k_3$ = {k3:g}")
ax.set(xlim=(10, 13), xlabel="t (s)", ylabel=r"$\dot X_\tau$ (N/s)",
       title="thrust rate of a 20 Hz surge law: chattering grows with $k_3$")
ax.legend()
fig.tight_layout()
fig.savefig(OUT / "06_chattering.png", dpi=80)

# %% [markdown]
# For $k_3 \le 30$ the sign of $s_1$ changes only as often as the disturbance does; for
# $k_3 = 300$ and beyond it flips at almost every sample and the thrust rate rattles.
# (The simulator integrates the laws continuously, so it never shows this: chattering
# is a property of the implementation as much as of the law.)
#
# %% [markdown]
# ## 3. Linearised surge loop
#
# Near the surface $\varepsilon\,\mathrm{sgn}(s) \approx k_2k_3\,s$, so the loop is
# linear in $(\tilde u_r, s_1, \tilde d_u)$. With $d_u$ constant, work out
# $\dot{\tilde u}_r$, $\dot s_1$ and $\dot{\tilde d}_u$ from (44)–(46) and give the three
# poles.
#
# ### Exercise 2 — poles of the linearised surge loop

# %%
c1, k2, k3, k4, k5 = gains.c1, gains.k2, gains.k3, gains.k4, gains.k5
my_A = np.array([[-c1, 1.0, 0.0],
                 [0.0, -k5, 0.0],  # TODO: two entries of this row are missing
                 [0.0, -k4 * c1, 0.0]])
my_poles = np.linalg.eigvals(my_A)
print(check_surge_loop_poles(my_poles, gains))

# %% [markdown]
# The checker linearises the library's `surge_law` on (18) numerically. You can look at
# that Jacobian too (in the coordinates $u_r, X_\tau, \hat d_u$; its eigenvalues are the
# same):

# %%
print(np.round(np.linalg.eigvals(surge_loop_jacobian(gains)), 4))

# %% [markdown]
# One pole is slow (about $-0.06\ \mathrm{s^{-1}}$): the adaptation, whose gain $k_4c_1$
# is small — it is why $\hat d_u$ took tens of seconds in section 1. The other two are
# set by $c_1$ and the linearised reaching gain $k_5 + k_2k_3$.
#
# ## 4. $V$ and $\dot V$ along a closed-loop run, loop by loop
#
# Now the whole cascade (`ClosedLoop`) on the exact model (`plant.model = "nominal"`,
# $d = 0$) and a straight level path ($q_F = r_F = 0$), the conditions of the paper's
# derivations. Every loop's $V$ is recorded; $\dot V$ is the directional derivative of
# $V$ along the state derivative, compared with the closed forms printed under
# (46), (51), (55).

# %%
sc = Scenario().with_changes(
    plant={"model": "nominal"}, guidance={"law": "los", "los": {"lookahead": 10.0}},
    path={"waypoints": ((0.0, 0.0, 5.0), (100.0, 0.0, 5.0), (200.0, 0.0, 5.0))},
    initial={"xi": 5.0, "eta": 3.0, "zeta": 4.0, "psi": 0.3, "surge": 0.8},
    run={"duration": 30.0})
loop = ClosedLoop(sc)
x = loop.initial_state()
T, n_sub = sc.run.guidance_period, 10
dt = T / n_sub
rows = []
for k in range(int(sc.run.duration / T)):
    cmd = loop.guidance_step(x)
    for j in range(n_sub):
        t_now = k * T + j * dt
        if j == n_sub // 2:  # one sample per guidance period, mid-way (command held)
            f = loop.derivative(t_now, x, cmd.theta_ed, cmd.psi_ed)
            rec, plus, minus = {}, {}, {}
            loop.derivative(t_now, x, cmd.theta_ed, cmd.psi_ed, rec)
            h = 1e-6
            loop.derivative(t_now, [a + h * b for a, b in zip(x, f, strict=True)],
                            cmd.theta_ed, cmd.psi_ed, plus)
            loop.derivative(t_now, [a - h * b for a, b in zip(x, f, strict=True)],
                            cmd.theta_ed, cmd.psi_ed, minus)
            vdot = {n: (plus[n] - minus[n]) / (2 * h) for n in ("V_surge", "V_pitch", "V_yaw")}
            eps = {n: gains.k2 * (1 - math.exp(-gains.k3 * abs(rec[n])))
                   for n in ("s1", "s2", "s3")}
            tt = rec["theta_e"] - cmd.theta_ed
            qt = x[8] + gains.k6 * tt
            pt = rec["psi_e"] - cmd.psi_ed
            rt = x[9] + gains.k9 * pt * math.cos(x[3])
            closed = {
                "V_surge": -gains.c1 * (x[5] - 1) ** 2 - gains.k5 * rec["s1"] ** 2
                - eps["s1"] * abs(rec["s1"]),
                "V_pitch": -gains.k6 * tt**2 - gains.c2 * qt**2 - gains.k8 * rec["s2"] ** 2
                - eps["s2"] * abs(rec["s2"]),
                "V_yaw": -gains.k9 * pt**2 - gains.c3 * rt**2 - gains.k11 * rec["s3"] ** 2
                - eps["s3"] * abs(rec["s3"]),
            }
            saturated = max(abs(x[I_DS]), abs(x[I_DR])) >= loop.fin_limit - 1e-6
            rows.append((t_now, rec, vdot, closed, saturated))
        x = loop.rk4_step(t_now, x, dt, cmd.theta_ed, cmd.psi_ed)

fig, axes = plt.subplots(2, 3, figsize=(14, 6), sharex=True)
tt_ = np.array([r[0] for r in rows])
sat = np.array([r[4] for r in rows])
for i, name in enumerate(("V_surge", "V_pitch", "V_yaw")):
    axes[0, i].semilogy(tt_, [r[1][name] for r in rows])
    axes[0, i].set(title=name)
    num = np.array([r[2][name] for r in rows])
    cf = np.array([r[3][name] for r in rows])
    axes[1, i].plot(tt_, num, label=r"numerical $\dot V$")
    axes[1, i].plot(tt_, cf, "--", label="closed form")
    axes[1, i].set(xlabel="t (s)", ylim=(min(cf.min(), 0) * 1.1 - 1e-6, 1e-3))
    ok = ~sat
    print(f"{name}: max V-dot {num[ok].max():+.2e} (fins free), "
          f"max |numerical - closed form| {np.max(np.abs(num[ok] - cf[ok])):.1e}, "
          f"{np.sum(sat)} samples with a fin at its limit")
axes[1, 0].legend()
fig.tight_layout()
fig.savefig(OUT / "06_lyapunov.png", dpi=80)

# %% [markdown]
# Away from fin saturation (where anti-windup holds the fin and the derivation no longer
# applies), $\dot V \le 0$ in every loop and matches the closed form to numerical
# precision. $V$ jumps only at the 0.1 s guidance samples, when $\theta_{ed}$ and
# $\psi_{ed}$ step — the impulses of their derivatives are ignored by design (see the
# theory page).
#
# ## Summary
#
# * Dynamic sliding mode: the laws give $\dot X_\tau, \dot\delta_s, \dot\delta_r$; the
#   actuators are integrated, so they stay smooth.
# * The surfaces contain measured accelerations; the adaptive estimates absorb constant
#   disturbances ($\hat d_u \to d_u$).
# * $k_3$ sets how close $\varepsilon\,\mathrm{sgn}(s)$ is to a discontinuous switch:
#   larger $k_3$, more chattering in the actuator rates.
# * On the exact model each loop's $\dot V$ is the negative closed form of the paper.
