"""What runs on a worker: one case in, one
[`CaseResult`][auvlab.studies.sweep.worker.CaseResult] out.

[`execute_case()`][auvlab.studies.sweep.worker.execute_case] wraps an *evaluator* -- by
default [`simulate_case()`][auvlab.studies.sweep.worker.simulate_case], which runs the
closed loop (on the Python or the C engine, [`auvlab.engine`][auvlab.engine]) and
[`auvlab.results.metrics.case_metrics()`][auvlab.results.metrics.case_metrics] -- and turns
any exception into an ``error`` result carrying the message, so a failed case is recorded,
never dropped. Both are module-level functions so that process pools and Dask can ship them.

Per-case timeout (``auvlab sweep --case-timeout``): a case that runs longer is an
``error`` result ``CaseTimeoutError: ...`` and the sweep goes on. It is enforced three
ways: a ``SIGALRM`` timer interrupts the case when it runs in a process's main thread
(serial and process-pool workers); the Python closed loop checks the deadline about once
per simulated second (so it also stops in Dask's worker threads); and a case that
returned after its deadline (a C run cannot be interrupted mid-call; it takes ms) is
recorded as timed out all the same.
"""

from __future__ import annotations

import functools
import math
import signal
import threading
import time
import traceback
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from auvlab.studies.sweep.cases import Case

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


class CaseTimeoutError(RuntimeError):
    """A case ran past its timeout."""


_deadline = threading.local()


def check_deadline() -> None:
    """Raise CaseTimeoutError if the case running in this thread is past its deadline."""
    limit = getattr(_deadline, "value", None)
    if limit is not None and time.perf_counter() > limit[0]:
        raise CaseTimeoutError(f"case exceeded its timeout of {limit[1]:g} s")


def simulate_case(case: Case, engine: str = "python") -> dict[str, Any]:
    """Run the case's closed loop on ``engine`` (``"python"`` or ``"c"``) and return its
    run facts and metrics."""
    from auvlab.engine import simulate
    from auvlab.results.metrics import case_metrics

    traj = simulate(case.scenario, progress=lambda t, d: check_deadline(), engine=engine)
    m = case.metrics
    out: dict[str, Any] = {"stop_reason": traj.meta.get("stop_reason", ""),
                           "divergence": traj.meta.get("divergence", ""),
                           "reached_path_end": bool(traj.meta.get("reached_path_end", False))}
    out.update(case_metrics(traj, m.window, m.band, m.Delta_L, angle_band=m.angle_band))
    return out


def _message(exc: BaseException) -> str:
    text = f"{type(exc).__name__}: {exc}"
    return " ".join(text.split())  # one line, for the CSV


def make_evaluator(engine: str = "python") -> Evaluator:
    """The default evaluator on ``engine`` (picklable, for process pools and Dask)."""
    if engine == "python":
        return simulate_case
    return functools.partial(simulate_case, engine=engine)


def evaluator_engine(evaluate: Evaluator) -> str | None:
    """The engine ``evaluate`` runs cases on: ``"python"`` or ``"c"`` for the evaluators of
    [`make_evaluator()`][auvlab.studies.sweep.worker.make_evaluator], None (unknown) for
    any other."""
    if evaluate is simulate_case:
        return "python"
    if isinstance(evaluate, functools.partial) and evaluate.func is simulate_case \
            and not evaluate.args and set(evaluate.keywords) <= {"engine"}:
        return str(evaluate.keywords.get("engine", "python"))
    return None


def _on_alarm(signum: int, frame: Any) -> None:  # noqa: ARG001
    if getattr(_deadline, "active", False):  # only while the evaluator runs
        check_deadline()


def execute_case(evaluate: Evaluator, case: Case, timeout: float | None = None) -> CaseResult:
    """Evaluate one case; exceptions, and a run past ``timeout`` seconds, become an
    ``error`` result (never raised)."""
    start = time.perf_counter()
    alarm = (timeout is not None and hasattr(signal, "setitimer")
             and threading.current_thread() is threading.main_thread())
    previous = None
    if timeout is not None:
        _deadline.value = (start + timeout, timeout)
    try:
        if alarm:
            previous = signal.signal(signal.SIGALRM, _on_alarm)
            signal.setitimer(signal.ITIMER_REAL, timeout or 0.0)
        _deadline.active = True
        try:
            outputs = dict(evaluate(case))
        finally:
            _deadline.active = False
        check_deadline()
    except Exception as exc:  # noqa: BLE001 - every failure is recorded in the table
        return CaseResult(case.case_id, "error", _message(exc),
                          timing={"wall_time_s": time.perf_counter() - start},
                          traceback=traceback.format_exc())
    finally:
        if alarm:
            signal.setitimer(signal.ITIMER_REAL, 0.0)
            signal.signal(signal.SIGALRM, previous if previous is not None else signal.SIG_DFL)
        _deadline.value = None
    timing = {"wall_time_s": time.perf_counter() - start}
    for name in TIMING_OUTPUTS:
        if name in outputs:
            value = outputs.pop(name)
            timing[name] = float(value) if value is not None else math.nan
    return CaseResult(case.case_id, "ok", "", outputs, timing)


def execute_batch(evaluate: Evaluator, cases: list[Case],
                  timeout: float | None = None) -> list[CaseResult]:
    """[`execute_case()`][auvlab.studies.sweep.worker.execute_case] over a batch (one task of a
    process pool or Dask)."""
    return [execute_case(evaluate, c, timeout) for c in cases]
