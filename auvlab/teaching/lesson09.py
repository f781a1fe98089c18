"""Lesson 09 exercises: drive the closed-loop FMU through fmpy by hand.

* ``parameter_defaults(fmu_path)`` -- every parameter of the FMU with its start value as
  a Python value of its FMI type (float, int, bool); checked against the
  ``modelDescription.xml`` read here with ``zipfile`` and ``xml.etree`` (not fmpy).
* ``fmu_outputs(fmu_path, start_values, names, t_end)`` -- instantiate
  ``fmpy.fmi2.FMU2Slave``, set start values by type, initialise, step to ``t_end`` with
  the guidance period and read outputs; checked against the Python reference
  ``auvlab.model.loop.simulate`` of the same scenario at the same time.

Both checkers need a built closed-loop FMU: pass ``fmu_path=...`` to ``check`` (the
lesson does), otherwise one is built once per process into a temporary folder.
"""

from __future__ import annotations

import functools
import tempfile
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


#: The checker's runs: (scenario, output names, t_end in s).
def _cases() -> list[tuple[Scenario, tuple[str, ...], float]]:
    los = paper_scenario("still_los1").with_changes(run={"duration": 4.0, "u_rd": 0.9})
    mpc = paper_scenario("wave_mpc").with_changes(run={"duration": 3.0, "u_rd": 1.2})
    return [(los, ("y_e", "z_e", "psi", "u_r"), 3.0),
            (mpc, ("x_e", "y_e", "theta", "sigma"), 2.5)]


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
        "Step with the guidance period (the parameter 'run.guidance_period') from t = 0 "
        "until t_end, i.e. round(t_end / T) calls of doStep(current_time, T); then getReal.",
    ),
    mistakes={
        "start_ignored": (
            "Your FMU ran its built-in defaults, not the scenario you were given: the start "
            "values were never set (or set after initialisation had ended).",
            "Parameters are set after instantiate() and before exitInitializationMode().",
        ),
        "types_skipped": (
            "The Real parameters were set, the Integer and Boolean ones were not: the "
            "guidance law, horizons and switches kept their defaults.",
            "Use setInteger for 'Integer' and setBoolean for 'Boolean' variables, each "
            "with its own valueReference.",
        ),
        "one_step_short": (
            "Your values are those one guidance period before t_end: one doStep is missing.",
            "Count the steps: from t = 0 to t_end there are t_end / T of them.",
        ),
        "one_step_long": (
            "Your values are those one guidance period after t_end: one doStep too many.",
            "Stop when the communication point reaches t_end; compare times with a "
            "tolerance or count steps with round(t_end / T).",
        ),
        "mismatch": (
            "Your outputs differ from the Python reference at t_end. Print the time you "
            "stopped at and the step size you used.",
            "The communication step must be the guidance period 'run.guidance_period' of the start "
            "values; read the outputs by the valueReference of each name.",
        ),
    },
)
def _check_outputs(answer: Any, fmu_path: Any = None) -> Outcome:
    from auvlab.fmu.cosim import fmu_capacities, start_values

    path = _fmu(fmu_path)
    caps = fmu_capacities(path)
    for scenario, names, t_end in _cases():
        start = start_values(scenario, *caps)
        out, bad = call(answer, "fmu_outputs", path, dict(start), list(names), t_end)
        if bad:
            return bad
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
        where = (f"{scenario.name} (law {scenario.guidance.law}), {', '.join(names)} at "
                 f"t = {t_end} s")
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
