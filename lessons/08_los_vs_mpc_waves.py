# %% [markdown]
# # Lesson 08 — LOS against MPC under waves (Sec. 5.3)
#
# **What you will learn**
#
# * how the paper's wave experiment is set up: a planned path, a 1 m regular wave, LOS
#   with a 5 m and a 15 m lookahead (LOS-1, LOS-2), and the MPC with a boundary layer
#   $\Delta_L = 0.5$ m;
# * how strongly the wave pushes the vehicle at its depth (the Airy orbital velocity);
# * how to compute the paper's rudder statistic — the mean square over a window — and the
#   reduction of MPC against LOS, and why the answer depends on choices the paper does
#   not state;
# * what the boundary layer and the lookahead change, with sliders and an animation.
#
# **Prerequisites**: lessons 05 (the LTV-MPC), 06 (the ADSMC loops) and 07 (the
# cascade); sines, exponentials and averages.
#
# **Estimated time**: 35 minutes.

# %%
# %matplotlib inline
import time

import matplotlib.pyplot as plt
import numpy as np
from IPython.display import HTML, display
from matplotlib import animation

from auvlab.engine import select_engine
from auvlab.engine import simulate as simulate_engine
from auvlab.model.path import NaturalCubicSpline
from auvlab.results.metrics import case_metrics, reduction_percent
from auvlab.studies.experiments import paper_scenario
from auvlab.studies.reproduce import planned_waypoints
from auvlab.teaching import check, hint  # noqa: F401  (hint: ask for more help)
from auvlab.teaching.diagrams import cascade_diagram
from auvlab.teaching.interactive import Slider, explore
from auvlab.teaching.style import output_dir, save, use_lesson_style

use_lesson_style()
DEG = 180.0 / np.pi

# %% [markdown]
# ## 1. The cascade, now with waves
#
# The wave acts on the plant only: it adds its orbital velocity $v_w$ to the kinematics
# (15), $\dot\eta = J(\eta)\,(v_r + v_w)$, while the hydrodynamic forces see the relative
# velocity $v_r$. Neither the guidance nor the ADSMC knows about it.

# %%
diagram = cascade_diagram(highlight="waves")
_ = save(diagram, "08_cascade")
diagram  # noqa: B018  (a notebook shows the figure)

# %% [markdown]
# ## 2. The path and the cases
#
# `planned_waypoints(0)` plans the path with IPSO (seed 0, the paper's Sec. 5.1
# settings); `paper_scenario(case, waypoints)` gives each case: the initial pose
# $P_o(0) = [0, 0, 3, 0, -\pi/2]$, the Sec. 5.2 gains, and for `wave_*` a 1 m regular
# wave (period 6 s and direction 45° are this package's choices — the paper gives only
# the height). The LOS law aims at a point $\Delta$ ahead of the target on the path
# tangent (this formula is a choice; the paper does not print it):
#
# $$\psi_{ed} = -\arctan\frac{y_e}{\Delta}, \qquad \theta_{ed} = \arctan\frac{z_e}{\Delta},$$
#
# with $\Delta = 5$ m (LOS-1) or $15$ m (LOS-2). The MPC weights (42) drop from
# $Q_{\max}$ to $Q_{\min}$ inside $|y_e|, |z_e| < \Delta_L$.

# %%
waypoints, source = planned_waypoints(0)
print(source)
path = NaturalCubicSpline(waypoints)
cases = ("wave_los1", "wave_los2", "wave_mpc")
labels = {"wave_los1": "LOS-1 (Δ = 5 m)", "wave_los2": "LOS-2 (Δ = 15 m)",
          "wave_mpc": "MPC (Δ_L = 0.5 m)"}
scenarios = {c: paper_scenario(c, waypoints) for c in cases}
wave = scenarios["wave_mpc"].waves
print(f"wave: {wave.kind}, height {wave.height} m, period {wave.period} s, "
      f"direction {wave.direction * DEG:.0f} deg")

