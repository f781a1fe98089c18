"""Throughput of ``auvlab sweep`` at 1 and 2 local workers, and Dask's scheduler overhead.

    python benchmarks/bench_sweep.py [--samples 6] [--duration 30] [--workers 1 2] [--repeat 2]
    python benchmarks/bench_sweep.py --dask-overhead [--samples 20] [--durations 0 30]
                                     [--engine c] [--repeat 2]

Throughput (the default): each worker count runs the same fresh sweep (irregular seas,
MPC and LOS-5 per sea) into its own temporary folder, exactly as the CLI does (1 worker =
serial in this process, more = a process pool, pool start-up included), and the tables
are checked to be equal. Worker counts are interleaved over ``--repeat`` rounds and the
best round is reported, so load from other programs on the machine (printed as the load
average) skews them alike.

``--dask-overhead``: the cases of the default sweep (``default_spec``; ``--durations``
gives run.duration, 0 = the default 200 s, which stops at the path end) run through
[`DaskBackend`][auvlab.studies.sweep.backends.DaskBackend] on a ``LocalCluster`` of 2
worker processes (1 thread each) with the default batch size, with its first size held
for the whole sweep (no adaptation to the case cost) and with one case per task
(``--repeat`` interleaved rounds, the round of median overhead shown), after a warm-up
that loads the code and the engine on both workers. Dask's task stream (recorded by the
scheduler) gives, per task, the worker that ran it and when. With

* C = the sum of the cases' compute times as the workers measured them
  (``CaseResult.timing["wall_time_s"]``, around the evaluator),
* T = the sum over the tasks of their compute spans on the workers (Dask's task stream),
* B = the worker-busy time: for each worker, the end of its last task minus the start of
  its first, summed over the workers -- every gap between two tasks on a worker (the
  scheduler's round trip, sending the result, receiving the next batch) is in it, the
  cluster's start and the idle tail after a worker's last task are not,

the scheduler overhead is ``1 - C / B``, beside the issue's goal of 5 %. The table also
gives the in-task share ``1 - C / T`` (the per-case bookkeeping of ``execute_batch``);
the rest of the overhead is between the tasks.
It is a measurement, printed, never a test.
"""

from __future__ import annotations

import argparse
import os
import resource
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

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


@dataclass
class Overhead:
    """One run of the cases through Dask: the sums of the docstring, in seconds."""

    batch_size: str  # "first -> last" when the backend adapted it
    tasks: int
    cases: int
    compute: float  # C
    task_time: float  # T
    busy: float  # B
    wall: float  # from the first submit to the last result (client side)

    @property
    def overhead(self) -> float:
        return 1.0 - self.compute / self.busy

    @property
    def in_task(self) -> float:
        return 1.0 - self.compute / self.task_time


def measure_overhead(client: Any, address: str, evaluate: Any, cases: list[Any],
                     batch_size: int | None) -> Overhead:
    """Run ``cases`` through DaskBackend at ``address`` and read the task stream."""
    from auvlab.studies.sweep import DaskBackend

    backend = DaskBackend(address, batch_size=batch_size)
    t0 = time.time()
    results = [r for batch in backend.run_batches(evaluate, cases) for r in batch]
    t1 = time.time()
    assert len(results) == len(cases) and all(r.status == "ok" for r in results)
    stream = [t for t in client.get_task_stream(start=t0, stop=t1 + 1.0)
              if str(t.get("key", "")).startswith("execute_batch")
              and min(m["start"] for m in t["startstops"]) >= t0]  # this run's only
    spans: dict[str, list[float]] = {}
    task_time = 0.0
    for task in stream:
        marks = [(m["start"], m["stop"]) for m in task["startstops"]]
        task_time += sum(b - a for (a, b), m in zip(marks, task["startstops"], strict=True)
                         if m["action"] == "compute")
        lo, hi = min(a for a, _ in marks), max(b for _, b in marks)
        span = spans.setdefault(task["worker"], [lo, hi])
        span[0], span[1] = min(span[0], lo), max(span[1], hi)
    first, last = backend.first_batch_size, backend.last_batch_size
    return Overhead(f"{first}" if first == last else f"{first} -> {last}", len(stream),
                    len(results),
                    sum(r.timing["wall_time_s"] for r in results), task_time,
                    sum(hi - lo for lo, hi in spans.values()), t1 - t0)


