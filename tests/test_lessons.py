"""Every lesson runs headless as a script and executes as a notebook.

Script: ``python lessons/NN_name.py`` in a temporary folder with MPLBACKEND=Agg, within
60 s. Notebook: jupytext -> nbformat -> nbclient with the python3 kernel, every cell
run, no error. Figures go to AUVLAB_LESSON_OUTPUT (a temporary folder here).
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

LESSONS = sorted((Path(__file__).resolve().parent.parent / "lessons").glob("[0-9][0-9]_*.py"))
TIMEOUT = 60


def _env(tmp_path):
    env = dict(os.environ)
    env["MPLBACKEND"] = "Agg"
    env["AUVLAB_LESSON_OUTPUT"] = str(tmp_path / "figures")
    return env


def test_there_are_lessons():
    assert len(LESSONS) >= 8


@pytest.mark.parametrize("lesson", LESSONS, ids=[p.stem for p in LESSONS])
def test_lesson_runs_as_a_script(lesson, tmp_path):
    proc = subprocess.run([sys.executable, str(lesson)], cwd=tmp_path, env=_env(tmp_path),
                          capture_output=True, text=True, timeout=TIMEOUT)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "Traceback" not in proc.stderr
    assert any((tmp_path / "figures").glob("*.png")) or "09_" in lesson.name


@pytest.mark.parametrize("lesson", LESSONS, ids=[p.stem for p in LESSONS])
def test_lesson_executes_as_a_notebook(lesson, tmp_path, monkeypatch):
    jupytext = pytest.importorskip("jupytext")
    nbclient = pytest.importorskip("nbclient")
    for key, value in _env(tmp_path).items():
        monkeypatch.setenv(key, value)
    nb = jupytext.read(lesson)
    assert sum(c.cell_type == "markdown" for c in nb.cells) >= 3
    assert nb.cells[0].cell_type == "markdown" and "learn" in nb.cells[0].source.lower()
    assert "summary" in nb.cells[-1].source.lower()
    client = nbclient.NotebookClient(nb, timeout=TIMEOUT, kernel_name="python3",
                                     resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
              if o.get("output_type") == "error"]
    assert not errors
