# %% [markdown]
# # Lesson 02 — Path planning with PSO and IPSO
#
# **What you will learn**
#
# * the seabed model (58) and the fitness (14), $F = L\,(1 + N_1 + N_2)$, that scores a
#   spline by its length, its samples inside the seabed and its over-curved samples;
# * how particle swarm optimisation (9) searches the inner waypoints;
# * what *premature convergence* looks like — fitness curves that stop improving and a
#   swarm that collapses — and how the paper's IPSO (10)–(11) keeps the swarm diverse.

# %%
import os
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from auvlab.planning.fitness import evaluate_paths
from auvlab.planning.planner import make_encoding, make_objective, plan_path
from auvlab.planning.pso import run_ipso, run_pso
from auvlab.planning.seabed import Seabed
from auvlab.planning.settings import PlannerSettings
from auvlab.planning.spline import NaturalCubicSpline

OUT = Path(os.environ.get("AUVLAB_LESSON_OUTPUT", Path(tempfile.gettempdir()) / "auvlab_lessons"))
OUT.mkdir(parents=True, exist_ok=True)

# %% [markdown]
# ## 1. The seabed (58)
#
# $$\zeta^e(\xi,\eta) = 10 - \sum_{i=1}^{12} H_o(i)\,
#   e^{-k_\xi(i)[\xi-\xi_o(i)]^2 - k_\eta(i)[\eta-\eta_o(i)]^2}$$
#
# is the water depth; a path point at depth $\zeta$ is inside a hill when
# $\zeta > \zeta^e$. The path runs at 5 m from $(0,-10)$ to $(100,-100)$.

# %%
seabed = Seabed()
gx, gy = np.meshgrid(np.linspace(0, 100, 201), np.linspace(-110, 0, 221))
depth = seabed.depth(gx, gy)
settings = PlannerSettings()  # the paper's Sec. 5.1: N_s = 5, 20 particles, 200 generations
print(settings.n_segments, settings.n_particles, settings.generations, settings.c_max)

# %% [markdown]
# ## 2. The fitness (14)
#
# Sample the spline every $\Delta\omega = 0.02$: $L$ is the polyline length, $N_1$ the
# number of samples below the seabed, $N_2$ the number whose curvature exceeds
# $c_{\max}$. A colliding path is not thrown away, only penalised: its fitness is
# multiplied by $1 + N_1 + N_2$. Compare the straight line with a path that bends
# around the hills:

# %%
start, end = np.array(settings.start), np.array(settings.end)
straight = np.linspace(start, end, settings.n_segments + 1)
bent = np.array([start, [15, -30, 5], [33, -43, 5], [55, -65, 5], [73, -87, 5], end])
scores = evaluate_paths(np.stack([straight, bent]), seabed, settings.d_omega, settings.c_max)
for name, i in (("straight", 0), ("bent", 1)):
    print(f"{name:8s}: L = {scores.length[i]:6.1f} m, N1 = {scores.n1[i]:3d}, "
          f"N2 = {scores.n2[i]}, F = {scores.fitness[i]:8.1f}")

# %% [markdown]
# The straight line is shorter but crosses hills, so its fitness is many times worse.
#
# ## 3. PSO against IPSO over a few seeds
#
# PSO (9) moves every particle with inertia $w$ towards its own best $p_i$ and the
# swarm's best $p_g$. IPSO splits the swarm: a *global* half with the large inertia
# $w_{\max}$, re-initialised when it stalls for $\bar G_L$ generations, and a *local*
# half with $w_{\min}$, chosen from the globals by the roulette (10) and mixed by the
# crossover (11).

# %%
seeds = (0, 1, 2, 3)
runs = {m: [plan_path(settings.with_changes(method=m), seed=s) for s in seeds]
        for m in ("pso", "ipso")}
for m, results in runs.items():
    fit = [r.fitness for r in results]
    print(f"{m:4s}: fitness {np.round(fit, 1)}, mean {np.mean(fit):.1f}, "
          f"all feasible: {all(r.feasible for r in results)}")
print("paper (20 runs): PSO 151.2, IPSO 141.4")

