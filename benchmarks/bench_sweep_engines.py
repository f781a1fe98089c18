"""Sweep throughput for serial, local processes and Dask, on both engines, in one run.

    python benchmarks/bench_sweep_engines.py [--c-samples 20] [--py-samples 4] [--duration 30]

Each (engine, backend) runs the same fresh sweep (irregular seas, hydro_scale 0.8-1.2;
MPC, LOS-5, LOS-15 per sea) into a temporary folder; cases/min is printed as a table.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--c-samples", type=int, default=20)
    ap.add_argument("--py-samples", type=int, default=4)
    ap.add_argument("--duration", type=float, default=30.0)
    args = ap.parse_args()
    from auvlab.engine import load_library
    from auvlab.studies.sweep import (
        DaskBackend,
        default_spec,
        make_backend,
        make_evaluator,
        run_sweep,
    )

    load_library()
    print(f"# sweep throughput ({os.cpu_count()} cores, load average "
          f"{os.getloadavg()[0]:.2f}, cases of {args.duration:g} s)\n")
    print("| engine | backend | cases | wall (s) | cases/min |")
    print("|---|---|---|---|---|")
    for engine, samples in (("c", args.c_samples), ("python", args.py_samples)):
        spec = default_spec(samples=samples, seed=0, duration=args.duration)
        for label in ("serial", "process:2", "dask:2"):
            backend = DaskBackend(n_workers=2) if label == "dask:2" else \
                make_backend(1 if label == "serial" else 2)
            with tempfile.TemporaryDirectory() as tmp:
                t0 = time.perf_counter()
                out = run_sweep(spec, Path(tmp), backend=backend,
                                evaluate=make_evaluator(engine), parquet=False)
                wall = time.perf_counter() - t0
            n = out.computed
            print(f"| {engine} | {label} | {n} | {wall:.1f} | {60 * n / wall:.0f} |",
                  flush=True)


if __name__ == "__main__":
    main()
