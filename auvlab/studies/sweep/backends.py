"""Where cases run: in this process, on a local process pool, or on a Dask cluster.

A backend maps [`execute_case()`][auvlab.studies.sweep.worker.execute_case] over cases and
yields the results in completion order, one batch at a time (``run_batches``; the sweep appends and
flushes each batch); the table is ordered by case afterwards, so every backend gives the
same table. Dask (``pip install auvlab[dask]``) is imported only by
[`DaskBackend`][auvlab.studies.sweep.backends.DaskBackend].

Batching. A pool or Dask task runs a batch of cases
([`execute_batch()`][auvlab.studies.sweep.worker.execute_batch]), so the per-task cost of the
scheduler (pickling, a round trip, bookkeeping: 1-5 ms per task on a local Dask cluster,
measured by ``benchmarks/bench_sweep.py --dask-overhead``) is paid once per batch: with
the C engine a case takes 4-40 ms, which one task per case would make a large share. The
default batch size is ``ceil(cases / (tasks_per_worker * workers))`` capped at 64 (pool)
or 256 (Dask), at least 1, with 16 (pool) or 8 (Dask) tasks per worker so the load still
balances ([`batch_size_for()`][auvlab.studies.sweep.backends.batch_size_for]). On Dask that
size is only the start: the first ``2 * workers`` batches are sent at it, and once one
of them is back with two cases or more (or more than ``workers`` are back) the rest are
sent in batches of at least
``MIN_TASK_SECONDS / c`` cases, ``c`` the lower quartile of the case times measured so far
([`adapted_batch_size()`][auvlab.studies.sweep.backends.adapted_batch_size]), so each task
computes at least 20 times the per-task cost (the scheduler's share stays under 5 %)
whatever the engine and the run length. ``batch_size`` fixes the size. An interrupted
sweep loses at most the batches in flight.

Processes. The worker count is capped at the number of cases and of usable cores (a note
is logged when it is). Pool workers die with the sweep, whatever signal ends it
([`auvlab.studies.sweep.lifetime`][auvlab.studies.sweep.lifetime]); an interrupted or
failed sweep stops its workers at once instead of waiting for their batches. On Dask the
scheduler address is checked before anything starts, the connection is given
``connect_timeout`` seconds, and a sweep that has no worker for ``no_worker_timeout``
seconds stops with [`NoWorkersError`][auvlab.studies.sweep.backends.NoWorkersError]; a local
cluster starts no dashboard unless ``dashboard_address`` asks for one.
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import re
import time
from collections.abc import Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any, Protocol

from auvlab.errors import ParameterError, check_int
from auvlab.studies.sweep.cases import Case
from auvlab.studies.sweep.lifetime import SWEEP_PID_ENV, die_with_parent, init_pool_worker
from auvlab.studies.sweep.worker import CaseResult, Evaluator, execute_batch, execute_case

log = logging.getLogger("auvlab.studies.sweep")

#: Seconds a Dask client waits for the scheduler before giving up.
CONNECT_TIMEOUT = 10.0
#: Seconds a Dask sweep waits with no worker in the cluster before it stops.
NO_WORKER_TIMEOUT = 60.0
_POLL = 0.5  # s between two looks at a Dask cluster while waiting for results


class MissingDependencyError(RuntimeError):
    """An optional dependency (Dask) is needed for what was asked and is not installed."""


class SchedulerUnreachableError(RuntimeError):
    """The Dask scheduler did not answer within the connection timeout."""


class NoWorkersError(RuntimeError):
    """The Dask cluster had no worker for longer than the sweep's no-worker timeout."""


class WorkerLostError(RuntimeError):
    """A process of the local pool died from outside (the kernel's out-of-memory killer,
    a ``kill -9``): the batches it and its peers held are lost, the finished ones kept."""


