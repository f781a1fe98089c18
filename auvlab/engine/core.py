"""The compiled closed loop, loaded in-process with ctypes, and one run on it.

[`simulate_c()`][auvlab.engine.core.simulate_c] is
[`auvlab.model.loop.simulate()`][auvlab.model.loop.simulate] on the C core of the FMU: the
same cascade (spline (1)-(8), REMUS 100 (15)-(18), waves, Frenet errors (20)-(25),
virtual target (26)-(30), LTV-MPC (31)-(43) or LOS, ADSMC (44)-(55), RK4 with the
guidance command held over each T), the same stop rules (duration, path end, leaving the
physical envelope of ``auvlab.model.envelope``) and the same
[`Trajectory`][auvlab.results.trajectory.Trajectory] with the same ``meta``. ``qp_time`` is
the wall time of the guidance step on both engines, of different solvers (the C core's
exact box QP of two channels, the Python engine's DAQP or cvxpy).

Each process loads each library once ([`load_library()`][auvlab.engine.core.load_library]
keeps a handle per array capacity), so the workers of a sweep pay for loading once.
"""

from __future__ import annotations

import ctypes
import logging
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from auvlab.engine.build import (
    EngineUnavailableError,
    build_library,
    capacities_for,
    plan_build,
)
from auvlab.model.envelope import Divergence
from auvlab.model.path import NaturalCubicSpline
from auvlab.results.trajectory import SIGNALS, Trajectory
from auvlab.settings.scenario import Scenario

log = logging.getLogger(__name__)

_DOUBLE_P = ctypes.POINTER(ctypes.c_double)
_INT_P = ctypes.POINTER(ctypes.c_int)
_MESSAGE_SIZE = 4096
_REASONS = {0: "duration", 1: "path end"}


class EngineError(RuntimeError):
    """The C core refused a scenario (its message names the parameter)."""


@dataclass
class Library:
    """A loaded engine library: its path, entry point and variable layout."""

    path: Path
    capacities: tuple[int, int]
    entry: Callable[..., int]
    counts: tuple[int, int, int]  # Real, Integer, Boolean values
    out_index: np.ndarray  # index in the Real array of each of SIGNALS[1:]
    first: dict[str, tuple[str, int]]  # parameter name -> (type, index of element 0)


_LOADED: dict[tuple[int, int], Library] = {}


def _table(scenario: Scenario, capacities: tuple[int, int]) -> list[Any]:  # Scalars
    from auvlab.fmu.closed_loop import MODEL_IDENTIFIER, closed_loop_variables
    from auvlab.fmu.spec import ModelSpec, expand

    variables = closed_loop_variables(scenario, path_capacity=capacities[0],
                                      wave_capacity=capacities[1])
    return expand(ModelSpec(MODEL_IDENTIFIER, "", (), variables))


def load_library(capacities: tuple[int, int] = capacities_for(0, 0)) -> Library:
    """The engine library with these array capacities, built on first use and loaded
    once per process.

    Raises:
        EngineUnavailableError: it cannot be built (no compiler, compile error) or loaded.
    """
    lib = _LOADED.get(capacities)
    if lib is not None:
        return lib
    plan = plan_build(capacities)
    path = build_library(plan)
    try:
        cdll = ctypes.CDLL(str(path))
        entry = cdll.auvlab_engine_run
    except (OSError, AttributeError) as exc:
        raise EngineUnavailableError(f"cannot load the C engine {path}: {exc}") from exc
    entry.restype = ctypes.c_int
    entry.argtypes = [_DOUBLE_P, ctypes.c_int, _INT_P, ctypes.c_int, _INT_P, ctypes.c_int,
                      _INT_P, ctypes.c_int, ctypes.c_int, _DOUBLE_P, _INT_P, _DOUBLE_P,
                      ctypes.c_char_p, ctypes.c_int]
    scalars = _table(Scenario(), capacities)
    counts = tuple(sum(1 for s in scalars if s.type == t) for t in ("Real", "Integer", "Boolean"))
    real_index = {s.name: s.index for s in scalars if s.type == "Real"}
    out_index = np.array([real_index[n] for n in SIGNALS[1:]], dtype=np.intc)
    first: dict[str, tuple[str, int]] = {}
    for s in scalars:
        if s.causality == "parameter":
            first.setdefault(s.name.partition("[")[0], (s.type, s.index))
    lib = Library(path, capacities, entry, counts, out_index, first)  # type: ignore[arg-type]
    _LOADED[capacities] = lib
    return lib