# %% [markdown]
# ## 3. Exercise 1 — how hard does the wave push at 5 m?
#
# In linear (Airy) deep-water theory a regular wave of height $H$ (crest to trough) and
# period $T_w$ has the angular frequency $\omega$ (rad/s) and a wave number $k$ (1/m)
# tied by the dispersion relation
#
# $$\omega^2 = g\,k .$$
#
# Each water particle goes once round a circle per wave period. At the surface the
# circle's radius is the wave's amplitude (half its height); below the surface every
# radius, and with it the particle's speed, shrinks with depth $d$ as
#
# $$\frac{r(d)}{r(0)} = e^{-k d}.$$
#
# Write `airy_orbital_speed(H, T_w, d, g=9.81)` returning the amplitude (m/s) of a
# particle's velocity at depth $d$: put the pieces together yourself (frequency from the
# period, $k$, the speed on the surface circle, the depth factor). The checker tries other
# waves and depths.

# %%
def airy_orbital_speed(H, T_w, d, g=9.81):
    """Amplitude (m/s) of the orbital velocity of a regular deep-water wave at depth d."""
    raise NotImplementedError("your code here")


print(check("airy_orbital_speed", airy_orbital_speed))

# %% [markdown]
# `hint("airy_orbital_speed", 2)` gives the next hint. The library's `WaveField`
# computes the same velocity field; here we sample it at the path depth along the
# vehicle's route for a minute. The peaks of the curves are the amplitude your function
# returns for this wave at $d = 5$ m: compare them, and compare them with the vehicle's
# speed of 1 m/s.

# %%
from auvlab.model.waves import WaveField  # noqa: E402

field = WaveField.from_settings(wave)
tt = np.arange(0.0, 60.0, 0.05)
uw, vw, ww = field.velocity_many(tt, 0.0 * tt, -10.0 - tt, 5.0 + 0.0 * tt)
fig, ax = plt.subplots(figsize=(8, 3.2))
ax.plot(tt, np.hypot(uw, vw), label="horizontal |(u_w, v_w)|")
ax.plot(tt, ww, label="vertical w_w (down +)")
ax.set(xlabel="t (s)", ylabel="orbital velocity (m/s)",
       title="wave velocity at 5 m depth on a route at 1 m/s")
ax.legend(loc="upper right")
_ = save(fig, "08_wave_velocity")

# %% [markdown]
# ## 4. Run the three cases
#
# Each run follows the whole path (about 145 s of simulated time) at the paper's
# $T = 0.1$ s guidance period, RK4 at 0.01 s. `select_engine()` picks the compiled
# engine (the FMU's C core, same trajectories as `auvlab.model.loop.simulate`) where it
# builds, else the Python one (a few seconds per run).

# %%
ENGINE, note = select_engine()
print(f"engine: {ENGINE}" + (f" ({note})" if note else ""))


def simulate(scenario, path=None):
    return simulate_engine(scenario, path, engine=ENGINE)


runs = {}
for case, scenario in scenarios.items():
    t0 = time.perf_counter()
    runs[case] = simulate(scenario, path)
    print(f"{case}: {runs[case].t[-1]:.1f} s simulated in {time.perf_counter() - t0:.1f} s, "
          f"stop: {runs[case].meta['stop_reason']}")
colors = {"wave_los1": "tab:red", "wave_los2": "tab:orange", "wave_mpc": "tab:blue"}

# %% [markdown]
# ## 5. The paths: plan view and depth
#
# Horizontal plane ($\xi$ north, $\eta$ east) and depth $\zeta$ (positive down) against
# the distance travelled along the path.

# %%
fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.5),
                               gridspec_kw={"width_ratios": (1, 1.3)})
p = path.position(np.linspace(0.0, path.sigma_end, 600))
ax1.plot(p[:, 1], p[:, 0], "k--", lw=1.2, label="planned path")
for case in cases:
    ax1.plot(runs[case]["eta"], runs[case]["xi"], color=colors[case], lw=1.2,
             label=labels[case])
ax1.set(xlabel="η east (m)", ylabel="ξ north (m)", title="horizontal plane")
ax1.set_aspect("equal", adjustable="datalim")
ax1.legend(loc="upper right")
for case in cases:
    tr = runs[case]
    along = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(tr["xi"]), np.diff(tr["eta"])))))
    ax2.plot(along, tr["zeta"], color=colors[case], lw=1.2, label=labels[case])
