"""Throughput of ``auvlab sweep`` at 1 and 2 local workers, measured in one run.

    python benchmarks/bench_sweep.py [--samples 6] [--duration 30] [--workers 1 2] [--repeat 2]

Each worker count runs the same fresh sweep (irregular seas, MPC and LOS-5 per sea) into
its own temporary folder, exactly as the CLI does (1 worker = serial in this process,
more = a process pool, pool start-up included), and the tables are checked to be equal.
Worker counts are interleaved over ``--repeat`` rounds and the best round is reported, so
load from other programs on the machine (printed as the load average) skews them alike.
"""

from __future__ import annotations

import argparse
import os
import resource
import tempfile
import time
from pathlib import Path

from auvlab.studies.sweep import make_backend, run_sweep, spec_from_mapping


def bench_spec(samples: int, duration: float, seed: int = 0):  # noqa: ANN201
    return spec_from_mapping({
        "sweep": {"samples": samples, "seed": seed},
        "waves": {"height": {"min": 0.5, "max": 1.5}, "period": {"min": 4.0, "max": 8.0},
                  "direction": {"min": 0.0, "max": 6.283185307179586}},
        "plant": {"hydro_scale": {"min": 0.8, "max": 1.2}},
        "run": {"duration": duration},
        "metrics": {"window": [min(10.0, duration / 2), duration]},
        "guidance": [{"law": "mpc", "Delta_L": 0.5}, {"law": "los", "lookahead": 5.0}],
    })


def _cpu_seconds() -> float:
    """User + system CPU time of this process and its finished children (pool workers)."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=6, help="environments (x2 cases)")
    ap.add_argument("--duration", type=float, default=30.0, help="run.duration (s)")
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--repeat", type=int, default=2, help="interleaved rounds (best kept)")
    args = ap.parse_args()
    spec = bench_spec(args.samples, args.duration)
    n_cases = args.samples * len(spec.variants)
    print(f"sweep: {n_cases} cases of {args.duration:g} s simulated, "
          f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} before")
    best: dict[int, float] = {}
    tables: list[bytes] = []
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(args.repeat):
            for w in args.workers:
                out = Path(tmp) / f"r{r}w{w}"
                backend = make_backend(w)
                start, cpu0 = time.perf_counter(), _cpu_seconds()
                outcome = run_sweep(spec, out, backend=backend)
                elapsed = time.perf_counter() - start
                cpu = _cpu_seconds() - cpu0
                assert outcome.computed == n_cases and outcome.errors == 0
                tables.append((out / "sweep.csv").read_bytes())
                best[w] = min(best.get(w, float("inf")), elapsed)
                print(f"round {r + 1}, workers {w:>2} ({backend.name:>9}): {elapsed:6.2f} s wall, "
                      f"{cpu:6.2f} s CPU, {cpu / elapsed:4.2f} cores busy")
    rates = {w: 60.0 * n_cases / t for w, t in best.items()}
    for w in args.workers:
        print(f"workers {w:>2}: {rates[w]:7.1f} cases/min (best of {args.repeat})")
    same = all(t == tables[0] for t in tables)
    print("(cores busy well below the worker count means other programs share the CPUs)")
    print(f"tables identical across worker counts: {same}")
    base = rates[args.workers[0]]
    for w in args.workers[1:]:
        print(f"speed-up {w} vs {args.workers[0]} worker(s): {rates[w] / base:.2f}x")


if __name__ == "__main__":
    main()
