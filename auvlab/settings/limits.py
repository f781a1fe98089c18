"""The one table of parameter ranges, shared by the Python settings and the C FMU.

Every numeric setting that the closed loop uses has a closed interval [min, max] here,
under the FMU's parameter name (``gains.k4``, ``mpc.T1``, ``initial.xi``, ...). The same
numbers are written into the FMU's modelDescription.xml (min/max) and its generated
``model_vars.h``, where ``closed_loop.c``'s ``validate()`` checks them, and
[`enforce()`][auvlab.settings.limits.enforce] applies them to the settings dataclasses of
[`auvlab.settings.scenario`][auvlab.settings.scenario], so Python and C refuse the same values:
physically
meaningless ones such as a subnormal gain (5e-324) or a start position of 1e300 m
included. Relations between parameters (Nc <= Np, Q_min <= Q_max, T1 > T, added mass)
are checked beside the ranges, by each side.
"""

from __future__ import annotations

import math
from dataclasses import fields
from typing import Any

from auvlab.errors import ParameterError

#: The FMU's box-QP size limit on mpc.Nc (boxqp.h BOXQP_MAX_N).
MAX_NC = 16
MAX_NP = 200

#: Largest magnitude of a horizontal coordinate (xi, eta) of a waypoint or of the start
#: position, m: 100 times the 100 m x 100 m seabed of (58), so "far outside the seabed"
#: (such as 1e300) is refused.
MAX_HORIZONTAL = 1e4
#: Depth range of a waypoint or of the start position, m (positive down).
DEPTH_RANGE = (-1e3, 1e4)
#: Smallest accepted value of a quantity that must be > 0 (gains, weights, time constants,
#: masses): refuses subnormal and other meaningless tiny values such as 5e-324.
TINY = 1e-6
#: Largest magnitude of a vehicle coefficient (SI units).
MAX_COEFFICIENT = 1e6
_HALF_PI_OPEN = math.pi / 2 - 1e-6  # (0, pi/2) as a closed interval

#: THE range table: FMU variable (arrays: their base name) -> closed interval [min, max].
#: The same numbers go into modelDescription.xml (min/max) and into model_vars.h, where
#: closed_loop.c's validate() checks every parameter against them. Relations between
#: parameters (Nc <= Np, T1 > T, Q_min <= Q_max, added mass, fin moments non-zero,
#: waypoint spacing, water depth 0 or >= MIN_WATER_DEPTH) are checked in C beside them.
RANGES: dict[str, tuple[float, float]] = {
    "run.u_rd": (0.01, 2.5),
    "run.T": (1e-3, 10.0),
    "run.substeps": (1, 1000),
    "guidance.law": (0, 1),
    "mpc.T1": (1e-3, 1e4),
    "mpc.T2": (1e-3, 1e4),
    "mpc.Nc": (1, MAX_NC),
    "mpc.Np": (1, MAX_NP),
    "mpc.Q_max": (TINY, 1e9),
    "mpc.Q_min": (0.0, 1e9),
    "mpc.Q33": (0.0, 1e9),
    "mpc.Q44": (0.0, 1e9),
    "mpc.R11": (TINY, 1e9),
    "mpc.R22": (TINY, 1e9),
    "mpc.Delta_L": (0.0, 1e4),
    "mpc.theta_ed_max": (TINY, _HALF_PI_OPEN),
    "mpc.psi_ed_max": (TINY, math.pi),
    "los.lookahead": (1e-3, 1e4),
    "los.theta_ed_max": (TINY, _HALF_PI_OPEN),
    "los.psi_ed_max": (TINY, math.pi),
    "plant.model": (0, 1),
    "plant.hydro_scale": (0.2, 5.0),
    "initial.xi": (-MAX_HORIZONTAL, MAX_HORIZONTAL),
    "initial.eta": (-MAX_HORIZONTAL, MAX_HORIZONTAL),
    "initial.zeta": DEPTH_RANGE,
    "initial.theta": (-_HALF_PI_OPEN, _HALF_PI_OPEN),
    "initial.psi": (-1e3, 1e3),
    "initial.surge": (-10.0, 10.0),
    "initial.sway": (-10.0, 10.0),
    "initial.heave": (-10.0, 10.0),
    "initial.pitch_rate": (-10.0, 10.0),
    "initial.yaw_rate": (-10.0, 10.0),
    "waves.amplitude": (0.0, 20.0),
    "waves.omega": (1e-3, 100.0),
    "waves.wavenumber": (1e-6, 1e3),
    "waves.phase": (-1e4, 1e4),
    "waves.direction": (-1e3, 1e3),
    "waves.water_depth": (0.0, 1e5),
    "path.xi": (-MAX_HORIZONTAL, MAX_HORIZONTAL),
    "path.eta": (-MAX_HORIZONTAL, MAX_HORIZONTAL),
    "path.zeta": DEPTH_RANGE,
}
for _g in ("k_xp", "k1", "k2", "k3", "k4", "k5", "k6", "k7", "k8", "k9", "k10", "k11",
           "c1", "c2", "c3"):
    RANGES[f"gains.{_g}"] = (TINY, 1000.0)