ax2.axhline(5.0, color="k", ls="--", lw=1.0, label="path depth")
ax2.invert_yaxis()
ax2.set(xlabel="distance travelled (m)", ylabel="depth ζ (m)", title="vertical plane")
ax2.legend(loc="lower right")
fig.tight_layout()
_ = save(fig, "08_paths")

# %% [markdown]
# ## 6. Tracking errors and the boundary layer
#
# The cross-track error $y_e$ and vertical error $z_e$ of (20); the grey band is the MPC's
# boundary layer $|e| < \Delta_L = 0.5$ m, where (42) relaxes the position weights so the
# MPC stops fighting the wave.

# %%
fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
for ax, name, sym in zip(axes, ("y_e", "z_e"), ("y_e", "z_e"), strict=True):
    ax.axhspan(-0.5, 0.5, color="0.88", label="boundary layer ±Δ_L")
    for case in cases:
        ax.plot(runs[case].t, runs[case][name], color=colors[case], lw=1.0,
                label=labels[case])
    ax.set(ylabel=f"{sym} (m)", ylim=(-1.5, 1.5))
axes[0].set_title("position errors in a 1 m regular wave")
axes[1].set_xlabel("t (s)")
axes[0].legend(loc="upper right", ncol=2)
fig.tight_layout()
_ = save(fig, "08_errors")

# %% [markdown]
# ## 7. The rudders
#
# Stern plane $\delta_s$ (pitch) and rudder $\delta_r$ (yaw), both limited to
# $|\delta| \le 20°$; samples at the limit are marked with crosses.

# %%
fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
lim = scenarios["wave_mpc"].vehicle.fin_limit
for ax, name, sym in zip(axes, ("delta_s", "delta_r"), ("δ_s", "δ_r"), strict=True):
    for case in cases:
        tr = runs[case]
        d = np.asarray(tr[name])
        ax.plot(tr.t, d * DEG, color=colors[case], lw=0.9, label=labels[case])
        sat = np.abs(d) >= lim - 1e-9
        if sat.any():
            ax.plot(np.asarray(tr.t)[sat], d[sat] * DEG, "x", color=colors[case], ms=4)
    ax.axhline(lim * DEG, color="k", lw=0.8, ls=":")
    ax.axhline(-lim * DEG, color="k", lw=0.8, ls=":", label="fin limit ±20°")
    ax.axvline(60.0, color="0.4", lw=0.8)
    ax.set(ylabel=f"{sym} (deg)")
axes[0].set_title("rudder angles (× = at the limit; window starts at 60 s)")
axes[1].set_xlabel("t (s)")
axes[0].legend(loc="upper right", ncol=2)
fig.tight_layout()
_ = save(fig, "08_rudders")

# %% [markdown]
# ## 8. Exercise 2 — the rudder statistic
#
# Sec. 5.3 reports that the MPC lowers the **mean square** of the rudder angles against
# LOS by 49 % ($\delta_r$) and 46 % ($\delta_s$). The mean square $\mathrm{MS}(\delta)$
# (rad²) is the average, over the samples $t_0 \le t_k \le t_1$ of a window, of the
# squared angle; the reduction $r$ is how much smaller the MPC's mean square is than the
# LOS's, in per cent of the LOS's (LOS is the reference).
#
# The paper does not say over which window; we use $t_0 = 60$ s (after the initial
# approach) to the end of the shorter run. Write
# `rudder_ms_reduction(t_mpc, delta_mpc, t_los, delta_los, window)` returning the tuple
# `(ms_mpc, ms_los, reduction_percent)`. The checker compares with an independent
# computation — the time average $\frac{1}{t_1 - t_0}\int_{t_0}^{t_1}\delta^2\,dt$ by
# the trapezoid rule — on runs you have not seen.

# %%
def rudder_ms_reduction(t_mpc, delta_mpc, t_los, delta_los, window):
    """Mean squares of the two rudder signals over the window and the reduction (%)."""
    raise NotImplementedError("your code here")


print(check("rudder_ms_reduction", rudder_ms_reduction))

