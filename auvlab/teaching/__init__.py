"""The course's exercises: check an answer, ask for a hint, reveal a solution, see progress.

>>> from auvlab.teaching import check, hint, reveal, progress
>>> print(check("spline_tangents", my_tangents))   # doctest: +SKIP
[NOT YET] spline_tangents: ...
  Hint 1/3: ...
>>> hint("spline_tangents", 2)                      # doctest: +SKIP

Each lesson's exercises live in ``auvlab.teaching.lessonNN``; worked solutions are text
files shown only by [`reveal()`][auvlab.teaching.core.reveal], which your progress
records. Progress is kept in a small file in your data directory
([`auvlab.teaching.store`][auvlab.teaching.store]).
"""

from auvlab.teaching.core import (
    CheckResult,
    Exercise,
    check,
    exercises,
    hint,
    reveal,
)
from auvlab.teaching.store import progress, reset_progress

__all__ = ["CheckResult", "Exercise", "check", "exercises", "hint", "progress", "reset_progress",
           "reveal"]
