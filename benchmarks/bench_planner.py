"""Planner speed: one 200-generation, 20-particle plan (goal < 0.5 s) and one swarm
fitness evaluation (eq. 14) -- medians over repeats measured in this one run.

    python benchmarks/bench_planner.py [--repeats 7]

The machine may be shared and noisy: compare rows with each other, not across machines.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time
from collections.abc import Callable

import numpy as np

from auvlab.planning.fitness import evaluate_paths
from auvlab.planning.planner import make_encoding, make_objective, plan_path
from auvlab.settings.planner import PlannerSettings


def _median_time(fn: Callable[[], object], repeats: int, inner: int = 1) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(inner):
            fn()
        times.append((time.perf_counter() - t0) / inner)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args()
    print(f"# planner benchmark ({platform.processor() or platform.machine()}, "
          f"Python {platform.python_version()}, numpy {np.__version__})\n")
    s = PlannerSettings()
    enc = make_encoding(s)
    rng = np.random.default_rng(0)
    half = enc.initial_positions(s.n_particles // 2, rng, s.init)
    full = enc.initial_positions(s.n_particles, rng, s.init)
    objective = make_objective(s, enc)
    swarm = enc.decode(full)
    plan_path(s, 0)  # warm caches (sampling matrices, imports)
    rows = [
        ("fitness (14), 10 particles (one IPSO batch)", _median_time(
            lambda: objective(half), args.repeats, 200)),
        ("fitness (14), 20 particles", _median_time(
            lambda: objective(full), args.repeats, 200)),
        ("fitness (14), 20 particles, reference spline route", _median_time(
            lambda: evaluate_paths(swarm, s.seabed, s.d_omega, s.c_max, reference=True),
            args.repeats, 100)),
        ("plan IPSO, N_PSO 20, G_g 200 (goal < 0.5 s)", _median_time(
            lambda: plan_path(s, 1), args.repeats)),
        ("plan PSO, N_PSO 20, G_g 200", _median_time(
            lambda: plan_path(s.with_changes(method="pso"), 1), args.repeats)),
    ]
    print("| what | median time per call |")
    print("|---|---|")
    for name, t in rows:
        value = f"{t * 1e3:.1f} ms" if t >= 1e-3 else f"{t * 1e6:.0f} us"
        print(f"| {name} | {value} |")
    print(f"\nmedians of {args.repeats} repeats")


if __name__ == "__main__":
    main()