# %% [markdown]
# The library computes the same statistics in `auvlab.results.metrics.case_metrics` (names
# `ms_delta_s`, `is_delta_s`, ...; see the metrics page). The table below uses it for both
# lookaheads and two windows: from 60 s on, and the whole run.

# %%
t_end = min(r.t[-1] for r in runs.values())
windows = {"from 60 s": (60.0, t_end), "whole run": None}
table = {}
for wname, window in windows.items():
    for case, tr in runs.items():
        table[(wname, case)] = case_metrics(tr, window, band=0.5, Delta_L=0.5)
print(f"{'window':10s} {'quantity':11s} " + " ".join(f"{c:>10s}" for c in cases)
      + "   MPC vs LOS-1   MPC vs LOS-2")
for wname in windows:
    for key in ("ms_delta_s", "ms_delta_r", "is_delta_s", "is_delta_r"):
        vals = [table[(wname, c)][key] for c in cases]
        r1 = reduction_percent(vals[2], vals[0])
        r2 = reduction_percent(vals[2], vals[1])
        print(f"{wname:10s} {key:11s} " + " ".join(f"{v:10.5f}" for v in vals)
              + f"   {r1:+9.1f} %   {r2:+9.1f} %")
for case in cases:
    m = table[("from 60 s", case)]
    print(f"{case}: share of the window inside the 0.5 m layer {m['boundary_layer_share']:.2f}, "
          f"RMS y_e {m['rms_window_y_e']:.3f} m, RMS z_e {m['rms_window_z_e']:.3f} m")
for case in cases:  # how hard each law works its fins in the window from 60 s
    tt = np.asarray(runs[case].t)
    in_window = (tt >= 60.0) & (tt <= t_end)
    fins = {n: np.abs(np.asarray(runs[case][n]))[in_window] for n in ("delta_s", "delta_r")}
    print(f"{case}: at the ±20° limit δ_s {100 * np.mean(fins['delta_s'] >= lim - 1e-9):3.0f} %, "
          f"δ_r {100 * np.mean(fins['delta_r'] >= lim - 1e-9):3.0f} % of the window; "
          f"largest |δ_s| {fins['delta_s'].max() * DEG:5.2f}°, "
          f"MS δ_s {table[('from 60 s', case)]['ms_delta_s']:.1e} rad²")

# %% [markdown]
# Read the printed table: the signs and sizes of the reductions depend on which LOS you
# compare against and on the window. The +100.0 % of `ms_delta_s` from 60 s is not a bug.
# With $\Delta = 5$ m, LOS-1 keeps its fins saturated: they swing from one 20° limit to
# the other once per wave period and sit at a limit for about 40 % ($\delta_s$) and more
# than half ($\delta_r$) of the window (the last rows; the crosses of the rudder figure).
# The MPC's stern plane, meanwhile, is at rest: from about 40 s on its depth error stays
# inside the boundary layer, where (42) relaxes the position weight, and the wave pushes
# only the kinematics, so nothing else disturbs the pitch loop. Its $\delta_s$ stays
# within a fraction of a degree, its mean square is about $10^{-6}$ rad², and the
# reduction rounds to 100 % against either LOS — far from the paper's 46 %. LOS-2 is
# itself a slow, smooth law; LOS-1 works its rudders much harder. That is why
# `auvlab reproduce` reports every combination.
#
# ## 9. Explore: the boundary layer and the lookahead
#
# The sliders (in a live notebook) rerun an 80 s MPC case with another $\Delta_L$ and an
# LOS case with another lookahead $\Delta$, and show the stern-plane angle and the depth
# error side by side. Run headless, the figure shows the paper's values
# ($\Delta_L = 0.5$ m, $\Delta = 5$ m).

# %%
SHORT = 80.0


def short_run(case, **guidance):
    sc = paper_scenario(case, waypoints).with_changes(run={"duration": SHORT})
    if guidance:
        sc = sc.with_changes(guidance=guidance)
    return simulate(sc, path)


def cropped(tr):
    """The first SHORT seconds of a run already computed above (same scenario)."""
    return tr.window(0.0, SHORT)


