"""IPSO-SP path planning (Sec. 2.3): encode (12)-(13), optimise (9)-(11) on fitness (14),
re-check the winner densely.

[`plan_path()`][auvlab.planning.planner.plan_path] is the one entry point the rest of auvlab needs::

    result = plan_path(PlannerSettings(), seed=0)
    result.waypoints          # (N_s + 1, 3), endpoints included

The fitness samples the spline only at d_omega; a path can clip a hill between two
samples, so every result also carries a *dense re-check* of the same spline at
d_omega / dense_factor (N1, N2, the minimum clearance above the seabed and the peak
curvature there).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TypedDict

import numpy as np
from numpy.typing import NDArray

from auvlab.errors import ParameterError
from auvlab.planning.encoding import Encoding
from auvlab.planning.fitness import evaluate_paths, swarm_fitness
from auvlab.planning.pso import run_ipso, run_pso
from auvlab.settings.planner import PlannerSettings

FloatArray = NDArray[np.float64]
Progress = Callable[[int, float], None]


class _SwarmOptions(TypedDict):
    """The keyword arguments run_pso and run_ipso share (eqs. 9-11)."""

    n_particles: int
    generations: int
    b1: float
    b2: float
    w_max: float
    w_min: float
    v_max: float
    progress: Progress | None


@dataclass(frozen=True)
class DenseCheck:
    """Feasibility of a spline re-evaluated at ``d_omega`` much finer than the fitness'."""

    d_omega: float
    n1: int
    n2: int
    min_clearance: float  # m of water between path and seabed (min over samples; < 0 = hit)
    max_curvature: float  # 1/m
    length: float  # m

    @property
    def feasible(self) -> bool:
        return self.n1 == 0 and self.n2 == 0


@dataclass(frozen=True, eq=False)
class PlanResult:
    """The best path of one planning run and how it scored on eq. (14).

    Compared by identity (it holds arrays); compare ``waypoints`` explicitly.
    """

    waypoints: FloatArray  # (N_s + 1, 3): start, free waypoints, end
    fitness: float  # F of (14)
    length: float  # L (m)
    n1: int  # samples inside the seabed
    n2: int  # samples above c_max
    max_curvature: float  # 1/m at the d_omega samples
    history: FloatArray  # (G_g,) best fitness after each generation
    initial_fitness: float  # best fitness of the initial swarm
    method: str
    seed: int
    dense: DenseCheck
    evaluations: int
    reinitialisations: int

    @property
    def feasible(self) -> bool:
        """N1 = N2 = 0 on the d_omega sampling of (14)."""
        return self.n1 == 0 and self.n2 == 0


def make_objective(settings: PlannerSettings,
                   encoding: Encoding) -> Callable[[FloatArray], FloatArray]:
    """Particle rows (n, D_PSO) -> fitness (14), vectorised over the swarm."""
    planar = settings.plane == "horizontal"

    def objective(x: FloatArray) -> FloatArray:
        # evaluate_paths(...).fitness, bit for bit, without the unused statistics
        return swarm_fitness(encoding.decode(x), settings.seabed, settings.d_omega,
                             settings.c_max, settings.clearance, planar=planar)

    return objective


def make_encoding(settings: PlannerSettings) -> Encoding:
    return Encoding(settings.start, settings.end, settings.n_segments, settings.plane)


def dense_check(waypoints: FloatArray, settings: PlannerSettings) -> DenseCheck:
    """Feasibility of the spline through ``waypoints`` at d_omega / dense_factor."""
    d = settings.dense_d_omega
    s = evaluate_paths(waypoints, settings.seabed, d, settings.c_max, settings.clearance,
                       reference=True)
    return DenseCheck(d, int(s.n1), int(s.n2), float(s.min_clearance),
                      float(s.max_curvature), float(s.length))


