"""Running a sweep into a folder, resumably, at the scale of 10,000s of cases.

``run_sweep(spec, out)`` writes

* ``out/sweep.csv`` -- one row per finished case (see
  [`auvlab.studies.sweep.table`][auvlab.studies.sweep.table]).
  While the sweep runs, the rows of each batch the backend returns are *appended* and
  flushed (O(1) per case, not a rewrite of the file); when every case is done the file is
  rewritten once in case order, so a finished table is byte-identical for the same
  definition whatever the backend, batch size or history;
* ``out/sweep.parquet`` -- the same table with typed columns, when pyarrow is installed
  (``pip install 'auvlab[parquet]'``), written when the sweep completes;
* ``out/timing.csv`` -- wall times per case (kept out of sweep.csv), with the backend
  and the engine that ran it, appended likewise;
* ``out/sweep.json`` -- the definition and the engine (``"c"`` or ``"python"``; null when
  the evaluator is not one of auvlab's), for the record;
* ``out/errors/<case_id>.txt`` -- the traceback of each failed case.

Resuming: rows already in ``sweep.csv`` whose ``case_id`` belongs to the sweep are kept
and not recomputed (failed ones too, unless ``retry_failed``). While a sweep runs, each
appended row carries a last cell ``row_check`` (the CRC-32 of its other cells); the
complete table, written atomically at the end, has no such column. A row torn or cut
short by a kill, a full disk or a crash (the file does not end in a newline, the row has
the wrong number of cells, its check does not match, its status is neither ``ok`` nor
``error``) is dropped and its case recomputed, and a case id seen twice is kept once, so
no row is lost or duplicated.

Safety (see docs/guarantees.md): the sweep holds the folder's lock
([`FolderLock`][auvlab.studies.sweep.folder.FolderLock]) from start to end, so a second
sweep into it is refused; it deletes the temporary files of killed writes on start and on
exit; whole-file writes are fsynced before their rename; a failed write (a full disk)
raises [`OutputWriteError`][auvlab.studies.sweep.folder.OutputWriteError] naming the
folder. Rows whose id is *not* part of the sweep -- the definition,
base scenario, metric settings or package version changed -- are never reused: they are
moved to ``out/sweep.stale.csv`` and counted in
[`SweepOutcome.stale`][auvlab.studies.sweep.engine.SweepOutcome.stale].

One engine per folder: the C and the Python engine agree only to round-off, so a sweep
that would reuse rows computed on the other engine is refused with
[`EngineMismatchError`][auvlab.studies.sweep.engine.EngineMismatchError] before any case
runs or any file changes. The rows' engine is the one ``sweep.json`` records, else the
one their ``timing.csv`` rows name; a folder where neither says (written before the
engine was recorded) is resumed, and a run of unknown engine (a custom evaluator) never
erases a folder's record.
"""

from __future__ import annotations

import csv
import json
import time
import zlib
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

from auvlab.errors import check_choice
from auvlab.results.io import atomic_open, write_json
from auvlab.studies.sweep.backends import Backend, SerialBackend
from auvlab.studies.sweep.cases import Case, build_cases, parameter_columns
from auvlab.studies.sweep.folder import FolderLock, disk_errors, remove_temporaries
from auvlab.studies.sweep.spec import SweepSpec
from auvlab.studies.sweep.table import (
    TIMING_COLUMNS,
    columns,
    make_row,
    read_rows,
    timing_row,
    write_parquet,
    write_rows,
)
from auvlab.studies.sweep.worker import CaseResult, Evaluator, evaluator_engine, simulate_case

CSV_NAME = "sweep.csv"
PARQUET_NAME = "sweep.parquet"
STALE_NAME = "sweep.stale.csv"
TIMING_NAME = "timing.csv"
SPEC_NAME = "sweep.json"
#: Last column of a table while it is being appended to (dropped when complete).
CHECK_COLUMN = "row_check"
STATUSES = ("ok", "error")
ENGINES = ("c", "python")


