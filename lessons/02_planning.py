# %% [markdown]
# # Lesson 02 — Path planning with PSO and IPSO
#
# **What you will learn**
#
# * the seabed model (58) and the fitness (14), $F = L\,(1 + N_1 + N_2)$, that scores a
#   spline by its length, its samples inside the seabed and its over-curved samples —
#   you write it yourself;
# * how particle swarm optimisation (9) searches the inner waypoints, and the roulette
#   selection (10) of the paper's IPSO — you write that too;
# * what *premature convergence* looks like — fitness curves that stop improving and a
#   swarm that collapses — and how IPSO (10)–(11) keeps the swarm diverse;
# * with sliders: how the sampling $\Delta\omega$ and the curvature limit $c_{\max}$
#   change what (14) counts.
#
# **Prerequisites**: lesson 01 (the natural cubic spline through waypoints, its
# curvature). Maths: sums and counts over arrays, probabilities that add up to 1.
#
# **Estimated time**: 45 minutes (20 of them for the two exercises).

# %%
# %matplotlib inline
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.lines import Line2D

from auvlab.model.path import NaturalCubicSpline
from auvlab.planning.fitness import evaluate_paths
from auvlab.planning.planner import make_encoding, make_objective, plan_path
from auvlab.planning.pso import run_ipso, run_pso
from auvlab.settings.planner import PlannerSettings
from auvlab.settings.seabed import Seabed
from auvlab.teaching import check, hint  # noqa: F401  (hint: ask for more help)
from auvlab.teaching.interactive import Slider, explore
from auvlab.teaching.style import save, use_lesson_style

use_lesson_style()

# %% [markdown]
# ## 1. The seabed (58)
#
# $$\zeta^e(\xi,\eta) = 10 - \sum_{i=1}^{12} H_o(i)\,
#   e^{-k_\xi(i)[\xi-\xi_o(i)]^2 - k_\eta(i)[\eta-\eta_o(i)]^2}$$
#
# is the water depth (m) under the point $(\xi, \eta)$: twelve Gaussian hills of heights
# $H_o(i)$ rising from a 10 m deep floor. Depth $\zeta$ is positive **down**, so a path
# point at depth $\zeta^s$ is inside a hill when $\zeta^s > \zeta^e$. The path runs at
# 5 m depth from $(0,-10)$ to $(100,-100)$.

# %%
seabed = Seabed()
gx, gy = np.meshgrid(np.linspace(0, 100, 201), np.linspace(-110, 0, 221))
depth = seabed.depth(gx, gy)
settings = PlannerSettings()  # the paper's Sec. 5.1: N_s = 5, 20 particles, 200 generations
print(settings.n_segments, settings.n_particles, settings.generations, settings.c_max)

# %% [markdown]
# ## 2. The fitness (14) — Exercise 1
#
# Sample the spline every $\Delta\omega = 0.02$ on each of the $N_s$ segments: points
# $(\xi_i^s, \eta_i^s, \zeta_i^s)$, $i = 0, \dots, N_s/\Delta\omega$, with the water depth
# $\zeta_i^e$ under each and the curvature $c_i^s$. Then
#
# $$F = L\,(1 + N_1 + N_2),\qquad
#   L = \sum_{i=0}^{N_s/\Delta\omega - 1}
#       \sqrt{(\xi_{i+1}^s-\xi_i^s)^2 + (\eta_{i+1}^s-\eta_i^s)^2 + (\zeta_{i+1}^s-\zeta_i^s)^2},$$
#
# $$N_1 = \sum_{i=0}^{N_s/\Delta\omega} n_i^o,\quad
#   n_i^o = \begin{cases}1, & \zeta_i^s > \zeta_i^e\\ 0, & \zeta_i^s \le \zeta_i^e\end{cases}
#   \qquad
#   N_2 = \sum_{i=0}^{N_s/\Delta\omega} n_i^c,\quad
#   n_i^c = \begin{cases}1, & c_i^s > c_{\max}\\ 0, & c_i^s \le c_{\max}\end{cases}$$
#
# A colliding or over-curved path is not thrown away, only penalised: some "illegal"
# paths evolve into legal ones.
#
# **Exercise 1.** Write `path_fitness(points, seabed_depth, kappa, c_max)`: `points` is
# the $(M, 3)$ array of samples (columns $\xi, \eta, \zeta$ in m), `seabed_depth` the
# $M$ water depths $\zeta_i^e$ (m), `kappa` the $M$ curvatures (1/m); return $F$ (m).
# The checker scores feasible paths, paths through the hills and paths over the
# curvature limit, some of them 3-D.

