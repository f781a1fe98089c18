# %% [markdown]
# # Lesson 10 — The still-water pitch oscillation
#
# **What you will learn**
#
# * how to find out, by experiment, what keeps an oscillation of a nonlinear closed loop
#   going: remove or replace one nonlinearity at a time and measure amplitude, period
#   and whether it decays;
# * how to linearise a sampled cascade (guidance every $T$, continuous plant and ADSMC)
#   numerically, and read period and damping from the eigenvalues of its one-period map;
# * what a describing function is, how to compute one (closed form for a relay, numerical
#   harmonic balance for the ADSMC switching term), and when it does — and does not —
#   explain a measured oscillation.
#
# **Prerequisites**: lessons 05 (the LTV-MPC and its constraint (40)), 06 (the ADSMC
# pitch loop (48)-(51)) and 07 (the linearised cascade, margins); complex exponentials,
# Fourier series.
#
# **Estimated time**: 40 minutes.

# %%
# %matplotlib inline
import math
import time

import control
import matplotlib.pyplot as plt
import numpy as np
from scipy.optimize import brentq

from auvlab.engine import select_engine
from auvlab.engine import simulate as simulate_engine
from auvlab.model.loop import simulate
from auvlab.studies.experiments import paper_scenario
from auvlab.teaching import check, hint  # noqa: F401  (hint: ask for more help)
from auvlab.teaching.diagrams import cascade_diagram
from auvlab.teaching.lesson10 import (
    PitchSwitchScale,
    SmoothCoupling,
    cascade_jacobian,
    harmonic_balance,
    pitch_pair,
    switch_loop,
    switching_term,
)
from auvlab.teaching.style import save, use_lesson_style

use_lesson_style()
DEG = 180.0 / math.pi
T = 0.1  # s, guidance period
ENGINE, note = select_engine()  # the compiled engine where it builds, else python
print(f"engine for unmodified runs: {ENGINE}" + (f" ({note})" if note else ""))


def run(scenario):
    """simulate() on the faster engine; runs with a wrapper in place must use python."""
    return simulate_engine(scenario, engine=ENGINE)

# %% [markdown]
# ## 1. The claim and the loop
#
# The claim (the theory page, section 6): with the paper's gains, in still water, the MPC
# run's stern plane $\delta_s$ still oscillates after 60 s, by about 2.5° peak to peak
# with a period of about 5 s — far inside the fin limit of 20°, while LOS holds it within
# 0.01°. Section 2 measures both numbers again. Looked at in that one
# window it could be a limit cycle (an earlier version of this package's theory page
# called it one). Four nonlinearities of the cascade could sustain such an oscillation:
#
# 1. **fin saturation** $|\delta_s| \le 20°$ (the integrated fin state is clipped);
# 2. **the switching term** of the pitch law (51),
#    $$\dot\delta_s = \frac{1}{F_M k_\delta}\Big[\dots - k_8 s_2 - \varepsilon(s_2)\,
#    \mathrm{sgn}(s_2)\Big], \qquad \varepsilon(s) = k_2\left(1 - e^{-k_3 |s|}\right),$$
#    on the sliding variable $s_2 = c_2\tilde q + \dot{\tilde q} + \tilde\theta$ with
#    $\tilde\theta = \theta_e - \theta_{ed}$, $\tilde q = q - q_d$,
#    $q_d = q_F - k_6\tilde\theta$;
# 3. **the sign constraint (40)** of the MPC on its first move,
#    $k_\theta = -\mathrm{sgn}(z_e)\,\theta_{ed} \le 0$;
# 4. **the gain switch** below (32): $k_z = 1$ for $|\theta_e| \le \pi/12$, else
#    $k_z = \sin\theta_e/\theta_e$ (and likewise $k_y$).
#
# The pitch part of the cascade of Fig. 1 is what we study:

# %%
diagram = cascade_diagram(highlight=("guidance", "adsmc"))
_ = save(diagram, "10_cascade")
diagram  # noqa: B018  (a notebook shows the figure)

# %% [markdown]
# ## 2. Measure first
#
# The still-water MPC case on the package's default path (constant depth 5 m, started
# at 3 m; the IPSO path of lesson 08 is also level and gives the same pitch history
# within a few per cent), 80 s. We record $\delta_s$ and $\theta_e$, mark samples at the
# fin limit, and measure the peak-to-peak swing in each 10 s window.