def draw(Delta_L=0.5, lookahead=5.0):
    # the paper's values were run in section 4: reuse those runs, rerun anything else
    mpc = (cropped(runs["wave_mpc"]) if Delta_L == 0.5
           else short_run("wave_mpc", mpc={"Delta_L": Delta_L}))
    los = (cropped(runs["wave_los1"]) if lookahead == 5.0
           else short_run("wave_los1", los={"lookahead": lookahead}))
    fig, axes = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    for tr, lab, col in ((los, f"LOS, Δ = {lookahead:g} m", "tab:red"),
                         (mpc, f"MPC, Δ_L = {Delta_L:g} m", "tab:blue")):
        axes[0].plot(tr.t, np.asarray(tr["delta_s"]) * DEG, color=col, lw=0.9, label=lab)
        axes[1].plot(tr.t, tr["z_e"], color=col, lw=0.9, label=lab)
    axes[1].axhspan(-Delta_L, Delta_L, color="0.88", label="±Δ_L")
    axes[0].set(ylabel="δ_s (deg)", title="stern plane and depth error in the wave")
    axes[1].set(xlabel="t (s)", ylabel="z_e (m)")
    for ax in axes:
        ax.legend(loc="upper right")
    fig.tight_layout()
    return fig


fig = explore(draw, Slider("Delta_L", 0.5, 0.0, 1.5, 0.1, "Δ_L (m)"),
              Slider("lookahead", 5.0, 2.0, 25.0, 1.0, "LOS lookahead Δ (m)"))
_ = save(fig, "08_explore")

# %% [markdown]
# ## 10. The vehicle along its path
#
# An animation of the plan view: the vehicle under MPC and under LOS-1 every 5 s of
# simulated time (frames subsampled to keep it small). It is shown below in a notebook
# and saved as an HTML page (`08_animation.html`) in the lesson's output folder.

# %%
step = 50  # samples per frame (T = 0.1 s, so 5 s)
n_frames = min(len(runs[c].t) for c in ("wave_mpc", "wave_los1")) // step
fig, ax = plt.subplots(figsize=(5.0, 4.6), dpi=60)
ax.plot(p[:, 1], p[:, 0], "k--", lw=1.0, label="path")
marks, trails = {}, {}
for case in ("wave_los1", "wave_mpc"):
    (trails[case],) = ax.plot([], [], color=colors[case], lw=1.2, label=labels[case])
    (marks[case],) = ax.plot([], [], "o", color=colors[case], ms=7)
ax.set(xlabel="η east (m)", ylabel="ξ north (m)")
ax.set_aspect("equal", adjustable="datalim")
ax.legend(loc="upper right", fontsize=8)
stamp = ax.set_title("t = 0 s")


def frame(i):
    k = i * step
    for case in ("wave_los1", "wave_mpc"):
        tr = runs[case]
        trails[case].set_data(tr["eta"][: k + 1], tr["xi"][: k + 1])
        marks[case].set_data([tr["eta"][k]], [tr["xi"][k]])
    stamp.set_text(f"t = {k * 0.1:.0f} s")
    return [*trails.values(), *marks.values(), stamp]


anim = animation.FuncAnimation(fig, frame, frames=n_frames, interval=150, blit=False)
html = anim.to_jshtml(fps=6, default_mode="once")
plt.close(fig)
page = output_dir() / "08_animation.html"
page.write_text(html, encoding="utf-8")
display(HTML(html))
print(f"{n_frames} frames, saved to {page.name}")

# %% [markdown]
# ## Summary
#
# * The wave reaches the vehicle with the Airy orbital velocity (particles on circles
#   that shrink as $e^{-kd}$, $\omega^2 = gk$): a sizeable fraction of the 1 m/s speed at
#   5 m depth, felt by the kinematics only.
# * The rudder statistic is a mean square over a window, in rad², and the reduction is
#   measured against LOS, in per cent.
# * Whether and by how much the MPC beats LOS depends on the lookahead and on the
#   window — neither is given by the paper; the table prints the combinations.
# * Inside the boundary layer $\Delta_L$ the MPC lets the wave move the vehicle and spares
#   its rudders: position accuracy is traded for smooth fins (sliders of section 9).
