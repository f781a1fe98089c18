"""Lesson 09 exercises: drive the closed-loop FMU through fmpy by hand.

* ``parameter_defaults(fmu_path)`` -- every parameter of the FMU with its start value as
  a Python value of its FMI type (float, int, bool); checked against the
  ``modelDescription.xml`` read here with ``zipfile`` and ``xml.etree`` (not fmpy).
* ``fmu_outputs(fmu_path, start_values, names, t_end)`` -- instantiate
  ``fmpy.fmi2.FMU2Slave``, set start values by type, initialise, step to ``t_end`` (any
  steps that land on it; the guidance period is the natural one) and read outputs;
  checked against the Python reference ``auvlab.model.loop.simulate`` of the same
  scenario at the same time. A setter the FMU refuses (a value reference of another type,
  a parameter after initialisation) is traced back to its variable and named.

Both checkers need a built closed-loop FMU: pass ``fmu_path=...`` to ``check`` (the
lesson does), otherwise one is built once per process into a temporary folder.
"""

from __future__ import annotations

import functools
import tempfile
import traceback
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from auvlab.model.loop import simulate
from auvlab.settings.scenario import Scenario
from auvlab.studies.experiments import paper_scenario
from auvlab.teaching.answers import as_array, call
from auvlab.teaching.core import Outcome, exercise, right, wrong


@functools.lru_cache(maxsize=1)
def _built_fmu() -> str:
    from auvlab.fmu.build import build_fmu
    from auvlab.fmu.closed_loop import closed_loop_spec

    folder = Path(tempfile.mkdtemp(prefix="auvlab_lesson09_"))
    return str(build_fmu(closed_loop_spec(), folder))


def _fmu(fmu_path: Any) -> str:
    return str(fmu_path) if fmu_path is not None else _built_fmu()


def _xml_parameters(fmu_path: str) -> dict[str, Any]:
    """Parameters and typed start values straight from the XML in the zip."""
    with zipfile.ZipFile(fmu_path) as zf:
        root = ET.fromstring(zf.read("modelDescription.xml"))
    converters: tuple[tuple[str, Callable[[str], float | int | bool]], ...] = (
        ("Real", float), ("Integer", int),
        ("Boolean", lambda s: s.strip().lower() in ("true", "1")))
    out: dict[str, Any] = {}
    for sv in root.iter("ScalarVariable"):
        if sv.get("causality") != "parameter":
            continue
        for kind, convert in converters:
            el = sv.find(kind)
            if el is not None:
                out[sv.get("name", "")] = convert(el.get("start", ""))
    return out


@exercise(
    "parameter_defaults", lesson=9,
    title="Every FMU parameter with its typed start value, from the model description",
    hints=(
        "fmpy.read_model_description(path).modelVariables lists every variable with its "
        "name, causality, type ('Real', 'Integer', 'Boolean') and start value.",
        "Keep only causality == 'parameter'. The start attribute comes from XML: it is "
        "text, so convert it according to the variable's type.",
        "float(s) for Real, int(s) for Integer; for Boolean compare the text with 'true' "
        "-- bool('false') is True in Python.",
    ),
    mistakes={
        "text_values": (
            "Your values are strings: the model description is XML, and fmpy hands the start "
            "attribute over as text. An FMU setter needs numbers.",
            "Convert each start value by the variable's type (v.type).",
        ),
        "bool_text": (
            "Your Boolean parameters are all True: bool('false') is True, because any "
            "non-empty string is truthy.",
            "A Boolean start value is the text 'true' or 'false': compare it with 'true'.",
        ),
        "integer_type": (
            "Integer parameters (counts and switches such as guidance.law, guidance.mpc.Np) came "
            "back as floats: FMI Integer variables are set with setInteger, which wants ints.",
            "Use int(...) for variables whose type is 'Integer'.",
        ),
        "missing_types": (
            "Some parameters are missing: the FMU has Integer and Boolean parameters too, "
            "not only Real ones.",
            "Go through every model variable with causality 'parameter', whatever its type.",
        ),
        "not_parameters": (
            "Your dictionary has variables that are not parameters (outputs have no start "
            "value you could set).",
            "Filter on v.causality == 'parameter'.",
        ),
        "wrong_values": (
            "Some start values differ from the model description: compare one by hand with "
            "the <ScalarVariable> element in modelDescription.xml.",
        ),
    },
)
def _check_defaults(answer: Any, fmu_path: Any = None) -> Outcome:
    path = _fmu(fmu_path)
    out, bad = call(answer, "parameter_defaults", path)
    if bad:
        return bad
    if out is None:
        return wrong("parameter_defaults returned None.", "none")
    if not isinstance(out, dict):
        return wrong(f"expected a dict name -> value, got {type(out).__name__}.",
                     "not_numeric")
    want = _xml_parameters(path)
    extra = set(out) - set(want)
    if extra:
        return wrong(f"{len(extra)} entries are not parameters, e.g. {sorted(extra)[0]!r}.",
                     "not_parameters")
    missing = set(want) - set(out)
    if missing:
        return wrong(f"{len(missing)} of {len(want)} parameters are missing, e.g. "
                     f"{sorted(missing)[0]!r}.", "missing_types")
    if any(isinstance(v, str) for v in out.values()):
        return wrong("the values are text, e.g. "
                     f"{next(k for k, v in out.items() if isinstance(v, str))!r}.",
                     "text_values")
    for name, value in want.items():
        got = out[name]
        if isinstance(value, bool):
            if bool(got) != value:
                return wrong(f"{name} = {got!r}, the model description says "
                             f"{str(value).lower()}.", "bool_text")
        elif isinstance(value, int):
            if isinstance(got, float) or not isinstance(got, int | np.integer):
                return wrong(f"{name} = {got!r} ({type(got).__name__}), an Integer "
                             f"variable.", "integer_type")
            if got != value:
                return wrong(f"{name} = {got!r}, expected {value}.", "wrong_values")
        elif not (isinstance(got, float | int | np.floating) and float(got) == value):
            return wrong(f"{name} = {got!r}, expected {value!r}.", "wrong_values")
    return right(f"all {len(want)} parameters with start values of the right type.")