# %%
def ptp_windows(tr, name, width=10.0, scale=DEG):
    """Peak-to-peak of a signal in consecutive windows of `width` seconds."""
    t, x = np.asarray(tr.t), np.asarray(tr[name]) * scale
    starts = np.arange(0.0, t[-1] - 1e-9, width)
    return starts, np.array([np.ptp(x[(t >= a) & (t < a + width)]) for a in starts])


def period_of(tr, name, t0, t1):
    """Mean time between upward zero crossings of the signal minus its mean in [t0, t1]."""
    t, x = np.asarray(tr.t), np.asarray(tr[name])
    m = (t >= t0) & (t <= t1)
    t, x = t[m], x[m] - x[m].mean()
    k = np.where((x[:-1] < 0) & (x[1:] >= 0))[0]
    tc = t[k] - x[k] * (t[k + 1] - t[k]) / (x[k + 1] - x[k])
    return float(np.diff(tc).mean()) if tc.size > 2 else float("nan")


def decay_rate(starts, ptp, t0, t1):
    """sigma (1/s) of ptp ~ exp(-sigma t): least-squares line through log ptp."""
    m = (starts >= t0) & (starts < t1) & (ptp > 0)
    slope = np.polyfit(starts[m], np.log(ptp[m]), 1)[0]
    return float(-slope)


base = paper_scenario("still_mpc").with_changes(run={"duration": 80.0})
t0 = time.perf_counter()
run0 = run(base)
print(f"still_mpc: {run0.t[-1]:.0f} s simulated in {time.perf_counter() - t0:.1f} s")
lim = base.vehicle.fin_limit
starts, pp0 = ptp_windows(run0, "delta_s")
_, pp0_theta = ptp_windows(run0, "theta_e")
print("window (s)        " + " ".join(f"{a:5.0f}" for a in starts))
print("delta_s p-p (deg) " + " ".join(f"{v:5.2f}" for v in pp0))
print("theta_e p-p (deg) " + " ".join(f"{v:5.2f}" for v in pp0_theta))


def at_limit_share(tr, a, b, limit):
    """Share (%) of the samples in [a, b) with the fin at +-limit."""
    tt, dd = np.asarray(tr.t), np.abs(np.asarray(tr["delta_s"]))
    m = (tt >= a) & (tt < b)
    return 100.0 * float(np.mean(dd[m] >= limit - 1e-9))


print("at a limit (%)    " + " ".join(f"{at_limit_share(run0, a, a + 10, lim):5.0f}"
                                      for a in starts))
P0 = period_of(run0, "delta_s", 60.0, 80.0)
sigma0 = decay_rate(starts, pp0, 50.0, 80.0)
print(f"60-80 s: period {P0:.2f} s; the swing shrinks as exp(-sigma t), sigma = {sigma0:.3f} 1/s, "
      f"a factor {math.exp(10 * sigma0):.1f} every 10 s")

# %%
fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
t = np.asarray(run0.t)
ds = np.asarray(run0["delta_s"])
axes[0].plot(t, ds * DEG, lw=1.0, label="δ_s")
sat = np.abs(ds) >= lim - 1e-9
axes[0].plot(t[sat], ds[sat] * DEG, "x", color="tab:red", ms=3, label="at the fin limit")
axes[0].axhline(lim * DEG, color="k", ls=":", lw=0.8)
axes[0].axhline(-lim * DEG, color="k", ls=":", lw=0.8, label="±20° limit")
axes[0].set(ylabel="δ_s (deg)", title="still water, MPC with the paper's gains")
axes[0].legend(loc="upper right", ncol=3)
axes[1].semilogy(starts + 5.0, pp0, "o-", label="δ_s peak to peak")
axes[1].semilogy(starts + 5.0, pp0_theta, "s-", label="θ_e peak to peak")
axes[1].set(xlabel="t (s)", ylabel="swing per 10 s window (deg)")
axes[1].legend(loc="lower left")
fig.tight_layout()
_ = save(fig, "10_measured")

