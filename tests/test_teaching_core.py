"""The exercise machinery: verdicts, tiered hints per diagnosed mistake, reveals, progress.

A throw-away exercise ("_demo" style names are not allowed, so it is called
``zz_core_demo``) is registered for these tests and removed afterwards.
"""

import json
import os

import numpy as np
import pytest

from auvlab.errors import ParameterError
from auvlab.teaching import check, core, hint, progress, reset_progress, store
from auvlab.teaching.answers import as_array, call, match_sets


@pytest.fixture()
def demo():
    @core.exercise("zz_core_demo", lesson=99, title="square a number",
                   hints=("general 1", "general 2"),
                   mistakes={"doubled": ("you doubled", "x * x, not x + x", "last one")})
    def _check(answer):
        value, bad = call(answer, "your function", 3.0)
        if bad:
            return bad
        arr, bad = as_array(value, "the square")
        if bad:
            return bad
        if float(arr) == 6.0:
            return core.wrong("f(3) = 6, expected 9.", "doubled")
        if float(arr) != 9.0:
            return core.wrong(f"f(3) = {float(arr)}, expected 9.", "other")
        return core.right("f(3) = 9.")

    core.exercises()
    yield "zz_core_demo"
    core._REGISTRY.pop("zz_core_demo", None)


def test_right_and_wrong_verdicts_record_attempts(demo):
    wrong = check(demo, lambda x: x + x)
    assert not wrong and wrong.mistake == "doubled"
    assert "Hint 1/3: you doubled" in str(wrong) and 'hint("zz_core_demo", 2)' in str(wrong)
    good = check(demo, lambda x: x * x)
    assert good and str(good).startswith("[RIGHT]")
    row = next(r for r in progress().rows if r.name == demo)
    assert row.solved and row.attempts == 2 and row.status == "solved (2 attempts)"


def test_hints_follow_the_last_mistake_and_tier_up(demo):
    assert "general 1" in hint(demo)                      # nothing diagnosed yet
    check(demo, lambda x: x + x)
    assert "Hint 2/3" in hint(demo, 2) and "x * x" in hint(demo, 2)
    last = hint(demo, 7)
    assert "last one" in last and 'reveal("zz_core_demo")' in last
    with pytest.raises(ParameterError, match="level"):
        hint(demo, 0)


def test_common_mistakes_get_their_own_hints(demo):
    assert check(demo, "not a function").mistake == "not_callable"
    assert check(demo, lambda x: 1 / 0).mistake == "raised"
    assert check(demo, lambda x: float("nan")).mistake == "nan"
    assert check(demo, lambda x: None).mistake == "none"
    assert check(demo, lambda x: "nine").mistake == "not_numeric"
    hints = {check(demo, a).hint for a in ("s", lambda x: 1 / 0, lambda x: float("nan"))}
    assert len(hints) == 3


def test_running_the_skeleton_is_not_an_attempt(demo):
    """The lesson's skeleton (raise NotImplementedError) gets a TO DO note with the
    general hints, and nothing is recorded: hint() afterwards still gives the general
    hints, not those of a mistake, and the attempt count does not move."""
    from auvlab.teaching import store

    def skeleton(x):
        raise NotImplementedError("your code here")

    def attempts() -> int:
        return int(store._load().get(demo, {}).get("attempts", 0))

    result = check(demo, skeleton)
    assert not result and result.mistake == "not_written"
    assert str(result).startswith("[TO DO] zz_core_demo:") and "general 1" in str(result)
    assert "general 1" in hint(demo) and "general 2" in hint(demo, 2)
    assert attempts() == 0 and store.last_mistake(demo) is None
    check(demo, lambda x: 1 / 0)  # a real attempt is recorded and steers the hints
    assert attempts() == 1 and "traceback" in hint(demo)


def test_a_librarys_not_implemented_error_is_an_attempt(demo):
    """Only a plain NotImplementedError of the learner's own code is the skeleton: a
    library's subclass (python-control's ControlMIMONotImplementedError for a MIMO system) or
    one raised inside a library is a real error of an attempt ("raised")."""
    import types

    class MIMONotImplementedError(NotImplementedError):
        pass

    def uses_mimo(x):
        raise MIMONotImplementedError("MIMO not supported")

    assert check(demo, uses_mimo).mistake == "raised"
    inside = types.FunctionType(compile("def f():\n    raise NotImplementedError('x')\n",
                                        "<scipy>", "exec").co_consts[0],
                                {"__name__": "scipy.fake"})
    assert check(demo, lambda x: inside()).mistake == "raised"


def test_unknown_exercise_names_the_known_ones(demo):
    with pytest.raises(ParameterError, match="zz_core_demo"):
        check("no_such_exercise", 1)


def test_progress_file_is_json_in_the_data_dir_and_survives_a_new_session(demo):
    check(demo, lambda x: x * x)
    path = store.progress_file()
    assert str(path).startswith(os.environ["AUVLAB_DATA_DIR"])
    data = json.loads(path.read_text())
    assert data["exercises"][demo]["solved"] is True
    store._MEMORY.clear()                                   # a new Python session
    assert next(r for r in progress().rows if r.name == demo).solved
    reset_progress()
    assert not next(r for r in progress().rows if r.name == demo).attempts


