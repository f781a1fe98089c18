"""Fuzz the closed-loop FMU: 10,000 random parameter sets and 10,000
random FMI call sequences under AddressSanitizer + UndefinedBehaviorSanitizer, each case
in its own child process (tests/fmu_fuzz/fuzz.c), and print the table.

    python benchmarks/bench_fmu_fuzz.py [--n 10000] [--seed 1]
"""

from __future__ import annotations

import argparse
import tempfile
import time

from auvlab.fmu.fuzz import build_fuzzer, run_fuzzer


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, default=10_000)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        exe = build_fuzzer(tmp)
        rows = []
        for mode in ("params", "calls"):
            t0 = time.perf_counter()
            counts, _ = run_fuzzer(exe, mode, args.n, args.seed)
            rows.append((mode, counts, time.perf_counter() - t0))
    print(f"FMU fuzzing, seed {args.seed} (ASan + UBSan, one child process per case)\n")
    print("| cases | tried | refused | ran | crashed | non-finite with OK | "
          "sanitizer reports | invalid status | time |")
    print("|---|---|---|---|---|---|---|---|---|")
    for mode, c, dt in rows:
        label = "random parameter sets" if mode == "params" else "random call sequences"
        print(f"| {label} | {c['tried']} | {c['refused']} | {c['ran']} | {c['crashed']} | "
              f"{c['nonfinite_ok']} | {c['sanitizer']} | {c['bad_status']} | {dt:.1f} s |")


if __name__ == "__main__":
    main()