_POSITIVE_VEHICLE = ("mass", "weight", "buoyancy", "length", "diameter", "I_yy", "I_zz",
                     "prop_diameter", "thrust_coefficient", "water_density", "max_rpm")
#: Smallest magnitude of the fin moment coefficients M_uuds, N_uudr (the laws divide by
#: them) and smallest finite water depth (m), checked in C beside the ranges.
MIN_FIN_MOMENT = TINY
MIN_WATER_DEPTH = 0.01


def vehicle_range(name: str) -> tuple[float, float]:
    """The range of ``vehicle.<name>``."""
    if name in _POSITIVE_VEHICLE:
        return (TINY, MAX_COEFFICIENT)
    if name == "fin_limit":
        return (TINY, math.pi / 2)
    return (-MAX_COEFFICIENT, MAX_COEFFICIENT)


def range_of(name: str) -> tuple[float, float] | None:
    """The closed range [min, max] of FMU variable ``name`` (arrays: base name), or None."""
    if name.startswith("vehicle."):
        return vehicle_range(name.split(".", 1)[1])
    return RANGES.get(name)


#: FMU-only limits that are capacities of the compiled model, not ranges of a setting
#: (Python accepts more: larger horizons run on the Python engine).
CAPACITY_LIMITS = frozenset({"mpc.Nc", "mpc.Np", "run.substeps", "guidance.law",
                             "plant.model"})


def _fmt(x: float) -> str:
    return repr(float(x)) if isinstance(x, float) else str(x)


def check_in_range(field: str, value: Any, table_name: str) -> None:
    """Raise ParameterError naming ``field`` when ``value`` is outside the table's
    interval for ``table_name`` (no-op for names without a range)."""
    rng = range_of(table_name)
    if rng is None or value is None or isinstance(value, bool | str):
        return
    lo, hi = rng
    try:
        v = float(value)
    except (TypeError, ValueError):
        return  # the section's own checks name the type error
    if not (lo <= v <= hi):
        raise ParameterError(field, value, f"a number in [{_fmt(lo)}, {_fmt(hi)}]")


def enforce(obj: Any, table_prefix: str, field_prefix: str | None = None) -> None:
    """Check every field of the settings dataclass ``obj`` that has a range in the table
    under ``<table_prefix>.<field>``; errors name ``<field_prefix>.<field>``."""
    shown = field_prefix or table_prefix
    for f in fields(obj):
        name = f"{table_prefix}.{f.name}"
        if name in CAPACITY_LIMITS:
            continue
        check_in_range(f"{shown}.{f.name}", getattr(obj, f.name), name)