# %% [markdown]
# Read the print-out and the lower panel: in each 10 s window of the first 30 s the fin
# swings from one limit to the other (40° peak to peak) and sits at a limit for a share of
# the samples (the row "at a limit": about a quarter in the first 20 s); after 40 s it
# no longer reaches them, and the swing **shrinks at a steady rate** — a straight line on the log
# scale — through the window from 60 s, where it passes the 2.5° of the theory page on
# its way down. A limit cycle would keep a constant swing; this one does not. The 2.5°
# is one window of a decaying oscillation.
#
# ## 3. Which nonlinearity? Remove one at a time
#
# Each run changes one thing, with the library's settings where they exist:
#
# * fin saturation: `vehicle.fin_limit` = 80°, four times the paper's 20°;
# * the switching term: a small wrapper, `PitchSwitchScale(0)`, that sets $k_2 \to 0$ in
#   the pitch law only (the simulator calls the wrapper instead of `pitch_law`);
# * the constraint (40): `guidance.mpc.stability_constraints = False`;
# * the gain switch: `SmoothCoupling()`, which uses $\sin a / a$ at every angle.
#
# The two wrappers replace Python functions, so those runs use the Python simulator
# (`auvlab.model.loop.simulate`); the others may run on the compiled engine, which
# gives the same trajectories.

# %%
DUR = 80.0
short = base.with_changes(run={"duration": DUR})
variants = {
    "paper's settings": (None, None),  # the run of section 2
    "no fin saturation (80°)": (short.with_changes(vehicle={"fin_limit": math.radians(80.0)}),
                                None),
    "no switching term in (51)": (short, PitchSwitchScale(0.0)),
    "no sign constraint (40)": (
        short.with_changes(guidance={"mpc": {"stability_constraints": False}}), None),
    "no gain switch at π/12": (short, SmoothCoupling()),
}
runs = {}
for name, (sc, change) in variants.items():
    if name == "paper's settings":
        runs[name] = run0
    elif change is None:
        runs[name] = run(sc)
    else:  # the wrapper replaces a Python function: run the Python simulator
        with change:
            runs[name] = simulate(sc)
print(f"{'variant':28s} {'p-p 60-70 s':>12s} {'p-p 70-80 s':>12s} {'max|δ_s| >60 s':>15s} "
      f"{'at limit >60 s':>15s} {'period':>8s} {'max|θ_e|':>9s}")
summary = {}
for name, tr in runs.items():
    st, pp = ptp_windows(tr, "delta_s")
    tt, dd = np.asarray(tr.t), np.abs(np.asarray(tr["delta_s"])) * DEG
    peak = dd[tt >= 60.0].max()
    P = period_of(tr, "delta_s", 60.0, DUR)
    lim_run = math.radians(80.0) if "80" in name else lim
    share = at_limit_share(tr, 60.0, DUR + 1.0, lim_run)
    theta_max = np.abs(np.asarray(tr["theta_e"])).max() * DEG
    summary[name] = (pp[-2], pp[-1], peak, P)
    print(f"{name:28s} {pp[-2]:10.2f}°  {pp[-1]:10.2f}°  {peak:13.1f}°  {share:13.0f} %"
          f"  {P:6.2f} s {theta_max:8.1f}°")

# %%
fig, ax = plt.subplots(figsize=(9, 4.5))
styles = ("o-", "s--", "^-", "v:", "D--")
for (name, tr), style, shift in zip(runs.items(), styles, (0.0, 0.6, 1.2, 1.8, 2.4),
                                    strict=True):
    st, pp = ptp_windows(tr, "delta_s")
    ax.semilogy(st + 4.0 + shift, pp, style, ms=7, mfc="none", label=name)
ax.axhline(2 * lim * DEG, color="k", ls=":", lw=0.8, label="±20° swing (40°)")
ax.set(xlabel="t (s), middle of each 10 s window", ylabel="δ_s peak to peak (deg)",
       title="one nonlinearity removed at a time (markers shifted to stay visible)")
ax.legend(loc="lower left", fontsize=8.5)
_ = save(fig, "10_candidates")

