"""The output folder of a sweep: one sweep at a time, no litter, durable writes.

* [`FolderLock`][auvlab.studies.sweep.folder.FolderLock] holds ``out/.sweep.lock`` with
  ``fcntl.flock`` for the whole run. A second sweep into the same folder is refused with
  [`SweepLockedError`][auvlab.studies.sweep.folder.SweepLockedError], which names the folder
  and the holder's pid. The kernel releases the lock when its process dies, however it
  dies, so a lock left by a killed sweep (a dead pid in the file) is simply taken over.
  Within one process the lock is re-entrant (the CLI holds it around the sweep *and* the
  report; ``run_sweep`` takes it too).
* [`remove_temporaries()`][auvlab.studies.sweep.folder.remove_temporaries] deletes the
  temporary files an atomic write leaves behind when its process is killed
  (``.sweep.csv.<hex>.tmp``, ...); the sweep calls it, under the lock, on start and exit.
* Every file is written with [`atomic_open()`][auvlab.results.io.atomic_open], which
  fsyncs the data before the rename and the folder after it, so a finished file survives a
  power cut too.
* [`disk_errors()`][auvlab.studies.sweep.folder.disk_errors] turns an ``OSError`` raised
  while writing (a full disk, a quota, a read-only remount) into
  [`OutputWriteError`][auvlab.studies.sweep.folder.OutputWriteError] naming the folder.
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import socket
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows: no lock (docs/guarantees.md)
    fcntl = None  # type: ignore[assignment]

LOCK_NAME = ".sweep.lock"

#: Temporary files of atomic writes (auvlab.results.io: ``.<name>.<12 hex>.tmp``) and of
#: the CLI's write probe (``.auvlab-write-test-*``).
_TEMPORARY = re.compile(r"^\.(.+\.[0-9a-f]{12}\.tmp|auvlab-write-test-.*)$")


class SweepLockedError(RuntimeError):
    """Another live sweep holds the output folder."""

    def __init__(self, folder: Path, holder: str) -> None:
        self.folder = folder
        self.holder = holder
        super().__init__(
            f"--out {str(folder)!r} is in use by another sweep ({holder}); wait for it to "
            "finish or choose another folder")


class OutputWriteError(RuntimeError):
    """Writing into the output folder failed (full disk, quota, permissions)."""

    def __init__(self, folder: Path, exc: OSError) -> None:
        self.folder = folder
        self.errno = exc.errno
        reason = exc.strerror or str(exc)
        hint = " (free some space and run the same command again to resume)" \
            if exc.errno in (errno.ENOSPC, errno.EDQUOT) else ""
        super().__init__(f"cannot write into {str(folder)!r}: {reason}{hint}; the cases "
                         "finished so far are kept")


#: errno of flock on a file system that does not support it.
_NO_FLOCK = {errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOSYS, errno.EINVAL}

_held: dict[Path, list[Any]] = {}  # folder -> [open lock file, depth] held by this process
_held_guard = threading.Lock()


def _holder_text(path: Path) -> str:
    try:
        text = path.read_text(encoding="utf-8", errors="replace").split()
    except OSError:
        return "pid unknown"
    fields = dict(f.split("=", 1) for f in text if "=" in f)
    pid = fields.get("pid", "unknown")
    host = fields.get("host")
    return f"pid {pid}" + (f" on {host}" if host and host != socket.gethostname() else "")


class FolderLock:
    """``with FolderLock(out): ...`` -- the sweep's exclusive hold on ``out``.

    Raises:
        SweepLockedError: another process holds the lock (checked without waiting).
    """

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder)
        self.path = self.folder / LOCK_NAME
        self._key: Path | None = None

    def acquire(self) -> None:
        self.folder.mkdir(parents=True, exist_ok=True)
        key = self.folder.resolve()
        with _held_guard:
            if key in _held:
                _held[key][1] += 1
                self._key = key
                return
            if fcntl is None:  # pragma: no cover
                _held[key] = [None, 1]
                self._key = key
                return
            while True:
                fh = open(self.path, "a+", encoding="utf-8")  # noqa: SIM115 - kept open
                try:
                    fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
                except BlockingIOError:
                    fh.close()
                    raise SweepLockedError(self.folder, _holder_text(self.path)) from None
                except OSError as exc:
                    if exc.errno not in _NO_FLOCK:
                        fh.close()
                        raise
                    break  # a file system without flock (some network mounts): no lock
                # the previous holder may have unlinked the file between our open and
                # our flock: then we hold a lock nobody else can see; start again
                try:
                    same = os.path.samestat(os.fstat(fh.fileno()), os.stat(self.path))
                except FileNotFoundError:
                    same = False
                if same:
                    break
                fh.close()
            fh.seek(0)
            fh.truncate()
            fh.write(f"pid={os.getpid()} host={socket.gethostname()}\n")
            fh.flush()
            _held[key] = [fh, 1]
            self._key = key

    def release(self) -> None:
        key, self._key = self._key, None
        if key is None:
            return
        with _held_guard:
            entry = _held[key]
            entry[1] -= 1
            if entry[1] > 0:
                return
            del _held[key]
            fh = entry[0]
            if fh is not None:
                # unlink while still holding the lock, so no one can lock the old inode
                with contextlib.suppress(OSError):
                    os.unlink(self.path)
                fh.close()

    def __enter__(self) -> FolderLock:
        self.acquire()
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


def remove_temporaries(folder: str | Path) -> list[Path]:
    """Delete the temporary files killed writes left in ``folder`` and ``folder/errors``;
    call it only while holding the folder's lock. Returns the paths removed."""
    removed = []
    for sub in (Path(folder), Path(folder) / "errors"):
        if not sub.is_dir():
            continue
        for entry in sub.iterdir():
            if _TEMPORARY.match(entry.name) and entry.is_file():
                with contextlib.suppress(FileNotFoundError):
                    entry.unlink()
                    removed.append(entry)
    return removed


@contextlib.contextmanager
def disk_errors(folder: str | Path) -> Iterator[None]:
    """Re-raise an ``OSError`` of the block as
    [`OutputWriteError`][auvlab.studies.sweep.folder.OutputWriteError] naming ``folder``."""
    try:
        yield
    except OutputWriteError:
        raise
    except OSError as exc:
        raise OutputWriteError(Path(folder), exc) from exc
