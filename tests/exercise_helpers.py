"""Helpers the exercise tests share: run a worked solution, and check that wrong answers
are each diagnosed with a mistake of their own and a hint of their own."""

from auvlab.teaching import check
from auvlab.teaching.core import get_exercise, solution_code


def solution_namespace(name):
    """The namespace a worked solution defines (it must define ``name``)."""
    namespace = {"__name__": f"solution_{name}"}
    exec(compile(solution_code(name), f"<solution {name}>", "exec"), namespace)
    assert name in namespace, f"the solution of {name} must define {name}"
    return namespace


def solution(name):
    """The answer object of exercise ``name``'s worked solution."""
    return solution_namespace(name)[name]


def distinct_results(name, results):
    """Every result is wrong, with its own mistake key and its own first hint."""
    keys = [r.mistake for r in results]
    assert all(not r.passed for r in results)
    assert len(set(keys)) == len(keys), keys
    hints = [get_exercise(name).hints_for(k)[0] for k in keys]
    assert len(set(hints)) == len(hints)


def mistake_keys(name, answers, **kw):
    """Check each labelled wrong answer; they must be diagnosed apart. Returns label -> key."""
    results = {label: check(name, a, **kw) for label, a in answers.items()}
    for label, r in results.items():
        assert not r.passed, label
    distinct_results(name, list(results.values()))
    return {label: r.mistake for label, r in results.items()}


def expected_mistakes(name, answers):
    """Each answer, labelled by the mistake it makes, is diagnosed as exactly that mistake,
    with hints that differ. Returns mistake -> first hint."""
    hints = {}
    for key, answer in answers.items():
        result = check(name, answer)
        assert not result.passed, key
        assert result.mistake == key, (key, str(result))
        hints[key] = result.hint
    assert len(set(hints.values())) == len(hints)
    return hints
