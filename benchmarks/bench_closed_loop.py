"""Closed-loop speed: MPC step time per back end beside the paper's 10 ms, and the
real-time factor of whole runs on the Python reference and on the C engine (the fast path,
``--engine c``).

    python benchmarks/bench_closed_loop.py [--repeats 3]

MPC steps are timed on the error states the MPC actually met in the still-water and wave
runs (building + solving the QP, as the loop sees it). Each whole run is repeated and the
median wall time quoted; real-time factor = simulated seconds / wall seconds. All numbers
come from one invocation on this machine (shared and noisy: compare ratios, not absolutes).
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time

import numpy as np

from auvlab import engine
from auvlab.model.loop import simulate
from auvlab.studies.experiments import paper_scenario
from auvlab.studies.reproduce import PAPER_MPC_STEP_MS, time_mpc_backends


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    print(f"# closed-loop benchmark ({platform.processor() or platform.machine()}, "
          f"Python {platform.python_version()})\n")
    rows = []
    trajs = {}
    for case in ("still_mpc", "still_los1", "wave_mpc", "wave_los1"):
        sc = paper_scenario(case).with_changes(run={"duration": 200.0})
        walls = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            tr = simulate(sc)
            walls.append(time.perf_counter() - t0)
        trajs[case] = tr
        sim = float(tr.t[-1])
        wall = statistics.median(walls)
        rows.append((case, sim, wall, sim / wall))
        if engine.engine_status()[0]:
            engine.simulate(sc, engine="c")  # build / load the library once
            walls = []
            for _ in range(args.repeats):
                t0 = time.perf_counter()
                tc = engine.simulate(sc, engine="c")
                walls.append(time.perf_counter() - t0)
            wall = statistics.median(walls)
            rows.append((f"{case} (C engine)", float(tc.t[-1]), wall, float(tc.t[-1]) / wall))
    sc = paper_scenario("wave_mpc").with_changes(
        run={"duration": 30.0}, guidance={"mpc": {"backend": "cvxpy"}})
    t0 = time.perf_counter()
    tr = simulate(sc)
    wall = time.perf_counter() - t0
    rows.append(("wave_mpc (cvxpy, 30 s)", float(tr.t[-1]), wall, float(tr.t[-1]) / wall))
    print("| run | simulated (s) | wall, median (s) | real-time factor |")
    print("|---|---|---|---|")
    for case, sim, wall, rtf in rows:
        print(f"| {case} | {sim:.1f} | {wall:.2f} | {rtf:.0f}x |")
    states = np.vstack([np.column_stack([trajs[c][s] for s in ("y_e", "z_e", "theta_e", "psi_e")])
                        for c in ("still_mpc", "wave_mpc")])
    sc = paper_scenario("wave_mpc")
    timing = time_mpc_backends(states, sc.guidance.mpc, sc.run.u_rd, sc.run.guidance_period)
    print("\n| MPC back end | median (ms) | p95 (ms) | steps | paper |")
    print("|---|---|---|---|---|")
    for be in ("daqp", "cvxpy"):
        t = timing[be]
        print(f"| {be} | {t['median_ms']:.4f} | {t['p95_ms']:.4f} | {t['steps']} | "
              f"< {PAPER_MPC_STEP_MS:.0f} |")
    ratio = timing["cvxpy"]["median_ms"] / timing["daqp"]["median_ms"]
    print(f"\ncvxpy / daqp median ratio: {ratio:.0f}x; largest first-move difference "
          f"{timing['agreement']['max_abs_first_move_difference']:.1e} rad")


if __name__ == "__main__":
    main()