# %%
def path_fitness(points, seabed_depth, kappa, c_max):
    points = np.asarray(points, dtype=float)
    raise NotImplementedError("L from the samples, then N1 and N2, then (14)")


print(check("path_fitness", path_fitness))

# %% [markdown]
# The library scores whole swarms at once (`evaluate_paths`). The straight line against
# a path that bends around the hills:

# %%
start, end = np.array(settings.start), np.array(settings.end)
straight = np.linspace(start, end, settings.n_segments + 1)
bent = np.array([start, [15, -30, 5], [33, -43, 5], [55, -65, 5], [73, -87, 5], end])
scores = evaluate_paths(np.stack([straight, bent]), seabed, settings.d_omega, settings.c_max)
for name, i in (("straight", 0), ("bent", 1)):
    print(f"{name:8s}: L = {scores.length[i]:6.1f} m, N1 = {scores.n1[i]:3d} samples in "
          f"the seabed, N2 = {scores.n2[i]} over-curved, feasible: {bool(scores.feasible[i])}")
ratio = scores.fitness[0] / scores.fitness[1]
print(f"the straight line is {scores.length[1] - scores.length[0]:.1f} m shorter, but "
      f"{int(scores.n1[0])} of its samples are inside hills: F(straight) / F(bent) = "
      f"{ratio:.0f}")

# %% [markdown]
# Being a little shorter does not help the straight line: every sample inside a hill
# adds one more path length to its fitness, so it scores dozens of times worse than the
# detour (the numbers are printed above).

# %% [markdown]
# ## 3. The swarm: PSO (9) and IPSO's roulette (10) — Exercise 2
#
# A particle $x_i$ is the vector of the inner waypoints' coordinates (here $\xi, \eta$
# of the $N_s - 1 = 4$ inner waypoints). PSO (9) moves every particle with inertia $w$
# towards its own best $p_i$ and the swarm's best $p_g$, with random $r_1, r_2 \in [0,1]$:
#
# $$v_{i,j}(t+1) = w\,v_{i,j}(t) + b_1 r_1\,[p_{i,j} - x_{i,j}(t)]
#   + b_2 r_2\,[p_{g,j} - x_{i,j}(t)],\qquad x_{i,j}(t+1) = x_{i,j}(t) + v_{i,j}(t+1),$$
#
# each velocity component clamped to $[-V_{\max}, V_{\max}]$. IPSO splits the swarm: a
# *global* half moved with the large inertia $w_{\max}$ and re-initialised when its best
# has not improved for $\bar G_L$ generations, and a *local* half moved with $w_{\min}$.
# Every generation the better half of the global particles is copied into the local
# half, and the rest of the local half is drawn from the $N/2$ global particles by a
# roulette with the probabilities (10). Eq. (10) is the simplest rule that favours a low
# fitness: each global particle's probability $P_i^s$ is proportional to one minus its
# share of the total fitness,
#
# $$P_i^s = c\left(1 - \frac{fit(x_i)}{S}\right),\qquad
#   S = \sum_{j=1}^{N/2} fit(x_j),\qquad i = 1, \dots, N/2,$$
#
# with one constant $c$ for all particles, chosen so that the $N/2$ probabilities add up
# to 1. After the draw, adjacent local particles are mixed by the crossover (11),
# $x_i \leftarrow r_3 x_i + (1-r_3) x_{i+1}$, $x_{i+1} \leftarrow r_3 x_{i+1} + (1-r_3) x_i$.
#
# **Exercise 2.** Work out the constant $c$ (it depends only on the number of particles
# $n = N/2$) and write `roulette_probabilities(fitness)`: for the fitness values of the
# $n$ global particles (a 1-D array), return the pair `(P, c)` — their selection
# probabilities (10) and the constant $c$ you worked out, as a formula in $n$. The
# checker tries swarms of several sizes.

# %%
def roulette_probabilities(fitness):
    fitness = np.asarray(fitness, dtype=float)
    raise NotImplementedError("c from the two requirements, then eq. (10); return P, c")


print(check("roulette_probabilities", roulette_probabilities))

# %% [markdown]
# Four seeds of each optimiser, with the paper's settings (20 particles, 200
# generations, $b_1 = b_2 = 2$, $w_{\max} = 0.8$, $w_{\min} = 0.5$, $V_{\max} = 1$,
# $\bar G_L = 10$):

# %%
seeds = (0, 1, 2, 3)
runs = {m: [plan_path(settings.with_changes(method=m), seed=s) for s in seeds]
        for m in ("pso", "ipso")}
for m, results in runs.items():
    fit = [r.fitness for r in results]
    late = [r.history[49] - r.history[-1] for r in results]
    print(f"{m:4s}: fitness {np.round(fit, 1)} m, mean {np.mean(fit):.1f} m, "
          f"all feasible: {all(r.feasible for r in results)}; "
          f"gained after generation 50: {np.round(late, 2)} m")