# %% [markdown]
# Read the table: **no removal stops the oscillation, and none is needed for it to
# decay.** Removing the gain switch changes the swing by 1-3 %: $|\theta_e|$ never
# reaches $\pi/12 = 15°$ in this run (last column), so the switch is never crossed, and
# what `SmoothCoupling` changes is $k_z = 1$ into $\sin\theta_e/\theta_e$, which differs
# from 1 by less than 1.2 % below 15°. The other three removals make it *worse*: without
# the switching term the fin swings from one 20° limit to the other to the end of the run
# and sits at a limit for about half of the samples after 60 s; without (40) it also
# swings between ±20° (at a limit for about a fifth of the samples); with the limit
# moved to 80° it swings between ±80°. These nonlinearities damp the oscillation rather
# than sustain it. The oscillation itself must
# be a property of the loop near its operating point: we linearise.
#
# ## 4. The linear explanation
#
# On a straight, level path started on the path, the cascade's operating point is an
# equilibrium (zero errors, trim thrust, fins centred). Over one guidance period the
# sampled loop is a map $x_{k+1} = \Phi(x_k)$ of the 18 continuous states (the guidance
# step, then the RK4 substeps with the command held). Its Jacobian
# $J = \partial\Phi/\partial x$ (central differences) has eigenvalues $z_i$; a mode
# $e^{s t}$ of the continuous-time equivalent appears as
#
# $$z = e^{sT}, \qquad s = -\zeta\omega_n \pm i\,\omega_d, \qquad
#   \omega_d = \omega_n\sqrt{1-\zeta^2},$$
#
# a response $e^{-\zeta\omega_n t}\cos(\omega_d t + \varphi)$: it oscillates at the
# damped frequency $\omega_d$ (rad/s), and its **damped period** is the time of one full
# oscillation at $\omega_d$; $\omega_n$ is the natural frequency, and the **damping
# ratio** $\zeta$ (dimensionless, $0 < \zeta < 1$ for a decaying oscillation) is the
# envelope's decay rate $\zeta\omega_n$ in units of $\omega_n$.
# (At the equilibrium $z_e = 0$, the constraint (40) sits on its kink, where it has no
# derivative; the central differences average its two sides. The linearisation of the
# loop without (40) is computed too.)

# %%
WAYPOINTS = ((0.0, -10.0, 5.0), (0.0, -40.0, 5.0), (0.0, -70.0, 5.0), (0.0, -100.0, 5.0))
straight = paper_scenario("still_mpc", WAYPOINTS).with_changes(
    initial={"eta": -10.0, "zeta": 5.0})
J, x_eq = cascade_jacobian(straight)
z_all = np.linalg.eigvals(J)
s_pitch = pitch_pair(J, T)
print(f"{z_all.size} eigenvalues, largest |z| = {np.abs(z_all).max():.4f}; the pitch pair "
      f"s = {s_pitch.real:.3f} ± {s_pitch.imag:.3f}i 1/s, z = {np.exp(s_pitch * T):.4f}")
J_free, _ = cascade_jacobian(straight.with_changes(
    guidance={"mpc": {"stability_constraints": False}}))
s_free = pitch_pair(J_free, T)
print(f"without (40), the unconstrained MPC gain: s = {s_free.real:.3f} ± {s_free.imag:.3f}i 1/s")

# %% [markdown]
# ### Exercise 1 — period and damping from an eigenvalue
#
# Write `mode_from_eigenvalue(z, T)` returning `(period, zeta)` of the mode with
# eigenvalue `z` (complex, $\mathrm{Im}\,z \ne 0$) of a map sampled every `T` seconds, using
# the relations above. The checker builds modes of known period and damping.

# %%
def mode_from_eigenvalue(z, T):
    """(period in s, damping ratio) of the mode whose one-period eigenvalue is z."""
    raise NotImplementedError("your code here")


print(check("mode_from_eigenvalue", mode_from_eigenvalue))

# %% [markdown]
# All eigenvalues of $J$ in the $s$-plane, each $z$ taken back through $z = e^{sT}$, with
# the pitch pair circled:

# %%
s_all = np.log(z_all.astype(complex)) / T
fig, ax = plt.subplots(figsize=(7, 4.5))
ax.plot(s_all.real, s_all.imag, "x", color="0.4", label="eigenvalues ln(z)/T")
ax.plot([s_pitch.real] * 2, [s_pitch.imag, -s_pitch.imag], "o", mfc="none", ms=10,
        color="tab:blue", label="pitch pair")
ax.axvline(0.0, color="k", lw=0.8)
ax.set(xlim=(-1.2, 0.2), ylim=(-2.0, 2.0), xlabel="Re s (1/s)", ylabel="Im s (rad/s)",
       title="linearised cascade on a straight level path")
ax.legend(loc="upper left")
_ = save(fig, "10_poles")

