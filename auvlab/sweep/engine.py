"""Running a sweep into a folder, resumably.

``run_sweep(spec, out)`` writes

* ``out/sweep.csv`` -- one row per finished case, in case order (see
  [`auvlab.sweep.table`][auvlab.sweep.table]); rewritten atomically after every finished case, so an
  interruption loses at most the cases that were running;
* ``out/timing.csv`` -- wall times per case (kept out of sweep.csv, which is
  byte-identical for the same definition whatever the backend or history);
* ``out/sweep.json`` -- the definition, for the record;
* ``out/errors/<case_id>.txt`` -- the traceback of each failed case.

Resuming: rows already in ``sweep.csv`` whose ``case_id`` belongs to the sweep are kept
and not recomputed (failed ones too, unless ``retry_failed``). Rows whose id is *not*
part of the sweep -- the definition, base scenario, metric settings or package version
changed -- are never reused: they are moved to ``out/sweep.stale.csv`` and counted in
[`SweepOutcome.stale`][auvlab.sweep.engine.SweepOutcome.stale].
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from auvlab.io import write_json, write_text
from auvlab.sweep.backends import Backend, SerialBackend
from auvlab.sweep.cases import Case, build_cases, parameter_columns
from auvlab.sweep.spec import SweepSpec
from auvlab.sweep.table import (
    TIMING_COLUMNS,
    columns,
    make_row,
    read_rows,
    timing_row,
    write_rows,
)
from auvlab.sweep.worker import CaseResult, Evaluator, simulate_case

CSV_NAME = "sweep.csv"
STALE_NAME = "sweep.stale.csv"
TIMING_NAME = "timing.csv"
SPEC_NAME = "sweep.json"


@dataclass(frozen=True)
class SweepProgress:
    """Passed to the progress callback after each finished case."""

    done: int  # cases finished, reused ones included
    total: int
    reused: int  # cases taken from an earlier run
    errors: int  # failed cases so far (reused ones included)
    elapsed: float  # s since run_sweep started computing
    last: CaseResult | None  # None for the first call (before any computation)


@dataclass(frozen=True)
class SweepOutcome:
    """What [`run_sweep()`][auvlab.sweep.engine.run_sweep] did."""

    rows: list[dict[str, str]]  # the table, in case order
    csv_path: Path
    computed: int
    reused: int
    stale: int
    errors: int
    elapsed: float  # s


def _move_stale(out: Path, stale: list[dict[str, str]]) -> None:
    if not stale:
        return
    rows = read_rows(out / STALE_NAME) + stale
    header: dict[str, None] = {}
    for row in rows:
        header.update(dict.fromkeys(row))
    write_rows(out / STALE_NAME, rows, list(header))


def run_sweep(spec: SweepSpec, out: str | Path, *, backend: Backend | None = None,
              evaluate: Evaluator = simulate_case,
              progress: Callable[[SweepProgress], None] | None = None,
              retry_failed: bool = False) -> SweepOutcome:
    """Run every case of ``spec`` not already in ``out/sweep.csv`` and return the table.

    Args:
        spec: the sweep (validated; all cases are built before any runs).
        out: the folder to write into (created).
        backend: where to run (default: serially in this process).
        evaluate: the case runner, ``evaluate(case) -> {column: value}``; the default
            simulates and computes [`auvlab.metrics.case_metrics()`][auvlab.metrics.case_metrics].
            Must be a
            module-level function for process and Dask backends.
        progress: called after each finished case (and once before the first).
        retry_failed: recompute cases recorded as failed.
    """
    cases = build_cases(spec)
    backend = backend or SerialBackend()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    csv_path = out / CSV_NAME
    params = parameter_columns(spec)
    by_id: dict[str, Case] = {c.case_id: c for c in cases}

    old = read_rows(csv_path)
    rows: dict[str, dict[str, str]] = {}
    stale: list[dict[str, str]] = []
    for row in old:
        cid = row.get("case_id", "")
        if cid in by_id and not (retry_failed and row.get("status") != "ok"):
            rows[cid] = row
        elif cid not in by_id:
            stale.append(row)
    _move_stale(out, stale)
    reused = len(rows)
    timings = {r["case_id"]: r for r in read_rows(out / TIMING_NAME) if r.get("case_id") in rows}

    write_json(out / SPEC_NAME, spec.to_dict())

    def flush() -> None:
        ordered = [rows[c.case_id] for c in cases if c.case_id in rows]
        write_rows(csv_path, ordered, columns(ordered, params))
        timed = [timings[c.case_id] for c in cases if c.case_id in timings]
        write_rows(out / TIMING_NAME, timed, TIMING_COLUMNS)

    flush()
    errors = sum(1 for r in rows.values() if r.get("status") != "ok")
    todo = [c for c in cases if c.case_id not in rows]
    start = time.perf_counter()
    if progress is not None:
        progress(SweepProgress(len(rows), len(cases), reused, errors, 0.0, None))
    computed = 0
    for result in backend.run(evaluate, todo):
        case = by_id[result.case_id]
        rows[case.case_id] = make_row(case, result)
        timings[case.case_id] = timing_row(case, result, backend.name)
        if result.status != "ok":
            errors += 1
            write_text(out / "errors" / f"{case.case_id}.txt",
                       f"case {case.index} ({case.scenario.name})\n{result.traceback}")
        computed += 1
        flush()
        if progress is not None:
            progress(SweepProgress(len(rows), len(cases), reused, errors,
                                   time.perf_counter() - start, result))
    ordered = [rows[c.case_id] for c in cases]
    return SweepOutcome(ordered, csv_path, computed, reused, len(stale), errors,
                        time.perf_counter() - start)
