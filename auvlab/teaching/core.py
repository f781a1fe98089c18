"""Exercises that check themselves: the registry, verdicts, tiered hints and reveals.

An exercise is a checker function registered with [`exercise()`][auvlab.teaching.core.exercise].
The checker receives the learner's answer (usually a function the learner wrote, so that
it can be tried on cases the learner never saw), compares it with an *independent*
computation and returns [`right()`][auvlab.teaching.core.right] or
[`wrong()`][auvlab.teaching.core.wrong] with the key of the mistake it diagnosed. Each
mistake key has its own tiered hints: level 1 names the idea behind the mistake, the
last level is close to a recipe, and none of them is the answer.

An exercise that asks the learner to *write* a step the package already implements
declares that implementation with ``library=`` (a function returning the library objects,
called at check time so that expensive imports stay lazy) and ``writes=`` (what the
learner writes): an answer that is, or calls, one of them is refused as the mistake
``"library"`` before the checker runs.

Learners use four functions (re-exported by [`auvlab.teaching`][auvlab.teaching]):
``check(name, answer)``, ``hint(name, level)``, ``reveal(name)`` and ``progress()``.
A checker never raises on a bad answer: a wrong shape, a NaN, a function that raises all
come back as a diagnosed mistake.
"""

from __future__ import annotations

import functools
import importlib
import pkgutil
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

from auvlab.errors import ParameterError
from auvlab.teaching import store as _store

#: The "mistake" of an answer that is still the lesson's skeleton (it raises
#: NotImplementedError): not an attempt, so nothing is recorded and hint() keeps giving
#: the exercise's general hints.
NOT_WRITTEN = "not_written"

COMMON_MISTAKES: dict[str, tuple[str, ...]] = {
    "none": ("Your answer is None: the function (or cell) must *return* its result, "
             "not print it.",),
    "not_callable": ("Pass the function itself (its name, without parentheses), so the "
                     "checker can call it on its own test cases.",),
    "raised": ("Your code raised an exception on one of the checker's cases. Call it "
               "yourself with the arguments shown and read the traceback.",
               "The checker also tries cases you did not see in the lesson (other sizes, "
               "signs and operating points): make the code general, not tied to the "
               "lesson's numbers."),
    "not_numeric": ("Return numbers (a float or a numpy array), not text or a list of "
                    "mixed types.",),
    "shape": ("The answer has the wrong shape or the wrong number of values. Count what "
              "the exercise asks for (how many poles, time constants, rows and columns) "
              "and write down the size of every block before you build it.",
              "np.shape(x) on each intermediate result shows where the size goes wrong."),
    "nan": ("The result holds NaN or inf: a division by zero or a log/sqrt of a "
            "negative number somewhere. Check the operating point where it happens.",),
    "pair": ("Return exactly the values asked for, as a tuple in the stated order.",),
}
"""Mistakes that any checker may diagnose, with their tiered hints."""


@dataclass(frozen=True)
class Outcome:
    """What a checker concluded: right, or wrong with the key of the mistake."""

    passed: bool
    message: str
    mistake: str | None = None


def right(message: str) -> Outcome:
    """The answer is right; ``message`` says what was verified."""
    return Outcome(True, message)


def wrong(message: str, mistake: str) -> Outcome:
    """The answer is wrong; ``mistake`` keys the hints that teach the idea behind it."""
    return Outcome(False, message, mistake)


class Note(str):
    """Text that shows as itself in a notebook cell (no quotes, real line breaks)."""

    def __repr__(self) -> str:
        return str(self)


