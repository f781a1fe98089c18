"""Your progress through the exercises, kept in a small JSON file.

The file is ``progress.json`` in the user's data directory: ``$AUVLAB_DATA_DIR`` if set,
else ``$XDG_DATA_HOME/auvlab`` (``~/.local/share/auvlab``) on Linux,
``~/Library/Application Support/auvlab`` on macOS and ``%APPDATA%\\auvlab`` on Windows.
It is rewritten atomically (temporary file, then rename); when it cannot be written, the
attempt is still counted for this session and a warning is logged, never raised.
"""

from __future__ import annotations

import json
import logging
import os
import sys
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from auvlab.results.io import write_json

log = logging.getLogger(__name__)
_MEMORY: dict[str, dict[str, Any]] = {}


def data_dir() -> Path:
    """The folder that holds ``progress.json``."""
    if os.environ.get("AUVLAB_DATA_DIR"):
        return Path(os.environ["AUVLAB_DATA_DIR"])
    if sys.platform == "win32":
        return Path(os.environ.get("APPDATA", Path.home() / "AppData" / "Roaming")) / "auvlab"
    if sys.platform == "darwin":
        return Path.home() / "Library" / "Application Support" / "auvlab"
    base = os.environ.get("XDG_DATA_HOME") or str(Path.home() / ".local" / "share")
    return Path(base) / "auvlab"


def progress_file() -> Path:
    """Path of the progress file."""
    return data_dir() / "progress.json"


def _load() -> dict[str, dict[str, Any]]:
    path = progress_file()
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        entries = data.get("exercises", {}) if isinstance(data, dict) else {}
        if isinstance(entries, dict):
            merged = {k: dict(v) for k, v in entries.items() if isinstance(v, dict)}
            for k, v in _MEMORY.items():
                merged.setdefault(k, {}).update(v)
            return merged
    except FileNotFoundError:
        pass
    except (OSError, ValueError) as exc:
        log.warning("progress file %s is unreadable (%s); starting afresh", path, exc)
    return {k: dict(v) for k, v in _MEMORY.items()}


def _save(entries: dict[str, dict[str, Any]]) -> None:
    _MEMORY.clear()
    _MEMORY.update({k: dict(v) for k, v in entries.items()})
    try:
        data_dir().mkdir(parents=True, exist_ok=True)
        write_json(progress_file(), {"version": 1, "exercises": entries})
    except OSError as exc:
        log.warning("could not save progress to %s (%s); kept for this session only",
                    progress_file(), exc)


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


def record_attempt(name: str, passed: bool, mistake: str | None) -> None:
    """Count one checked answer of exercise ``name``."""
    entries = _load()
    e = entries.setdefault(name, {"attempts": 0, "solved": False, "revealed": False})
    e["attempts"] = int(e.get("attempts", 0)) + 1
    e["last_mistake"] = mistake
    if passed and not e.get("solved"):
        e["solved"] = True
        e["solved_at"] = _now()
    _save(entries)


def record_reveal(name: str) -> None:
    """Note that the solution of ``name`` was shown."""
    entries = _load()
    e = entries.setdefault(name, {"attempts": 0, "solved": False, "revealed": False})
    e["revealed"] = True
    _save(entries)


def last_mistake(name: str) -> str | None:
    """Key of the mistake diagnosed at the last wrong check of ``name`` (None if none)."""
    value = _load().get(name, {}).get("last_mistake")
    return value if isinstance(value, str) else None


def reset_progress() -> None:
    """Forget every attempt (the file is rewritten empty)."""
    _MEMORY.clear()
    _save({})


@dataclass(frozen=True)
class ProgressRow:
    """One exercise in the summary."""

    lesson: int
    name: str
    title: str
    attempts: int
    solved: bool
    revealed: bool

    @property
    def status(self) -> str:
        if self.solved:
            text = f"solved ({self.attempts} attempt{'s' if self.attempts != 1 else ''})"
        elif self.attempts:
            text = f"tried {self.attempts}x"
        else:
            text = "not started"
        return text + (", solution revealed" if self.revealed else "")


@dataclass(frozen=True)
class Progress:
    """What you have solved, lesson by lesson (``print(progress())``)."""

    rows: tuple[ProgressRow, ...]
    path: Path

    @property
    def solved(self) -> int:
        return sum(r.solved for r in self.rows)

    @property
    def revealed(self) -> int:
        return sum(r.revealed for r in self.rows)

    def __str__(self) -> str:
        width = max((len(r.name) for r in self.rows), default=8)
        lines = [f"lesson  {'exercise'.ljust(width)}  status"]
        lines += [f"  {r.lesson:02d}    {r.name.ljust(width)}  {r.status}" for r in self.rows]
        lines.append(f"{self.solved} of {len(self.rows)} solved, {self.revealed} revealed "
                     f"(kept in {self.path}).")
        return "\n".join(lines)

    __repr__ = __str__


def progress() -> Progress:
    """Summary of every exercise of the course and how far you got with it."""
    from auvlab.teaching.core import exercises

    entries = _load()
    rows = []
    for name, ex in exercises().items():
        e = entries.get(name, {})
        rows.append(ProgressRow(ex.lesson, name, ex.title, int(e.get("attempts", 0)),
                                bool(e.get("solved", False)), bool(e.get("revealed", False))))
    return Progress(tuple(rows), progress_file())