#: The checker's runs: (scenario, output names, t_end in s). 2.3 s is 23 guidance periods,
#: but 2.3 / 0.1 = 22.999999999999996 in floating point: int() of it is one step short.
def _cases() -> list[tuple[Scenario, tuple[str, ...], float]]:
    los = paper_scenario("still_los1").with_changes(run={"duration": 4.0, "u_rd": 0.9})
    mpc = paper_scenario("wave_mpc").with_changes(run={"duration": 3.0, "u_rd": 1.2})
    return [(los, ("y_e", "z_e", "psi", "u_r"), 3.0),
            (mpc, ("x_e", "y_e", "theta", "sigma"), 2.3)]


def _xml_variables(fmu_path: str) -> dict[int, tuple[str, str, str]]:
    """valueReference -> (name, type, causality) of every variable, from the XML."""
    with zipfile.ZipFile(fmu_path) as zf:
        root = ET.fromstring(zf.read("modelDescription.xml"))
    out: dict[int, tuple[str, str, str]] = {}
    for sv in root.iter("ScalarVariable"):
        kind = next((k for k in ("Real", "Integer", "Boolean", "String")
                     if sv.find(k) is not None), "")
        out[int(sv.get("valueReference", "-1"))] = (sv.get("name", ""), kind,
                                                    sv.get("causality", "local"))
    return out


#: fmpy's FMU2Slave setters and the FMI type each one sets.
_SETTERS = {"setReal": "Real", "setInteger": "Integer", "setBoolean": "Boolean"}


def _refused_setter(exc: BaseException, fmu_path: str, where: str) -> Outcome | None:
    """A diagnosis when ``exc`` came out of one of fmpy's setters: a value reference of
    another type (the types mistake), or a parameter the FMU refused to set although the
    type was right (set after initialisation). None for any other exception."""
    frames = [frame for frame, _ in traceback.walk_tb(exc.__traceback__)]
    for frame in reversed(frames):  # the innermost setter call
        kind = _SETTERS.get(frame.f_code.co_name)
        if kind is None or not str(frame.f_globals.get("__name__", "")).startswith("fmpy"):
            continue
        try:
            refs = [int(r) for r in frame.f_locals.get("vr", ())]
        except (TypeError, ValueError):
            return None
        variables = _xml_variables(fmu_path)
        known = [variables[r] for r in refs if r in variables]
        other = next((v for v in known if v[1] != kind), None)
        if other is not None:
            article = "an" if other[1][:1] in "AEIOU" else "a"
            return wrong(f"{where}: {frame.f_code.co_name} was given the value reference of "
                         f"{other[0]!r}, {article} {other[1]} variable, and failed "
                         f"({type(exc).__name__}).", "types_skipped")
        from fmpy.fmi1 import FMICallException

        param = next((v for v in known if v[2] == "parameter"), None)
        if isinstance(exc, FMICallException) and param is not None:
            return wrong(f"{where}: the FMU refused {frame.f_code.co_name} for the {kind} "
                         f"parameter {param[0]!r}: the right setter at a moment when the FMU "
                         "no longer takes parameters.", "start_ignored")
        return None
    return None


def _fmpy_run(path: str, start: dict[str, Any], names: tuple[str, ...], t_end: float,
              T: float) -> np.ndarray:
    """fmpy.simulate_fmu's result at t_end (used to name a wrong answer)."""
    import fmpy

    res = fmpy.simulate_fmu(path, start_time=0.0, stop_time=t_end, output_interval=T,
                            output=list(names), start_values=start)
    i = int(np.argmin(np.abs(np.asarray(res["time"]) - t_end)))
    return np.array([float(res[n][i]) for n in names])


