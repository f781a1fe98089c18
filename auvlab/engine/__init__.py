"""The compiled closed loop behind ``--engine c``: the FMU's C core run in-process.

``auvlab follow``, ``reproduce`` and ``sweep`` run a case on one of two engines that give
the same [`Trajectory`][auvlab.results.trajectory.Trajectory]:

* ``python`` -- [`auvlab.model.loop.simulate()`][auvlab.model.loop.simulate], the readable
  reference;
* ``c`` -- [`simulate_c()`][auvlab.engine.core.simulate_c], the same sources as the FMU
  (``closed_loop.c``, ``boxqp.c``) built on first use and cached
  ([`auvlab.engine.build`][auvlab.engine.build]), loaded with ctypes.

[`select_engine()`][auvlab.engine.select_engine] picks the default: ``c`` where it can be
built and loaded, otherwise ``python`` with the reason.
"""

from __future__ import annotations

from collections.abc import Callable

from auvlab.engine.build import EngineUnavailableError, cache_dir, find_c_compiler
from auvlab.engine.core import EngineError, load_library, simulate_c
from auvlab.errors import ParameterError
from auvlab.model.path import NaturalCubicSpline
from auvlab.results.trajectory import Trajectory
from auvlab.settings.scenario import Scenario

ENGINES: tuple[str, ...] = ("c", "python")

__all__ = ["ENGINES", "EngineError", "EngineUnavailableError", "cache_dir", "engine_status",
           "find_c_compiler", "load_library", "select_engine", "simulate", "simulate_c"]


def engine_status() -> tuple[bool, str]:
    """(True, library path) if the C engine builds and loads here, else (False, why)."""
    try:
        return True, str(load_library().path)
    except EngineUnavailableError as exc:
        return False, str(exc)


def select_engine(requested: str | None = None) -> tuple[str, str | None]:
    """The engine to run and, when the default fell back to ``python``, a one-line note.

    Args:
        requested: ``"c"``, ``"python"`` or ``None`` (default: ``c`` where available).

    Raises:
        ParameterError: an unknown engine name.
        EngineUnavailableError: ``"c"`` was asked for explicitly and cannot be built/loaded.
    """
    if requested is not None and requested not in ENGINES:
        raise ParameterError("--engine", requested, "'c' or 'python'")
    if requested == "python":
        return "python", None
    ok, why = engine_status()
    if ok:
        return "c", None
    if requested == "c":
        raise EngineUnavailableError(why)
    return "python", f"auvlab: using the python engine: {why}"


def simulate(scenario: Scenario, path: NaturalCubicSpline | None = None,
             progress: Callable[[float, float], None] | None = None, *,
             engine: str = "python") -> Trajectory:
    """Run ``scenario`` on ``engine`` (``"c"`` or ``"python"``); same arguments and result
    as [`auvlab.model.loop.simulate()`][auvlab.model.loop.simulate]."""
    if engine == "c":
        return simulate_c(scenario, path, progress)
    if engine != "python":
        raise ParameterError("engine", engine, "'c' or 'python'")
    from auvlab.model.loop import simulate as simulate_python

    return simulate_python(scenario, path, progress)