class EngineMismatchError(RuntimeError):
    """The folder's rows were computed on another engine than this sweep's."""

    def __init__(self, folder: Path, recorded: str, engine: str, rows: int) -> None:
        self.folder = folder
        self.recorded = recorded
        self.engine = engine
        super().__init__(
            f"--engine {engine}: --out {str(folder)!r} was started on the {recorded} "
            f"engine ({rows} case(s) in {CSV_NAME}, engine recorded in {SPEC_NAME}); the "
            f"two engines agree only to round-off, so their rows are not mixed: run again "
            f"with --engine {recorded} to resume it, or give a new --out for a {engine}-"
            "engine sweep")


def recorded_engine(out: str | Path) -> str | None:
    """The engine ``out/sweep.json`` names; None when the file, or the field, is missing
    or unreadable (a folder of an earlier version: unknown)."""
    try:
        data = json.loads((Path(out) / SPEC_NAME).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    engine = data.get("engine") if isinstance(data, dict) else None
    return engine if engine in ENGINES else None


def row_check(cells: Sequence[str]) -> str:
    """The ``row_check`` cell of a row: CRC-32 of its other cells, 8 hex digits."""
    return f"{zlib.crc32(chr(31).join(cells).encode()):08x}"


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
    """What [`run_sweep()`][auvlab.studies.sweep.engine.run_sweep] did."""

    rows: list[dict[str, str]]  # the table, in case order
    csv_path: Path
    computed: int
    reused: int
    stale: int
    errors: int
    elapsed: float  # s
    parquet_path: Path | None = None
    engine: str | None = None  # "c", "python", or None (unknown evaluator)


def _move_stale(out: Path, stale: list[dict[str, str]]) -> None:
    if not stale:
        return
    rows = read_rows(out / STALE_NAME) + stale
    header: dict[str, None] = {}
    for row in rows:
        header.update(dict.fromkeys(row))
    write_rows(out / STALE_NAME, rows, list(header))


def repair_table(path: Path) -> None:
    """Drop a torn last line (no final newline) of an appended table, in place."""
    if not path.is_file():
        return
    with open(path, "rb+") as fh:
        fh.seek(0, 2)
        size = fh.tell()
        if size == 0:
            return
        fh.seek(size - 1)
        if fh.read(1) == b"\n":
            return
        # find the last newline and cut after it
        block = 65536
        pos = size
        while pos > 0:
            start = max(0, pos - block)
            fh.seek(start)
            chunk = fh.read(pos - start)
            k = chunk.rfind(b"\n")
            if k >= 0:
                fh.truncate(start + k + 1)
                return
            pos = start
        fh.truncate(0)


def read_table(path: Path) -> list[dict[str, str]]:
    """The rows of an appended table: torn rows (wrong cell count, a ``row_check`` that
    does not match, a status other than ok / error) dropped, empty cells left out, the
    first row of each case id kept; the ``row_check`` column is not returned."""
    repair_table(path)
    if not path.is_file():
        return []
    out: list[dict[str, str]] = []
    seen: set[str] = set()
    with open(path, newline="") as fh:
        reader = csv.reader(fh)
        header = next(reader, None)
        if not header:
            return []
        checked = header[-1] == CHECK_COLUMN
        names = header[:-1] if checked else header
        for cells in reader:
            if len(cells) != len(header):
                continue
            if checked and cells[-1] != row_check(cells[:-1]):
                continue
            row = {k: v for k, v in zip(names, cells, strict=False) if v != ""}
            if "status" in names and row.get("status") not in STATUSES:
                continue
            cid = row.get("case_id", "")
            if cid in seen:
                continue
            seen.add(cid)
            out.append(row)
    return out


class AppendedTable:
    """A CSV that grows by appending rows under a fixed header (flushed per batch), each
    row ending in its ``row_check`` cell.

    A row with a column the header lacks (e.g. the first batch held only failures)
    rewrites the file once with the wider header.
    """

    def __init__(self, path: Path, header: Sequence[str], rows: Sequence[dict[str, str]]) -> None:
        self.path = path
        self.header = list(header)
        self.rows = list(rows)  # every row in the file, in file order
        self._fh: TextIO | None = None
        self._rewrite()

    def _cells(self, row: dict[str, str]) -> list[str]:
        cells = [row.get(k, "") for k in self.header]
        return [*cells, row_check(cells)]

    def _rewrite(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None
        with atomic_open(self.path, "w", newline="") as fh:
            writer = csv.writer(fh, lineterminator="\n")
            writer.writerow([*self.header, CHECK_COLUMN])
            writer.writerows(self._cells(r) for r in self.rows)
        self._fh = open(self.path, "a", newline="")  # noqa: SIM115 - closed in close()
        self._writer = csv.writer(self._fh, lineterminator="\n")

    def append(self, rows: Sequence[dict[str, str]]) -> None:
        known = set(self.header)
        extra = [k for r in rows for k in r if k not in known]
        self.rows.extend(rows)
        if extra:
            self.header += list(dict.fromkeys(extra))
            self._rewrite()
        else:
            assert self._fh is not None
            self._writer.writerows(self._cells(r) for r in rows)
            self._fh.flush()

    def close(self) -> None:
        if self._fh is not None:
            fh, self._fh = self._fh, None
            fh.close()


def _batches(backend: Backend, evaluate: Evaluator, cases: list[Case],
             ) -> Iterator[list[CaseResult]]:
    run_batches = getattr(backend, "run_batches", None)
    if run_batches is not None:
        yield from run_batches(evaluate, cases)
    else:
        for result in backend.run(evaluate, cases):
            yield [result]


def run_sweep(spec: SweepSpec, out: str | Path, *, backend: Backend | None = None,
              evaluate: Evaluator = simulate_case,
              progress: Callable[[SweepProgress], None] | None = None,
              retry_failed: bool = False, parquet: bool = True,
              engine: str | None = None) -> SweepOutcome:
    """Run every case of ``spec`` not already in ``out/sweep.csv`` and return the table.

    Args:
        spec: the sweep (validated; all cases are built before any runs).
        out: the folder to write into (created).
        backend: where to run (default: serially in this process).
        evaluate: the case runner, ``evaluate(case) -> {column: value}``; the default
            simulates and computes
            [`auvlab.results.metrics.case_metrics()`][auvlab.results.metrics.case_metrics]
            (see
            [`auvlab.studies.sweep.worker.make_evaluator()`][auvlab.studies.sweep.worker.make_evaluator]
            for the engine and the per-case timeout). Must be picklable (a module-level
            function or a partial of one) for process and Dask backends.
        progress: called after each finished case (and once before the first).
        retry_failed: recompute cases recorded as failed.
        parquet: also write ``sweep.parquet`` at the end if pyarrow is installed.
        engine: the engine the cases run on, ``"c"`` or ``"python"``, recorded in
            ``sweep.json`` and ``timing.csv``; default: the engine of ``evaluate`` when it
            is one of [`make_evaluator()`][auvlab.studies.sweep.worker.make_evaluator]'s,
            else unknown (None).

    Raises:
        EngineMismatchError: rows of the folder would be reused and its ``sweep.json``
            names another engine (nothing is run or changed).
        SweepLockedError: another sweep holds the folder.
        OutputWriteError: a write into the folder failed.
    """
    if engine is None:
        engine = evaluator_engine(evaluate)
    else:
        check_choice("engine", engine, ENGINES)
    cases = build_cases(spec)
    backend = backend or SerialBackend()
    out = Path(out)
    with disk_errors(out):
        lock = FolderLock(out)
        lock.acquire()
    try:
        with disk_errors(out):
            remove_temporaries(out)
        return _run_locked(spec, cases, out, backend, evaluate, progress, retry_failed,
                           parquet, engine)
    finally:
        try:
            remove_temporaries(out)
        finally:
            lock.release()


def _engine_of_rows(out: Path, rows: Mapping[str, Mapping[str, str]],
                    timings: Mapping[str, Mapping[str, str]]) -> str | None:
    """The engine the reused ``rows`` were computed on: the one ``sweep.json`` records,
    else the one their ``timing.csv`` rows name (when they name one), else None (a folder
    of an older version, or of a custom evaluator)."""
    if not rows:
        return None
    recorded = recorded_engine(out)
    if recorded is not None:
        return recorded
    named = {t.get("engine", "") for t in timings.values()} - {""}
    return named.pop() if len(named) == 1 else None


def _write_error(out: Path, case: Case, result: CaseResult) -> None:
    with atomic_open(out / "errors" / f"{case.case_id}.txt", "w") as fh:
        fh.write(f"case {case.index} ({case.scenario.name})\n{result.traceback}")


def _run_locked(spec: SweepSpec, cases: list[Case], out: Path, backend: Backend,
                evaluate: Evaluator, progress: Callable[[SweepProgress], None] | None,
                retry_failed: bool, parquet: bool, engine: str | None) -> SweepOutcome:
    csv_path = out / CSV_NAME
    params = parameter_columns(spec)
    by_id: dict[str, Case] = {c.case_id: c for c in cases}

    rows: dict[str, dict[str, str]] = {}
    stale: list[dict[str, str]] = []
    with disk_errors(out):
        for row in read_table(csv_path):
            cid = row.get("case_id", "")
            if cid in by_id and not (retry_failed and row.get("status") != "ok"):
                rows[cid] = row
            elif cid not in by_id:
                stale.append(row)
        timings = {r["case_id"]: r for r in read_table(out / TIMING_NAME)
                   if r.get("case_id") in rows}
        before = _engine_of_rows(out, rows, timings)
        if rows and engine is not None and before is not None and before != engine:
            raise EngineMismatchError(out, before, engine, len(rows))
        _move_stale(out, stale)
        reused = len(rows)

        # the folder's engine: this run's for a fresh table; with reused rows the one they
        # were computed on, which a run of unknown engine (a custom evaluator) never erases
        write_json(out / SPEC_NAME, {**spec.to_dict(),
                                     "engine": before if rows else engine})
        ordered = [rows[c.case_id] for c in cases if c.case_id in rows]
        table = AppendedTable(csv_path, columns(ordered, params), ordered)
        timed = [timings[c.case_id] for c in cases if c.case_id in timings]
        timing_table = AppendedTable(out / TIMING_NAME, TIMING_COLUMNS, timed)

    errors = sum(1 for r in rows.values() if r.get("status") != "ok")
    todo = [c for c in cases if c.case_id not in rows]
    start = time.perf_counter()
    if progress is not None:
        progress(SweepProgress(len(rows), len(cases), reused, errors, 0.0, None))
    computed = 0
    try:
        for batch in _batches(backend, evaluate, todo):
            new_rows, new_timings = [], []
            with disk_errors(out):
                for result in batch:
                    case = by_id[result.case_id]
                    row = make_row(case, result)
                    rows[case.case_id] = row
                    new_rows.append(row)
                    new_timings.append(timing_row(case, result, backend.name, engine))
                    if result.status != "ok":
                        errors += 1
                        _write_error(out, case, result)
                table.append(new_rows)
                timing_table.append(new_timings)
            for result in batch:
                computed += 1
                if progress is not None:
                    progress(SweepProgress(reused + computed, len(cases), reused, errors,
                                           time.perf_counter() - start, result))
    finally:
        with disk_errors(out):
            try:
                table.close()
            finally:
                timing_table.close()
    # complete: the table once more, in case order (byte-identical whatever the history)
    ordered = [rows[c.case_id] for c in cases]
    with disk_errors(out):
        write_rows(csv_path, ordered, columns(ordered, params))
        by_timing = {r["case_id"]: r for r in timing_table.rows}
        write_rows(out / TIMING_NAME, [by_timing[c.case_id] for c in cases
                                       if c.case_id in by_timing], TIMING_COLUMNS)
        parquet_path = None
        if parquet:
            parquet_path = write_parquet(out / PARQUET_NAME, ordered, columns(ordered, params))
    return SweepOutcome(ordered, csv_path, computed, reused, len(stale), errors,
                        time.perf_counter() - start, parquet_path, engine)
