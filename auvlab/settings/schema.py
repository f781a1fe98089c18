"""The settings schema: every setting is declared once, as a dataclass field with metadata.

[`setting()`][auvlab.settings.schema.setting] declares a field with its unit, range (or
choices), description and source; [`section()`][auvlab.settings.schema.section] a nested
table. From these declarations alone come

* the validation ([`validate()`][auvlab.settings.schema.validate], called by each
  dataclass' ``__post_init__``): a bad value is a ParameterError naming the TOML path and
  the allowed range with its unit; numpy scalars are accepted wherever a float or an int
  is;
* the mapping reader ([`from_mapping()`][auvlab.settings.schema.from_mapping]) used for
  the Scenario, the PlannerSettings and the sweep definition, and the TOML writer
  (auvlab.settings.toml_io);
* the walker [`iter_settings()`][auvlab.settings.schema.iter_settings] that
  docs/parameters.md and the FMU's range table (auvlab.settings.limits) are generated from.

Relations between fields (Nc <= Np, T1 > T, ...) are explicit checks in the dataclasses.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np

from auvlab.errors import ParameterError

#: Key of the schema entry in a dataclass field's metadata.
KEY = "auvlab"
KINDS = ("float", "int", "bool", "str", "point", "points", "section", "any")


@dataclass(frozen=True)
class Spec:
    """What one setting is. ``low``/``high`` bound numbers (``None``: unbounded); an end
    is open when ``low_open``/``high_open``. ``optional``: None is accepted (meaning given
    in ``doc``); ``allow_inf``: +inf is accepted beside the range. ``fmu``: None when
    the FMU parameter is named as the TOML path, "" when the FMU has no such variable,
    the array's name for a point's coordinate (the rule:
    auvlab.settings.limits.fmu_name); ``fmu_range``: the FMU's closed range when it
    differs (a capacity of the compiled model, or an encoding such as 0 = deep water).
    ``item``: for ``points``, the dataclass whose fields bound each coordinate."""

    kind: str
    unit: str = ""
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    choices: tuple[str, ...] | None = None
    optional: bool = False
    allow_inf: bool = False
    doc: str = ""
    source: str = ""
    fmu: str | None = None
    fmu_range: tuple[float, float] | None = None
    item: type | None = None
    section_type: type | None = None
    max_length: int | None = None

    def allowed(self) -> str:
        """The accepted values, in words (the ``expected ...`` of a ParameterError)."""
        unit = f" ({self.unit})" if self.unit and self.kind in ("float", "int") else ""
        if self.kind == "bool":
            text = "true or false (a bool)"
        elif self.kind == "str":
            text = ("one of " + ", ".join(repr(c) for c in self.choices) if self.choices
                    else "a string" + (f" of at most {self.max_length} characters"
                                       if self.max_length else ""))
        elif self.kind == "section":
            name = self.section_type.__name__ if self.section_type else "settings"
            text = f"a {name} (in TOML: a table of its fields)"
        elif self.kind == "point":
            text = "three finite numbers [xi, eta, zeta] (m)"
        elif self.kind == "points":
            text = "a list of [xi, eta, zeta] points (m)"
        elif self.kind in ("float", "int"):
            noun = "an integer" if self.kind == "int" else "a number"
            if self.low is None and self.high is None:
                text = f"{noun} (finite)"
            else:
                lo = "-inf" if self.low is None else _num(self.low)
                hi = "inf" if self.high is None else _num(self.high)
                lb = "(" if self.low_open or self.low is None else "["
                hb = ")" if self.high_open or self.high is None else "]"
                text = f"{noun} in {lb}{lo}, {hi}{hb}"
            if self.allow_inf:
                text += " or inf"
            text += unit
        else:
            text = self.doc or "a value"
        if self.optional:
            text += " (or the key left out)"
        return text


def _num(x: float) -> str:
    """A bound as written in a message: 1e5 and 1e-6, not 100000 and 1e-06."""
    if not isinstance(x, float):
        return str(x)
    if x != 0 and (abs(x) >= 1e5 or abs(x) < 1e-3):
        mantissa, exponent = f"{x:.6e}".split("e")
        return f"{mantissa.rstrip('0').rstrip('.')}e{int(exponent)}"
    return f"{x:.6g}"


def setting(default: Any, *, unit: str = "", low: float | None = None,
            high: float | None = None, low_open: bool = False, high_open: bool = False,
            choices: tuple[str, ...] | None = None, optional: bool = False,
            allow_inf: bool = False, doc: str, source: str, kind: str | None = None,
            fmu: str | None = None, fmu_range: tuple[float, float] | None = None,
            item: type | None = None, max_length: int | None = None) -> Any:
    """A dataclass field for one setting, its schema entry in the metadata."""
    if kind is None:
        kind = {bool: "bool", int: "int", float: "float", str: "str"}.get(type(default), "")
    if kind not in KINDS:
        raise TypeError(f"setting(): give kind= for default {default!r}")
    spec = Spec(kind=kind, unit=unit, low=low, high=high, low_open=low_open,
                high_open=high_open, choices=choices, optional=optional, allow_inf=allow_inf,
                doc=doc, source=source, fmu=fmu, fmu_range=fmu_range, item=item,
                max_length=max_length)
    return dataclasses.field(default=default, metadata={KEY: spec})


def section(cls: type, *, doc: str, source: str = "") -> Any:
    """A dataclass field holding a nested settings table (a dataclass of type ``cls``)."""
    spec = Spec(kind="section", doc=doc, source=source, section_type=cls)
    return dataclasses.field(default_factory=cls, metadata={KEY: spec})


def spec_of(f: dataclasses.Field[Any]) -> Spec | None:
    """The schema entry of a field (None: a field declared without the schema)."""
    spec = f.metadata.get(KEY)
    return spec if isinstance(spec, Spec) else None


_FIELDS: dict[type, tuple[tuple[str, Spec | None], ...]] = {}


def field_specs(cls: type) -> tuple[tuple[str, Spec | None], ...]:
    """(name, spec) of every field of dataclass ``cls``, in field order (cached)."""
    hit = _FIELDS.get(cls)
    if hit is None:
        hit = _FIELDS[cls] = tuple((f.name, spec_of(f)) for f in dataclasses.fields(cls))
    return hit


# --------------------------------------------------------------------------------------
# checking one value
# --------------------------------------------------------------------------------------
def _is_bool(v: Any) -> bool:
    return isinstance(v, bool | np.bool_)


def _real(path: str, spec: Spec, value: Any) -> float:
    if _is_bool(value) or not isinstance(value, numbers.Real):
        raise ParameterError(path, value, spec.allowed())
    try:
        return float(value)
    except (TypeError, ValueError, OverflowError):
        raise ParameterError(path, value, spec.allowed()) from None


def _in_range(spec: Spec, v: float) -> bool:
    if spec.low is not None and (v <= spec.low if spec.low_open else v < spec.low):
        return False
    return not (spec.high is not None and (v >= spec.high if spec.high_open else v > spec.high))


def check(path: str, spec: Spec, value: Any) -> Any:
    """``value`` validated against ``spec`` and normalised (numpy scalars to float/int,
    sequences to tuples); a bad one raises ParameterError naming ``path``."""
    if value is None:
        if spec.optional:
            return None
        raise ParameterError(path, value, spec.allowed())
    kind = spec.kind
    if kind == "float":
        v = value if type(value) is float else _real(path, spec, value)
        if spec.allow_inf and v == math.inf:
            return v
        if not math.isfinite(v) or not _in_range(spec, v):
            raise ParameterError(path, value, spec.allowed())
        return v
    if kind == "int":
        if type(value) is not int and (_is_bool(value)
                                       or not isinstance(value, numbers.Integral)):
            raise ParameterError(path, value, spec.allowed())
        i = int(value)
        if not _in_range(spec, i):
            raise ParameterError(path, value, spec.allowed())
        return i
    if kind == "bool":
        if not _is_bool(value):
            raise ParameterError(path, value, spec.allowed())
        return bool(value)
    if kind == "str":
        if not isinstance(value, str):
            raise ParameterError(path, value, spec.allowed())
        if spec.choices is not None and value not in spec.choices:
            raise ParameterError(path, value, spec.allowed())
        if spec.max_length is not None and len(value) > spec.max_length:
            raise ParameterError(path, value, spec.allowed())
        try:
            value.encode("utf-8")
        except UnicodeEncodeError:
            raise ParameterError(path, value, "text that UTF-8 can encode") from None
        return value
    if kind == "point":
        return _point(path, spec, value)
    if kind == "points":
        if isinstance(value, str | bytes | Mapping) or not hasattr(value, "__iter__"):
            raise ParameterError(path, value, spec.allowed())
        return tuple(_point(f"{path}[{i}]", spec, p) for i, p in enumerate(value))
    if kind == "section":
        if spec.section_type is not None and not isinstance(value, spec.section_type):
            raise ParameterError(path, value, spec.allowed())
        return value
    return value


def _point(path: str, spec: Spec, value: Any) -> tuple[float, float, float]:
    if isinstance(value, str | bytes | Mapping) or not hasattr(value, "__len__") \
            or len(value) != 3:
        raise ParameterError(path, value, "three coordinates [xi, eta, zeta] (m)")
    out = []
    for j, c in enumerate(value):
        if _is_bool(c) or not isinstance(c, numbers.Real) or not math.isfinite(float(c)):
            raise ParameterError(path, value, "three finite numbers [xi, eta, zeta] (m)")
        v = float(c)
        if spec.item is not None:  # the coordinate's own range, e.g. depth >= 0
            name, cspec = field_specs(spec.item)[j]
            if cspec is not None and not _in_range(cspec, v):
                raise ParameterError(path, value, f"{name} {cspec.allowed()}")
        out.append(v)
    return (out[0], out[1], out[2])


def validate(obj: Any, prefix: str) -> None:
    """Check every schema field of the dataclass instance ``obj`` (errors name
    ``<prefix>.<field>``) and store the normalised values (``obj`` is frozen)."""
    for name, spec in field_specs(type(obj)):
        if spec is None:
            continue
        value = getattr(obj, name)
        norm = check(f"{prefix}.{name}" if prefix else name, spec, value)
        if norm is not value:
            object.__setattr__(obj, name, norm)


# --------------------------------------------------------------------------------------
# the tree
# --------------------------------------------------------------------------------------
def iter_settings(tree: Any, prefix: str = "") -> Iterator[tuple[str, Spec, Any]]:
    """(TOML path, spec, value) of every leaf setting under ``tree`` -- a settings
    dataclass (values: its defaults) or an instance (values: its own) -- depth first in
    field order (``guidance.mpc.T1``, ...)."""
    obj = tree() if isinstance(tree, type) else tree
    for name, spec in field_specs(type(obj)):
        if spec is None:
            continue
        path = f"{prefix}.{name}" if prefix else name
        value = getattr(obj, name)
        if spec.kind == "section" and spec.section_type is not None \
                and any(s is not None for _, s in field_specs(spec.section_type)):
            yield from iter_settings(value, path)
        else:
            yield path, spec, value


def is_section(v: Any) -> bool:
    """A dataclass *instance* (a settings table)."""
    return hasattr(type(v), "__dataclass_fields__")


T = TypeVar("T")


def from_mapping(base: T, data: Any, prefix: str = "") -> T:
    """``base`` (a settings dataclass instance) with the keys of ``data`` (nested
    mappings, e.g. TOML tables) applied and validated. Unknown keys, tables where a value
    is expected and values where a table is expected raise ParameterError naming the
    TOML path and what is expected there, before anything is built."""
    where = prefix or "the document"
    specs = dict(field_specs(type(base)))
    if not isinstance(data, Mapping):
        raise ParameterError(where, data, _table_text(prefix, base, specs))
    changes: dict[str, Any] = {}
    for key, value in data.items():
        name = f"{prefix}.{key}" if prefix else str(key)
        if key not in specs:
            raise ParameterError(name, value, "a known key: " + ", ".join(sorted(specs)))
        current = getattr(base, key)
        if is_section(current):
            if isinstance(value, type(current)):
                changes[key] = value
            elif isinstance(value, Mapping):
                changes[key] = from_mapping(current, value, name)
            else:
                raise ParameterError(name, value, _table_text(
                    name, current, dict(field_specs(type(current)))))
        else:  # checked (by the same path) in the dataclass' __post_init__
            changes[key] = value
    try:
        return dataclasses.replace(base, **changes)  # type: ignore[type-var]
    except (TypeError, AttributeError) as exc:  # a field without a schema entry
        raise ParameterError(where, dict(data), f"values of the right type ({exc})") from None


def _table_text(prefix: str, obj: Any, specs: Mapping[str, Any]) -> str:
    keys = ", ".join(specs)
    table = f"a table [{prefix}]" if prefix else "a table"
    return f"{table} of {type(obj).__name__} settings (keys: {keys})"


def to_mapping(obj: Any) -> dict[str, Any]:
    """Plain nested dict (JSON/TOML-friendly: tuples as lists) of every field."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        out[f.name] = to_mapping(v) if is_section(v) else _plain(v)
    return out


def _plain(v: Any) -> Any:
    if isinstance(v, tuple | list):
        return [_plain(x) for x in v]
    return v