# %%
fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.5))
cs = ax1.contourf(gx, gy, depth, levels=20, cmap="Blues_r")
fig.colorbar(cs, ax=ax1, label="water depth (m)")
ax1.contour(gx, gy, depth, levels=[5.0], colors="k", linewidths=1.5)
for m, style in (("pso", "--"), ("ipso", "-")):
    for r in runs[m]:
        sig = np.linspace(0, settings.n_segments, 300)
        p = NaturalCubicSpline(r.waypoints).position(sig)
        ax1.plot(p[:, 0], p[:, 1], style, color="C1" if m == "pso" else "C3", lw=1)
ax1.set(xlabel=r"$\xi$ (m)", ylabel=r"$\eta$ (m)", title="paths (black: 5 m contour)")
for m, color in (("pso", "C1"), ("ipso", "C3")):
    for i, r in enumerate(runs[m]):
        ax2.plot(np.arange(1, len(r.history) + 1), r.history, color=color,
                 label=m.upper() if i == 0 else None)
ax2.set(xlabel="generation", ylabel="best fitness (14)", yscale="log",
        title="fitness curves")
ax2.legend()
fig.tight_layout()
fig.savefig(OUT / "02_paths_and_fitness.png", dpi=80)

# %% [markdown]
# ## 4. Premature convergence made visible
#
# The planner's objective is called once per group of particles it evaluates. Wrapping
# it lets us record every position the swarm visits and measure the swarm's
# **diversity** each generation: the median distance of the evaluated particles from
# their median position (metres of waypoint displacement; the median ignores a few
# outliers).

# %%
def diversity_run(method, seed, generations=200):
    enc = make_encoding(settings)
    objective = make_objective(settings, enc)
    seen, per_gen = [], []

    def watched(x):
        seen.append(np.array(x))
        return objective(x)

    def progress(gen, best):
        pts = np.concatenate(seen)
        centre = np.median(pts, axis=0)
        per_gen.append(np.median(np.linalg.norm(pts - centre, axis=1)))
        seen.clear()

    def init(n, rng):
        return enc.initial_positions(n, rng, settings.init, settings.init_spread)

    rng = np.random.default_rng(seed)
    common = dict(n_particles=settings.n_particles, generations=generations,
                  progress=progress)
    if method == "pso":
        res = run_pso(watched, init, rng, **common)
    else:
        res = run_ipso(watched, init, rng, stall_limit=settings.stall_limit, **common)
    return np.array(per_gen), res


fig, ax = plt.subplots(figsize=(7, 4))
for m, color in (("pso", "C1"), ("ipso", "C3")):
    for i, seed in enumerate(seeds[:3]):
        div, res = diversity_run(m, seed)
        ax.plot(div, color=color, label=m.upper() if i == 0 else None)
        print(f"{m:4s} seed {seed}: diversity gen 1 {div[0]:5.2f} m, last 100 gens "
              f"{div[100:].min():.2f}-{div[100:].max():5.2f} m, best {res.best_fitness:.2f}, "
              f"restarts {res.reinitialisations}")
ax.set(xlabel="generation", ylabel="swarm diversity (m)", yscale="log",
       title="PSO collapses, IPSO keeps exploring")
ax.legend()
fig.tight_layout()
fig.savefig(OUT / "02_diversity.png", dpi=80)

# %% [markdown]
# PSO's diversity falls from tens of metres to about a metre within ~30 generations
# and stays there: every particle hovers around $p_g$ (the residual metre is the
# velocity clamp $V_{\max} = 1$ shaking them), so the fitness curve goes flat — that is
# premature convergence, and a run that fell into the wrong valley between two hills
# stays there. IPSO's stalled global particles are re-initialised (Step 7), which shows
# as bursts of diversity long after PSO has frozen, and its best fitness keeps
# improving late in the run. With only 4 seeds the means are close; the paper's 20 runs
# (and `auvlab plan --runs 20`) show the gap better.
#
# ## Summary
#
# * The fitness (14) trades path length against seabed hits $N_1$ and curvature
#   violations $N_2$; infeasible paths stay in the swarm, penalised.
# * PSO converges fast and then stalls; IPSO's two sub-swarms, roulette (10), crossover
#   (11) and restarts keep it exploring and usually find a shorter feasible path.
# * The diversity curve, not only the fitness curve, shows why.
