"""Worker processes die with the sweep that started them, however it ends.

A pool worker whose parent is killed (SIGKILL, a crash, an OOM kill) is re-parented to
init and would run on for good, holding the sweep's stdout and stderr pipes open, so
``auvlab sweep ... | cat`` never ends. Two mechanisms stop it:

* on Linux, ``prctl(PR_SET_PDEATHSIG, SIGKILL)`` (through ctypes): the kernel kills the
  worker the moment its parent exits;
* everywhere, a daemon thread in the worker polls its parent's pid every
  ``WATCH_PERIOD`` seconds and exits the worker once the parent is gone (re-parented:
  ``os.getppid()`` changed).

Workers also ignore SIGINT: a Ctrl-C in a terminal reaches the whole process group, and
the sweep (the parent) decides what happens -- it stops the workers itself.

[`terminate_as_interrupt()`][auvlab.studies.sweep.lifetime.terminate_as_interrupt] makes
SIGTERM (``kill PID``, a job scheduler's stop) behave as Ctrl-C in the main process: the
sweep flushes the finished cases, cleans up and exits.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator
from typing import Any

#: Seconds between two checks of the parent by a worker's watchdog thread.
WATCH_PERIOD = 0.5
_PR_SET_PDEATHSIG = 1


class Terminated(KeyboardInterrupt):
    """SIGTERM received by the sweep's main process (handled as an interruption)."""

    signum = signal.SIGTERM


def _set_parent_death_signal() -> bool:
    """Ask Linux to SIGKILL this process when its parent exits; False elsewhere."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        return int(libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)) == 0
    except (OSError, AttributeError):
        return False


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # exists, owned by someone else
        return True
    return True


def _orphaned(parent: int, sweep: int | None) -> bool:
    return os.getppid() != parent or (sweep is not None and not _alive(sweep))


def _watch_parent(parent: int, sweep: int | None) -> None:
    while True:
        time.sleep(WATCH_PERIOD)
        if _orphaned(parent, sweep):
            os._exit(1)  # the sweep is gone: nobody will read our results


def die_with_parent(sweep: int | None = None) -> None:
    """Make this (worker) process end when its parent does, and when the process
    ``sweep`` (the sweep's main process, if known) does -- they differ when a fork
    server starts the workers. Safe to call more than once."""
    parent = os.getppid()
    _set_parent_death_signal()
    if sweep is not None and not _alive(sweep):  # gone before the signal was armed
        os._exit(1)
    if not any(t.name == "auvlab-parent-watch" for t in threading.enumerate()):
        threading.Thread(target=_watch_parent, args=(parent, sweep), daemon=True,
                         name="auvlab-parent-watch").start()


def init_pool_worker(sweep: int) -> None:
    """Initializer of the sweep's process-pool workers: die with the sweep's process
    ``sweep`` (a pid), ignore SIGINT, die on SIGTERM (a forked worker would otherwise
    inherit the sweep's handler of it)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    die_with_parent(sweep)


#: Environment variable giving a local Dask cluster's workers the sweep's pid.
SWEEP_PID_ENV = "AUVLAB_SWEEP_PID"


def dask_setup(worker: Any) -> None:  # noqa: ARG001 - Dask's preload hook
    """Run by a local Dask cluster's worker process at start (``preload`` of this
    module): die with the sweep whose pid is in ``AUVLAB_SWEEP_PID``."""
    pid = os.environ.get(SWEEP_PID_ENV, "")
    if pid.isdigit() and int(pid) != os.getpid():
        die_with_parent(int(pid))


def _raise_terminated(signum: int, frame: Any) -> None:  # noqa: ARG001
    raise Terminated


@contextlib.contextmanager
def terminate_as_interrupt() -> Iterator[None]:
    """Within the block, SIGTERM raises [`Terminated`][auvlab.studies.sweep.lifetime.Terminated]
    (a KeyboardInterrupt) in the main thread; a no-op outside the main thread."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