# %% [markdown]
# Now put prediction and measurement side by side. The prediction is the pitch pair of
# the linearisation; the measurements are the paper-path run of section 2 (60-80 s) and
# a run on the straight path started with a 5° pitch offset (10-50 s), whose swing
# decays from the start.

# %%
offset = run(straight.with_changes(initial={"theta": math.radians(5.0)},
                                        run={"duration": 50.0}))
st5, pp5 = ptp_windows(offset, "delta_s", width=5.0)
P5 = period_of(offset, "delta_s", 10.0, 50.0)
sigma5 = decay_rate(st5, pp5, 10.0, 50.0)
pred_P = 2.0 * math.pi / s_pitch.imag
pred_sigma = -s_pitch.real
print(f"{'':32s}{'period (s)':>12s}{'decay sigma (1/s)':>20s}")
print(f"{'linearised cascade (predicted)':32s}{pred_P:12.2f}{pred_sigma:20.3f}")
print(f"{'straight path, 5° offset':32s}{P5:12.2f}{sigma5:20.3f}")
print(f"{'paper case, 60-80 s':32s}{P0:12.2f}{sigma0:20.3f}")
print(f"differences from the prediction: straight {100 * (P5 / pred_P - 1):+.0f} % period, "
      f"{100 * (sigma5 / pred_sigma - 1):+.0f} % decay; paper case "
      f"{100 * (P0 / pred_P - 1):+.0f} % period, {100 * (sigma0 / pred_sigma - 1):+.0f} % decay")

# %% [markdown]
# The linearised loop's pitch pair is stable but lightly damped — read its $\zeta$ with
# your function — and it predicts the measured tail of the oscillation: the period within
# a few per cent on the straight path and within 20 % on the paper's path, the decay rate
# within 20 % (the measured decay is a little slower). The paper's path turns, and the
# yaw loop is coupled in; we have not isolated why its period is longer. The constraint
# (40) leaves the linearisation unchanged (the same pair is printed with and without it):
# what it does in section 3 happens at large amplitude. So: **no
# nonlinearity sustains the late oscillation; it is the lightly damped pitch mode of the
# linear cascade, ringing down after the large saturated transient of the first 40 s.**
#
# ## 5. The switching term's describing function
#
# Why does removing the switching term make things so much worse? A describing function
# answers it. For a static nonlinearity $f$ driven by $x = a\sin\omega t$, keep only the
# first harmonic of the output:
#
# $$N(a) = \frac{b_1 + i\,a_1}{a}, \quad b_1 = \frac{1}{\pi}\int_0^{2\pi} f(a\sin\vartheta)
# \sin\vartheta\,d\vartheta, \quad a_1 = \frac{1}{\pi}\int_0^{2\pi} f(a\sin\vartheta)
# \cos\vartheta\,d\vartheta .$$
#
# (The sliding variable $s_2$ adds terms of different units with unit weights, as (49)
# does; we quote its amplitude in the units of $\dot{\tilde q}$, rad/s².)
# For large $|s|$ the switching term $\varepsilon(s)\,\mathrm{sgn}(s)$ tends to the ideal
# relay $k_2\,\mathrm{sgn}(s)$; for small $|s|$ it is the linear gain $k_2 k_3$.
#
# ### Exercise 2 — the relay
#
# Write `relay_df(a, M)`, the describing function of the ideal relay $M\,\mathrm{sgn}(x)$
# for an input of amplitude $a > 0$ (a real number; the relay adds no phase). The
# checker compares with a numerical harmonic balance (FFT of the relay's output).

# %%
def relay_df(a, M):
    """Describing function of M sgn(x) for the input a sin(wt)."""
    raise NotImplementedError("your code here")


print(check("relay_df", relay_df))

# %% [markdown]
# The switching term has no such short formula; python-control's
# `describing_function` computes $N(a)$ numerically, and the lesson's own FFT harmonic
# balance agrees with it:

# %%
k2, k3 = base.gains.k2, base.gains.k3
f_switch = lambda s: switching_term(s, k2, k3)  # noqa: E731
amps = np.logspace(-3.3, 0.0, 60)
N_ctrl = np.real(control.describing_function(f_switch, amps))
N_fft = np.array([harmonic_balance(f_switch, a).real for a in amps])
print(f"k2 k3 = {k2 * k3:g} (slope at s = 0); largest |python-control - FFT| = "
      f"{np.abs(N_ctrl - N_fft).max():.1e}")