def dask_overhead(args: argparse.Namespace) -> None:
    """The ``--dask-overhead`` table (module docstring)."""
    import logging

    from distributed import Client, LocalCluster

    from auvlab.engine import engine_status
    from auvlab.studies.sweep import build_cases, default_spec, make_evaluator
    from auvlab.studies.sweep.backends import (
        DASK_BATCH_CAP,
        DASK_TASKS_PER_WORKER,
        batch_size_for,
    )

    engine = args.engine or ("c" if engine_status()[0] else "python")
    evaluate = make_evaluator(engine)
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                           dashboard_address=None, silence_logs=logging.ERROR,
                           scheduler_kwargs={"dashboard": False,
                                             "dashboard_address": "127.0.0.1:0"})
    client = Client(cluster)
    try:
        client.get_task_stream()  # the scheduler records from now on
        print(f"# Dask scheduler overhead: LocalCluster, 2 worker processes x 1 thread, "
              f"{engine} engine, {os.cpu_count()} cores, load average "
              f"{os.getloadavg()[0]:.2f} before\n")
        print("| cases | case (ms) | batch | tasks | C (s) | T (s) | B (s) | wall (s) | "
              "in-task | overhead 1 - C/B | goal |")
        print("|---|---|---|---|---|---|---|---|---|---|---|")
        for duration in args.durations:
            spec = default_spec(samples=args.samples, seed=0,
                                duration=duration if duration > 0 else None)
            cases = build_cases(spec)
            measure_overhead(client, cluster.scheduler_address, evaluate, cases[:8], 1)
            # the default; its first size held for the whole sweep (the rule before the
            # adaptation to the case cost); one case per task
            first = batch_size_for(len(cases), 2, DASK_TASKS_PER_WORKER, DASK_BATCH_CAP)
            runs: dict[int | None, list[Overhead]] = {None: [], first: [], 1: []}
            for _ in range(args.repeat):  # interleaved; the median round is shown
                for size in runs:
                    runs[size].append(measure_overhead(client, cluster.scheduler_address,
                                                       evaluate, cases, size))
            for size in runs:
                m = sorted(runs[size], key=lambda r: r.overhead)[(args.repeat - 1) // 2]
                label = f"{m.batch_size} (default)" if size is None else \
                    f"{size} (fixed)" if size > 1 else "1"
                print(f"| {m.cases} | {1e3 * m.compute / m.cases:.1f} | {label} | {m.tasks} | "
                      f"{m.compute:.2f} | {m.task_time:.2f} | {m.busy:.2f} | {m.wall:.2f} | "
                      f"{100 * m.in_task:.1f} % | {100 * m.overhead:.1f} % | "
                      f"{'met' if m.overhead < 0.05 else 'missed'} (< 5 %) |", flush=True)
    finally:
        client.close()
        cluster.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=None,
                    help="environments (throughput: x2 cases, default 6; --dask-overhead: "
                         "x3 cases, default 20)")
    ap.add_argument("--duration", type=float, default=30.0, help="run.duration (s)")
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--repeat", type=int, default=2,
                    help="interleaved rounds (throughput: best kept; --dask-overhead: the "
                         "median round shown)")
    ap.add_argument("--dask-overhead", action="store_true",
                    help="measure Dask's scheduler overhead instead (docstring)")
    ap.add_argument("--durations", type=float, nargs="+", default=[0.0, 30.0],
                    help="--dask-overhead: run.duration of the cases (0 = the default)")
    ap.add_argument("--engine", choices=("c", "python"), default=None,
                    help="--dask-overhead: engine (default c where it can be built)")
    args = ap.parse_args()
    if args.dask_overhead:
        args.samples = args.samples or 20
        dask_overhead(args)
        return
    args.samples = args.samples or 6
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
