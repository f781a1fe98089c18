# %% [markdown]
# # Lesson 06 — The ADSMC loops (44)–(55)
#
# **What you will learn**
#
# * the *dynamic* sliding mode of Sec. 4.3: each law gives the **derivative** of its
#   actuator ($\dot X_\tau$, $\dot\delta_s$, $\dot\delta_r$), which is then integrated;
# * the three laws (44)–(55) written out with the dots the printed paper loses;
# * the switching gain $\varepsilon = k_2(1 - e^{-k_3|s|})$, the small-signal gain of the
#   switching term, and why a steep one chatters;
# * the poles of the surge loop linearised near its sliding surface;
# * the Lyapunov function $V_4$ of the pitch loop: you write $\dot V_4$ from the logged
#   signals and check its sign along a run in which the fins saturate.
#
# **Prerequisites**: lesson 03 (the REMUS 100 model (18): $F_u$, $F_X$, $F_q$, $F_M$,
# $k_\delta$, $M_{HS}$) and lesson 04 (the guidance commands $\theta_{ed}, \psi_{ed}$);
# Lyapunov functions and eigenvalues of a $3\times3$ matrix.
#
# **Estimated time**: 60–75 minutes (three exercises).
#
# Exercises: `switching_gain` (the slope of the switching term), `surge_loop_poles`,
# `pitch_vdot`. Each cell runs
# `check(...)`; `hint(name, level)` gives tiered hints for the mistake it found.

# %%
# %matplotlib inline
import math
from dataclasses import replace

import matplotlib.pyplot as plt
import numpy as np

from auvlab.model.control.adsmc import surge_law
from auvlab.model.loop import simulate
from auvlab.model.vehicle import NominalModel
from auvlab.settings.scenario import ControllerGains, Remus100
from auvlab.studies.experiments import paper_scenario
from auvlab.teaching import check, hint, progress  # noqa: F401  (hint: use it when stuck)
from auvlab.teaching.diagrams import cascade_diagram
from auvlab.teaching.interactive import Slider, explore
from auvlab.teaching.lesson06 import LOG_KEYS, pitch_run
from auvlab.teaching.style import save, use_lesson_style

use_lesson_style()
gains = ControllerGains()  # the paper's Sec. 5.2 gains
vehicle = Remus100()
model = NominalModel.from_vehicle(vehicle, u_rd=1.0)
FIN_LIMIT_DEG = math.degrees(vehicle.fin_limit)
print(f"fin limit {FIN_LIMIT_DEG:.0f} deg; gains: {gains}")

# %% [markdown]
# ## 1. Where the loops sit
#
# The guidance law (lesson 04/05) turns the path errors into the commands
# $\theta_{ed}, \psi_{ed}$; the dynamic controller (highlighted) makes the vehicle
# follow them and holds the surge speed $u_{rd}$.

# %%
diagram = cascade_diagram(highlight="adsmc")
save(diagram, "06_cascade")
diagram  # noqa: B018  (a notebook shows the figure)

