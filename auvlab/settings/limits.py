"""Named bounds of the settings, and the FMU's range table derived from the schema.

The ranges themselves are declared once, in the settings dataclasses (auvlab.settings.
scenario, via auvlab.settings.schema.setting); this module holds the constants they are
written with, and [`fmu_ranges()`][auvlab.settings.limits.fmu_ranges], the closed range
[min, max] of every FMU parameter keyed by its FMU name (the setting's TOML path, see
[`fmu_name()`][auvlab.settings.limits.fmu_name] for the naming rule), walked from that
schema. The same numbers go into the FMU's modelDescription.xml (min/max) and its generated
``model_vars.h``, where ``closed_loop.c``'s ``validate()`` checks them, so Python and C
refuse the same values. Relations between parameters (Nc <= Np, Q_min <= Q_max, T1 > T,
added mass, fin moments non-zero, waypoint spacing, water depth 0 or >= MIN_WATER_DEPTH) are
checked beside the ranges, by each side.
"""

from __future__ import annotations

import functools
import math
from typing import Any

#: The FMU's box-QP size limit on guidance.mpc.Nc (boxqp.h BOXQP_MAX_N).
MAX_NC = 16
#: Longest prediction horizon (Python and FMU).
MAX_NP = 200
#: Largest magnitude of a horizontal coordinate (xi, eta) of a waypoint or of the start
#: position, m: 100 times the 100 m x 100 m seabed of (58), so "far outside the seabed"
#: (such as 1e300) is refused.
MAX_HORIZONTAL = 1e4
#: Depth range of a waypoint or of the start position, m (zeta positive down: the model's
#: waves and hydrostatics need the vehicle in the water, zeta >= 0).
DEPTH_RANGE = (0.0, 1e4)
#: Smallest accepted value of a quantity that must be > 0 (gains, weights, time constants,
#: masses): refuses subnormal and other meaningless tiny values such as 5e-324.
TINY = 1e-6
#: Largest magnitude of a vehicle coefficient (SI units).
MAX_COEFFICIENT = 1e6
#: (0, pi/2) as a closed interval.
HALF_PI_OPEN = math.pi / 2 - 1e-6
#: Smallest magnitude of the fin moment coefficients M_uuds, N_uudr (the laws divide by
#: them) and smallest finite water depth (m), checked in C beside the ranges.
MIN_FIN_MOMENT = TINY
MIN_WATER_DEPTH = 0.01


def fmu_name(path: str, spec: Any) -> str | None:
    """The FMU variable of the setting at TOML path ``path`` (None: not in the FMU).

    The naming rule of the FMU, in one place:

    * a setting that is an FMU parameter has its TOML path as name (``guidance.mpc.T1``,
      ``run.guidance_period``, ``gains.k4``, ``vehicle.mass``); a choice is an Integer,
      the index of its value in the setting's choices (``guidance.law``: 0 = mpc,
      1 = los), a bool a Boolean;
    * a setting whose ``fmu`` metadata is "" is not in the FMU (it is used before the FMU
      is built: ``waves.kind``, ``waves.height``, ``run.duration``, ...);
    * the coordinates of a list of points name their FMU array in ``fmu``: the TOML
      ``path.waypoints = [[xi, eta, zeta], ...]`` is ``path.n`` and the arrays
      ``path.xi[i]``, ``path.eta[i]``, ``path.zeta[i]`` (FMI structured names);
    * FMU-only variables (no setting) are named by auvlab.fmu.closed_loop, under names
      that are no TOML path: the wave components ``wave_components.n`` and the arrays
      ``wave_components.amplitude[i]``, ``.omega[i]``, ``.wavenumber[i]``, ``.phase[i]``
      (the waves reach the FMU only as these components, so ``waves.kind``, ``height``,
      ``period``, ``phase``, ... are ``fmu = ""``), ``initial.surge_given``, and the
      outputs, named as the signals of auvlab.results.trajectory.SIGNAL_INFO (no dot).

    [`fmu_specs()`][auvlab.settings.limits.fmu_specs] refuses any other ``fmu`` name.
    """
    if spec.fmu is None:
        return path
    return spec.fmu or None


def _closed(name: str, spec: Any) -> tuple[float, float] | None:
    if spec.fmu_range is not None:
        return (spec.fmu_range[0], spec.fmu_range[1])
    if spec.choices is not None:
        return (0, len(spec.choices) - 1)
    if spec.kind not in ("float", "int"):
        return None
    if spec.low is None or spec.high is None or spec.low_open or spec.high_open:
        raise ValueError(f"FMU parameter {name} needs a closed range in the schema")
    return (spec.low, spec.high)


@functools.cache
def fmu_specs() -> dict[str, Any]:
    """FMU variable (arrays: their base name) -> its schema entry, walked from the
    schema of Scenario, its waypoints and the FMU's wave components.

    Raises:
        ValueError: a setting outside a list of points has an ``fmu`` name other than ""
            (its FMU name must be its TOML path, see
            [`fmu_name()`][auvlab.settings.limits.fmu_name]).
    """
    from auvlab.settings.scenario import Scenario, WaveComponentLimits
    from auvlab.settings.schema import iter_settings

    out: dict[str, Any] = {}
    for path, spec, _ in iter_settings(Scenario):
        if spec.kind == "points" and spec.item is not None:
            for ipath, ispec, _ in iter_settings(spec.item, path):
                name = fmu_name(ipath, ispec)
                if name:
                    out[name] = ispec
            continue
        if spec.fmu:
            raise ValueError(f"setting {path}: its FMU name is its TOML path (fmu= is only "
                             f"'' or, for a point's coordinates, the array's name)")
        name = fmu_name(path, spec)
        if name:
            out[name] = spec
    for path, spec, _ in iter_settings(WaveComponentLimits, "wave_components"):
        name = fmu_name(path, spec)
        if name:
            out[name] = spec
    return out


@functools.cache
def fmu_ranges() -> dict[str, tuple[float, float]]:
    """FMU variable (arrays: their base name) -> closed range [min, max] (the table the
    FMU's modelDescription.xml and C range checks are written from)."""
    out: dict[str, tuple[float, float]] = {}
    for name, spec in fmu_specs().items():
        rng = _closed(name, spec)
        if rng is not None:
            out[name] = rng
    return out


def range_of(name: str) -> tuple[float, float] | None:
    """The closed range [min, max] of FMU variable ``name`` (arrays: base name), or None."""
    return fmu_ranges().get(name)

