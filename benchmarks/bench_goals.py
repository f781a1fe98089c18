"""Issue 11's goals beside the figures measured on this machine, in one run.

    python benchmarks/bench_goals.py [--sweep-samples 40] [--full-sweep] [--against REV]

Printed as a table (never a timed test). Each figure is a median over a few repeats or
one run as stated, all from this one run; the machine is shared, so the load average is
printed with the table and ratios within one run are the figures to compare. The sweep
rate is measured twice: on the default sweep (``auvlab sweep`` without --config:
irregular 40-component seas, cases to the path end, about 146 s) and on the same sweep
with 30 s cases (the length docs/sweep.md has always quoted). The 10,000-case time is
extrapolated from the default-case rate plus the measured cost of building 10,000 cases,
unless --full-sweep runs it (minutes).

``--against REV`` measures the package of git revision REV (exported to a temporary
folder and imported from there) and the working tree alternately, twice each, and
prints both columns and their ratio: a before/after on the same machine under the same
load, which a shared machine cannot give otherwise.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path


def _median(f: Callable[[], object], repeats: int) -> float:
    walls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        walls.append(time.perf_counter() - t0)
    return statistics.median(walls)


def _sweep_rate(samples: int, duration: float | None) -> tuple[float, int, float]:
    """(cases/min, cases, wall s) of a fresh default sweep on 2 processes, C engine."""
    from auvlab.studies.sweep import default_spec, make_backend, make_evaluator, run_sweep

    spec = default_spec(samples=samples, seed=0, duration=duration)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        out = run_sweep(spec, Path(tmp, "s"), backend=make_backend(2),
                        evaluate=make_evaluator("c"), parquet=False)
        wall = time.perf_counter() - t0
    return 60.0 * out.computed / wall, out.computed, wall


def measure(sweep_samples: int, full_sweep: bool = False) -> dict[str, float]:
    """The figures of the goal table, measured in this process (seconds, cases/min)."""
    from auvlab.engine import load_library, simulate
    from auvlab.engine.build import capacities_for
    from auvlab.planning.planner import plan_path
    from auvlab.settings.planner import PlannerSettings
    from auvlab.studies.experiments import paper_scenario
    from auvlab.studies.sweep import default_spec
    from auvlab.studies.sweep.cases import build_cases

    load_library()  # the libraries built (or found in the cache) before timing
    load_library(capacities_for(6, 40))
    sc = paper_scenario("wave_mpc").with_changes(run={"duration": 200.0,
                                                      "stop_at_path_end": False})
    m: dict[str, float] = {}
    m["c_case"] = _median(lambda: simulate(sc, engine="c"), 7)
    m["py_case"] = _median(lambda: simulate(sc, engine="python"), 1)
    sea = build_cases(default_spec(samples=1, seed=0))[0].scenario
    m["c_sea"] = _median(lambda: simulate(sea, engine="c"), 5)
    m["rate"], m["n_cases"], m["sweep_s"] = _sweep_rate(sweep_samples, None)
    m["rate30"], m["n30"], m["sweep30_s"] = _sweep_rate(sweep_samples, 30.0)
    t0 = time.perf_counter()
    build_cases(default_spec(samples=3334, seed=1))
    m["build_10k"] = time.perf_counter() - t0
    m["ten_k_run"] = 0.0
    if full_sweep:
        from auvlab.studies.sweep import make_backend, make_evaluator, run_sweep

        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            run_sweep(default_spec(samples=3334, seed=1), Path(tmp, "b"),
                      backend=make_backend(2), evaluate=make_evaluator("c"))
            m["ten_k_run"] = time.perf_counter() - t0
    m["ten_k"] = m["ten_k_run"] or 10002 / m["rate"] * 60.0 + m["build_10k"]
    env = {**os.environ, "MPLBACKEND": "Agg"}
    for key, extra in (("reproduce", []), ("reproduce_nofig", ["--no-figures"])):
        runs = []
        for _ in range(3):
            with tempfile.TemporaryDirectory() as tmp:
                t0 = time.perf_counter()
                subprocess.run([sys.executable, "-m", "auvlab", "reproduce", "--engine", "c",
                                "--out", tmp, *extra], env=env, check=True,
                               capture_output=True)
                runs.append(time.perf_counter() - t0)
        m[key] = statistics.median(runs)
    m["plan"] = _median(lambda: plan_path(PlannerSettings(), seed=0), 5)
    return m


def _rows(m: dict[str, float]) -> list[tuple[str, str, str, bool | None]]:
    ten_k = (f"{m['ten_k'] / 60:.1f} min (run)" if m["ten_k_run"] else
             f"{m['ten_k'] / 60:.1f} min (extrapolated: {m['n_cases']:.0f} cases at the "
             f"rate above + {m['build_10k']:.1f} s building the cases)")
    return [
        ("C engine, 200 s case (wave_mpc, median of 7)", "<= 20 ms",
         f"{m['c_case'] * 1e3:.1f} ms", m["c_case"] <= 0.020),
        ("C engine, one default sweep case (40-component sea, to the path end, median "
         "of 5)", "", f"{m['c_sea'] * 1e3:.1f} ms", None),
        (f"sweep, 2 workers, C engine, default cases ({m['n_cases']:.0f})",
         ">= 3000 cases/min", f"{m['rate']:.0f} cases/min", m["rate"] >= 3000),
        (f"sweep, 2 workers, C engine, 30 s cases ({m['n30']:.0f})", ">= 3000 cases/min",
         f"{m['rate30']:.0f} cases/min", m["rate30"] >= 3000),
        ("10,000-case default sweep, 2 workers, C engine", "< 5 min", ten_k,
         m["ten_k"] < 300),
        ("auvlab reproduce --engine c (wall, incl. start-up, median of 3)", "< 5 s",
         f"{m['reproduce']:.1f} s", m["reproduce"] < 5),
        ("auvlab reproduce --engine c --no-figures (median of 3)", "< 5 s",
         f"{m['reproduce_nofig']:.1f} s", m["reproduce_nofig"] < 5),
        ("Python engine, 200 s case (one run)", "< 2 s", f"{m['py_case']:.2f} s",
         m["py_case"] < 2),
        ("one IPSO plan (median of 5)", "<= 0.25 s", f"{m['plan']:.2f} s", m["plan"] <= 0.25),
    ]


#: For --against: the figure behind each row, and whether larger is better.
_ROW_KEYS = (("c_case", False), ("c_sea", False), ("rate", True), ("rate30", True),
             ("ten_k", False), ("reproduce", False), ("reproduce_nofig", False),
             ("py_case", False), ("plan", False))


def _against(rev: str, sweep_samples: int) -> None:
    root = Path(__file__).resolve().parents[1]
    sides: dict[str, list[dict[str, float]]] = {rev: [], "working tree": []}
    with tempfile.TemporaryDirectory(prefix="auvlab-bench-") as tmp:
        tree = Path(tmp, "tree")  # not the working directory of the runs below: a
        tree.mkdir()  # "python -m auvlab" there would import this tree on both sides
        archive = subprocess.run(["git", "-C", str(root), "archive", rev, "auvlab", "fmu"],
                                 check=True, capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(tree)], input=archive, check=True)
        # the C sources are installed as auvlab.fmu.sources (pyproject package-dir): put
        # them there, or the editable install would hand that revision today's C files
        (tree / "fmu").rename(tree / "auvlab" / "fmu" / "sources")
        for _ in range(2):
            for side, path in ((rev, str(tree)), ("working tree", str(root))):
                env = {**os.environ, "PYTHONPATH": path, "MPLBACKEND": "Agg"}
                out = subprocess.run([sys.executable, __file__, "--measure-json",
                                      "--sweep-samples", str(sweep_samples)], env=env,
                                     cwd=tmp, capture_output=True, text=True)
                if out.returncode != 0:
                    sys.exit(f"measuring {side} failed:\n{out.stderr[-3000:]}")
                sides[side].append(json.loads(out.stdout.strip().splitlines()[-1]))
    med = {side: {k: statistics.median(r[k] for r in runs) for k in runs[0]}
           for side, runs in sides.items()}
    old, new = med[rev], med["working tree"]
    print(f"# issue 11 goals, {rev} against the working tree ({os.cpu_count()} cores, "
          f"alternating runs, median of 2 each; load average {os.getloadavg()[0]:.2f} "
          "at the end)\n")
    print(f"| goal | target | {rev} | working tree | ratio | met |")
    print("|---|---|---|---|---|---|")
    for (name, target, got, ok), (_, _, was, _), (key, larger) in zip(
            _rows(new), _rows(old), _ROW_KEYS, strict=True):
        ratio = (new[key] / old[key]) if larger else (old[key] / new[key])
        met = "" if ok is None else ("yes" if ok else "no")
        change = f"{ratio:.2f}x faster" if ratio >= 1 else f"{1 / ratio:.2f}x slower"
        print(f"| {name} | {target} | {was} | {got} | {change} | {met} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sweep-samples", type=int, default=40,
                    help="sea samples of each measured sweep (3 cases each)")
    ap.add_argument("--full-sweep", action="store_true", help="run the 10,000 cases")
    ap.add_argument("--against", metavar="REV", help="also measure git revision REV")
    ap.add_argument("--measure-json", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.against:
        _against(args.against, args.sweep_samples)
        return
    m = measure(args.sweep_samples, args.full_sweep)
    if args.measure_json:
        print(json.dumps(m))
        return
    print(f"# issue 11 goals ({os.cpu_count()} cores, load average "
          f"{os.getloadavg()[0]:.2f} at the end of the run)\n")
    print("| goal | target | measured | met |")
    print("|---|---|---|---|")
    for name, target, got, ok in _rows(m):
        met = "" if ok is None else ("yes" if ok else "no")
        print(f"| {name} | {target} | {got} | {met} |")
    print(f"\nC / Python on the 200 s case: {m['py_case'] / m['c_case']:.0f}x. Sweeps: "
          f"{m['n_cases']:.0f} default cases in {m['sweep_s']:.1f} s, {m['n30']:.0f} cases "
          f"of 30 s in {m['sweep30_s']:.1f} s (irregular seas, MPC + 2 LOS). Ceiling of the "
          f"default sweep on 2 workers from the C run alone: {2 * 60 / m['c_sea']:.0f} "
          "cases/min.")


if __name__ == "__main__":
    main()
