"""What runs on a worker: one case in, one [`CaseResult`][auvlab.sweep.worker.CaseResult] out.

[`execute_case()`][auvlab.sweep.worker.execute_case] wraps an *evaluator* -- by default
[`simulate_case()`][auvlab.sweep.worker.simulate_case], which runs
the closed loop and [`auvlab.metrics.case_metrics()`][auvlab.metrics.case_metrics] -- and turns any
exception into
an ``error`` result carrying the message, so a failed case is recorded, never dropped.
Both are module-level functions so that process pools and Dask can ship them.
"""

from __future__ import annotations

import math
import time
import traceback
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from auvlab.sweep.cases import Case

#: Outputs that measure wall time; kept out of sweep.csv (they go to timing.csv).
TIMING_OUTPUTS: tuple[str, ...] = ("mpc_step_median_ms", "mpc_step_p95_ms")

Evaluator = Callable[[Case], Mapping[str, Any]]


@dataclass(frozen=True)
class CaseResult:
    """The outcome of one case.

    ``outputs`` are the columns after ``status`` (run facts and metrics, deterministic);
    ``timing`` holds wall-time figures, which differ from run to run.
    """

    case_id: str
    status: str  # "ok" | "error"
    error: str = ""
    outputs: dict[str, Any] = field(default_factory=dict)
    timing: dict[str, float] = field(default_factory=dict)
    traceback: str = ""


def simulate_case(case: Case) -> dict[str, Any]:
    """Run the case's closed loop and return its run facts and metrics."""
    from auvlab.metrics import case_metrics
    from auvlab.simulation import simulate

    traj = simulate(case.scenario)
    m = case.metrics
    out: dict[str, Any] = {"stop_reason": traj.meta.get("stop_reason", ""),
                           "reached_path_end": bool(traj.meta.get("reached_path_end", False))}
    out.update(case_metrics(traj, m.window, m.band, m.Delta_L, angle_band=m.angle_band))
    return out


def _message(exc: BaseException) -> str:
    text = f"{type(exc).__name__}: {exc}"
    return " ".join(text.split())  # one line, for the CSV


def execute_case(evaluate: Evaluator, case: Case) -> CaseResult:
    """Evaluate one case; exceptions become an ``error`` result (never raised)."""
    start = time.perf_counter()
    try:
        outputs = dict(evaluate(case))
    except Exception as exc:  # noqa: BLE001 - every failure is recorded in the table
        return CaseResult(case.case_id, "error", _message(exc),
                          timing={"wall_time_s": time.perf_counter() - start},
                          traceback=traceback.format_exc())
    timing = {"wall_time_s": time.perf_counter() - start}
    for name in TIMING_OUTPUTS:
        if name in outputs:
            value = outputs.pop(name)
            timing[name] = float(value) if value is not None else math.nan
    return CaseResult(case.case_id, "ok", "", outputs, timing)
