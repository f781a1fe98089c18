"""The sweep table: one row per case, as strings, written atomically.

Rows are ``dict[str, str]`` both when fresh and when read back, so a resumed sweep and a
fresh one produce the same bytes. Floats are written with ``repr`` (shortest round-trip
form; ``nan``/``inf`` as such), booleans as ``true``/``false``, "not applicable" as an
empty cell. Columns, in order: [`ID_COLUMNS`][auvlab.studies.sweep.table.ID_COLUMNS],
the parameter columns, ``status``, ``error``, then the outputs (run facts, metrics) in the
order the first case that has them returned them.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from auvlab.results.io import atomic_open
from auvlab.studies.sweep.cases import Case
from auvlab.studies.sweep.worker import CaseResult

ID_COLUMNS: tuple[str, ...] = ("case_id", "setting_id", "sample", "variant")
STATUS_COLUMNS: tuple[str, ...] = ("status", "error")
TIMING_COLUMNS: tuple[str, ...] = ("case_id", "variant", "backend", "engine", "wall_time_s",
                                   "mpc_step_median_ms", "mpc_step_p95_ms")
#: Columns whose Parquet type is fixed whatever their cells look like (a case id of 16
#: hex digits may happen to read as a number).
FIXED_TYPES: dict[str, str] = {
    "case_id": "string", "setting_id": "string", "sample": "int64", "variant": "string",
    "status": "string", "error": "string", "stop_reason": "string", "divergence": "string",
    "guidance.law": "string", "waves.kind": "string",
}


def format_value(value: Any) -> str:
    """A cell: repr for floats, true/false for booleans, '' for None."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)
    if hasattr(value, "item"):  # numpy scalar
        return format_value(value.item())
    return " ".join(str(value).split())


def parse_float(cell: str | None) -> float:
    """A cell as a float (NaN when empty or not a number)."""
    if not cell:
        return math.nan
    try:
        return float(cell)
    except ValueError:
        return math.nan


def make_row(case: Case, result: CaseResult) -> dict[str, str]:
    """The table row of a finished case (empty cells are left out)."""
    row = {"case_id": case.case_id, "setting_id": case.setting_id,
           "sample": str(case.sample), "variant": case.variant}
    row.update((k, format_value(v)) for k, v in case.parameters)
    row["status"] = result.status
    row["error"] = format_value(result.error)
    row.update((k, format_value(v)) for k, v in result.outputs.items())
    return {k: v for k, v in row.items() if v != ""}


def columns(rows: Iterable[Mapping[str, str]], parameters: Sequence[str]) -> list[str]:
    """Header: ids, parameters, status, then outputs by first appearance."""
    fixed = [*ID_COLUMNS, *parameters, *STATUS_COLUMNS]
    known = set(fixed)
    extra: dict[str, None] = {}
    for row in rows:
        for key in row:
            if key not in known:
                extra[key] = None
    return fixed + list(extra)


def write_rows(path: str | Path, rows: Sequence[Mapping[str, str]],
               header: Sequence[str]) -> Path:
    """Atomically and durably (fsync before the rename) write ``rows`` under ``header``
    (missing cells empty)."""
    with atomic_open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(header), restval="",
                                lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    return Path(path)


def read_rows(path: str | Path) -> list[dict[str, str]]:
    """Rows of a table written by [`write_rows()`][auvlab.studies.sweep.table.write_rows], empty
    cells left
    out; [] if absent."""
    path = Path(path)
    if not path.is_file():
        return []
    with open(path, newline="") as fh:
        return [{k: v for k, v in row.items() if k is not None and v not in ("", None)}
                for row in csv.DictReader(fh)]


def timing_row(case: Case, result: CaseResult, backend: str,
               engine: str | None = None) -> dict[str, str]:
    """The timing.csv row of a finished case (``engine`` empty when unknown)."""
    row = {"case_id": case.case_id, "variant": case.variant, "backend": backend}
    if engine:
        row["engine"] = engine
    row.update((k, format_value(v)) for k, v in result.timing.items())
    return row


def _typed(cells: list[str | None], kind: str | None = None) -> tuple[str, list[Any]]:
    """A column's type (bool, int64, float64 or string; ``kind`` if given) and values
    (None = empty)."""
    if kind == "string":
        return kind, cells
    if kind == "int64":
        return kind, [None if c is None else int(c) for c in cells]
    present = [c for c in cells if c is not None]
    if present and all(c in ("true", "false") for c in present):
        return "bool", [None if c is None else c == "true" for c in cells]
    try:
        ints = [None if c is None else int(c) for c in cells]
        if present:
            return "int64", ints
    except ValueError:
        pass
    try:
        return "float64", [None if c is None else float(c) for c in cells]
    except ValueError:
        return "string", cells


def write_parquet(path: str | Path, rows: Sequence[Mapping[str, str]],
                  header: Sequence[str]) -> Path | None:
    """Write ``rows`` as Parquet with typed columns, atomically; None (nothing written)
    when pyarrow is not installed.

    A column is bool when every cell is ``true``/``false``, int64 when every cell is an
    integer, float64 when every cell is a number (``nan``, ``inf`` included), else string;
    the columns of [`FIXED_TYPES`][auvlab.studies.sweep.table.FIXED_TYPES] keep their type.
    Empty cells are nulls."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return None
    arrays, names = [], []
    for name in header:
        kind, values = _typed([r.get(name) for r in rows], FIXED_TYPES.get(name))
        arrays.append(pa.array(values, type={"bool": pa.bool_(), "int64": pa.int64(),
                                             "float64": pa.float64(),
                                             "string": pa.string()}[kind]))
        names.append(name)
    with atomic_open(path, "wb") as fh:
        pq.write_table(pa.Table.from_arrays(arrays, names=names), fh)
    return Path(path)
