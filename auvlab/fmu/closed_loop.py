"""The variable table of the closed-loop FMU (core ``closed_loop.c``), built from a
[`Scenario`][auvlab.settings.scenario.Scenario].

Every setting of the scenario that the closed loop uses is a parameter whose start value
is the scenario's value, named exactly as its TOML path (``vehicle.mass``, ``gains.k1``,
``guidance.mpc.Np``, ``run.u_rd``, ...; the rule is
[`auvlab.settings.limits.fmu_name()`][auvlab.settings.limits.fmu_name]), so a key of
scenario.toml can be set on the FMU as it is. Beside them:

* ``guidance.law`` (0 = MPC, 1 = LOS) and ``plant.model`` (0 = coupled, 1 = nominal) are
  Integers, the index of the choice;
* ``run.guidance_period`` is the guidance sample period T (FMI 3.0
  ``fixedInternalStepSize``); communication steps may be any h > 0;
* ``initial.surge_given``: false means u_r(0) = u_rd (the scenario's ``surge = None``);
* the waves as components (``wave_components.n`` and the arrays
  ``wave_components.amplitude[i]``, ``.omega[i]``, ``.wavenumber[i]``, ``.phase[i]``, from
  [`auvlab.model.waves.wave_components()`][auvlab.model.waves.wave_components]),
  ``waves.direction`` and ``waves.water_depth`` (0 = deep water);
* the waypoints (``path.n`` and the arrays ``path.xi[i]``, ``path.eta[i]``,
  ``path.zeta[i]``).

Array capacities are fixed when the FMU is built (at least 16 waypoints and 64 wave
components, more if the scenario needs them); unused entries are ignored.

Outputs: every signal of [`auvlab.results.trajectory.SIGNALS`][auvlab.results.trajectory.SIGNALS]
except ``t`` (the master's time), with the same name, plus ``path_end`` and ``qp_failures``.
"""

from __future__ import annotations

import math
from typing import Any

from auvlab.errors import MIN_WAYPOINT_GAP, ParameterError
from auvlab.fmu.spec import UNITS, ModelSpec, Variable
from auvlab.model.waves import wave_components
from auvlab.results.trajectory import SIGNAL_INFO, SIGNALS
from auvlab.settings.limits import (
    MAX_NC,
    MAX_NP,
    MIN_FIN_MOMENT,
    MIN_WATER_DEPTH,
    fmu_name,
    fmu_specs,
    range_of,
)
from auvlab.settings.scenario import Scenario
from auvlab.settings.schema import iter_settings

MODEL_IDENTIFIER = "auvlab_closed_loop"
MIN_WAYPOINTS = 16
MIN_WAVES = 64


def _unit(name: str) -> str | None:
    """The schema's unit of FMU variable ``name``, if FMI can declare it."""
    spec = fmu_specs().get(name)
    return spec.unit if spec is not None and spec.unit in UNITS else None


def _doc(name: str) -> str:
    spec = fmu_specs().get(name)
    return spec.doc if spec is not None else ""


def _par(name: str, start: float | int | bool, description: str | None = None,
         type: str = "Real") -> Variable:
    """A parameter; unit, range and (by default) description from the schema."""
    lo, hi = range_of(name) or (None, None)
    return Variable(name, type=type, causality="parameter", variability="fixed",
                    start=start, unit=_unit(name) if type == "Real" else None,
                    description=_doc(name) if description is None else description,
                    min=lo, max=hi)


def _setting_par(name: str, spec: Any, value: Any) -> Variable:
    """The FMU parameter of one setting: choices as their index, ints as Integers."""
    if spec.choices is not None:
        codes = ", ".join(f"{i} = {c}" for i, c in enumerate(spec.choices))
        return _par(name, spec.choices.index(value), f"{spec.doc} ({codes})", "Integer")
    kind = {"bool": "Boolean", "int": "Integer"}.get(spec.kind, "Real")
    return _par(name, value, type=kind)


#: Scenario sections whose settings are FMU parameters, in the table's order.
_PARAMETER_SECTIONS = ("run", "guidance", "gains", "vehicle", "plant", "initial")


def _arr(name: str, start: tuple[float, ...], size: int,
         description: str | None = None) -> Variable:
    lo, hi = range_of(name) or (None, None)
    return Variable(name, causality="parameter", variability="fixed", start=start,
                    unit=_unit(name), size=size, min=lo, max=hi,
                    description=_doc(name) if description is None else description)


def _capacity(field: str, needed: int, capacity: int | None, minimum: int) -> int:
    if capacity is None:
        return max(minimum, needed)
    if needed > capacity:
        raise ParameterError(field, needed, f"at most {capacity} (the FMU's capacity; "
                             "rebuild it for this scenario)")
    return capacity