# %% [markdown]
# Treat the switching term as the gain $N(a)$: in the linearised loop it is the gain
# $g\,k_2k_3$ with $g = N(a)/(k_2k_3)$ falling from 1 (small oscillations) towards 0 (large
# ones). Scaling $k_2$ in the pitch law by $g$ and linearising again traces the pitch pair
# as the effective switching gain drops — a root locus in $g$:

# %%
g_values = (1.0, 0.75, 0.5, 0.375, 0.25, 0.125, 0.0)


def locus(scenario, g_values=g_values):
    out = []
    for g in g_values:
        with PitchSwitchScale(g):
            Jg, _ = cascade_jacobian(scenario)
        out.append(pitch_pair(Jg, T))
    return np.array(out)


s_g = locus(straight)
for g, s in zip(g_values, s_g, strict=True):
    print(f"g = {g:5.3f}: pitch pair {s.real:+.3f} ± {s.imag:.3f}i 1/s")


def crossing(g_vals, s_vals):
    """g* where Re s = 0 (linear interpolation between the bracketing g values)."""
    re = np.real(s_vals)
    for i in range(len(g_vals) - 1):
        if re[i] < 0.0 <= re[i + 1]:
            w = re[i] / (re[i] - re[i + 1])
            return (g_vals[i] + w * (g_vals[i + 1] - g_vals[i]),
                    s_vals[i].imag + w * (s_vals[i + 1].imag - s_vals[i].imag))
    return float("nan"), float("nan")


g_star, w_star = crossing(g_values, s_g)
a_star = brentq(lambda a: harmonic_balance(f_switch, a).real - g_star * k2 * k3, 1e-4, 10.0)
print(f"the pitch pair crosses into the right half plane at g* = {g_star:.2f}: "
      f"N(a*) = g* k2 k3 at a* = {a_star:.3f} (amplitude of s2), period "
      f"{2 * math.pi / w_star:.2f} s")

# %%
fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.3))
ax1.loglog(amps, N_ctrl / (k2 * k3), label="N(a)/(k2 k3), switching term")
ax1.loglog(amps, 4 * k2 / (math.pi * amps) / (k2 * k3), "--", label="relay k2 sgn(s)")
ax1.axhline(g_star, color="tab:red", lw=0.9, label=f"g* = {g_star:.2f}")
ax1.axvline(a_star, color="tab:red", lw=0.9, ls=":")
ax1.set(xlabel="amplitude a of s2 (rad/s²)", ylabel="N(a) / (k2 k3) (dimensionless)",
        ylim=(0.02, 2.0),
        title="describing function of ε(s) sgn(s)")
ax1.legend(loc="lower left", fontsize=8.5)
sc = ax2.scatter(s_g.real, s_g.imag, c=g_values, cmap="viridis", zorder=3)
ax2.plot(s_g.real, s_g.imag, color="0.6", lw=0.8)
ax2.axvline(0.0, color="k", lw=0.8)
ax2.set(xlabel="Re s (1/s)", ylabel="Im s (rad/s)", title="pitch pair against g")
fig.colorbar(sc, ax=ax2, label="g = effective / nominal switching slope")
fig.tight_layout()
_ = save(fig, "10_describing_function")

# %% [markdown]
# ### The same on a Nyquist plot
#
# Cut the loop at the switching term: replace $\varepsilon(s_2)\,\mathrm{sgn}(s_2)$ by an
# input $w$ held over each period, linearise the map as
# $x_{k+1} = A x_k + B w_k$, $s_{2,k} = C x_k$, and close it again with $w = N s_2$:
#
# $$x_{k+1} = (A + N B C)\,x_k, \qquad 1 + N\,L(z) = 0, \qquad
# L(z) = -C\,(zI - A)^{-1}B .$$
#
# Harmonic balance asks for a frequency $\omega$ and an amplitude $a$ with
# $L(e^{i\omega T}) = -1/N(a)$: where the Nyquist curve of $L$ crosses the locus of
# $-1/N(a)$, which for this real, positive $N$ is the negative real axis from
# $-1/(k_2k_3)$ to $-\infty$. Holding $w$ over $T$ adds a little lag, so the closed pair
# differs slightly from the one of the full linearisation above.