def _values(scenario: Scenario, lib: Library) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    real = np.zeros(lib.counts[0])
    integer = np.zeros(lib.counts[1], dtype=np.intc)
    boolean = np.zeros(lib.counts[2], dtype=np.intc)
    arrays: dict[str, np.ndarray] = {"Real": real, "Integer": integer, "Boolean": boolean}
    from auvlab.fmu.closed_loop import closed_loop_variables

    # the same table as the FMU's start values (auvlab.fmu.cosim.start_values), written
    # straight into the value arrays at the layout of the loaded library
    for var in closed_loop_variables(scenario, path_capacity=lib.capacities[0],
                                     wave_capacity=lib.capacities[1]):
        if var.causality != "parameter":
            continue
        kind, index = lib.first[var.name]
        if var.size == 1:
            arrays[kind][index] = var.start
        else:
            arrays[kind][index:index + var.size] = var.start
    return real, integer, boolean


_LENGTHS: dict[tuple[tuple[float, float, float], ...], float] = {}


def _path_length(waypoints: tuple[tuple[float, float, float], ...]) -> float:
    """NaturalCubicSpline(waypoints).length(), remembered (sweep cases share paths)."""
    length = _LENGTHS.get(waypoints)
    if length is None:
        if len(_LENGTHS) > 64:
            _LENGTHS.clear()
        length = _LENGTHS[waypoints] = NaturalCubicSpline(waypoints).length()
    return length


def _ptr(a: np.ndarray, kind: type) -> object:
    return a.ctypes.data_as(ctypes.POINTER(kind))


def simulate_c(scenario: Scenario, path: NaturalCubicSpline | None = None,
               progress: Callable[[float, float], None] | None = None) -> Trajectory:
    """Run ``scenario`` on the compiled C core; the same result as
    [`auvlab.model.loop.simulate()`][auvlab.model.loop.simulate] (to round-off).

    Args:
        scenario: the experiment.
        path: only its length is used (``meta["path_length"]``); the C core builds the
            spline (1)-(8) from ``scenario.path.waypoints`` itself.
        progress: called once, as ``progress(t_end, duration)``, after the run (it takes
            milliseconds).

    Raises:
        EngineUnavailableError: the library cannot be built or loaded here.
        EngineError: the C core refused the scenario (message names the parameter).
        ParameterError: the scenario exceeds the C core's limits (e.g. guidance.mpc.Nc > 16), or
            the run is outside the envelope at t = 0 (as simulate()).
    """
    from auvlab.model.waves import wave_components

    run = scenario.run
    n_waves = len(wave_components(scenario.waves)) if scenario.waves.kind != "none" else 0
    caps = capacities_for(len(scenario.path.waypoints), n_waves)
    lib = load_library(caps)
    real, integer, boolean = _values(scenario, lib)
    T = run.guidance_period
    n_steps = int(math.floor(run.duration / T + 1e-9))
    width = len(SIGNALS)
    rows = np.empty((n_steps + 1, width))
    info = np.zeros(5, dtype=np.intc)
    final = np.zeros(3)
    message = ctypes.create_string_buffer(_MESSAGE_SIZE)
    rc = lib.entry(_ptr(real, ctypes.c_double), real.size, _ptr(integer, ctypes.c_int),
                   integer.size, _ptr(boolean, ctypes.c_int), boolean.size,
                   _ptr(lib.out_index, ctypes.c_int), lib.out_index.size, n_steps + 1,
                   _ptr(rows, ctypes.c_double), _ptr(info, ctypes.c_int),
                   _ptr(final, ctypes.c_double), message, _MESSAGE_SIZE)
    if rc == -1:
        text = message.value.decode(errors="replace").strip() or "refused the scenario"
        raise EngineError(f"C engine: {text}")
    if rc != 0:
        raise EngineUnavailableError(f"the C engine {lib.path} failed with code {rc}")
    n, failures, reason, at_end, code = (int(x) for x in info)
    divergence = Divergence(float(final[1]), code, float(final[2])) if reason == 2 else None
    if divergence is not None and divergence.time == 0.0:
        raise divergence.as_error(scenario)
    stop_reason = "diverged" if divergence is not None else _REASONS[reason]
    if failures:
        log.warning("scenario %s: %d guidance steps failed (previous command held)",
                    scenario.name, failures)
    data = rows[:n]
    reached = bool(at_end) or bool(final[0] >= len(scenario.path.waypoints) - 1)
    meta: dict[str, object] = {
        "scenario": scenario.name, "guidance": scenario.guidance.law,
        "qp_failures": failures, "stop_reason": stop_reason,
        "reached_path_end": reached, "final_time": float(data[-1, 0]) if n else 0.0,
        "path_length": path.length() if path is not None else
        _path_length(tuple((float(a), float(b), float(c))
                           for a, b, c in scenario.path.waypoints)),
    }
    if divergence is not None:
        meta["divergence"] = divergence.describe(scenario)
        log.warning("scenario %s diverged: %s", scenario.name, meta["divergence"])
    if progress is not None and n:
        progress(float(data[-1, 0]), run.duration)
    return Trajectory({name: data[:, i].copy() for i, name in enumerate(SIGNALS)}, meta)
