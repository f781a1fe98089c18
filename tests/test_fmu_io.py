"""auvlab.results.io.atomic_open: files, the .fmu included, get the user's umask."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest

from auvlab.results.io import atomic_open, write_text


@pytest.mark.parametrize("umask, mode", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_files_are_written_with_the_umask(tmp_path: Path, umask: int, mode: int) -> None:
    old = os.umask(umask)
    try:
        path = write_text(tmp_path / "a.txt", "x")
        with atomic_open(tmp_path / "b.bin", "wb") as fh:
            fh.write(b"\0")
    finally:
        os.umask(old)
    for p in (path, tmp_path / "b.bin"):
        assert stat.S_IMODE(p.stat().st_mode) == mode
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt", "b.bin"]  # no leftovers


def test_a_failed_write_leaves_the_old_file(tmp_path: Path) -> None:
    path = write_text(tmp_path / "a.txt", "old")
    with pytest.raises(RuntimeError), atomic_open(path) as fh:
        fh.write("new")
        raise RuntimeError
    assert path.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["a.txt"]


def test_the_fmu_gets_mode_0644(tmp_path: Path) -> None:
    pytest.importorskip("fmpy")
    from fixtures.oscillator import build_oscillator

    old = os.umask(0o022)
    try:
        path = build_oscillator(tmp_path)
    finally:
        os.umask(old)
    assert stat.S_IMODE(path.stat().st_mode) == 0o644
