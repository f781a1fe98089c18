"""Lesson 09 checkers: model-description start values and a hand-driven FMU2Slave run,
right and diagnosed wrong answers. Builds the closed-loop FMU once (a few seconds)."""

import shutil

import fmpy
import numpy as np
import pytest
from exercise_helpers import mistake_keys
from fmpy.fmi2 import FMU2Slave

from auvlab.teaching import check
from auvlab.teaching.core import get_exercise

pytestmark = pytest.mark.filterwarnings("ignore")


@pytest.fixture(scope="module")
def fmu_path(tmp_path_factory):
    from auvlab.fmu.build import build_fmu
    from auvlab.fmu.closed_loop import closed_loop_spec

    return str(build_fmu(closed_loop_spec(), tmp_path_factory.mktemp("fmu")))


def _defaults(path, boolean=lambda s: s == "true", integer=int, types=("Real", "Integer",
              "Boolean"), causality=("parameter",), raw=False):
    conv = {"Real": float, "Integer": integer, "Boolean": boolean}
    md = fmpy.read_model_description(path)
    return {v.name: (v.start if raw else conv[v.type](v.start)) for v in md.modelVariables
            if v.causality in causality and v.type in types}


def test_parameter_defaults_right_and_wrong(fmu_path):
    assert check("parameter_defaults", _defaults, fmu_path=fmu_path)
    keys = mistake_keys("parameter_defaults", {
        "strings": lambda p: _defaults(p, raw=True),
        "bool(text)": lambda p: _defaults(p, boolean=bool),
        "ints as floats": lambda p: _defaults(p, integer=float),
        "reals only": lambda p: _defaults(p, types=("Real",)),
        "outputs too": lambda p: _defaults(p) | {"y_e": 0.0},
    }, fmu_path=fmu_path)
    assert keys == {"strings": "text_values", "bool(text)": "bool_text",
                    "ints as floats": "integer_type", "reals only": "missing_types",
                    "outputs too": "not_parameters"}


def _run(path, start, names, t_end, extra_steps=0, skip_types=(), set_start=True, step=None,
         truncate=False, setter_for=None, set_late=False):
    md = fmpy.read_model_description(path)
    by = {v.name: v for v in md.modelVariables}
    folder = fmpy.extract(path)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=folder,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="t")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    if set_late:
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
    for name, value in (start.items() if set_start else ()):
        v = by[name]
        if v.type in skip_types:
            continue
        setters = {"Real": fmu.setReal, "Integer": fmu.setInteger, "Boolean": fmu.setBoolean}
        setters[setter_for(v.type) if setter_for else v.type]([v.valueReference], [value])
    if not set_late:
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
    T = step or start["run.guidance_period"]
    n = int(t_end / T) if truncate else int(round(t_end / T))
    for k in range(n + extra_steps):
        fmu.doStep(k * T, T)
    out = np.array(fmu.getReal([by[n].valueReference for n in names]))
    fmu.terminate()
    fmu.freeInstance()
    shutil.rmtree(folder, ignore_errors=True)
    return out


def test_fmu_outputs_right_and_wrong(fmu_path):
    assert check("fmu_outputs", _run, fmu_path=fmu_path)
    keys = mistake_keys("fmu_outputs", {
        "no start values": lambda *a: _run(*a, set_start=False),
        "reals only": lambda *a: _run(*a, skip_types=("Integer", "Boolean")),
        "one short": lambda *a: _run(*a, extra_steps=-1),
        "one long": lambda *a: _run(*a, extra_steps=1),
        "wrong shape": lambda *a: _run(*a)[:2],
    }, fmu_path=fmu_path)
    assert keys == {"no start values": "start_ignored", "reals only": "types_skipped",
                    "one short": "one_step_short", "one long": "one_step_long",
                    "wrong shape": "shape"}


def test_any_steps_that_land_on_t_end_are_right(fmu_path):
    """The FMU samples its guidance on its own clock (closed_loop.c, model_advance): a
    single doStep(0, t_end) and steps of 0.01 s give the reference's outputs as steps of
    T do, so the page and the hints must not call T a requirement."""
    def single(path, start, names, t_end):
        return _run(path, start, names, t_end, step=t_end)

    assert check("fmu_outputs", single, fmu_path=fmu_path).passed
    assert check("fmu_outputs", lambda *a: _run(*a, step=0.01), fmu_path=fmu_path).passed
    ex = get_exercise("fmu_outputs")
    for text in (*ex.hints, *ex.mistakes["mismatch"]):
        assert "must be the guidance period" not in text


def test_int_truncation_of_the_step_count_is_one_step_short(fmu_path):
    """int(t_end / T) is one step short where t_end / T falls just below a whole number:
    2.3 / 0.1 = 22.999999999999996 -> 22 steps, the reference's values at 2.2 s."""
    assert int(2.3 / 0.1) == 22
    result = check("fmu_outputs", lambda *a: _run(*a, truncate=True), fmu_path=fmu_path)
    assert not result.passed and result.mistake == "one_step_short"
    assert "t = 2.3 s" in result.message and "t = 2.2 s" in result.message


def test_a_setter_of_the_wrong_type_is_the_types_mistake(fmu_path):
    """setReal on every parameter: the FMU refuses the first Integer value reference
    (an FMI error, not a generic exception), and the message names that variable."""
    result = check("fmu_outputs", lambda *a: _run(*a, setter_for=lambda kind: "Real"),
                   fmu_path=fmu_path)
    assert not result.passed and result.mistake == "types_skipped"
    assert "setReal" in result.message and "an Integer variable" in result.message
    booleans_as_integers = check(
        "fmu_outputs", lambda *a: _run(*a, setter_for=lambda kind: "Integer"
                                       if kind == "Boolean" else kind), fmu_path=fmu_path)
    assert booleans_as_integers.mistake == "types_skipped"
    assert "a Boolean variable" in booleans_as_integers.message


def test_parameters_set_after_initialisation_are_start_ignored(fmu_path):
    result = check("fmu_outputs", lambda *a: _run(*a, set_late=True), fmu_path=fmu_path)
    assert not result.passed and result.mistake == "start_ignored"
    assert "no longer takes parameters" in result.message


def test_an_exception_of_the_learner_stays_raised(fmu_path):
    def broken(path, start, names, t_end):
        return [start[n] for n in names]  # KeyError: outputs are not start values

    assert check("fmu_outputs", broken, fmu_path=fmu_path).mistake == "raised"