# %% [markdown]
# ## 2. The three laws, with their dots
#
# The model (18) of lesson 03 reads, per channel,
# $\dot u_r = F_u u_r + F_X X_\tau + d_u$,
# $\dot q = F_q q + F_M M_{HS} + F_M k_\delta \delta_s + d_q$,
# $\dot r = F_r r + F_N k_\delta \delta_r + d_r$, where the $d$'s lump everything the
# model leaves out. The laws are **dynamic**: they give $\dot X_\tau, \dot\delta_s,
# \dot\delta_r$. The printed paper drops several of these dots (and prints
# $\dot{\hat d}$ as $\hat d$); each law below is rebuilt from the $\dot V$ line printed
# under it, as `auvlab.model.control.adsmc` does.
#
# **Surge (44)–(46).** With $\tilde u_r = u_r - u_{rd}$ and $\tilde d_u = d_u - \hat d_u$:
#
# $$s_1 = c_1\tilde u_r + \dot{\tilde u}_r, \qquad
#   V_2 = \tfrac12\tilde u_r^2 + \tfrac{1}{2k_4}\tilde d_u^2 + \tfrac12 s_1^2,$$
#
# $$\dot X_\tau = \frac{1}{F_X}\Big[-c_1\big(F_u u_r + F_X X_\tau + \hat d_u\big)
#   - \tfrac{d}{dt}\big(F_u u_r\big) - \tilde u_r - k_5 s_1
#   - \varepsilon_2\,\mathrm{sgn}(s_1)\Big], \qquad \dot{\hat d}_u = k_4 c_1 s_1,$$
#
# and, with $d_u$ constant, $\dot V_2 = -c_1\tilde u_r^2 - k_5 s_1^2 - \varepsilon_2|s_1|
# \le 0$.
#
# **Pitch (48)–(51).** With $\tilde\theta_e = \theta_e - \theta_{ed}$, the desired pitch
# rate $q_d = \dot\theta_{ed} + q_F - k_6\tilde\theta_e$, $\tilde q = q - q_d$ and
# $\tilde d_q = d_q - \hat d_q$. The pitch error $\theta_e = \theta - \theta_F$ is
# measured from the path's pitch angle, which turns at the rate $q_F$, so
# $\dot\theta_e = q - q_F$ (the kinematics (25); the first-order lag
# $\dot\theta_e = (\theta_{ed} - \theta_e)/T_1$ of lesson 04 is the MPC's model of the
# closed loop, not this identity):
#
# $$V_3 = \tfrac12\tilde\theta_e^2, \qquad s_2 = c_2\tilde q + \dot{\tilde q}
#   + \tilde\theta_e, \qquad
#   V_4 = V_3 + \tfrac12\tilde q^2 + \tfrac{1}{2k_7}\tilde d_q^2 + \tfrac12 s_2^2,$$
#
# $$\dot\delta_s = \frac{1}{F_M k_\delta}\Big[-c_2\big(F_q q + F_M M_{HS}
#   + F_M k_\delta\delta_s + \hat d_q - \dot q_d\big) - \tfrac{d}{dt}\big(F_q q\big)
#   - F_M\dot M_{HS} - F_M\dot k_\delta\,\delta_s + \ddot q_d - \dot{\tilde\theta}_e
#   - \tilde q - k_8 s_2 - \varepsilon_3\,\mathrm{sgn}(s_2)\Big], \qquad
#   \dot{\hat d}_q = k_7 c_2 s_2,$$
#
# and, with $d_q$ constant,
#
# $$\dot V_4 = -k_6\tilde\theta_e^2 - c_2\tilde q^2 - k_8 s_2^2 - \varepsilon_3|s_2| \le 0.$$
#
# ($k_\delta = M_{uu\delta_s}u_r^2 < 0$ depends on $u_r$,
# hence the $\dot k_\delta$ term the paper's constant $k_\delta$ hides.)
#
# **Yaw (52)–(55).** With $\tilde\psi_e = \psi_e - \psi_{ed}$,
# $r_d = (\dot\psi_{ed} + q_F\psi_e\tan\theta_F + r_F - k_9\tilde\psi_e)\cos\theta/\cos\theta_F$,
# $k_r = \tilde\psi_e\cos\theta_F/\cos\theta$, $\tilde r = r - r_d$,
# $\tilde d_r = d_r - \hat d_r$:
#
# $$V_5 = \tfrac12\tilde\psi_e^2, \qquad s_3 = c_3\tilde r + \dot{\tilde r} + k_r, \qquad
#   V_6 = V_5 + \tfrac12\tilde r^2 + \tfrac{1}{2k_{10}}\tilde d_r^2 + \tfrac12 s_3^2,$$
#
# $$\dot\delta_r = \frac{1}{F_N k_\delta}\Big[-c_3\big(F_r r + F_N k_\delta\delta_r
#   + \hat d_r - \dot r_d\big) - \tfrac{d}{dt}\big(F_r r\big) - F_N\dot k_\delta\,\delta_r
#   + \ddot r_d - \dot k_r - \tilde r - k_{11}s_3 - \varepsilon_4\,\mathrm{sgn}(s_3)\Big],
#   \qquad \dot{\hat d}_r = k_{10}c_3 s_3,$$
#
# and $\dot V_6 = -k_9\tilde\psi_e^2 - c_3\tilde r^2 - k_{11}s_3^2 - \varepsilon_4|s_3|
# \le 0$. Every $\varepsilon_i = k_2(1 - e^{-k_3|s|})$ with its own $s$.
#
# Two choices where the paper is silent (see the theory page): the held commands
# $\theta_{ed}, \psi_{ed}$ have $\dot\theta_{ed} = \dot\psi_{ed} = 0$ between the 0.1 s
# guidance samples, and $\dot q_F, \dot r_F$ are neglected. The surfaces contain the
# accelerations $\dot{\tilde u}_r, \dot{\tilde q}, \dot{\tilde r}$, taken as measured.
#
# ### Exercise 1 — the small-signal gain of the switching term
#
# Every law ends with the switching term $\varepsilon(s)\,\mathrm{sgn}(s)$. A
# linearisation (Exercise 2 here, lessons 07 and 10) replaces it near a value $s$ by its
# slope $\frac{d}{ds}\big[\varepsilon(s)\,\mathrm{sgn}(s)\big]$: the gain the term
# presents to a small change of $s$. Write `switching_gain(s, k2, k3)` returning that
# slope at $s$ (at $s = 0$, its limit from either side). The checker tries it on both sides
# of the surface, on it, and for other gains, against a finite difference of the term.

