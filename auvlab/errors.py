"""Errors raised by auvlab, and the small checks every settings object uses.

Every check names the field it rejects and the range it accepts, so a bad TOML
file or option fails before any work starts with a message a user can act on.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable, Sequence
from typing import Any


class ParameterError(ValueError):
    """A setting is outside its allowed range.

    Attributes:
        field: dotted name of the setting, e.g. ``"guidance.mpc.Nc"`` (its TOML path).
        value: the rejected value.
        allowed: human-readable description of the accepted range.
    """

    def __init__(self, field: str, value: object, allowed: str) -> None:
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(f"{field} = {value!r} is not allowed; expected {allowed}")


class SolverError(RuntimeError):
    """A numerical solver did not return a usable answer."""


def _is_bool(value: Any) -> bool:
    """bool or numpy.bool_ (neither is a number here)."""
    return isinstance(value, bool) or type(value).__name__ == "bool_"


def check_finite(field: str, value: float) -> float:
    """``value`` as a float; any real number type (numpy scalars included) but bool."""
    if not isinstance(value, numbers.Real) or _is_bool(value):
        raise ParameterError(field, value, "a finite number")
    v = float(value)
    if not math.isfinite(v):
        raise ParameterError(field, value, "a finite number")
    return v


def check_positive(field: str, value: float) -> float:
    v = check_finite(field, value)
    if v <= 0.0:
        raise ParameterError(field, value, "a finite number > 0")
    return v


def check_nonnegative(field: str, value: float) -> float:
    v = check_finite(field, value)
    if v < 0.0:
        raise ParameterError(field, value, "a finite number >= 0")
    return v


def check_range(
    field: str, value: float, low: float, high: float, *, low_open: bool = False,
    high_open: bool = False,
) -> float:
    v = check_finite(field, value)
    too_low = v <= low if low_open else v < low
    too_high = v >= high if high_open else v > high
    if too_low or too_high:
        lb = "(" if low_open else "["
        hb = ")" if high_open else "]"
        raise ParameterError(field, value, f"a number in {lb}{low:g}, {high:g}{hb}")
    return v


def check_int(field: str, value: int, low: int, high: int | None = None) -> int:
    """``value`` as an int; any integer type (numpy scalars included) but bool."""
    if not isinstance(value, numbers.Integral) or _is_bool(value):
        raise ParameterError(field, value, "an integer")
    i = int(value)
    if i < low or (high is not None and i > high):
        allowed = f"an integer >= {low}" if high is None else f"an integer in [{low}, {high}]"
        raise ParameterError(field, value, allowed)
    return i


def check_choice(field: str, value: str, choices: Iterable[str]) -> str:
    options = tuple(choices)
    if not isinstance(value, str) or value not in options:
        raise ParameterError(field, value, "one of " + ", ".join(repr(c) for c in options))
    return value


MIN_WAYPOINT_GAP = 1e-6  # m, consecutive waypoints closer than this are "repeated"


def check_waypoints(field: str, points: Sequence[Sequence[float]],
                    ) -> tuple[tuple[float, float, float], ...]:
    """Waypoints of a spline path: at least 2, three finite coordinates each, no point
    repeating the one before it (the tridiagonal system (8) would give a zero-length
    segment). Returns them as a tuple of float triples."""
    pts: list[tuple[float, float, float]] = []
    for i, p in enumerate(points):
        coords = tuple(p)
        if len(coords) != 3:
            raise ParameterError(f"{field}[{i}]", coords, "three coordinates [xi, eta, zeta]")
        try:
            xyz = tuple(float(c) for c in coords)
        except (TypeError, ValueError):
            raise ParameterError(f"{field}[{i}]", coords, "three numbers") from None
        if not all(math.isfinite(c) for c in xyz):
            raise ParameterError(f"{field}[{i}]", coords, "finite coordinates")
        if pts and math.dist(xyz, pts[-1]) < MIN_WAYPOINT_GAP:
            raise ParameterError(f"{field}[{i}]", coords,
                                 "a point distinct from the previous waypoint")
        pts.append(xyz)  # type: ignore[arg-type]
    if len(pts) < 2:
        raise ParameterError(field, len(pts), "at least 2 waypoints")
    return tuple(pts)
