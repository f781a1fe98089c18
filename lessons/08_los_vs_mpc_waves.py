# %% [markdown]
# # Lesson 08 — LOS against MPC under waves (Sec. 5.3)
#
# **What you will learn**
#
# * how the paper's wave experiment is set up: a planned path, a 1 m regular wave, LOS
#   with a 5 m and a 15 m lookahead (LOS-1, LOS-2), and the MPC with a boundary layer
#   $\Delta_L = 0.5$ m;
# * how to run the cases with `auvlab.experiments` and `auvlab.simulation` and draw a
#   Fig. 4-style figure with `auvlab.plotting`;
# * how the paper's rudder statistics — mean square (MS) and integral of square (IS) —
#   compare, and why the answer depends on choices the paper does not state.

# %%
import os
import tempfile
import time
from pathlib import Path

import matplotlib.pyplot as plt

from auvlab.experiments import paper_scenario
from auvlab.metrics import case_metrics, reduction_percent
from auvlab.planning.spline import NaturalCubicSpline
from auvlab.plotting import case_figure
from auvlab.reproduce import planned_waypoints
from auvlab.simulation import simulate

OUT = Path(os.environ.get("AUVLAB_LESSON_OUTPUT", Path(tempfile.gettempdir()) / "auvlab_lessons"))
OUT.mkdir(parents=True, exist_ok=True)

# %% [markdown]
# ## 1. The path and the cases
#
# `planned_waypoints(0)` plans the path with IPSO (seed 0, the paper's Sec. 5.1
# settings); `paper_scenario(case, waypoints)` gives each case: the initial pose
# $P_o(0) = [0, 0, 3, 0, -\pi/2]$, the Sec. 5.2 gains, and for `wave_*` a 1 m regular
# wave (period 6 s and direction 45° are this package's choices — the paper gives only
# the height).

# %%
waypoints, source = planned_waypoints(0)
print(source)
path = NaturalCubicSpline(waypoints)
cases = ("wave_los1", "wave_los2", "wave_mpc")
scenarios = {c: paper_scenario(c, waypoints) for c in cases}
sc = scenarios["wave_mpc"]
print("wave:", sc.waves.kind, sc.waves.height, "m,", sc.waves.period, "s; Delta_L =",
      sc.guidance.mpc.Delta_L, "m")

# %% [markdown]
# ## 2. Run them
#
# Each run follows the whole path (about 145 s of simulated time) at the paper's
# $T = 0.1$ s guidance period, RK4 at 0.01 s; a few seconds of computing each.

# %%
runs = {}
for case, scenario in scenarios.items():
    t0 = time.perf_counter()
    runs[case] = simulate(scenario, path)
    print(f"{case}: {runs[case].t[-1]:.1f} s simulated in {time.perf_counter() - t0:.1f} s, "
          f"stop: {runs[case].meta['stop_reason']}")

# %% [markdown]
# ## 3. A Fig. 4-style figure

# %%
fig = case_figure(runs, path, title="1 m regular wave: LOS-1, LOS-2 and MPC")
fig.savefig(OUT / "08_fig4.png", dpi=60)
fig  # noqa: B018 - show the figure in a notebook

# %% [markdown]
# ## 4. The rudders
#
# Sec. 5.3 reports that the MPC lowers the mean square of the horizontal and vertical
# rudder angles by 49 % and 46 %, and their integral of square by 73 % and 71 %,
# against LOS. The paper gives neither the LOS lookahead of that comparison nor the
# window of its statistics, so we show both lookaheads and two windows: from 60 s on
# (after the initial approach), and the whole run.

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

# %% [markdown]
# Against the short lookahead (LOS-1) the MPC is far smoother on both rudders, in
# either window — the direction of the paper's claim, by more than it reports. Against
# LOS-2 the picture depends on the window: LOS-2 is itself a smooth, slow law. The
# numbers you get depend on the lookahead and window you pick, which is why
# `auvlab reproduce` reports all of them.
#
# ## 5. Tracking in the boundary layer
#
# The MPC's weights (42) drop to $Q_{\min}$ inside $|y_e|, |z_e| < \Delta_L$; the errors
# then wander inside the layer instead of being fought down:

# %%
fig, axes = plt.subplots(1, 2, figsize=(12, 3.5), sharey=True)
for ax, name in zip(axes, ("y_e", "z_e"), strict=True):
    for case in cases:
        ax.plot(runs[case].t, runs[case][name], lw=0.8, label=case)
    ax.axhspan(-0.5, 0.5, color="0.9")
    ax.set(xlabel="t (s)", title=name, ylim=(-1.5, 1.5))
axes[0].set_ylabel("m")
axes[0].legend()
fig.tight_layout()
fig.savefig(OUT / "08_errors.png", dpi=80)
for case in cases:
    m = table[("from 60 s", case)]
    print(f"{case}: share of the window inside the 0.5 m layer {m['boundary_layer_share']:.2f}, "
          f"RMS y_e {m['rms_window_y_e']:.3f} m, RMS z_e {m['rms_window_z_e']:.3f} m")

# %% [markdown]
# ## Summary
#
# * `paper_scenario` and `simulate` rebuild each case of Sec. 5.3 in a few seconds;
#   `case_figure` draws the Fig. 4 panels.
# * The MPC with the boundary layer uses its rudders much less than LOS with a 5 m
#   lookahead; against a 15 m lookahead the gain is smaller and depends on the window.
# * Position accuracy is traded for smooth rudders: inside $\Delta_L$ the MPC lets the
#   wave move the vehicle. The full comparison with every claim judged is
#   `auvlab reproduce` (see the theory page for its results).