# %%
def switching_gain(s, k2, k3):
    raise NotImplementedError("your code here")


print(check("switching_gain", switching_gain))

# %% [markdown]
# ## 3. The surge loop alone
#
# Fly the surge loop on (18) with an unknown constant $d_u = -0.05\ \mathrm{m/s^2}$
# (a drag stronger than the model's), from $u_r = 0.8$ m/s to $u_{rd} = 1$ m/s.

# %%
def surge_run(g, d_u=-0.05, duration=40.0, dt=0.01, u0=0.8):
    """(t, u_r, X_tau, d_hat_u, s1, V2) of the surge loop on (18) + constant d_u (RK4)."""
    def f(x):
        u, X, dh = x
        u_dot = model.F_u(u) * u + model.F_X * X + d_u
        out = surge_law(u, u_dot, X, dh, 1.0, model, g)
        return np.array([u_dot, out.actuator_rate, out.estimate_rate]), out

    x = np.array([u0, model.trim_thrust(1.0), 0.0])
    rows = []
    for k in range(int(round(duration / dt))):
        k1, out = f(x)
        rows.append((k * dt, *x, out.s, out.V))
        k2 = f(x + dt / 2 * k1)[0]
        k3 = f(x + dt / 2 * k2)[0]
        k4 = f(x + dt * k3)[0]
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return np.array(rows).T


t, u, X, dh, s1, V2 = surge_run(gains)
print(f"u_r(40 s) = {u[-1]:.5f} m/s; d_hat_u(40 s) = {dh[-1]:.4f} m/s^2 (true -0.05); "
      f"V2 from {V2[0]:.3g} to {V2[-1]:.2g}; largest increase of V2 between samples "
      f"{np.max(np.diff(V2)):.1e}")

fig, axes = plt.subplots(2, 2, figsize=(10, 6), sharex=True)
axes[0, 0].plot(t, u)
axes[0, 0].axhline(1.0, color="k", ls=":", label=r"$u_{rd}$")
axes[0, 0].set(ylabel="surge speed $u_r$ (m/s)", title="speed")
axes[0, 0].legend()
axes[0, 1].plot(t, X)
axes[0, 1].set(ylabel=r"thrust $X_\tau$ (N)", title="integrated thrust")
axes[1, 0].plot(t, dh, label=r"estimate $\hat d_u$")
axes[1, 0].axhline(-0.05, color="k", ls=":", label="true $d_u$")
axes[1, 0].set(xlabel="time (s)", ylabel=r"disturbance (m/s$^2$)", title="adaptation")
axes[1, 0].legend()
axes[1, 1].semilogy(t, V2)
axes[1, 1].set(xlabel="time (s)", ylabel="$V_2$ (45) (mixed units)",
               title="Lyapunov function of the surge loop")
fig.tight_layout()
save(fig, "06_surge")

# %% [markdown]
# The speed reaches $u_{rd}$ within about 3 s. The estimate $\hat d_u$ reaches
# $-0.05$ in about a second, undershoots slightly and then creeps back over tens of
# seconds. $V_2$ never increases (the printed largest increase is negative): a fast drop
# while $\tilde u_r$ and $s_1$ decay, then a slow exponential tail — the adaptation.
#
# ### Exercise 2 — poles of the linearised surge loop
#
# In the state $(\tilde u_r, s_1, \tilde d_u)$ and with $d_u$ constant, the surge loop
# is a third-order system. Derive $\dot{\tilde u}_r$, $\dot s_1$ and $\dot{\tilde d}_u$
# from (44)–(46), linearise them near the sliding surface $s_1 = 0$ and return the three
# poles as a function of the gains. The checker compares them, for the paper's gains and
# two other sets, with the eigenvalues of a numerical Jacobian of the library's
# `surge_law` on the model (18).

# %%
def surge_loop_poles(c1, k2, k3, k4, k5):
    raise NotImplementedError("your code here")