@dataclass(frozen=True)
class Exercise:
    """One exercise of a lesson.

    Attributes:
        name: unique id used by check/hint/reveal, e.g. ``"mpc_qp"``.
        lesson: number of the lesson that asks it.
        title: one line a learner recognises.
        checker: ``checker(answer, **context) -> Outcome``.
        hints: general tiered hints, given before any wrong answer was diagnosed.
        mistakes: tiered hints per mistake key the checker can return.
        library: ``library() -> objects``, the package's own implementation of the step
            the learner writes, refused as the mistake ``"library"`` (None when the
            exercise refuses nothing).
    """

    name: str
    lesson: int
    title: str
    checker: Callable[..., Outcome]
    hints: tuple[str, ...]
    mistakes: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    library: Callable[[], Sequence[Any]] | None = None

    def hints_for(self, mistake: str | None) -> tuple[str, ...]:
        """The tiered hints that follow a diagnosed mistake (general ones if none, or for
        an answer not written yet)."""
        if mistake is None or mistake == NOT_WRITTEN:
            return self.hints
        if mistake in self.mistakes:
            return self.mistakes[mistake]
        return COMMON_MISTAKES.get(mistake, self.hints)


@dataclass(frozen=True)
class CheckResult:
    """The verdict shown to the learner.

    Attributes:
        exercise: the exercise's name.
        passed: True when the answer is right.
        message: what was checked and, when wrong, what is off.
        mistake: key of the diagnosed mistake (None when right).
        hint: the first hint for that mistake ("" when right).
        levels: how many hint levels exist for it.
    """

    exercise: str
    passed: bool
    message: str
    mistake: str | None = None
    hint: str = ""
    levels: int = 0

    def __bool__(self) -> bool:
        return self.passed

    def __str__(self) -> str:
        if self.passed:
            return f"[RIGHT] {self.exercise}: {self.message}"
        tag = "[TO DO]" if self.mistake == NOT_WRITTEN else "[NOT YET]"
        text = f"{tag} {self.exercise}: {self.message}\n  Hint 1/{self.levels}: {self.hint}"
        if self.levels > 1:
            text += f'\n  More: hint("{self.exercise}", 2)'
        return text

    __repr__ = __str__


_REGISTRY: dict[str, Exercise] = {}
_LOADED = False
_NAME = re.compile(r"^[a-z][a-z0-9_]*$")


def exercise(name: str, lesson: int, title: str, hints: tuple[str, ...],
             mistakes: Mapping[str, tuple[str, ...]] | None = None, *,
             library: Callable[[], Sequence[Any]] | None = None,
             writes: str | None = None,
             ) -> Callable[[Callable[..., Outcome]], Callable[..., Outcome]]:
    """Register the decorated checker as exercise ``name`` of lesson ``lesson``.

    Every mistake key the checker can return must have hints here or in
    [`COMMON_MISTAKES`][auvlab.teaching.core.COMMON_MISTAKES]; its solution is the text
    file ``solutions/<name>.txt`` of this package (Python source, kept as text so
    that it is not an importable module).

    With ``library`` (a function returning the package's own implementation of the step,
    called at every check so that its imports stay lazy) and ``writes`` (what the learner
    writes, e.g. ``"the gain K"``), the registered checker first refuses an answer that
    is, or calls, one of those objects
    ([`library_mistake()`][auvlab.teaching.answers.library_mistake]), and the mistake
    ``"library"`` gets the hints of
    [`library_hints(writes)`][auvlab.teaching.answers.library_hints]. Give both or
    neither, and leave ``"library"`` out of ``mistakes``.
    """
    if not _NAME.match(name):
        raise ValueError(f"exercise name {name!r} must be lower_snake_case")
    if not hints:
        raise ValueError(f"exercise {name!r} needs at least one general hint")
    if (library is None) != (writes is None):
        raise ValueError(f"exercise {name!r}: give both library= and writes=, or neither")
    tiers = dict(mistakes or {})
    if library is not None:
        if "library" in tiers:
            raise ValueError(f"exercise {name!r}: the hints of mistake 'library' come from "
                             "writes=, not from mistakes")
        from auvlab.teaching.answers import library_hints  # answers imports this module

        assert writes is not None
        tiers = {"library": library_hints(writes), **tiers}

    def register(checker: Callable[..., Outcome]) -> Callable[..., Outcome]:
        if name in _REGISTRY and _REGISTRY[name].checker.__qualname__ != checker.__qualname__:
            raise ValueError(f"exercise {name!r} is registered twice")
        run = checker if library is None else _refusing(name, library, checker)
        _REGISTRY[name] = Exercise(name, lesson, title, run, tuple(hints), tiers, library)
        return run

    return register