def usable_cores() -> int:
    """Cores this process may run on (its CPU affinity where the OS tells it)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def capped_workers(requested: int, n_cases: int | None = None) -> int:
    """``requested`` workers capped at the usable cores and at ``n_cases``; the cap is
    logged (INFO) when it applies."""
    limit = usable_cores() if n_cases is None else min(usable_cores(), max(1, n_cases))
    if requested > limit:
        why = f"{usable_cores()} usable cores" if n_cases is None or \
            usable_cores() <= n_cases else f"{n_cases} cases"
        log.info("--workers %d capped at %d (%s)", requested, limit, why)
        return limit
    return requested


_ADDRESS = re.compile(r"^(?:(?P<scheme>[a-z][a-z0-9+]*)://)?"
                      r"(?P<host>\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+)(?::(?P<port>[0-9]+))?$")
_SCHEMES = ("tcp", "tls", "ws", "wss", "ucx")


def check_scheduler_address(address: str) -> str:
    """``address`` if it is a Dask scheduler address (``[tcp|tls|ws|wss|ucx://]host[:port]``,
    port 1-65535, or an in-process ``inproc://...`` one), else ParameterError naming
    ``--scheduler``."""
    if isinstance(address, str) and re.fullmatch(r"inproc://[\w.:-]+/\d+/\d+", address):
        return address
    m = _ADDRESS.match(address.strip()) if isinstance(address, str) else None
    allowed = ("a scheduler address such as tcp://127.0.0.1:8786 or host:8786 "
               f"(scheme one of {', '.join(_SCHEMES)}; port 1-65535)")
    if m is None or (m["scheme"] or "tcp") not in _SCHEMES or \
            (m["port"] is None and m["scheme"] is None) or \
            (m["port"] is not None and not 1 <= int(m["port"]) <= 65535):
        raise ParameterError("--scheduler", address, allowed)
    return address.strip()


class Backend(Protocol):
    """Runs cases; ``name`` describes it (e.g. for timing.csv)."""

    name: str

    def run(self, evaluate: Evaluator, cases: Iterable[Case]) -> Iterator[CaseResult]:
        """Yield one result per case, in completion order."""
        ...


#: Tasks per worker and the largest batch of the default batch size, process pool.
POOL_TASKS_PER_WORKER, POOL_BATCH_CAP = 16, 64
#: The same on Dask.
DASK_TASKS_PER_WORKER, DASK_BATCH_CAP = 8, 256
#: Dask's cost per task (s): serialising, the scheduler's round trip, sending the result;
#: 1 ms measured on an idle 2-core machine and 3-5 ms on a loaded one, for a local cluster
#: (``benchmarks/bench_sweep.py --dask-overhead``): the high end.
DASK_TASK_OVERHEAD = 0.005
#: Least compute per Dask task (s) once the case cost is known: 20 x the per-task cost, so
#: that the scheduler's share of the work stays under 5 %.
MIN_TASK_SECONDS = 20 * DASK_TASK_OVERHEAD


def batch_size_for(n_cases: int, workers: int, tasks_per_worker: int, cap: int) -> int:
    """Cases per task: about ``tasks_per_worker`` tasks per worker, at most ``cap``."""
    return max(1, min(cap, math.ceil(n_cases / max(1, tasks_per_worker * workers))))


def adapted_batch_size(size: int, remaining: int, workers: int, case_seconds: Iterable[float],
                       cap: int = DASK_BATCH_CAP,
                       min_task: float = MIN_TASK_SECONDS) -> int:
    """The batch size for the ``remaining`` cases once some cases took ``case_seconds``.

    At least ``size`` (the count-based size of
    [`batch_size_for()`][auvlab.studies.sweep.backends.batch_size_for]); raised to
    ``ceil(min_task / c)``, ``c`` the lower quartile of the finite case times given (the
    first case on a fresh worker also pays its imports, so a low quantile is the warm
    cost; not the minimum, so that one cheap outlier, a run that stopped at once, does
    not turn a sweep of slow cases into one huge batch per worker), but to no more than
    ``cap`` and no more than ``ceil(remaining / workers)``, so every worker still gets a
    batch.
    """
    times = sorted(t for t in case_seconds if math.isfinite(t) and t > 0)
    if not times or remaining <= 0:
        return size
    want = math.ceil(min_task / times[(len(times) - 1) // 4])
    return max(size, min(cap, want, math.ceil(remaining / max(1, workers))))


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
    The pool has at most as many processes as there are cases.
    """

    def __init__(self, workers: int | None = None, mp_context: Any = None, *,
                 timeout: float | None = None, batch_size: int | None = None) -> None:
        self.workers = check_int("--workers", workers if workers is not None else
                                 usable_cores(), 1, 4096)
        if batch_size is not None:
            check_int("--batch-size", batch_size, 1, 100000)
        self.mp_context = mp_context
        self.timeout = timeout
        self.batch_size = batch_size
        self.name = f"process:{self.workers}"

    def run_batches(self, evaluate: Evaluator, cases: Iterable[Case],
                    ) -> Iterator[list[CaseResult]]:
        cases = list(cases)
        if not cases:
            return
        workers = min(self.workers, len(cases))
        if workers < self.workers:
            log.info("--workers %d capped at %d (%d cases)", self.workers, workers, len(cases))
        self.name = f"process:{workers}"
        size = self.batch_size or batch_size_for(len(cases), workers,
                                                 POOL_TASKS_PER_WORKER, POOL_BATCH_CAP)
        todo = _chunks(cases, size)
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=self.mp_context,
                                   initializer=init_pool_worker, initargs=(os.getpid(),))
        pending: set[Future[list[CaseResult]]] = set()
        finished = False
        try:
            while True:
                for batch in todo:
                    pending.add(pool.submit(execute_batch, evaluate, batch, self.timeout))
                    if len(pending) >= 2 * workers:
                        break
                if not pending:
                    break
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for fut in done:
                    yield fut.result()
            finished = True
        except BrokenProcessPool:  # from a result, or from submit once the pool is broken
            raise WorkerLostError(
                "a worker process died while running cases (killed from outside, e.g. by "
                "the out-of-memory killer); the finished cases are kept: run the same "
                "command again to resume") from None
        finally:
            if not finished:  # interrupted, or the caller stopped: do not wait for batches
                _stop_workers(pool)
            pool.shutdown(wait=True, cancel_futures=True)

    def run(self, evaluate: Evaluator, cases: Iterable[Case]) -> Iterator[CaseResult]:
        for batch in self.run_batches(evaluate, cases):
            yield from batch


def _stop_workers(pool: ProcessPoolExecutor) -> None:
    # concurrent.futures has no public way to stop running tasks; its processes are kept
    # in ``_processes`` (pid -> Process) in every CPython since 3.2
    for proc in list(getattr(pool, "_processes", {}).values()):
        if proc.is_alive():
            proc.terminate()
    for proc in list(getattr(pool, "_processes", {}).values()):
        proc.join(5.0)


def _quiet_worker(sweep: int, level: int) -> None:
    """Run on each process of a local Dask cluster: die with the sweep, keep the logs
    at ``level``."""
    for name in ("distributed", "tornado", "asyncio"):
        logging.getLogger(name).setLevel(level)
    if os.getpid() != sweep:  # a worker process (not a thread of the sweep itself)
        die_with_parent(sweep)


def _close_half_started(clusters: set[Any]) -> None:
    """Close clusters whose start was interrupted, quietly, and keep distributed's exit
    hook from trying again (it would print an AssertionError traceback)."""
    from distributed.deploy.spec import SpecCluster

    for cluster in clusters:
        with contextlib.suppress(Exception):
            cluster.close(timeout=5)
        with contextlib.suppress(Exception):
            SpecCluster._instances.discard(cluster)


class DaskBackend:
    """A Dask distributed cluster: the scheduler at ``address``, or, with ``address=None``,
    a `distributed.LocalCluster` started for the sweep and closed after it.

    ``connect_timeout`` (s) bounds the wait for the scheduler
    ([`SchedulerUnreachableError`][auvlab.studies.sweep.backends.SchedulerUnreachableError]);
    ``no_worker_timeout`` (s) bounds the time the cluster may have no worker while cases
    are left ([`NoWorkersError`][auvlab.studies.sweep.backends.NoWorkersError]). A local
    cluster logs only at ``log_level`` and above (default: ERROR) and starts its dashboard
    only at ``dashboard_address`` (default: none).
    """

    def __init__(self, address: str | None = None, n_workers: int | None = None,
                 processes: bool = True, *, timeout: float | None = None,
                 batch_size: int | None = None, connect_timeout: float = CONNECT_TIMEOUT,
                 no_worker_timeout: float = NO_WORKER_TIMEOUT,
                 dashboard_address: str | None = None,
                 log_level: int = logging.ERROR) -> None:
        if address is not None:
            address = check_scheduler_address(address)
        if n_workers is not None:
            check_int("--workers", n_workers, 1, 4096)
        if batch_size is not None:
            check_int("--batch-size", batch_size, 1, 100000)
        for name, value in (("connect_timeout", connect_timeout),
                            ("no_worker_timeout", no_worker_timeout)):
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ParameterError(name, value, "a number of seconds > 0")
        try:
            import distributed  # noqa: F401
        except ImportError as exc:
            raise MissingDependencyError(
                "running on Dask needs dask[distributed]: pip install 'auvlab[dask]'"
            ) from exc
        self.address = address
        self.n_workers = n_workers
        self.processes = processes
        self.timeout = timeout
        self.batch_size = batch_size
        self.connect_timeout = float(connect_timeout)
        self.no_worker_timeout = float(no_worker_timeout)
        self.dashboard_address = dashboard_address
        self.log_level = log_level
        self.first_batch_size = 0  # of the last run: the size it started with
        self.last_batch_size = 0  # of the last run: the size of its last batches
        self.name = f"dask:{address}" if address else "dask:local"

    def _client(self, n_cases: int) -> tuple[Any, Any]:
        from distributed import Client, LocalCluster

        if self.address:
            try:
                return Client(self.address,  # type: ignore[no-untyped-call]
                              timeout=self.connect_timeout), None
            except (OSError, TimeoutError) as exc:
                raise SchedulerUnreachableError(
                    f"--scheduler {self.address}: no Dask scheduler answered within "
                    f"{self.connect_timeout:g} s ({type(exc).__name__})") from None
        n = capped_workers(self.n_workers or usable_cores(), n_cases)
        # a scheduler always runs an HTTP server; without a dashboard it goes on a free
        # loopback port instead of the fixed :8787
        http = self.dashboard_address or "127.0.0.1:0"
        extra: dict[str, Any] = {}
        if self.processes:  # worker processes die with the sweep from their first moment
            extra = {"preload": ["auvlab.studies.sweep.lifetime"],
                     "env": {SWEEP_PID_ENV: str(os.getpid())}}
        from distributed.deploy.spec import SpecCluster

        before = set(getattr(SpecCluster, "_instances", ()))
        try:
            cluster = LocalCluster(  # type: ignore[no-untyped-call]
                n_workers=n, threads_per_worker=1, processes=self.processes,
                dashboard_address=None, silence_logs=self.log_level,
                scheduler_kwargs={"dashboard": self.dashboard_address is not None,
                                  "dashboard_address": http}, **extra)
        except BaseException:
            _close_half_started(set(getattr(SpecCluster, "_instances", ())) - before)
            raise
        try:
            client = Client(cluster,  # type: ignore[no-untyped-call]
                            timeout=self.connect_timeout)
            client.run(_quiet_worker, os.getpid(), self.log_level)
        except BaseException:
            _close_half_started({cluster})
            raise
        return client, cluster

    def _workers(self, client: Any) -> int:
        try:
            return len(client.nthreads())
        except (OSError, TimeoutError):
            return 0

    def run_batches(self, evaluate: Evaluator, cases: Iterable[Case],
                    ) -> Iterator[list[CaseResult]]:
        from distributed import KilledWorker
        from distributed import wait as dask_wait

        cases = list(cases)
        if not cases:
            return
        client, cluster = self._client(len(cases))
        futures: list[Any] = []
        try:
            workers = self._workers(client) or self.n_workers or 1
            size = self.batch_size or batch_size_for(len(cases), workers,
                                                     DASK_TASKS_PER_WORKER, DASK_BATCH_CAP)
            self.first_batch_size = self.last_batch_size = size
            # the default size is adapted to the case cost after the first batches
            head = cases if self.batch_size else cases[:2 * workers * size]
            rest = cases[len(head):]

            def submit(part: list[Case], per_task: int) -> set[Any]:
                new = [client.submit(execute_batch, evaluate, batch, self.timeout, pure=False)
                       for batch in _chunks(part, per_task)]
                futures.extend(new)
                return set(new)

            pending = submit(head, size)
            back = 0
            seconds: list[float] = []
            alone_since: float | None = None
            while pending:
                try:
                    done = dask_wait(list(pending),  # type: ignore[no-untyped-call]
                                     timeout=_POLL,
                                     return_when="FIRST_COMPLETED").done
                except TimeoutError:
                    done = set()
                if not done:
                    if self._workers(client):
                        alone_since = None
                    elif alone_since is None:
                        alone_since = time.monotonic()
                    elif time.monotonic() - alone_since > self.no_worker_timeout:
                        raise NoWorkersError(
                            f"the Dask cluster ({self.name}) has had no worker for "
                            f"{self.no_worker_timeout:g} s with {len(pending)} batch(es) "
                            "left; the finished cases are kept, run again to resume")
                    continue
                for fut in done:
                    pending.discard(fut)
                    try:
                        result = fut.result()
                    except KilledWorker:
                        raise WorkerLostError(
                            "Dask workers died running a batch of cases (distributed gave "
                            "up on it: KilledWorker; e.g. the out-of-memory killer); the "
                            "finished cases are kept: run the same command again to "
                            "resume") from None
                    if rest:
                        back += 1
                        ok = [r.timing.get("wall_time_s", math.nan) for r in result
                              if r.status == "ok"]
                        seconds += ok
                        # a warm case is known once a batch had two (its first case may
                        # pay the worker's imports) or a worker ran two batches
                        if len(ok) >= 2 or back > workers or not pending:
                            size = adapted_batch_size(size, len(rest), workers, seconds)
                            self.last_batch_size = size
                            pending |= submit(rest, size)
                            rest = []
                    yield result
        finally:
            for fut in futures:
                fut.cancel()
            try:
                client.close()
            finally:
                if cluster is not None:
                    _close_half_started({cluster})

    def run(self, evaluate: Evaluator, cases: Iterable[Case]) -> Iterator[CaseResult]:
        for batch in self.run_batches(evaluate, cases):
            yield from batch


def make_backend(workers: int | None = None, dask: bool = False,
                 scheduler: str | None = None, *, timeout: float | None = None,
                 batch_size: int | None = None, dashboard_address: str | None = None,
                 log_level: int = logging.ERROR) -> Backend:
    """The backend the CLI options describe: Dask if asked for, serial for one worker,
    else a process pool (all usable cores by default, at most that many); ``timeout`` (s)
    per case."""
    if timeout is not None and not (math.isfinite(timeout) and timeout > 0):
        raise ParameterError("--case-timeout", timeout, "a number of seconds > 0")
    if scheduler is not None or dask:
        return DaskBackend(scheduler, n_workers=workers, timeout=timeout,
                           batch_size=batch_size, dashboard_address=dashboard_address,
                           log_level=log_level)
    if workers is not None:
        check_int("--workers", workers, 1, 4096)
    n = capped_workers(workers) if workers is not None else usable_cores()
    if n == 1:
        return SerialBackend(timeout)
    return ProcessBackend(n, timeout=timeout, batch_size=batch_size)