print("paper (20 runs): PSO 151.2, IPSO 141.4")
late_gain = {m: [r.history[49] - r.history[-1] for r in results]
             for m, results in runs.items()}
for m, gains in late_gain.items():
    i = int(np.argmax(gains))
    r = runs[m][i]
    print(f"largest gain after generation 50, {m.upper():4s}: {gains[i]:.2f} m "
          f"(seed {seeds[i]}: {r.history[49]:.1f} -> {r.history[-1]:.1f} m)")

# %%
COLORS = {"pso": "C1", "ipso": "C3"}
STYLES = {"pso": "--", "ipso": "-"}
fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 10), height_ratios=(1.35, 1))
cs = ax1.contourf(gx, gy, depth, levels=20, cmap="Blues_r")
fig.colorbar(cs, ax=ax1, label=r"water depth $\zeta^e$ (m)")
ax1.contour(gx, gy, depth, levels=[5.0], colors="k", linewidths=1.5)
sig = np.linspace(0, settings.n_segments, 300)
for m in ("pso", "ipso"):
    for r in runs[m]:
        p = NaturalCubicSpline(r.waypoints).position(sig)
        ax1.plot(p[:, 0], p[:, 1], STYLES[m], color=COLORS[m], lw=1.4)
ax1.plot(*start[:2], "ks", ms=7)
ax1.plot(*end[:2], "k*", ms=11)
ax1.legend(handles=[
    Line2D([], [], ls="--", color=COLORS["pso"], label=f"PSO paths ({len(seeds)} seeds)"),
    Line2D([], [], ls="-", color=COLORS["ipso"], label=f"IPSO paths ({len(seeds)} seeds)"),
    Line2D([], [], color="k", lw=1.5, label="hill outline at the path depth 5 m"),
    Line2D([], [], ls="", marker="s", color="k", label="start"),
    Line2D([], [], ls="", marker="*", ms=10, color="k", label="end"),
], loc="lower left", fontsize=9)
ax1.set(xlabel=r"$\xi$ (m)", ylabel=r"$\eta$ (m)", aspect="equal",
        title="Planned paths over the seabed (58)")
for m in ("pso", "ipso"):
    for i, r in enumerate(runs[m]):
        ax2.plot(np.arange(1, len(r.history) + 1), r.history, STYLES[m], color=COLORS[m],
                 label=m.upper() if i == 0 else None)
ax2.set(xlabel="generation", ylabel="best fitness $F$ (14) (m)", yscale="log",
        title="Best fitness of the swarm, per generation")
ax2.legend(loc="upper left")
# the last metres (the 136-138 m valleys of section 4) on a linear scale
zoom = ax2.inset_axes((0.36, 0.42, 0.6, 0.5))
tails = [r.history[24:] for m in ("pso", "ipso") for r in runs[m]]
for m in ("pso", "ipso"):
    for r in runs[m]:
        zoom.plot(np.arange(25, len(r.history) + 1), r.history[24:], STYLES[m],
                  color=COLORS[m], lw=1.2)
zoom.set(xlim=(25, settings.generations), ylim=(min(map(min, tails)) - 0.5,
                                                 max(map(max, tails)) + 0.5))
zoom.set_title("generations 25-200, linear (m)", fontsize=9)
zoom.tick_params(labelsize=8)
fig.tight_layout()
save(fig, "02_paths_and_fitness")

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


fig, ax = plt.subplots()
for m, color in COLORS.items():
    for i, seed in enumerate(seeds[:3]):
        div, res = diversity_run(m, seed)
        ax.plot(div, color=color, label=m.upper() if i == 0 else None)
        print(f"{m:4s} seed {seed}: diversity gen 1 {div[0]:5.2f} m, last 100 gens "
              f"{div[100:].min():.2f}-{div[100:].max():5.2f} m, best {res.best_fitness:.2f}, "
              f"restarts {res.reinitialisations}")
ax.set(xlabel="generation", ylabel="swarm diversity (m)", yscale="log",
       title="Swarm diversity: PSO collapses, IPSO keeps exploring")
ax.legend(title="3 seeds each")
fig.tight_layout()
save(fig, "02_diversity")