def closed_loop_variables(scenario: Scenario, path_capacity: int | None = None,
                          wave_capacity: int | None = None) -> tuple[Variable, ...]:
    """The variable table for ``scenario`` (order fixes the value references).

    The array capacities default to max(16, waypoints) and max(64, wave components).
    """
    sc = scenario
    run, mpc, ini = sc.run, sc.guidance.mpc, sc.initial
    if mpc.Nc > MAX_NC:
        raise ParameterError("guidance.mpc.Nc", mpc.Nc, f"<= {MAX_NC} for the FMU")
    if mpc.Np > MAX_NP:
        raise ParameterError("guidance.mpc.Np", mpc.Np, f"<= {MAX_NP} for the FMU")
    out: list[Variable] = []
    for section in _PARAMETER_SECTIONS:  # in this order: it fixes the value references
        for path, spec, value in iter_settings(getattr(sc, section), section):
            name = fmu_name(path, spec)
            if name is None:
                continue
            if name == "initial.surge" and value is None:
                value = run.u_rd
            out.append(_setting_par(name, spec, value))
        if section == "initial":
            out.append(_par("initial.surge_given", ini.surge is not None,
                            "false: u_r(0) = run.u_rd", "Boolean"))
    comps = wave_components(sc.waves)
    nw = len(comps)
    cap_w = _capacity("waves.components", nw, wave_capacity, MIN_WAVES)

    def padded(values: tuple[float, ...], fill: float) -> tuple[float, ...]:
        return tuple(values) + (fill,) * (cap_w - len(values))

    depth = 0.0 if comps.water_depth == math.inf else comps.water_depth
    out += [
        Variable("wave_components.n", type="Integer", causality="parameter", variability="fixed",
                 start=nw, description="number of wave components in use", min=0,
                 max=cap_w),
        _arr("wave_components.amplitude", padded(comps.amplitude, 0.0), cap_w),
        _arr("wave_components.omega", padded(comps.omega, 1.0), cap_w),
        _arr("wave_components.wavenumber", padded(comps.wavenumber, 1.0), cap_w),
        _arr("wave_components.phase", padded(comps.phase, 0.0), cap_w,
             "wave component phase phi_i"),
        _par("waves.direction", comps.direction),
        _par("waves.water_depth", depth, "water depth h (0 = deep water)"),
    ]
    pts = sc.path.waypoints
    cap_p = _capacity("path.waypoints", len(pts), path_capacity, MIN_WAYPOINTS)
    last = pts[-1]
    pad = [last] * (cap_p - len(pts))
    allp = list(pts) + pad
    out += [
        Variable("path.n", type="Integer", causality="parameter", variability="fixed",
                 start=len(pts), description="number of waypoints in use", min=2,
                 max=cap_p),
    ]
    out += [_arr(f"path.{axis}", tuple(p[i] for p in allp), cap_p)
            for i, axis in enumerate(("xi", "eta", "zeta"))]
    for name in SIGNALS:
        if name == "t":
            continue
        unit, text = SIGNAL_INFO[name].unit or None, SIGNAL_INFO[name].description
        out.append(Variable(name, unit=unit, description=text))
    out += [
        Variable("path_end", type="Boolean", variability="discrete",
                 description="the virtual target reached the end of the path"),
        Variable("qp_failures", type="Integer", variability="discrete",
                 description="guidance steps whose QP failed so far"),
    ]
    return tuple(out)


def stop_time(scenario: Scenario) -> float:
    """The last whole guidance period at or before ``run.duration``."""
    T = scenario.run.guidance_period
    return math.floor(scenario.run.duration / T + 1e-9) * T


def closed_loop_spec(scenario: Scenario | None = None) -> ModelSpec:
    """The closed-loop FMU for ``scenario`` (default: the package's default scenario).

    The default experiment runs the scenario's duration (whole guidance periods) with
    the output interval T.
    """
    sc = scenario if scenario is not None else Scenario()
    T = sc.run.guidance_period
    return ModelSpec(
        model_identifier=MODEL_IDENTIFIER,
        description="REMUS 100 path following: spline path + virtual target, LTV-MPC or "
                    "LOS guidance, ADSMC, waves (auvlab, C core)",
        core_sources=("closed_loop.c", "boxqp.c"),
        extra_headers=("boxqp.h", "envelope.h", "array_math.h"),
        variables=closed_loop_variables(sc),
        start_time=0.0,
        stop_time=stop_time(sc),
        step_size=T,
        internal_step_variable="run.guidance_period",
        constants=(("MODEL_MIN_FIN_MOMENT", MIN_FIN_MOMENT),
                   ("MODEL_MIN_WATER_DEPTH", MIN_WATER_DEPTH),
                   ("MODEL_MIN_WAYPOINT_GAP", MIN_WAYPOINT_GAP)),
    )
