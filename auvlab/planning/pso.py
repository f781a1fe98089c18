"""Particle swarm optimisers: traditional PSO, eq. (9), and the paper's IPSO, eqs. (10)-(11)
with Steps 1-9 of Sec. 2.3.3.

The pieces are pure functions so they can be checked by hand:

* [`velocity_update()`][auvlab.planning.pso.velocity_update] -- eq. (9) with the V_max clamp, random
factors passed in;
* [`roulette_probabilities()`][auvlab.planning.pso.roulette_probabilities] -- eq. (10);
[`roulette_pick()`][auvlab.planning.pso.roulette_pick] draws from them;
* [`crossover()`][auvlab.planning.pso.crossover] -- eq. (11) on adjacent pairs.

[`run_pso()`][auvlab.planning.pso.run_pso] and [`run_ipso()`][auvlab.planning.pso.run_ipso] minimise
any batch objective ``f(X) -> fitness``
(X of shape (n, D)); the planner passes eq. (14). Every random number comes from the
``numpy.random.Generator`` handed in, so a seed fixes the whole run.

Choices where the paper is silent (also in docs/planning.md):

* r1, r2 of (9) are drawn per particle *and* per dimension, r3 of (11) once per pair;
* velocities are clamped component-wise to [-V_max, V_max] before the position step;
  positions are not bounded;
* Step 4: the ceil(N/4) global particles with the best current fitness are copied into
  the first local slots (best first), the remaining local slots are filled by roulette
  draws (with replacement) over *all* N/2 global particles; a local particle takes the
  selected particle's position, velocity and personal best;
* Step 7 counts generations in which a global particle's personal best did not improve
  in Step 8; at G_L the particle is redrawn by the initialiser with a fresh velocity in
  [-V_max, V_max], and its personal best restarts at its new position (fitness +inf, so
  the next evaluation replaces it);
* traditional PSO moves all N particles with one inertia weight (``inertia``): w_max
  (default), w_min, or decreasing linearly from w_max to w_min over the run.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]
Objective = Callable[[FloatArray], FloatArray]
Initialiser = Callable[[int, np.random.Generator], FloatArray]
Progress = Callable[[int, float], None]


def velocity_update(x: ArrayLike, v: ArrayLike, p: ArrayLike, g: ArrayLike, w: float,
                    b1: float, b2: float, r1: ArrayLike, r2: ArrayLike,
                    v_max: float) -> tuple[FloatArray, FloatArray]:
    """One step of eq. (9): v <- w v + b1 r1 (p - x) + b2 r2 (g - x), clamped to
    [-v_max, v_max] component-wise; x <- x + v.

    Args:
        x: positions, shape (n, D).
        v: velocities, shape (n, D).
        p: personal bests, shape (n, D).
        g: global best, shape (D,).
        w: inertia weight.
        b1: learning parameter of individual experience.
        b2: learning parameter of group experience.
        r1: random factors in [0, 1], broadcastable to (n, D).
        r2: random factors in [0, 1], broadcastable to (n, D).
        v_max: velocity clamp.

    Returns:
        (new positions, new velocities).
    """
    x = np.asarray(x, dtype=float)
    v_new = (w * np.asarray(v, dtype=float) + b1 * np.asarray(r1) * (np.asarray(p) - x)
             + b2 * np.asarray(r2) * (np.asarray(g) - x))
    v_new = np.clip(v_new, -v_max, v_max)
    return x + v_new, v_new


def roulette_probabilities(fitness: ArrayLike) -> FloatArray:
    """Selection probabilities of eq. (10) for n >= 2 positive fitness values:

        P_i = (1 - f_i / sum_j f_j) / (n - 1)

    They sum to exactly 1 (sum_i (1 - f_i / S) = n - 1) and are all >= 0; a lower (better)
    fitness gets a higher probability, but only mildly: for similar fitness values every
    P_i is close to 1/n.
    """
    f = np.asarray(fitness, dtype=np.float64)
    n: int = f.shape[-1]
    if n < 2:
        raise ValueError("eq. (10) needs at least 2 particles")
    total: FloatArray = np.sum(f, axis=-1, keepdims=True)
    return (1.0 - f / total) / (n - 1)


def roulette_pick(probabilities: ArrayLike, u: ArrayLike) -> NDArray[np.intp]:
    """Roulette-wheel draw by inverse CDF: index i is returned for u in
    [P_0 + ... + P_{i-1}, P_0 + ... + P_i). ``u`` are uniform numbers in [0, 1)."""
    cdf = np.cumsum(np.asarray(probabilities, dtype=float))
    idx = np.searchsorted(cdf, np.asarray(u, dtype=float), side="right")
    return np.minimum(idx, cdf.size - 1)


def crossover(x: ArrayLike, r3: ArrayLike) -> FloatArray:
    """Eq. (11) on adjacent pairs of rows (0, 1), (2, 3), ...:

        x_i' = r3 x_i + (1 - r3) x_{i+1},   x_{i+1}' = r3 x_{i+1} + (1 - r3) x_i

    with one r3 per pair (length n // 2). An odd last row is left unchanged.
    """
    x = np.asarray(x, dtype=float)
    out = x.copy()
    m = x.shape[0] // 2
    r = np.asarray(r3, dtype=float).reshape(m, 1)
    a, b = x[0:2 * m:2], x[1:2 * m:2]
    out[0:2 * m:2] = r * a + (1.0 - r) * b
    out[1:2 * m:2] = r * b + (1.0 - r) * a
    return out


@dataclass(frozen=True)
class SwarmResult:
    """Outcome of one optimiser run."""

    best_position: FloatArray  # (D,)
    best_fitness: float
    history: FloatArray  # (G_g,) global-best fitness after each generation
    initial_best: float  # global best after initialisation (Step 3)
    evaluations: int  # objective evaluations (particles)
    reinitialisations: int  # IPSO Step 7 restarts


class _Swarm:
    """Positions, velocities, personal bests and the global best, with the update rules."""

    def __init__(self, x: FloatArray, v: FloatArray, objective: Objective) -> None:
        self.objective = objective
        self.x, self.v = x, v
        self.f = objective(x)
        self.evaluations = x.shape[0]
        self.p, self.pf = x.copy(), self.f.copy()
        i = int(np.argmin(self.f))
        self.g, self.gf = x[i].copy(), float(self.f[i])

    def evaluate(self, idx: slice) -> NDArray[np.bool_]:
        """Evaluate particles ``idx``; update personal and global bests. Returns which
        personal bests improved."""
        f = self.objective(self.x[idx])
        self.evaluations += f.shape[0]
        self.f[idx] = f
        better = f < self.pf[idx]
        p, pf = self.p[idx], self.pf[idx]
        p[better] = self.x[idx][better]
        pf[better] = f[better]
        self.p[idx], self.pf[idx] = p, pf
        j = int(np.argmin(f))
        if f[j] < self.gf:
            self.g, self.gf = self.x[idx][j].copy(), float(f[j])
        return better

    def move(self, idx: slice, w: float, b1: float, b2: float, v_max: float,
             rng: np.random.Generator) -> None:
        shape = self.x[idx].shape
        r1, r2 = rng.random(shape), rng.random(shape)
        self.x[idx], self.v[idx] = velocity_update(self.x[idx], self.v[idx], self.p[idx],
                                                   self.g, w, b1, b2, r1, r2, v_max)


def run_pso(objective: Objective, initialiser: Initialiser, rng: np.random.Generator, *,
            n_particles: int = 20, generations: int = 200, b1: float = 2.0, b2: float = 2.0,
            w_max: float = 0.8, w_min: float = 0.5, v_max: float = 1.0,
            inertia: str = "w_max", progress: Progress | None = None) -> SwarmResult:
    """Traditional PSO, eq. (9): all particles move with one inertia weight per generation
    (``inertia`` = "w_max", "w_min" or "linear" from w_max to w_min)."""
    x = initialiser(n_particles, rng)
    v = rng.uniform(-v_max, v_max, size=x.shape)
    s = _Swarm(x, v, objective)
    initial = s.gf
    history = np.empty(generations)
    everyone = slice(0, n_particles)
    for t in range(generations):
        if inertia == "w_max":
            w = w_max
        elif inertia == "w_min":
            w = w_min
        else:
            w = w_max - (w_max - w_min) * t / max(generations - 1, 1)
        s.move(everyone, w, b1, b2, v_max, rng)
        s.evaluate(everyone)
        history[t] = s.gf
        if progress is not None:
            progress(t + 1, s.gf)
    return SwarmResult(s.g, s.gf, history, initial, s.evaluations, 0)


def run_ipso(objective: Objective, initialiser: Initialiser, rng: np.random.Generator, *,
             n_particles: int = 20, generations: int = 200, b1: float = 2.0, b2: float = 2.0,
             w_max: float = 0.8, w_min: float = 0.5, v_max: float = 1.0,
             stall_limit: int = 10, progress: Progress | None = None) -> SwarmResult:
    """IPSO, Steps 1-9 of Sec. 2.3.3 (particles 0..N/2-1 global, N/2..N-1 local)."""
    h = n_particles // 2
    glob, loc = slice(0, h), slice(h, n_particles)
    n_best = (h + 1) // 2
    # Steps 2-3: initialise (12)-(13), evaluate (14), personal and global bests.
    x = initialiser(n_particles, rng)
    v = rng.uniform(-v_max, v_max, size=x.shape)
    s = _Swarm(x, v, objective)
    initial = s.gf
    stall = np.zeros(h, dtype=int)
    improved = np.ones(h, dtype=bool)
    restarts = 0
    history = np.empty(generations)
    for t in range(generations):
        # Step 4: local particles = best half of the globals + roulette picks (10).
        order = np.argsort(s.f[glob], kind="stable")
        picks = roulette_pick(roulette_probabilities(s.f[glob]), rng.random(h - n_best))
        chosen = np.concatenate([order[:n_best], picks])
        s.x[loc], s.v[loc] = s.x[chosen], s.v[chosen]
        s.p[loc], s.pf[loc], s.f[loc] = s.p[chosen], s.pf[chosen], s.f[chosen]
        s.move(loc, w_min, b1, b2, v_max, rng)
        # Step 5: evaluate the local particles.
        s.evaluate(loc)
        # Step 6: crossover (11) of adjacent local particles, evaluate again.
        s.x[loc] = crossover(s.x[loc], rng.random(h // 2))
        s.evaluate(loc)
        # Step 7: stalled global particles are reinitialised.
        stall = np.where(improved, 0, stall + 1)
        dead = np.flatnonzero(stall >= stall_limit)
        if dead.size:
            restarts += dead.size
            s.x[dead] = initialiser(dead.size, rng)
            s.v[dead] = rng.uniform(-v_max, v_max, size=(dead.size, s.x.shape[1]))
            s.p[dead], s.pf[dead] = s.x[dead], np.inf
            stall[dead] = 0
        # Step 8: global particles move with w_max and are evaluated.
        s.move(glob, w_max, b1, b2, v_max, rng)
        improved = s.evaluate(glob)
        # Step 9.
        history[t] = s.gf
        if progress is not None:
            progress(t + 1, s.gf)
    return SwarmResult(s.g, s.gf, history, initial, s.evaluations, restarts)
