"""Lesson 09 checkers: model-description start values and a hand-driven FMU2Slave run,
right and diagnosed wrong answers. Builds the closed-loop FMU once (a few seconds)."""

import shutil

import fmpy
import numpy as np
import pytest
from exercise_helpers import mistake_keys
from fmpy.fmi2 import FMU2Slave

from auvlab.teaching import check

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


def _run(path, start, names, t_end, extra_steps=0, skip_types=(), set_start=True):
    md = fmpy.read_model_description(path)
    by = {v.name: v for v in md.modelVariables}
    folder = fmpy.extract(path)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=folder,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="t")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    for name, value in (start.items() if set_start else ()):
        v = by[name]
        if v.type in skip_types:
            continue
        setter = {"Real": fmu.setReal, "Integer": fmu.setInteger,
                  "Boolean": fmu.setBoolean}[v.type]
        setter([v.valueReference], [value])
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    T = start["run.guidance_period"]
    for k in range(int(round(t_end / T)) + extra_steps):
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