print(check("surge_loop_poles", surge_loop_poles))

# %% [markdown]
# ## 4. Chattering against $k_3$
#
# As $k_3 \to \infty$, $\varepsilon\,\mathrm{sgn}(s)$ becomes the discontinuous
# $k_2\,\mathrm{sgn}(s)$ of classic sliding mode: robust, but a *digital* controller that
# updates every $T_c$ and holds its output in between then overshoots the surface at
# every sample — chattering. Here the surge law runs at 20 Hz ($T_c = 0.05$ s) with its
# rates held, against a disturbance that wobbles, $d_u(t) = -0.05 + 0.02\sin 2t$. The
# law is dynamic, so the chattering lands in $\dot X_\tau$.

# %%
def digital_surge_run(g, Tc=0.05, duration=15.0, dt=0.005, wobble=0.02, d_u=-0.05):
    """Surge loop with the law sampled every Tc and held; plant stepped every dt (Euler)."""
    x = np.array([0.8, model.trim_thrust(1.0), 0.0])
    rows = []
    for k in range(int(round(duration / Tc))):
        t0 = k * Tc
        u_, X_, dh_ = x
        u_dot = model.F_u(u_) * u_ + model.F_X * X_ + d_u + wobble * math.sin(2 * t0)
        out = surge_law(u_, u_dot, X_, dh_, 1.0, model, g)
        rows.append((t0, out.s, out.actuator_rate))
        for j in range(int(round(Tc / dt))):
            u_, X_, dh_ = x
            u_dot = (model.F_u(u_) * u_ + model.F_X * X_ + d_u
                     + wobble * math.sin(2 * (t0 + j * dt)))
            x = np.array([u_ + dt * u_dot, X_ + dt * out.actuator_rate,
                          dh_ + dt * out.estimate_rate])
    return np.array(rows).T


print("    k3 | sign changes of s1 after 5 s | mean |change of thrust rate| per sample")
chatter = {}
for k3 in (3.0, 30.0, 300.0, 1000.0):
    res = digital_surge_run(replace(gains, k3=k3))
    chatter[k3] = res
    late = res[0] > 5.0
    flips = int(np.sum(np.diff(np.sign(res[1][late])) != 0))
    print(f" {k3:6.0f} | {flips:28d} | {np.mean(np.abs(np.diff(res[2][late]))):.3f} N/s")

fig, ax = plt.subplots(figsize=(8, 3.6))
for k3, res in chatter.items():
    ax.step(res[0], res[2], where="post", lw=0.9, label=f"$k_3$ = {k3:g}")
ax.set(xlim=(10, 13), xlabel="time (s)", ylabel=r"thrust rate $\dot X_\tau$ (N/s)",
       title="20 Hz surge law: the thrust rate against $k_3$")
ax.legend(ncol=2)
fig.tight_layout()
save(fig, "06_chattering")

# %% [markdown]
# Read the table: for $k_3 = 3$ and $30$ the sign of $s_1$ changes only a few times
# after 5 s; for $k_3 = 300$ and $1000$ it changes at a large share of the 200 samples
# and the thrust rate rattles. The paper's $k_3 = 30$ is on the quiet side. (The
# simulator integrates the laws continuously, so it never shows this: chattering is a
# property of the implementation as much as of the law.)
#
# ## 5. The pitch loop alone, with its fins saturating
#
# `pitch_run` flies the pitch loop on (18) with an unknown constant pitch acceleration
# $d_q = 0.02\ \mathrm{rad/s^2}$ after a command step $\theta_{ed} = 0.35$ rad
# ($20^\circ$) on a level straight path ($\theta_F = q_F = 0$, so $\theta_e = \theta$).
# The fin is integrated with the simulator's anti-windup: at the $\pm20^\circ$ limit a
# rate that pushes outward is zeroed and the adaptation is frozen. It returns a log of
# arrays, one entry per 0.01 s. You may use these entries:

# %%
run = pitch_run(gains)
print("log entries for the exercise:", ", ".join(LOG_KEYS))
print(f"{int(run['saturated'].sum())} of {run['t'].size} samples have the fin at its limit, "
      f"from t = {run['t'][run['saturated'] > 0][0]:.2f} s to "
      f"{run['t'][run['saturated'] > 0][-1]:.2f} s")

