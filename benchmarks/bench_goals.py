"""Issue 11's goals beside the figures measured on this machine, in one run.

    python benchmarks/bench_goals.py [--sweep-cases 120] [--full-sweep]

Printed as a table (never a timed test). Each figure is a median over a few repeats or
one run as stated; the machine is shared, so compare ratios within one run. The
10,000-case figure is extrapolated from the measured throughput unless --full-sweep is
given (which runs it: minutes).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _median(f, repeats: int) -> float:  # noqa: ANN001
    walls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        walls.append(time.perf_counter() - t0)
    return statistics.median(walls)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sweep-cases", type=int, default=120, help="cases of the sweep measured")
    ap.add_argument("--full-sweep", action="store_true", help="run the 10,000 cases")
    args = ap.parse_args()

    from auvlab.engine import load_library, simulate
    from auvlab.experiments import paper_scenario
    from auvlab.sweep import default_spec, make_backend, make_evaluator, run_sweep

    load_library()  # built (or found in the cache) before timing
    sc = paper_scenario("wave_mpc").with_changes(run={"duration": 200.0,
                                                      "stop_at_path_end": False})
    c_case = _median(lambda: simulate(sc, engine="c"), 7)
    py_case = _median(lambda: simulate(sc, engine="python"), 1)
    n_samples = max(1, args.sweep_cases // 3)
    spec = default_spec(samples=n_samples, seed=0)
    n_cases = 3 * n_samples
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        run_sweep(spec, Path(tmp, "s"), backend=make_backend(2), evaluate=make_evaluator("c"))
        sweep_s = time.perf_counter() - t0
    rate = 60.0 * n_cases / sweep_s
    if args.full_sweep:
        big = default_spec(samples=3334, seed=1)
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            run_sweep(big, Path(tmp, "b"), backend=make_backend(2),
                      evaluate=make_evaluator("c"))
            ten_k = time.perf_counter() - t0
        ten_k_text = f"{ten_k / 60:.1f} min (run)"
    else:
        ten_k = 10000 / rate * 60.0
        ten_k_text = f"{ten_k / 60:.1f} min (extrapolated from {n_cases} cases)"
    env = {**os.environ, "MPLBACKEND": "Agg"}
    walls = {}
    for label, extra in (("with figures", []), ("--no-figures", ["--no-figures"])):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "auvlab", "reproduce", "--engine", "c",
                            "--out", tmp, *extra], env=env, check=True,
                           capture_output=True)
            walls[label] = time.perf_counter() - t0
    from auvlab.planning.planner import plan_path
    from auvlab.planning.settings import PlannerSettings

    plan_s = _median(lambda: plan_path(PlannerSettings(), seed=0), 3)

    rows = [
        ("C engine, 200 s case (wave_mpc, median of 7)", "<= 20 ms", f"{c_case * 1e3:.1f} ms",
         c_case <= 0.020),
        ("sweep, 2 workers, C engine", ">= 3000 cases/min", f"{rate:.0f} cases/min",
         rate >= 3000),
        ("10,000-case sweep, 2 workers, C engine", "< 5 min", ten_k_text, ten_k < 300),
        ("auvlab reproduce --engine c (wall, incl. start-up)", "< 5 s",
         f"{walls['with figures']:.1f} s", walls["with figures"] < 5),
        ("auvlab reproduce --engine c --no-figures", "< 5 s",
         f"{walls['--no-figures']:.1f} s", walls["--no-figures"] < 5),
        ("Python engine, 200 s case (one run)", "< 2 s", f"{py_case:.2f} s", py_case < 2),
        ("one IPSO plan (median of 3)", "<= 0.25 s", f"{plan_s:.2f} s", plan_s <= 0.25),
    ]
    print(f"# issue 11 goals ({os.cpu_count()} cores, load average "
          f"{os.getloadavg()[0]:.2f})\n")
    print("| goal | target | measured | met |")
    print("|---|---|---|---|")
    for name, target, got, ok in rows:
        print(f"| {name} | {target} | {got} | {'yes' if ok else 'no'} |")
    print(f"\nC / Python on the 200 s case: {py_case / c_case:.0f}x; sweep of {n_cases} "
          f"default cases (irregular seas, MPC + 2 LOS) took {sweep_s:.1f} s")


if __name__ == "__main__":
    main()