def test_an_unwritable_data_dir_keeps_progress_for_the_session(demo, tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    monkeypatch.setenv("AUVLAB_DATA_DIR", str(blocker / "sub"))  # a folder under a file
    assert check(demo, lambda x: x * x)
    assert next(r for r in progress().rows if r.name == demo).solved


def test_a_corrupt_progress_file_starts_afresh(demo):
    store.progress_file().parent.mkdir(parents=True, exist_ok=True)
    store.progress_file().write_text("{not json")
    assert check(demo, lambda x: x * x)
    assert json.loads(store.progress_file().read_text())["exercises"][demo]["solved"]


def test_match_sets_pairs_in_any_order():
    assert match_sets(np.array([1, 2, 3j]), np.array([3j, 1, 2])) == 0.0
    assert match_sets(np.array([1.0]), np.array([1.0, 2.0])) == float("inf")
    assert match_sets(np.array([1.1]), np.array([1.0])) == pytest.approx(0.05)


def test_a_numpy_vector_counts_as_a_tuple_of_its_items():
    from auvlab.teaching.answers import as_pair

    got, bad = as_pair(np.array([1.5, 0.2]), "(omega_n, zeta)")
    assert bad is None and got == (1.5, 0.2)
    _, bad = as_pair(np.array([1.5, 0.2, 3.0]), "(omega_n, zeta)")
    assert bad is not None and bad.mistake == "pair"
    _, bad = as_pair(3.0, "(omega_n, zeta)")
    assert bad is not None and bad.mistake == "pair"


def _square_by_library(x):
    """Stands in for the package's own implementation of a step a learner should write."""
    return x * x


@pytest.fixture()
def refusing():
    """An exercise that declares its library: counts the calls of its checker and of its
    library factory."""
    calls = {"checker": 0, "library": 0}

    def library():
        calls["library"] += 1
        return (_square_by_library,)

    @core.exercise("zz_core_refusing", lesson=99, title="square a number by hand",
                   hints=("general",), library=library, writes="the square of x")
    def _check(answer, **context):
        calls["checker"] += 1
        calls["context"] = context
        value, bad = call(answer, "your function", 3.0)
        if bad:
            return bad
        return core.right("f(3) = 9.") if value == 9.0 else core.wrong("no", "other")

    core.exercises()
    yield "zz_core_refusing", calls
    core._REGISTRY.pop("zz_core_refusing", None)


def test_a_declared_library_is_refused_before_the_checker_runs(refusing):
    from auvlab.teaching.answers import library_hints

    name, calls = refusing
    assert calls["library"] == 0                  # the factory runs at check time only
    tiers = library_hints("the square of x")
    for answer in (_square_by_library, lambda x: _square_by_library(x)):
        r = check(name, answer)
        assert not r.passed and r.mistake == "library", str(r)
        assert "zz_core_refusing" in r.message and "_square_by_library" in r.message
        assert r.hint == tiers[0] and r.levels == len(tiers) == 2
    assert calls["checker"] == 0 and calls["library"] == 2
    assert tiers[1] in hint(name, 2)
    assert core.get_exercise(name).mistakes["library"] == tiers
    r = check(name, lambda x: x * x, extra=1)     # written by hand: the checker decides
    assert r.passed and calls["checker"] == 1 and calls["context"] == {"extra": 1}


def test_library_and_writes_come_together_and_library_hints_have_one_source():
    def checker(answer):
        return core.right("ok")

    lib = lambda: (_square_by_library,)  # noqa: E731
    bad = [dict(library=lib), dict(writes="the square"),
           dict(library=lib, writes="the square", mistakes={"library": ("mine",)})]
    for kwargs in bad:
        with pytest.raises(ValueError, match="zz_core_half"):
            core.exercise("zz_core_half", lesson=99, title="t", hints=("h",), **kwargs)(checker)
        assert "zz_core_half" not in core._REGISTRY


def test_a_refusing_exercise_still_detects_double_registration(refusing):
    name, _ = refusing
    ex = core.get_exercise(name)
    assert ex.checker.__qualname__.endswith("refusing.<locals>._check")

    def other(answer):
        return core.right("ok")

    with pytest.raises(ValueError, match="registered twice"):
        core.exercise(name, lesson=99, title="t", hints=("h",),
                      library=lambda: (), writes="w")(other)


_REFUSING_EXERCISES = {
    "spline_tangents", "segment_coefficients",                       # lesson 1
    "path_fitness", "roulette_probabilities",                        # lesson 2
    "trim_thrust", "pitch_mode",                                     # lesson 3
    "guidance_model_matrices", "guidance_poles", "mpc_feedback_gain",
    "closed_loop_time_constants",                                    # lesson 4
    "mpc_prediction_matrices", "mpc_weights", "mpc_first_move",      # lesson 5
}


def test_every_exercise_with_a_library_refuses_its_first_library_object():
    """The registry says, per exercise, what it refuses; the first object of each is
    refused. (Progress goes to the temporary store of tests/conftest.py.)"""
    declared = {n: ex for n, ex in core.exercises().items() if ex.library is not None}
    assert set(declared) >= _REFUSING_EXERCISES
    for name, ex in declared.items():
        objects = ex.library()
        assert len(objects) >= 1, name
        r = check(name, objects[0])
        assert not r.passed and r.mistake == "library", f"{name}: {r}"
        assert r.hint == ex.mistakes["library"][0]
    assert str(store.progress_file()).startswith(os.environ["AUVLAB_DATA_DIR"])