# %%
A_w, B_w, C_w = switch_loop(straight)
L_sys = control.ss(A_w, B_w, -C_w, 0, T)
closed = np.log(np.linalg.eigvals(A_w + k2 * k3 * B_w @ C_w).astype(complex)) / T
print("closed with N = k2 k3: pitch pair "
      f"{max((v for v in closed if v.imag > 1.3), key=lambda v: v.real):.3f} 1/s")
omega = np.linspace(0.2, 3.0, 1500)
L_resp = np.array([complex(np.squeeze(L_sys(np.exp(1j * w * T)))) for w in omega])
cross = [i for i in range(omega.size - 1)
         if np.sign(L_resp[i].imag) != np.sign(L_resp[i + 1].imag) and L_resp[i].real < 0]
i = cross[0]
frac = L_resp[i].imag / (L_resp[i].imag - L_resp[i + 1].imag)
w_x = omega[i] + frac * (omega[i + 1] - omega[i])
re_x = (L_resp[i] + frac * (L_resp[i + 1] - L_resp[i])).real
a_x = brentq(lambda a: harmonic_balance(f_switch, a).real + 1.0 / re_x, 1e-4, 10.0)
print(f"L crosses the negative real axis at {re_x:.3f}, omega = {w_x:.3f} rad/s: "
      f"N = {-1 / re_x:.2f} (g = {-1 / re_x / (k2 * k3):.2f}), a = {a_x:.3f}, "
      f"period {2 * math.pi / w_x:.2f} s")
pc = control.describing_function_response(L_sys, f_switch, np.logspace(-3, 0, 60),
                                          omega=omega, refine=False)
print("python-control describing_function_response (amplitude, frequency):",
      [(round(float(a), 3), round(float(w), 4)) for a, w in pc.intersections],
      f"(its frequency here equals omega T = {w_x * T:.4f})")

# %%
fig, ax = plt.subplots(figsize=(7.5, 5))
ax.plot(L_resp.real, L_resp.imag, label=r"$L(e^{i\omega T})$, $\omega$ = 0.2-3 rad/s")
ax.plot(L_resp.real, -L_resp.imag, color="tab:blue", lw=0.8, ls="--", label=r"mirror, $\omega < 0$")
neg = -1.0 / N_ctrl
ax.plot(neg, 0 * neg, color="tab:red", lw=3, alpha=0.6, label=r"$-1/N(a)$, switching term")
ax.plot([re_x], [0.0], "ko", mfc="none", ms=10, label=f"crossing: a = {a_x:.3f}, "
        f"{2 * math.pi / w_x:.2f} s")
ax.set(xlim=(-3, 3), ylim=(-3, 3), xlabel="Re L", ylabel="Im L",
       title="Nyquist curve of the loop seen by ε(s) sgn(s)")
ax.legend(loc="lower left", fontsize=8.5)
_ = save(fig, "10_nyquist")

# %% [markdown]
# The crossing and the root locus in $g$ give the same threshold amplitude within about
# 10 % (compare the two printed values of $a$), and python-control's
# `describing_function_response` finds the same intersection.
#
# What the describing function predicts: the loop needs at least the fraction $g^*$ of
# the switching term's small-signal slope $k_2k_3$ to stay damped. Oscillations of $s_2$
# with an amplitude above $a^*$ see less than that (the term acts more and more like a
# relay, whose gain $4k_2/(\pi a)$ falls as $1/a$), so their damping is gone: a
# describing-function "limit cycle" at $a^*$ that is **unstable** — a threshold, larger
# oscillations grow (until the fin limit stops them), smaller ones decay. With the
# switching term removed ($g = 0$) the pitch pair is unstable at every amplitude, which is
# the run of section 3 whose fin goes from one limit to the other until the end. The
# measured swing of $s_2$:

# %%
st2, pp2 = ptp_windows(run0, "s2", scale=1.0)
print("window (s)          " + " ".join(f"{a:6.0f}" for a in st2))
print("s2 amplitude (half p-p) " + " ".join(f"{v / 2:6.3f}" for v in pp2))
above = [f"{a:.0f}-{a + 10:.0f} s" for a, v in zip(st2, pp2, strict=True) if v / 2 > a_star]
print(f"a* = {a_star:.3f}: windows above it: {', '.join(above) or 'none'}")

