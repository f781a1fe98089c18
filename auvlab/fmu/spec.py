"""The variable table of an FMU: the single source of truth for value references, names,
units, descriptions, causality, variability and start values.

A [`ModelSpec`][auvlab.fmu.spec.ModelSpec] lists [`Variable`][auvlab.fmu.spec.Variable]
entries (an entry with ``size`` > 1 is an array, expanded to scalars ``name[0]``,
``name[1]``, ... in FMI's structured naming). Value references are the positions of the
expanded scalars in the table (0, 1, 2, ...), so the table's order fixes them;
[`expand()`][auvlab.fmu.spec.expand] gives the scalars with their references. Both the
``modelDescription.xml`` and the C header ``model_vars.h`` are written from it (see
[`auvlab.fmu.build`][auvlab.fmu.build]), so the two can never disagree.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

from auvlab import __version__
from auvlab.errors import ParameterError

TYPES = ("Real", "Integer", "Boolean")
CAUSALITIES = ("parameter", "calculatedParameter", "input", "output", "local")
VARIABILITIES = ("constant", "fixed", "tunable", "discrete", "continuous")

#: SI decomposition (FMI BaseUnit exponents, factor) of every unit a table may use.
UNITS: dict[str, dict[str, float]] = {
    "s": {"s": 1},
    "m": {"m": 1},
    "kg": {"kg": 1},
    "rad": {"rad": 1},
    "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "rad/s": {"rad": 1, "s": -1},
    "rad/s2": {"rad": 1, "s": -2},
    "1/s": {"s": -1},
    "1/m": {"m": -1},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "N/m": {"kg": 1, "s": -2},
    "N.s/m": {"kg": 1, "s": -1},
    "J": {"kg": 1, "m": 2, "s": -2},
    "kg.m2": {"kg": 1, "m": 2},
    "rpm": {"rad": 1, "s": -1, "factor": 2.0 * math.pi / 60.0},
}

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*$")


@dataclass(frozen=True)
class Variable:
    """One entry of the table (a scalar, or an array when ``size`` > 1).

    ``start`` is required for parameters and inputs (a sequence of ``size`` values or one
    value repeated for arrays) and must be ``None`` for outputs, calculated parameters and
    locals (their values are calculated by the model).
    """

    name: str
    type: str = "Real"
    causality: str = "output"
    variability: str = "continuous"
    start: float | int | bool | tuple[float, ...] | None = None
    unit: str | None = None
    description: str = ""
    size: int = 1
    #: closed range [min, max] of a parameter's value (None: no bound); written to
    #: modelDescription.xml as min/max and to model_vars.h for the C range checks
    min: float | None = None
    max: float | None = None


@dataclass(frozen=True)
class Scalar:
    """An expanded scalar variable with its value reference and per-type index.

    ``c_name`` is the name in C macros: dots become underscores (``vehicle.mass`` ->
    ``R_vehicle_mass``), array elements get their index (``path.xi[3]`` -> ``path_xi_3``).
    """

    name: str
    c_name: str
    type: str
    causality: str
    variability: str
    start: float | int | bool | None
    unit: str | None
    description: str
    value_reference: int
    index: int
    min: float | None = None
    max: float | None = None

    @property
    def initial(self) -> str | None:
        """FMI ``initial`` attribute implied by causality (None: attribute omitted)."""
        if self.causality == "parameter":
            return "exact"
        if self.causality == "input":
            return None
        return "calculated"


@dataclass(frozen=True)
class ModelSpec:
    """An FMU: identity, the C sources of its core, default experiment, variable table."""

    model_identifier: str
    description: str
    core_sources: tuple[str, ...]
    variables: tuple[Variable, ...]
    start_time: float = 0.0
    stop_time: float = 10.0
    step_size: float = 0.1
    version: str = __version__
    author: str = "auvlab developers"
    extra_headers: tuple[str, ...] = field(default_factory=tuple)
    #: the parameter whose start value is the internal step (FMI 3.0
    #: fixedInternalStepSize); None: the default experiment's step size
    internal_step_variable: str | None = None
    #: named numbers of the model's C checks beyond the per-variable ranges, written to
    #: model_vars.h as ``#define NAME value`` and ``#define NAME_TEXT "value"``
    constants: tuple[tuple[str, float], ...] = ()


def _check_variable(v: Variable) -> None:
    where = f"fmu.variables[{v.name!r}]"
    if not _NAME.match(v.name):
        raise ParameterError(f"{where}.name", v.name, "identifiers joined by dots")
    if v.type not in TYPES:
        raise ParameterError(f"{where}.type", v.type, "one of " + ", ".join(TYPES))
    if v.causality not in CAUSALITIES:
        raise ParameterError(f"{where}.causality", v.causality, ", ".join(CAUSALITIES))
    if v.variability not in VARIABILITIES:
        raise ParameterError(f"{where}.variability", v.variability, ", ".join(VARIABILITIES))
    if v.type != "Real" and v.variability == "continuous":
        raise ParameterError(f"{where}.variability", v.variability,
                             "not 'continuous' for Integer and Boolean variables")
    if v.causality in ("parameter", "calculatedParameter") and v.variability not in (
            "fixed", "tunable"):
        raise ParameterError(f"{where}.variability", v.variability, "'fixed' or 'tunable'")
    needs_start = v.causality in ("parameter", "input")
    if needs_start and v.start is None:
        raise ParameterError(f"{where}.start", v.start, "a start value")
    if not needs_start and v.start is not None:
        raise ParameterError(f"{where}.start", v.start, "None (the value is calculated)")
    if v.unit is not None and v.unit not in UNITS:
        raise ParameterError(f"{where}.unit", v.unit, "one of " + ", ".join(UNITS))
    if v.unit is not None and v.type != "Real":
        raise ParameterError(f"{where}.unit", v.unit, "None for Integer and Boolean variables")
    if not isinstance(v.size, int) or v.size < 1:
        raise ParameterError(f"{where}.size", v.size, "an integer >= 1")
    if isinstance(v.start, tuple) and len(v.start) != v.size:
        raise ParameterError(f"{where}.start", v.start, f"{v.size} values")
    if (v.min is not None or v.max is not None) and v.type == "Boolean":
        raise ParameterError(f"{where}.min", v.min, "None for Boolean variables")
    for bound in (v.min, v.max):
        if bound is not None and not math.isfinite(bound):
            raise ParameterError(f"{where}.min/max", bound, "a finite number or None")
    if v.min is not None and v.max is not None and not v.min <= v.max:
        raise ParameterError(f"{where}.min", v.min, f"<= max = {v.max}")
    starts = v.start if isinstance(v.start, tuple) else (v.start,)
    for value in starts:
        if value is None or isinstance(value, bool):
            continue
        if (v.min is not None and value < v.min) or (v.max is not None and value > v.max):
            raise ParameterError(f"{where}.start", value, f"a value in [{v.min}, {v.max}]")


def _start_value(v: Variable, k: int) -> float | int | bool | None:
    value = v.start[k] if isinstance(v.start, tuple) else v.start
    if value is None:
        return None
    where = f"fmu.variables[{v.name!r}].start"
    if v.type == "Real":
        value = float(value)
        if not math.isfinite(value):
            raise ParameterError(where, value, "a finite number")
        return value
    if v.type == "Integer":
        if isinstance(value, bool) or int(value) != value:
            raise ParameterError(where, value, "an integer")
        return int(value)
    return bool(value)


def expand(spec: ModelSpec) -> list[Scalar]:
    """The scalars of ``spec`` in value-reference order (ParameterError on a bad table)."""
    scalars: list[Scalar] = []
    counts = dict.fromkeys(TYPES, 0)
    seen: set[str] = set()
    for v in spec.variables:
        _check_variable(v)
        if v.name in seen:
            raise ParameterError("fmu.variables", v.name, "unique variable names")
        seen.add(v.name)
        for k in range(v.size):
            name = v.name if v.size == 1 else f"{v.name}[{k}]"
            c_name = v.name.replace(".", "_") + ("" if v.size == 1 else f"_{k}")
            scalars.append(Scalar(
                name=name, c_name=c_name, type=v.type, causality=v.causality,
                variability=v.variability, start=_start_value(v, k), unit=v.unit,
                description=v.description, value_reference=len(scalars),
                index=counts[v.type], min=v.min, max=v.max))
            counts[v.type] += 1
    return scalars


def arrays(spec: ModelSpec) -> dict[str, tuple[str, int]]:
    """Array entries of ``spec``: name -> (type, size)."""
    return {v.name: (v.type, v.size) for v in spec.variables if v.size > 1}