# %% [markdown]
# PSO's diversity falls from tens of metres to about a metre within ~30 generations
# and stays there: every particle hovers around $p_g$ (the residual metre is the
# velocity clamp $V_{\max} = 1$ shaking them), so the fitness curve goes flat — that is
# premature convergence, and a run that fell into the wrong valley between two hills
# stays there. IPSO's stalled global particles are re-initialised (Step 7), which shows
# as bursts of diversity long after PSO has frozen. After generation 50 PSO only
# polishes the path it has (its largest gain after generation 50, printed in section 3,
# is a fraction of a metre), while one IPSO run still improved by more than a metre
# after generation 50 (printed there too) — from one valley between the hills, with
# a fitness near 138 m, into the better one near 136 m (the inset of the fitness plot
# shows the last metres on a linear scale). With only 4 seeds the means are
# close; the paper's 20 runs (and `auvlab plan --runs 20`) show the gap better.

# %% [markdown]
# ## 5. What (14) counts: sampling and curvature limit (sliders)
#
# $N_1$ and $N_2$ are counts of *samples*, so they depend on the sampling interval
# $\Delta\omega$ (here as samples per segment, $1/\Delta\omega$) as much as on the path:
# halve $\Delta\omega$ and a collision costs twice as much, while a short excursion into
# a hill may slip between two samples when $\Delta\omega$ is coarse. The curvature limit
# $c_{\max}$ is the inverse of the tightest turn the vehicle is allowed (10 m for the
# paper's 0.1 m⁻¹; lesson 03 checks what the REMUS can fly). A zig-zag path that breaks
# both rules — in a live notebook, move the sliders:

# %%
zigzag = np.array([start, [20, -20, 5], [25, -45, 5], [50, -40, 5], [55, -70, 5],
                   [80, -75, 5], end])


def draw_counts(samples_per_segment=50.0, c_max=0.1):
    n = int(round(samples_per_segment))
    sc = evaluate_paths(zigzag[None], seabed, 1.0 / n, c_max)
    sig_s, pos, kappa = NaturalCubicSpline(zigzag).sample(1.0 / n)
    inside = pos[:, 2] > seabed.depth(pos[:, 0], pos[:, 1])
    bent_too_much = kappa > c_max
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pos, axis=0), axis=1))])
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 8.5), height_ratios=(1.3, 1))
    a1.contour(gx, gy, depth, levels=[5.0], colors="k", linewidths=1.2)
    a1.plot(pos[:, 0], pos[:, 1], ".", color="0.5", ms=3, label="samples")
    a1.plot(pos[inside, 0], pos[inside, 1], "x", color="C3", ms=6,
            label=f"inside the seabed: $N_1$ = {int(sc.n1[0])}")
    a1.plot(pos[bent_too_much, 0], pos[bent_too_much, 1], "o", mfc="none", color="C1",
            ms=7, label=rf"$\kappa > c_{{\max}}$: $N_2$ = {int(sc.n2[0])}")
    a1.plot(zigzag[:, 0], zigzag[:, 1], "ks", ms=5, label="waypoints")
    a1.set(xlabel=r"$\xi$ (m)", ylabel=r"$\eta$ (m)", aspect="equal",
           title=rf"$\Delta\omega$ = 1/{n}: {pos.shape[0]} samples, "
                 rf"L = {sc.length[0]:.1f} m")
    a1.legend(loc="lower left", fontsize=9)
    a2.plot(arc, kappa, color="C0", label=r"curvature $\kappa$ of the samples")
    a2.plot(arc[bent_too_much], kappa[bent_too_much], "o", mfc="none", color="C1",
            label="counted in $N_2$")
    a2.axhline(c_max, color="r", lw=1.0, label=rf"$c_{{\max}}$ = {c_max:.2f} 1/m")
    a2.set(xlabel="arc length along the path (m)", ylabel=r"$\kappa$ (1/m)",
           title="Curvature of the zig-zag")
    a2.legend(loc="upper right", fontsize=9)
    fig.tight_layout()
    return fig


fig = explore(draw_counts,
              Slider("samples_per_segment", 50.0, 5.0, 100.0, 5.0, "samples per segment"),
              Slider("c_max", 0.1, 0.02, 0.3, 0.01, "c_max (1/m)"))
save(fig, "02_what_14_counts")

# %% [markdown]
# ## Summary
#
# * The fitness (14), $F = L(1 + N_1 + N_2)$, trades path length against the number of
#   samples inside the seabed ($\zeta^s > \zeta^e$, depth positive down) and over the
#   curvature limit; infeasible paths stay in the swarm, penalised (Exercise 1).
# * $N_1$ and $N_2$ count samples, so they scale with $1/\Delta\omega$; the feasible set
#   shrinks as $c_{\max}$ decreases.
# * PSO converges fast and then stalls; IPSO's two sub-swarms, the roulette (10)
#   (Exercise 2: mildly selective, every $P_i$ close to $1/n$ for similar fitness),
#   the crossover (11) and the restarts keep it exploring.
# * The diversity curve, not only the fitness curve, shows why.
