"""Writing results so that nothing is ever half-written.

Every file auvlab produces goes through [`atomic_open()`][auvlab.results.io.atomic_open]: it is
written to a temporary file in the destination folder, flushed to disk (fsync), and renamed
over the target only once complete, so an interrupted run or a power cut leaves either the
old file or the new one, never a truncated one.
JSON is strict, with inf, -inf and NaN written as the strings of
[`NONFINITE_JSON`][auvlab.results.io.NONFINITE_JSON] and read back by
[`read_json()`][auvlab.results.io.read_json].
"""

from __future__ import annotations

import json
import math
import os
import secrets
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any


def _create_temporary(folder: Path, name: str) -> tuple[int, str]:
    """A new file beside the target, created with mode 0666 so that the kernel applies the
    user's umask (0644 with the usual 022), as for any file a program writes; mkstemp
    would give 0600."""
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0)
    for _ in range(100):
        tmp = folder / f".{name}.{secrets.token_hex(6)}.tmp"
        try:
            return os.open(tmp, flags, 0o666), str(tmp)
        except FileExistsError:
            continue
    raise FileExistsError(f"no free temporary name in {folder}")


@contextmanager
def atomic_open(path: str | Path, mode: str = "w", **kwargs: Any) -> Iterator[IO[Any]]:
    """Open a temporary sibling of ``path`` for writing; rename it to ``path`` on success.

    The data reach the disk (fsync) before the rename, and the rename reaches it after
    (fsync of the folder), so a crash never leaves a renamed but empty file. The file gets
    the permissions of any newly created file (0666 minus the umask)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = _create_temporary(path.parent, path.name)
    try:
        with os.fdopen(fd, mode, **kwargs) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    fsync_folder(path.parent)


def fsync_folder(folder: str | Path) -> None:
    """Put a rename in ``folder`` on disk; a no-op where folders cannot be opened (Windows)
    or synced."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


NONFINITE_JSON: dict[str, float] = {"Infinity": math.inf, "-Infinity": -math.inf,
                                    "NaN": math.nan}
"""How JSON files written here spell the floats strict JSON has no token for (the strings
Python's ``float()`` and JavaScript's ``Number()`` both parse); ``null`` stays a missing
value (None), so inf, -inf, NaN and None stay distinguishable.
[`read_json()`][auvlab.results.io.read_json] turns them back (docs/results.md)."""


def _encode_float(x: float) -> float | str:
    if math.isnan(x):
        return "NaN"
    if math.isinf(x):
        return "Infinity" if x > 0 else "-Infinity"
    return x


def to_json_value(obj: Any) -> Any:
    """``obj`` with numpy arrays and scalars made Python values, tuples made lists, keys
    made strings, and non-finite floats spelled as in
    [`NONFINITE_JSON`][auvlab.results.io.NONFINITE_JSON] (strict JSON)."""
    if isinstance(obj, dict):
        return {str(k): to_json_value(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [to_json_value(v) for v in obj]
    if hasattr(obj, "tolist"):
        return to_json_value(obj.tolist())
    if isinstance(obj, float):
        return _encode_float(obj)
    return obj


def from_json_value(obj: Any) -> Any:
    """The inverse of [`to_json_value()`][auvlab.results.io.to_json_value] on parsed JSON:
    the strings ``"Infinity"``, ``"-Infinity"`` and ``"NaN"`` become floats, anywhere in
    the tree (so a text value spelled exactly like one of them is read as a number)."""
    if isinstance(obj, dict):
        return {k: from_json_value(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [from_json_value(v) for v in obj]
    if isinstance(obj, str) and obj in NONFINITE_JSON:
        return NONFINITE_JSON[obj]
    return obj


def write_json(path: str | Path, data: Any) -> Path:
    """Atomically write ``data`` as indented strict JSON; inf, -inf and NaN are written
    as the strings ``"Infinity"``, ``"-Infinity"`` and ``"NaN"`` (docs/results.md)."""
    with atomic_open(path, "w", encoding="utf-8") as fh:
        json.dump(to_json_value(data), fh, indent=2, sort_keys=False, allow_nan=False)
        fh.write("\n")
    return Path(path)


def read_json(path: str | Path) -> Any:
    """Read a file written by [`write_json()`][auvlab.results.io.write_json], with the
    non-finite floats turned back into ``inf``, ``-inf`` and ``nan``."""
    with open(path, encoding="utf-8") as fh:
        return from_json_value(json.load(fh))


def write_text(path: str | Path, text: str) -> Path:
    """Atomically write ``text`` (UTF-8)."""
    with atomic_open(path, "w", encoding="utf-8") as fh:
        fh.write(text)
    return Path(path)


def save_figure(fig: Any, path: str | Path, **kwargs: Any) -> Path:
    """Atomically save a matplotlib figure; the format follows the suffix of ``path``."""
    path = Path(path)
    fmt = path.suffix.lstrip(".") or "png"
    with atomic_open(path, "wb") as fh:
        fig.savefig(fh, format=fmt, **kwargs)
    return path


def remove_stale(folder: str | Path, names: Iterable[str], keep: Iterable[str] = ()) -> list[str]:
    """Delete the files ``names`` in ``folder`` that are not in ``keep``: results an
    earlier run left there that this run did not write, so that nothing in the folder
    describes another run. Returns the names deleted (missing files are skipped)."""
    kept = set(keep)
    removed = []
    for name in names:
        if name in kept:
            continue
        try:
            (Path(folder) / name).unlink()
        except FileNotFoundError:
            continue
        removed.append(name)
    return removed

