"""Where cases run: in this process, on a local process pool, or on a Dask cluster.

A backend maps [`execute_case()`][auvlab.sweep.worker.execute_case] over cases and yields the
results in completion order; the table is ordered by case afterwards, so every backend
gives the same table. Dask (``pip install auvlab[dask]``) is imported only by
[`DaskBackend`][auvlab.sweep.backends.DaskBackend].
"""

from __future__ import annotations

import logging
import os
from collections.abc import Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Any, Protocol

from auvlab.errors import check_int
from auvlab.sweep.cases import Case
from auvlab.sweep.worker import CaseResult, Evaluator, execute_case


class MissingDependencyError(RuntimeError):
    """An optional dependency (Dask) is needed for what was asked and is not installed."""


class Backend(Protocol):
    """Runs cases; ``name`` describes it (e.g. for timing.csv)."""

    name: str

    def run(self, evaluate: Evaluator, cases: Iterable[Case]) -> Iterator[CaseResult]:
        """Yield one result per case, in completion order."""
        ...


class SerialBackend:
    """One case after another in this process (``--workers 1``)."""

    name = "serial"

    def run(self, evaluate: Evaluator, cases: Iterable[Case]) -> Iterator[CaseResult]:
        for case in cases:
            yield execute_case(evaluate, case)


class ProcessBackend:
    """A local `concurrent.futures.ProcessPoolExecutor` (default: all cores).

    At most ``2 * workers`` cases are in flight, so an interruption loses only those.
    """

    def __init__(self, workers: int | None = None, mp_context: Any = None) -> None:
        self.workers = check_int("--workers", workers if workers is not None else
                                 (os.cpu_count() or 1), 1, 4096)
        self.mp_context = mp_context
        self.name = f"process:{self.workers}"

    def run(self, evaluate: Evaluator, cases: Iterable[Case]) -> Iterator[CaseResult]:
        todo = iter(cases)
        pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=self.mp_context)
        pending: set[Future[CaseResult]] = set()
        try:
            while True:
                for case in todo:
                    pending.add(pool.submit(execute_case, evaluate, case))
                    if len(pending) >= 2 * self.workers:
                        break
                if not pending:
                    break
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for fut in done:
                    yield fut.result()
        finally:
            pool.shutdown(wait=True, cancel_futures=True)


class DaskBackend:
    """A Dask distributed cluster: the scheduler at ``address``, or, with ``address=None``,
    a `distributed.LocalCluster` started for the sweep and closed after it."""

    def __init__(self, address: str | None = None, n_workers: int | None = None,
                 processes: bool = True) -> None:
        try:
            import distributed  # noqa: F401
        except ImportError as exc:
            raise MissingDependencyError(
                "running on Dask needs dask[distributed]: pip install 'auvlab[dask]'"
            ) from exc
        if n_workers is not None:
            check_int("--workers", n_workers, 1, 4096)
        self.address = address
        self.n_workers = n_workers
        self.processes = processes
        self.name = f"dask:{address}" if address else "dask:local"

    def _client(self) -> tuple[Any, Any]:
        from distributed import Client, LocalCluster

        if self.address:
            return Client(self.address), None
        cluster = LocalCluster(n_workers=self.n_workers or os.cpu_count() or 1,
                               threads_per_worker=1, processes=self.processes,
                               dashboard_address=None, silence_logs=logging.ERROR)
        return Client(cluster), cluster

    def run(self, evaluate: Evaluator, cases: Iterable[Case]) -> Iterator[CaseResult]:
        from distributed import as_completed

        client, cluster = self._client()
        futures = []
        try:
            futures = [client.submit(execute_case, evaluate, c, pure=False) for c in cases]
            for fut in as_completed(futures):
                yield fut.result()
        finally:
            for fut in futures:
                fut.cancel()
            client.close()
            if cluster is not None:
                cluster.close()


def make_backend(workers: int | None = None, dask: bool = False,
                 scheduler: str | None = None) -> Backend:
    """The backend the CLI options describe: Dask if asked for, serial for one worker,
    else a process pool (all cores by default)."""
    if scheduler or dask:
        return DaskBackend(scheduler, n_workers=workers)
    if workers is not None:
        check_int("--workers", workers, 1, 4096)
    n = workers if workers is not None else (os.cpu_count() or 1)
    return SerialBackend() if n == 1 else ProcessBackend(n)
