"""Where cases run: in this process, on a local process pool, or on a Dask cluster.

A backend maps [`execute_case()`][auvlab.studies.sweep.worker.execute_case] over cases and yields
the
results in completion order, one batch at a time (``run_batches``; the sweep appends and
flushes each batch); the table is ordered by case afterwards, so every backend gives the
same table. Dask (``pip install auvlab[dask]``) is imported only by
[`DaskBackend`][auvlab.studies.sweep.backends.DaskBackend].

Batching. A pool or Dask task runs a batch of cases
([`execute_batch()`][auvlab.studies.sweep.worker.execute_batch]), so the per-task cost of the
scheduler (pickling, a round trip, bookkeeping: about 1-5 ms on Dask) is paid once per
batch: with the C engine a case takes tens of ms, which one task per case would make a
large share. The default batch size is ``ceil(cases / (tasks_per_worker * workers))``
capped at 64 (pool) or 256 (Dask), at least 1, with 16 (pool) or 8 (Dask) tasks per
worker so the load still balances; ``batch_size`` fixes it. An interrupted sweep loses
at most the batches in flight.
"""

from __future__ import annotations

import logging
import math
import os
from collections.abc import Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Any, Protocol

from auvlab.errors import ParameterError, check_int
from auvlab.studies.sweep.cases import Case
from auvlab.studies.sweep.worker import CaseResult, Evaluator, execute_batch, execute_case


class MissingDependencyError(RuntimeError):
    """An optional dependency (Dask) is needed for what was asked and is not installed."""


class Backend(Protocol):
    """Runs cases; ``name`` describes it (e.g. for timing.csv)."""

    name: str

    def run(self, evaluate: Evaluator, cases: Iterable[Case]) -> Iterator[CaseResult]:
        """Yield one result per case, in completion order."""
        ...


def batch_size_for(n_cases: int, workers: int, tasks_per_worker: int, cap: int) -> int:
    """Cases per task: about ``tasks_per_worker`` tasks per worker, at most ``cap``."""
    return max(1, min(cap, math.ceil(n_cases / max(1, tasks_per_worker * workers))))


def _chunks(cases: list[Case], size: int) -> Iterator[list[Case]]:
    for i in range(0, len(cases), size):
        yield cases[i:i + size]


class SerialBackend:
    """One case after another in this process (``--workers 1``); each case is a batch."""

    name = "serial"

    def __init__(self, timeout: float | None = None) -> None:
        self.timeout = timeout

    def run_batches(self, evaluate: Evaluator, cases: Iterable[Case],
                    ) -> Iterator[list[CaseResult]]:
        for case in cases:
            yield [execute_case(evaluate, case, self.timeout)]

    def run(self, evaluate: Evaluator, cases: Iterable[Case]) -> Iterator[CaseResult]:
        for batch in self.run_batches(evaluate, cases):
            yield from batch


class ProcessBackend:
    """A local `concurrent.futures.ProcessPoolExecutor` (default: all cores).

    At most ``2 * workers`` batches are in flight, so an interruption loses only those.
    """

    def __init__(self, workers: int | None = None, mp_context: Any = None, *,
                 timeout: float | None = None, batch_size: int | None = None) -> None:
        self.workers = check_int("--workers", workers if workers is not None else
                                 (os.cpu_count() or 1), 1, 4096)
        if batch_size is not None:
            check_int("--batch-size", batch_size, 1, 100000)
        self.mp_context = mp_context
        self.timeout = timeout
        self.batch_size = batch_size
        self.name = f"process:{self.workers}"

    def run_batches(self, evaluate: Evaluator, cases: Iterable[Case],
                    ) -> Iterator[list[CaseResult]]:
        cases = list(cases)
        size = self.batch_size or batch_size_for(len(cases), self.workers, 16, 64)
        todo = _chunks(cases, size)
        pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=self.mp_context)
        pending: set[Future[list[CaseResult]]] = set()
        try:
            while True:
                for batch in todo:
                    pending.add(pool.submit(execute_batch, evaluate, batch, self.timeout))
                    if len(pending) >= 2 * self.workers:
                        break
                if not pending:
                    break
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for fut in done:
                    yield fut.result()
        finally:
            pool.shutdown(wait=True, cancel_futures=True)

    def run(self, evaluate: Evaluator, cases: Iterable[Case]) -> Iterator[CaseResult]:
        for batch in self.run_batches(evaluate, cases):
            yield from batch


class DaskBackend:
    """A Dask distributed cluster: the scheduler at ``address``, or, with ``address=None``,
    a `distributed.LocalCluster` started for the sweep and closed after it."""

    def __init__(self, address: str | None = None, n_workers: int | None = None,
                 processes: bool = True, *, timeout: float | None = None,
                 batch_size: int | None = None) -> None:
        try:
            import distributed  # noqa: F401
        except ImportError as exc:
            raise MissingDependencyError(
                "running on Dask needs dask[distributed]: pip install 'auvlab[dask]'"
            ) from exc
        if n_workers is not None:
            check_int("--workers", n_workers, 1, 4096)
        if batch_size is not None:
            check_int("--batch-size", batch_size, 1, 100000)
        self.address = address
        self.n_workers = n_workers
        self.processes = processes
        self.timeout = timeout
        self.batch_size = batch_size
        self.last_batch_size = 0  # of the last run (for the record)
        self.name = f"dask:{address}" if address else "dask:local"

    def _client(self) -> tuple[Any, Any]:
        from distributed import Client, LocalCluster

        if self.address:
            return Client(self.address), None
        cluster = LocalCluster(n_workers=self.n_workers or os.cpu_count() or 1,
                               threads_per_worker=1, processes=self.processes,
                               dashboard_address=None, silence_logs=logging.ERROR)
        return Client(cluster), cluster

    def run_batches(self, evaluate: Evaluator, cases: Iterable[Case],
                    ) -> Iterator[list[CaseResult]]:
        from distributed import as_completed

        cases = list(cases)
        client, cluster = self._client()
        futures = []
        try:
            workers = len(client.scheduler_info().get("workers", {})) or self.n_workers or 1
            size = self.batch_size or batch_size_for(len(cases), workers, 8, 256)
            self.last_batch_size = size
            futures = [client.submit(execute_batch, evaluate, batch, self.timeout, pure=False)
                       for batch in _chunks(cases, size)]
            for fut in as_completed(futures):
                yield fut.result()
        finally:
            for fut in futures:
                fut.cancel()
            client.close()
            if cluster is not None:
                cluster.close()

    def run(self, evaluate: Evaluator, cases: Iterable[Case]) -> Iterator[CaseResult]:
        for batch in self.run_batches(evaluate, cases):
            yield from batch


def make_backend(workers: int | None = None, dask: bool = False,
                 scheduler: str | None = None, *, timeout: float | None = None,
                 batch_size: int | None = None) -> Backend:
    """The backend the CLI options describe: Dask if asked for, serial for one worker,
    else a process pool (all cores by default); ``timeout`` (s) per case."""
    if timeout is not None and not (math.isfinite(timeout) and timeout > 0):
        raise ParameterError("--case-timeout", timeout, "a number of seconds > 0")
    if scheduler or dask:
        return DaskBackend(scheduler, n_workers=workers, timeout=timeout,
                           batch_size=batch_size)
    if workers is not None:
        check_int("--workers", workers, 1, 4096)
    n = workers if workers is not None else (os.cpu_count() or 1)
    if n == 1:
        return SerialBackend(timeout)
    return ProcessBackend(n, timeout=timeout, batch_size=batch_size)