def plan_path(settings: PlannerSettings, seed: int,
              progress: Progress | None = None) -> PlanResult:
    """Plan one path with ``settings.method`` from ``seed`` (same seed -> same path).

    Args:
        settings: validated planner settings (defaults: the paper's Sec. 5.1).
        seed: seed of the ``numpy.random.Generator`` driving every random draw.
        progress: optional callback ``progress(generation, best_fitness)``.
    """
    if not isinstance(settings, PlannerSettings):
        raise ParameterError("settings", type(settings).__name__, "a PlannerSettings")
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ParameterError("seed", seed, "an integer >= 0")
    rng = np.random.default_rng(int(seed))
    enc = make_encoding(settings)
    objective = make_objective(settings, enc)

    def initialiser(n: int, r: np.random.Generator) -> FloatArray:
        return enc.initial_positions(n, r, settings.init, settings.init_spread,
                                     settings.init_depth_spread)

    common = _SwarmOptions(n_particles=settings.n_particles, generations=settings.generations,
                            b1=settings.b1, b2=settings.b2, w_max=settings.w_max,
                            w_min=settings.w_min, v_max=settings.v_max, progress=progress)
    if settings.method == "ipso":
        out = run_ipso(objective, initialiser, rng, stall_limit=settings.stall_limit, **common)
    else:
        out = run_pso(objective, initialiser, rng, inertia=settings.pso_inertia, **common)
    waypoints = enc.decode(out.best_position)
    s = evaluate_paths(waypoints, settings.seabed, settings.d_omega, settings.c_max,
                       settings.clearance, reference=True)
    return PlanResult(
        waypoints=waypoints, fitness=float(s.fitness), length=float(s.length),
        n1=int(s.n1), n2=int(s.n2), max_curvature=float(s.max_curvature),
        history=out.history, initial_fitness=out.initial_best, method=settings.method,
        seed=int(seed), dense=dense_check(waypoints, settings),
        evaluations=out.evaluations, reinitialisations=out.reinitialisations)


@dataclass(frozen=True)
class PlanStatistics:
    """Summary of fitness over several runs, and the shares of feasible paths."""

    runs: int
    mean: float
    median: float
    min: float
    max: float
    std: float
    feasible_share: float  # N1 = N2 = 0 at d_omega
    dense_feasible_share: float  # N1 = N2 = 0 on the dense re-check
    mean_length: float
    min_clearance: float  # smallest dense clearance over the runs (m)


def plan_statistics(results: Sequence[PlanResult]) -> PlanStatistics:
    """Mean, median, min, max (and std) of the fitness and the feasible shares."""
    if not results:
        raise ParameterError("results", 0, "at least one plan")
    f = np.array([r.fitness for r in results])
    return PlanStatistics(
        runs=len(results), mean=float(f.mean()), median=float(np.median(f)),
        min=float(f.min()), max=float(f.max()), std=float(f.std()),
        feasible_share=float(np.mean([r.feasible for r in results])),
        dense_feasible_share=float(np.mean([r.dense.feasible for r in results])),
        mean_length=float(np.mean([r.length for r in results])),
        min_clearance=float(min(r.dense.min_clearance for r in results)))


@dataclass(frozen=True, eq=False)
class PlanBatch:
    """Several runs of the same settings, their statistics and the best one."""

    results: tuple[PlanResult, ...]
    statistics: PlanStatistics

    @property
    def best(self) -> PlanResult:
        """Lowest fitness, preferring paths that pass the dense re-check."""
        return min(self.results, key=lambda r: (not r.dense.feasible, r.fitness))


def plan_many(settings: PlannerSettings, seeds: Sequence[int],
              progress: Callable[[int, PlanResult], None] | None = None) -> PlanBatch:
    """Run [`plan_path()`][auvlab.planning.planner.plan_path] for every seed;
    ``progress(i, result)`` after each run."""
    seeds = list(seeds)
    if not seeds:
        raise ParameterError("seeds", seeds, "at least one seed")
    results = []
    for i, seed in enumerate(seeds):
        r = plan_path(settings, seed)
        results.append(r)
        if progress is not None:
            progress(i, r)
    return PlanBatch(tuple(results), plan_statistics(results))
