"""Time one LTV-MPC guidance step (build + solve of (43)) per QP back end.

    python benchmarks/bench_mpc.py [--states 2000] [--seed 0]

Every back end sees the same random error states (y_e, z_e ~ N(0, 5^2) m, theta_e in
+-1 rad, psi_e in +-2.5 rad, Delta_L in {0, 0.5, 2} m), which puts box and stability
bounds active in a good share of the steps. "step" is GuidanceCommand.solve_time: wall
time of building A_k, Psi, Theta, E, F (numpy, mpc.build_qp) and the bounds and solving,
as the closed loop sees it; "solve" is the solver's share (QPResult.solve_time: DAQP, or
cvxpy with its polish). Both back ends run in the same process, so the ratios are
measured in one run. The paper reports "within 10 ms" on average (Matlab QP, i5-3230M).
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time

import numpy as np

from auvlab.model.guidance.mpc import MPCGuidance
from auvlab.settings.scenario import MPCSettings

PAPER_MS = 10.0


def random_states(n: int, seed: int) -> list[tuple[float, float, float, float, float]]:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        out.append((float(rng.choice([0.0, 0.5, 2.0])), float(rng.normal() * 5),
                    float(rng.normal() * 5), float(rng.uniform(-1, 1)),
                    float(rng.uniform(-2.5, 2.5))))
    return out


def run(backend: str, states, repeats: int) -> dict[str, float]:
    laws = {d: MPCGuidance(MPCSettings(Delta_L=d, backend=backend), 1.0, 0.1)
            for d in (0.0, 0.5, 2.0)}
    for law in laws.values():  # warm up (cvxpy canonicalises on the first solve)
        law.command(1.0, 1.0, 0.1, 0.1)
        law.reset()
    times, solves, iters, failed = [], [], [], 0
    for _ in range(repeats):
        for delta, y, z, th, ps in states:
            law = laws[delta]
            c = law.command(y, z, th, ps)
            times.append(c.solve_time)
            solves.append(law.last_qp[0].solve_time)
            iters.append(c.iterations)
            failed += c.status != "optimal"
    q = np.percentile(times, [50, 95])
    return {"median": float(q[0]), "p95": float(q[1]), "mean": statistics.fmean(times),
            "solve": float(np.median(solves)), "iters": statistics.fmean(iters),
            "failed": failed, "n": len(times)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--states", type=int, default=2000, help="random states per back end")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--daqp-repeats", type=int, default=5,
                    help="passes over the states for the daqp back end")
    args = ap.parse_args()
    states = random_states(args.states, args.seed)
    t0 = time.perf_counter()
    results = {"daqp": run("daqp", states, args.daqp_repeats), "cvxpy": run("cvxpy", states, 1)}
    wall = time.perf_counter() - t0

    print(f"MPC guidance step (build + solve), Np=6 Nc=3, {args.states} random states, "
          f"Python {platform.python_version()} on {platform.machine()}")
    hdr = (f"{'back end':<10}{'step med':>12}{'p95':>12}{'mean':>12}{'solve med':>12}"
           f"{'iters':>8}{'failed':>8}{'paper/median':>14}")
    print(hdr)
    print("-" * len(hdr))
    for name, r in results.items():
        print(f"{name:<10}{r['median'] * 1e6:>10.1f}us{r['p95'] * 1e6:>10.1f}us"
              f"{r['mean'] * 1e6:>10.1f}us{r['solve'] * 1e6:>10.1f}us"
              f"{r['iters']:>8.2f}{r['failed']:>8d}"
              f"{PAPER_MS * 1e-3 / r['median']:>13.0f}x")
    print(f"{'paper':<10}{'':>12}{'':>12}{PAPER_MS * 1e3:>10.1f}us  (average, Matlab QP)")
    f, c = results["daqp"], results["cvxpy"]
    print(f"cvxpy / daqp: step median {c['median'] / f['median']:.0f}x, "
          f"p95 {c['p95'] / f['p95']:.0f}x, solve median {c['solve'] / f['solve']:.0f}x"
          f"   (measured in this run, {wall:.1f} s)")


if __name__ == "__main__":
    main()
