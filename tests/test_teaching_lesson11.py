"""Lesson 11 checker: one Gauss-Seidel master step, right and diagnosed wrong answers
(each with its own first hint, none of them the answer)."""

from auvlab.teaching import check
from auvlab.teaching.core import get_exercise, solution_code
from auvlab.teaching.lesson11 import (
    ToyController,
    ToyPlant,
    _inputs_never_set,
    _jacobi,
    _late_time,
    _plant_first,
    _reference,
    _stale,
    _trace,
)


def gs(plant, controller, t, H, y):
    u = controller.step(t, H, y)
    plant.set_inputs(u)
    plant.do_step(t, H)
    return plant.outputs(), u


def test_right_answer_passes_and_solution_text_is_right():
    assert check("gauss_seidel_step", gs).passed
    ns: dict = {}
    exec(solution_code("gauss_seidel_step"), ns)  # noqa: S102
    assert check("gauss_seidel_step", ns["gauss_seidel_step"]).passed


def test_typical_mistakes_are_diagnosed_with_distinct_hints():
    answers = {
        "jacobi": _jacobi, "plant_first": _plant_first, "wrong_time": _late_time,
        "stale_outputs": _stale, "inputs_never_set": _inputs_never_set,
        "other": lambda p, c, t, H, y: gs(p, c, t, 2 * H, y),
    }
    keys = {}
    for label, a in answers.items():
        r = check("gauss_seidel_step", a)
        assert not r.passed, label
        keys[label] = r.mistake
    assert keys == {k: k for k in answers}
    ex = get_exercise("gauss_seidel_step")
    firsts = [ex.hints_for(k)[0] for k in keys.values()]
    assert len(set(firsts)) == len(firsts)
    for text in firsts + list(ex.hints):
        assert "controller.step(t, H, y)" not in text  # no hint is the answer


def test_bad_shapes_and_exceptions_are_diagnosed():
    assert check("gauss_seidel_step", None).mistake == "not_callable"
    assert check("gauss_seidel_step", lambda *a: None).mistake == "none"
    assert check("gauss_seidel_step", lambda *a: 1.0).mistake == "pair"
    assert check("gauss_seidel_step", lambda *a: 1 / 0).mistake == "raised"
    assert check("gauss_seidel_step",
                 lambda p, c, t, H, y: ({"x": float("nan"), "x_dot": 0.0}, 0.0)
                 ).mistake == "nan"


def test_the_variants_really_differ_and_the_toy_is_a_feedthrough_system():
    rows = {f.__name__: _trace(f, 0.4, 6)[0] for f in
            (_reference, _jacobi, _plant_first, _late_time, _stale, _inputs_never_set)}
    names = list(rows)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            assert abs(rows[a] - rows[b]).max() > 1e-4, (a, b)
    p, c = ToyPlant(), ToyController()
    before = p.outputs()["x_dot"]
    p.set_inputs(1.0)
    assert p.outputs()["x_dot"] - before == 0.8  # b u, no step taken
    assert c.output() == 0.2


def test_a_step_that_never_sets_the_plant_inputs_is_named():
    """The stub's calls without plant.set_inputs(u): the plant keeps the u it started
    with, u0 = 2 z0 = 0.2, for every step, while the controller's u moves on."""
    def skipped(plant, controller, t, H, y):
        u = controller.step(t, H, y)
        plant.do_step(t, H)
        return plant.outputs(), u

    result = check("gauss_seidel_step", skipped)
    assert not result.passed and result.mistake == "inputs_never_set"
    p, c = ToyPlant(), ToyController()
    p.set_inputs(c.output())
    for k in range(3):
        skipped(p, c, 0.4 * k, 0.4, p.outputs())
        assert p.u == 0.2  # the plant's input never moved


def test_the_stub_counts_the_calls_of_the_scheme():
    from pathlib import Path

    page = (Path(__file__).resolve().parent.parent / "lessons"
            / "11_cosimulation.py").read_text(encoding="utf-8")
    assert "four calls, the last in the return" in page
    assert "three calls" not in page
    assert '.png")' not in page  # save() adds the suffix itself