@exercise(
    "fmu_outputs", lesson=9,
    title="Set start values, initialise, step the FMU with fmpy's FMU2Slave, read outputs",
    hints=(
        "The FMI 2.0 co-simulation sequence: instantiate, setupExperiment, set the "
        "parameters, enterInitializationMode, exitInitializationMode, doStep ... doStep, "
        "get the outputs, terminate, freeInstance.",
        "fmpy.extract(path) unzips the FMU; FMU2Slave needs the guid, the unzip folder and "
        "the co-simulation modelIdentifier from read_model_description. Every value is "
        "addressed by its valueReference; the setter depends on the variable's type.",
        "Step from t = 0 until the communication point reaches t_end; the natural step "
        "is the guidance period T (the parameter 'run.guidance_period'), i.e. "
        "round(t_end / T) calls of doStep(current_time, T); then getReal.",
    ),
    mistakes={
        "start_ignored": (
            "Your FMU ran its built-in defaults, not the scenario you were given: the start "
            "values were never set (or set after initialisation had ended).",
            "Parameters are set after instantiate() and before exitInitializationMode().",
        ),
        "types_skipped": (
            "Each FMI type has its own setter, and the Integer and Boolean parameters (the "
            "guidance law, horizons, switches) need theirs: setReal on them is refused by "
            "the FMU, and left out they keep their defaults.",
            "Use setInteger for 'Integer' and setBoolean for 'Boolean' variables, each "
            "with its own valueReference.",
        ),
        "one_step_short": (
            "Your values are those one guidance period before t_end: one doStep is missing.",
            "Count the steps: t_end / T is computed in binary floating point, where "
            "2.3 / 0.1 is 22.999999999999996, and int() cuts that down to 22. Round to the "
            "nearest whole number of steps, or step until the time reaches t_end within a "
            "tolerance.",
        ),
        "one_step_long": (
            "Your values are those one guidance period after t_end: one doStep too many.",
            "Stop when the communication point reaches t_end; compare times with a "
            "tolerance or count steps with round(t_end / T).",
        ),
        "mismatch": (
            "Your outputs differ from the Python reference at t_end. Print the time you "
            "stopped at and the step size you used.",
            "The FMU samples its guidance every 'run.guidance_period' on its own clock, so "
            "any steps that land exactly on t_end work; the guidance period is the natural "
            "one. Stop at t_end, and read the outputs by the valueReference of each name.",
        ),
    },
)
def _check_outputs(answer: Any, fmu_path: Any = None) -> Outcome:
    from auvlab.fmu.cosim import fmu_capacities, start_values

    path = _fmu(fmu_path)
    caps = fmu_capacities(path)
    raised: list[BaseException] = []

    def recorded(*args: Any) -> Any:  # the learner's function, its exception kept
        try:
            return answer(*args)
        except Exception as exc:
            raised.append(exc)
            raise

    for scenario, names, t_end in _cases():
        start = start_values(scenario, *caps)
        where = (f"{scenario.name} (law {scenario.guidance.law}), {', '.join(names)} at "
                 f"t = {t_end} s")
        out, bad = call(recorded if callable(answer) else answer, "fmu_outputs", path,
                        dict(start), list(names), t_end)
        if bad:
            setter = (_refused_setter(raised[-1], path, where)
                      if bad.mistake == "raised" and raised else None)
            return setter or bad
        got, bad = as_array(out, "the outputs", (len(names),))
        if bad:
            return bad
        assert got is not None
        ref = simulate(scenario)
        T = scenario.run.guidance_period
        i = int(round(t_end / T))

        def at(k: int, ref: Any = ref, names: tuple[str, ...] = names) -> np.ndarray:
            return np.array([float(ref[n][k]) for n in names])

        def close(a: np.ndarray, b: np.ndarray) -> bool:
            return bool(np.allclose(a, b, rtol=0.0, atol=1e-6))

        if close(got, at(i)):
            continue
        if close(got, at(i - 1)):
            return wrong(f"{where}: your values are the reference's at t = "
                         f"{t_end - T:.1f} s.", "one_step_short")
        if i + 1 < len(ref) and close(got, at(i + 1)):
            return wrong(f"{where}: your values are the reference's at t = "
                         f"{t_end + T:.1f} s.", "one_step_long")
        if close(got, _fmpy_run(path, {}, names, t_end, T)):
            return wrong(f"{where}: your values are those of the FMU's default "
                         f"scenario.", "start_ignored")
        reals = {k: v for k, v in start.items() if isinstance(v, float)}
        if close(got, _fmpy_run(path, reals, names, t_end, T)):
            return wrong(f"{where}: only the Real start values took effect.",
                         "types_skipped")
        return wrong(f"{where}: yours {np.round(got, 5).tolist()}, Python "
                     f"{np.round(at(i), 5).tolist()}.", "mismatch")
    return right("the FMU, stepped by your code, gives the Python reference's outputs "
                 "(to 1e-6) for an LOS run at 0.9 m/s and an MPC run in waves at 1.2 m/s.")
