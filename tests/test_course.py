"""The course as a whole: every exercise has a worked solution that its checker marks
RIGHT, hints for every mistake it can diagnose, and no lesson shows an answer."""

import re
from pathlib import Path

import pytest
from exercise_helpers import solution_namespace

from auvlab.teaching import check, exercises
from auvlab.teaching.core import COMMON_MISTAKES

LESSONS = sorted((Path(__file__).resolve().parent.parent / "lessons").glob("[0-9][0-9]_*.py"))
EXERCISES = exercises()


@pytest.mark.parametrize("name", list(EXERCISES))
def test_the_worked_solution_is_right(name):
    namespace = solution_namespace(name)
    answer, kwargs = namespace[name], namespace.get("check_kwargs", {})
    result = check(name, answer, **kwargs)
    assert result.passed, str(result)


@pytest.mark.parametrize("name", list(EXERCISES))
def test_every_mistake_has_tiered_hints(name):
    ex = EXERCISES[name]
    assert ex.hints and all(h.strip() for h in ex.hints)
    for key, tiers in ex.mistakes.items():
        assert tiers and all(t.strip() for t in tiers), key
        assert key not in COMMON_MISTAKES, f"{key} shadows a common mistake"


@pytest.mark.parametrize("lesson", LESSONS, ids=[p.stem for p in LESSONS])
def test_no_lesson_reveals_or_imports_an_answer(lesson):
    code = "\n".join(line for line in lesson.read_text().splitlines()
                     if not line.lstrip().startswith("#"))
    assert not re.search(r"\breveal\s*\(", code), "a lesson must not call reveal()"
    assert "solution" not in code.lower() or "solution_code" not in code
    assert "auvlab.exercises" not in code, "use auvlab.teaching"