# %% [markdown]
# The describing function of the switching term does not produce the oscillation of
# section 2: its threshold $a^*$ is an unstable cycle, and the measured $s_2$ amplitude
# falls below it within the first 10 s and then decays with the linear mode. From 10 s
# to 40 s the fin still reaches its limits (section 2) while $s_2$ is already below
# $a^*$: that phase is held by the fin saturation, which this describing function leaves
# out. What the describing function does explain is why the switching term matters: most
# of the pitch mode's damping comes from its slope $k_2k_3$ at $s_2 = 0$.
#
# ## 6. What the fixes do
#
# The theory page (section 6) lists settings that damp the oscillation: the nominal
# plant (18) (no Munk moment or fin lift), $T_1 = 2$ s, $c_2 = 1$, $k_6 = 0.5$. For each, the
# linearised pitch pair, the threshold $g^*$ of the describing-function argument, and the
# measured swing from 60 s:

# %%
fixes = {
    "paper's settings": {},
    "nominal plant (18)": {"plant": {"model": "nominal"}},
    "T1 = 2 s": {"guidance": {"mpc": {"T1": 2.0}}},
    "c2 = 1": {"gains": {"c2": 1.0}},
    "k6 = 0.5": {"gains": {"k6": 0.5}},
}
g_coarse = (1.0, 0.5, 0.25, 0.125, 0.0)
print(f"{'setting':20s} {'pitch pair s (1/s)':>20s} {'zeta':>6s} {'period':>7s} {'g*':>6s} "
      f"{'a*':>6s} {'p-p 60-70 s':>12s}")
def threshold(g_star_):
    """a* with N(a*) = g* k2 k3 (NaN when the pair stays stable down to g = 0)."""
    if not np.isfinite(g_star_):
        return float("nan")
    return brentq(lambda a: harmonic_balance(f_switch, a).real - g_star_ * k2 * k3,
                  1e-4, 10.0)


for name, change in fixes.items():
    if name == "paper's settings":  # sections 3-5 (finer g grid)
        s1, gs, pp_meas = s_pitch, g_star, summary[name][0]
    else:
        s_fix = locus(straight.with_changes(**change), g_coarse)
        s1, (gs, _) = s_fix[0], crossing(g_coarse, s_fix)
        tr = run(base.with_changes(run={"duration": 70.0}, **change))
        pp_meas = ptp_windows(tr, "delta_s")[1][-1]
    print(f"{name:20s} {s1.real:+8.3f} ± {s1.imag:5.3f}i {-s1.real / abs(s1):6.3f} "
          f"{2 * math.pi / s1.imag:6.2f}s {gs:6.2f} {threshold(gs):6.3f} {pp_meas:10.2f}°")

# %% [markdown]
# Read the table: each fix moves the pitch pair further into the left half plane
# (a larger $\zeta$), so the ringing after the transient dies out sooner — the measured
# swing from 60 s is a fraction of the paper-settings one — and each lowers the share
# $g^*$ of the switching slope the loop needs, i.e. raises the threshold $a^*$ of the
# describing-function argument (where the table shows NaN, the pitch pair stays stable
# even with no switching term).
#
# ## Summary
#
# * Measured first: with the paper's gains the still-water stern-plane oscillation after
#   60 s is **not a limit cycle** — its swing shrinks by a steady factor every 10 s
#   (section 2). The 2.5° peak to peak after 60 s is one window of it.
# * Removing the candidates one at a time: the gain switch at $\pi/12$ does nothing;
#   removing fin saturation, the switching term $\varepsilon(s)\,\mathrm{sgn}(s)$ or the
#   constraint (40) each makes the oscillation larger and lasting (the fin swings
#   between its limits to the end). None sustains it.
# * The numerical linearisation of the sampled cascade, $z = e^{sT}$, gives a stable,
#   lightly damped pitch pair whose period and decay rate agree with the measured ones
#   within 20 %; the oscillation is that mode ringing down after the saturated
#   transient.
# * The describing function of the switching term (a relay $4k_2/(\pi a)$ at large
#   amplitude, the gain $k_2k_3$ at small) predicts only an unstable cycle, a threshold
#   amplitude above which the pitch loop loses its damping; it explains why the switching
#   term is needed, not the oscillation. The fixes add damping to the linear pair.
