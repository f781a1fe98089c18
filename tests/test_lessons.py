"""Every lesson runs headless as a script and executes as a notebook, and reads as a lesson.

Script: ``python lessons/NN_name.py`` in a temporary folder with MPLBACKEND=Agg, within
60 s. Notebook: jupytext -> nbformat -> nbclient with the python3 kernel, every cell
run, no error, figures shown inline. Figures go to AUVLAB_LESSON_OUTPUT (a temporary
folder here). The first cell states objectives, prerequisites and an estimated time; the
exercises a lesson checks are registered for that lesson.
"""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from auvlab.teaching import exercises

LESSONS = sorted((Path(__file__).resolve().parent.parent / "lessons").glob("[0-9][0-9]_*.py"))
TIMEOUT = 60


def _env(tmp_path):
    env = dict(os.environ)
    env["MPLBACKEND"] = "Agg"
    env["AUVLAB_LESSON_OUTPUT"] = str(tmp_path / "figures")
    env["AUVLAB_HEADLESS"] = "1"
    return env


def _number(lesson):
    return int(lesson.name[:2])


def test_the_course_has_its_lessons_and_exercises():
    assert len(LESSONS) >= 10
    registered = exercises()
    lessons_with_exercises = {ex.lesson for ex in registered.values()}
    assert len(registered) >= 20, sorted(registered)
    assert len(lessons_with_exercises) >= 8, sorted(lessons_with_exercises)


@pytest.mark.parametrize("lesson", LESSONS, ids=[p.stem for p in LESSONS])
def test_a_lesson_states_objectives_prerequisites_and_time(lesson):
    jupytext = pytest.importorskip("jupytext")
    nb = jupytext.read(lesson)
    first = nb.cells[0].source.lower()
    assert nb.cells[0].cell_type == "markdown" and "learn" in first
    assert "prerequisite" in first, "say what the learner should know first"
    assert re.search(r"\b\d+\s*(min|minutes)\b", first), "give an estimated time"
    assert "summary" in nb.cells[-1].source.lower()


@pytest.mark.parametrize("lesson", LESSONS, ids=[p.stem for p in LESSONS])
def test_a_lesson_checks_only_its_own_registered_exercises(lesson):
    names = set(re.findall(r"""\bcheck\(\s*["']([a-z0-9_]+)["']""", lesson.read_text()))
    registered = exercises()
    for name in names:
        assert name in registered, f"{name} is not a registered exercise"
        assert registered[name].lesson == _number(lesson), name
    own = {n for n, ex in registered.items() if ex.lesson == _number(lesson)}
    assert own <= names, f"registered but never asked: {sorted(own - names)}"


@pytest.mark.parametrize("lesson", LESSONS, ids=[p.stem for p in LESSONS])
def test_lesson_runs_as_a_script(lesson, tmp_path):
    proc = subprocess.run([sys.executable, str(lesson)], cwd=tmp_path, env=_env(tmp_path),
                          capture_output=True, text=True, timeout=TIMEOUT)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "Traceback" not in proc.stderr
    assert any((tmp_path / "figures").glob("*.png"))


@pytest.mark.parametrize("lesson", LESSONS, ids=[p.stem for p in LESSONS])
def test_lesson_executes_as_a_notebook_with_inline_figures(lesson, tmp_path, monkeypatch):
    jupytext = pytest.importorskip("jupytext")
    nbclient = pytest.importorskip("nbclient")
    for key, value in _env(tmp_path).items():
        monkeypatch.setenv(key, value)
    nb = jupytext.read(lesson)
    assert sum(c.cell_type == "markdown" for c in nb.cells) >= 3
    client = nbclient.NotebookClient(nb, timeout=TIMEOUT, kernel_name="python3",
                                     resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert images, "a lesson shows at least one figure inline"
    lost = [o["data"]["text/plain"] for o in outputs
            if "text/plain" in o.get("data", {}) and "image/png" not in o["data"]
            and str(o["data"]["text/plain"]).startswith("<Figure size")]
    assert not lost, f"figures printed as text instead of shown: {lost[:2]}"