def _refusing(name: str, library: Callable[[], Sequence[Any]],
              checker: Callable[..., Outcome]) -> Callable[..., Outcome]:
    """``checker`` preceded by the refusal of the objects ``library()`` returns."""
    from auvlab.teaching.answers import library_mistake  # answers imports this module

    @functools.wraps(checker)
    def run(answer: Any, **context: Any) -> Outcome:
        refused = library_mistake(answer, name, *library())
        if refused is not None:
            return refused
        return checker(answer, **context)

    return run


def _load_all() -> None:
    """Import every ``auvlab.teaching.lessonNN`` module so that its exercises register."""
    global _LOADED
    if _LOADED:
        return
    import auvlab.teaching as pkg

    for info in sorted(pkgutil.iter_modules(pkg.__path__), key=lambda m: m.name):
        if re.fullmatch(r"lesson\d\d", info.name):
            importlib.import_module(f"auvlab.teaching.{info.name}")
    _LOADED = True


def exercises() -> dict[str, Exercise]:
    """Every registered exercise, in lesson order."""
    _load_all()
    return dict(sorted(_REGISTRY.items(), key=lambda kv: (kv[1].lesson, kv[0])))


def get_exercise(name: str) -> Exercise:
    """The exercise called ``name``; a ParameterError lists the known names otherwise."""
    known = exercises()
    if name not in known:
        raise ParameterError("exercise", name, "one of " + ", ".join(known))
    return known[name]


def check(name: str, answer: Any, **context: Any) -> CheckResult:
    """Check ``answer`` for exercise ``name`` and record the attempt in your progress."""
    ex = get_exercise(name)
    try:
        outcome = ex.checker(answer, **context)
    except Exception as exc:  # a checker bug must not look like the learner's mistake
        raise RuntimeError(f"the checker of {name!r} failed: {exc}") from exc
    if outcome.mistake != NOT_WRITTEN:  # running the skeleton is not an attempt
        _store.record_attempt(name, outcome.passed, outcome.mistake)
    if outcome.passed:
        return CheckResult(name, True, outcome.message)
    tiers = ex.hints_for(outcome.mistake)
    return CheckResult(name, False, outcome.message, outcome.mistake, tiers[0], len(tiers))


def hint(name: str, level: int = 1) -> Note:
    """Hint number ``level`` (1 = gentlest) for your last mistake on exercise ``name``.

    Before any wrong answer was checked, the exercise's general hints are given.
    """
    ex = get_exercise(name)
    if not isinstance(level, int) or level < 1:
        raise ParameterError("level", level, "an integer >= 1")
    mistake = _store.last_mistake(name)
    tiers = ex.hints_for(mistake)
    shown = min(level, len(tiers))
    text = f"Hint {shown}/{len(tiers)} for {name}: {tiers[shown - 1]}"
    if level > len(tiers):
        text += f'\n(That is the last hint. reveal("{name}") shows a worked solution.)'
    elif shown < len(tiers):
        text += f'\nMore: hint("{name}", {shown + 1})'
    return Note(text)


def solution_code(name: str) -> str:
    """The worked solution of exercise ``name`` as Python source (does not record a reveal)."""
    get_exercise(name)
    path = resources.files("auvlab.teaching").joinpath("solutions", f"{name}.txt")
    return path.read_text(encoding="utf-8")


def reveal(name: str) -> Note:
    """Show a worked solution of exercise ``name``; your progress records the reveal."""
    code = solution_code(name)
    _store.record_reveal(name)
    return Note(f"# A solution of {name!r} (progress() now lists it as revealed).\n"
                f"# Try hint({name!r}, 2) and hint({name!r}, 3) first next time.\n\n{code}")