# %% [markdown]
# ### Exercise 3 — $\dot V_4$ of the pitch loop
#
# Write `pitch_vdot(log, gains)`: the time derivative of $V_4$ (50) along the run, as an
# array, from the logged signals above (`gains.k6`, `gains.k7`, ... are the gains).
# Derive it from the definition of $V_4$, with what you know of each signal's
# derivative; do not assume the law is acting as designed. The checker tries it on
# random signals (where $q_F \ne 0$) and three gain sets, then along a run: against a
# numerical derivative of $V_4$ and against the closed form under (51).

# %%
def pitch_vdot(log, gains):
    raise NotImplementedError("your code here")


print(check("pitch_vdot", pitch_vdot))

# %% [markdown]
# Now look at the run. The figure below uses the library's numerical derivative of $V_4$
# (central differences along the state derivative) and the closed form; samples with the
# fin held at its limit are marked in red. Move the slider to change the reaching gain
# $k_8$ (in a live notebook; a script or the docs show $k_8 = 0.1$, the paper's value).

# %%
def spans(mask, t):
    """(start, end) times of the runs of True in mask."""
    edges = np.flatnonzero(np.diff(np.r_[0, mask.astype(int), 0]))
    return [(t[a], t[min(b, t.size - 1)]) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def draw_pitch(k8=0.1):
    r = pitch_run(replace(gains, k8=k8))
    t_, sat = r["t"], r["saturated"] > 0.5
    fig, ax = plt.subplots(2, 2, figsize=(11, 6.5), sharex=True)
    ax[0, 0].plot(t_, np.degrees(r["theta_e"]), label=r"pitch $\theta$")
    ax[0, 0].plot(t_, np.degrees(r["theta_ed"]), "k:", label=r"command $\theta_{ed}$")
    ax[0, 0].set(ylabel="angle (deg)", title="pitch step")
    ax[0, 1].plot(t_, np.degrees(r["delta_s"]), label=r"fin $\delta_s$")
    ax[0, 1].plot(t_[sat], np.degrees(r["delta_s"][sat]), "r.", ms=3,
                  label="fin at its limit")
    ax[0, 1].axhline(-FIN_LIMIT_DEG, color="0.4", ls="--", lw=1, label=r"$\pm20^\circ$ limit")
    ax[0, 1].axhline(FIN_LIMIT_DEG, color="0.4", ls="--", lw=1)
    ax[0, 1].set(ylabel="fin angle (deg)", title="horizontal rudder")
    ax[1, 0].semilogy(t_, r["V"], label="$V_4$ (50)")
    ax[1, 0].set(xlabel="time (s)", ylabel="$V_4$ (mixed units)",
                 title="Lyapunov function of the pitch loop")
    ax[1, 1].plot(t_, r["V_dot_num"], label=r"numerical $\dot V_4$")
    ax[1, 1].plot(t_, r["V_dot_closed"], "--", label="closed form under (51)")
    ax[1, 1].axhline(0.0, color="k", lw=0.8)
    lo = float(np.min(r["V_dot_closed"][~sat])) if (~sat).any() else -0.1
    ax[1, 1].set(xlabel="time (s)", ylabel=r"$\dot V_4$ (mixed units per s)",
                 ylim=(1.3 * lo, 0.06),
                 title=r"$\dot V_4$: $\leq 0$ wherever the fin is free")
    for a in ax.ravel():
        for a0, a1 in spans(sat, t_):
            a.axvspan(a0, a1, color="r", alpha=0.12, lw=0,
                      label="fin saturated" if a is ax[1, 1] and a0 == spans(sat, t_)[0][0]
                      else None)
        a.legend(loc="best")
    fig.suptitle(f"pitch loop on (18) with $d_q$ = 0.02 rad/s$^2$, $k_8$ = {k8:g}")
    fig.tight_layout()
    return fig


fig = explore(draw_pitch, Slider("k8", 0.1, 0.05, 5.0, 0.05, label="reaching gain k8"))
save(fig, "06_pitch_lyapunov")
free = run["saturated"] < 0.5
gap = np.abs(run["V_dot_num"] - run["V_dot_closed"])[free]
print(f"fin free: largest numerical V4-dot {run['V_dot_num'][free].max():+.2e} (V4 units/s), "
      f"largest |numerical - closed form| {gap.max():.1e}")
print(f"fin saturated: largest numerical V4-dot {run['V_dot_num'][~free].max():+.2e} "
      f"(V4 units/s), "
      f"{int(np.sum(run['V_dot_num'][~free] > 0))} samples with V4-dot > 0")

# %% [markdown]
# Read the two printed lines: where the fin is free, $\dot V_4 \le 0$ and the numerical
# derivative equals the closed form to the printed precision. During the first seconds
# the law asks for more than $20^\circ$ of fin, the fin is held, the law's cancellation
# does not happen, and $\dot V_4$ leaves the closed form — on some samples it is
# positive. The Lyapunov argument of the paper says nothing while an actuator saturates.
# With the slider, a larger $k_8$ makes the law ask for fin faster: saturation starts
# earlier and ends at about the same time (near 4.8 s), because it is the fin limit, not
# the gain, that sets how fast the vehicle can pitch.
#
# ## 6. The whole cascade: the fins hit their limits
#
# The paper's still-water run (MPC guidance on the coupled plant) for 20 s. The
# trajectory records each loop's $V$ at the 0.1 s guidance samples.

# %%
traj = simulate(paper_scenario("still_mpc").with_changes(run={"duration": 20.0}))
lim = vehicle.fin_limit - 1e-6
sat_s = np.abs(traj["delta_s"]) >= lim
sat_r = np.abs(traj["delta_r"]) >= lim
print(f"samples with a fin at its limit: delta_s {int(sat_s.sum())}, delta_r "
      f"{int(sat_r.sum())} of {traj.t.size} (last one at t = "
      f"{traj.t[sat_s | sat_r][-1] if (sat_s | sat_r).any() else float('nan'):.1f} s)")

fig, ax = plt.subplots(1, 2, figsize=(11, 4))
for name, label in (("delta_s", r"$\delta_s$ (horizontal)"), ("delta_r", r"$\delta_r$ (vertical)")):
    ax[0].plot(traj.t, np.degrees(traj[name]), label=label)
both = sat_s | sat_r
ax[0].plot(traj.t[sat_s], np.degrees(traj["delta_s"][sat_s]), "r.", ms=4, label="at the limit")
ax[0].plot(traj.t[sat_r], np.degrees(traj["delta_r"][sat_r]), "r.", ms=4)
ax[0].set(xlabel="time (s)", ylabel="fin angle (deg)", title="fins in the paper's run")
ax[0].legend()
for name, label in (("V_surge", "$V_2$ surge (45)"), ("V_pitch", "$V_4$ pitch (50)"),
                    ("V_yaw", "$V_6$ yaw (54)")):
    ax[1].semilogy(traj.t, traj[name], label=label)
for a0, a1 in spans(both, traj.t):
    ax[1].axvspan(a0, a1, color="r", alpha=0.12, lw=0)
ax[1].set(xlabel="time (s)", ylabel="Lyapunov function (mixed units)", ylim=(1e-7, 10),
          title="the three loops (red: a fin saturated)")
ax[1].legend()
fig.tight_layout()
save(fig, "06_cascade_lyapunov")

# %% [markdown]
# Here the horizontal rudder $\delta_s$ swings from one limit to the other and back, about
# every 5 s, for the whole 20 s, and $\delta_r$ touches its limit once, near 3 s. The
# $V$'s rise and fall with the swing instead of decreasing: on the coupled plant the $d$'s
# are neither zero nor constant, the commands step every 0.1 s, and the fin is often held
# at its limit — none of the premises of the closed forms holds. (At $t = 0$ the surge
# loop starts on its surface, so $V_2$ starts near zero.) This pitch swing, and the
# smaller oscillation it leaves after a minute, is the subject of lesson 10.
#
# ## Summary
#
# * Dynamic sliding mode: the laws (46), (51), (55) give $\dot X_\tau, \dot\delta_s,
#   \dot\delta_r$; the actuators are integrated, so they move smoothly.
# * Each surface contains a measured acceleration; the adaptive estimates $\hat d$ absorb
#   constant disturbances, slowly (small $k_4c_1$, $k_7c_2$).
# * $\varepsilon = k_2(1 - e^{-k_3|s|})$ is zero on the surface; a large $k_3$ makes it a
#   near-discontinuous switch that chatters in a sampled controller.
# * $\dot V_4$ by the chain rule holds at every sample; the closed form
#   $-k_6\tilde\theta_e^2 - c_2\tilde q^2 - k_8 s_2^2 - \varepsilon_3|s_2|$ only where the
#   law acts as designed. With a fin at its limit $\dot V_4$ can be positive: the
#   Lyapunov proof is silent during saturation, which in the pitch step of section 5
#   lasts until about 4.8 s and in the paper's run recurs about every 5 s for all 20 s.
# * `progress()` lists what you have solved.
